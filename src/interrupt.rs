//! Ctrl-C: the first press asks long runs (many frames, benches, sweeps) to stop at the next
//! frame boundary, so every Vulkan object is destroyed in order and no output is left
//! half-written; a second press exits at once.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Installs the handler (the binary does this; library users keep their own).
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        if REQUESTED.swap(true, Ordering::SeqCst) {
            eprintln!("\ninterrupted again: exiting now");
            std::process::exit(130);
        }
        eprintln!("\ninterrupted: stopping after the current frame (Ctrl-C again to exit at once)");
    });
}

/// Whether Ctrl-C was pressed.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// The error a loop returns when it stops for Ctrl-C; `main` turns it into exit status 130.
pub const MESSAGE: &str = "interrupted";
