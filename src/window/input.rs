//! What the user asks of a window, whichever window system delivered it.

/// What the user asked for, from the keyboard, the mouse or the window manager.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Input {
    /// Left/right arrows: the time of day, in minutes (±15).
    ShiftTime(i64),
    /// `T`: the next shadow technique.
    NextShadowTechnique,
    /// `E`: estimate the exposure from the ground, or lock it.
    ToggleExposure,
    /// `P`
    TogglePause,
    /// `S`
    Screenshot,
    /// `H`
    ToggleHelp,
    /// Esc, `Q` or the window's close button.
    Quit,
    /// The framebuffer's new size in pixels.
    Resized(u32, u32),
    /// A drag with the left button held, in pixels.
    Drag(f64, f64),
    /// The scroll wheel.
    Scroll(f64),
}

/// The keys, as the help overlay lists them.
pub const HELP: &[&str] = &[
    "Left/Right  time of day -/+ 15 min",
    "T  next shadow technique",
    "E  exposure: estimated / locked",
    "P  pause",
    "S  screenshot",
    "H  this help",
    "drag / wheel  turn / move the camera (view, markerless ar)",
    "Esc  quit",
];
