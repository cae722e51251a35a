//! Files that are never half-written: every output goes to a temporary file in the same folder
//! and is renamed over the target only once it is complete and flushed to disk. An interrupted
//! run leaves the old file or the new one, never a truncated mix; rename within one folder is
//! atomic on POSIX file systems.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use crate::output::OutputError;

/// The temporary file being written; removed if dropped without `commit` (an error or a panic
/// on the way), so failed runs leave nothing behind. A killed process leaves it, under a name
/// that says what it is, beside the untouched target.
pub struct AtomicFile {
    temp: PathBuf,
    target: PathBuf,
    committed: bool,
}

/// The prefix of temporary files (`.<name>.partial-<pid>-<n>`), for cleaning up and for tests.
pub const PARTIAL_MARK: &str = ".partial-";

impl AtomicFile {
    /// Creates the temporary file beside `target` and returns it with its guard.
    pub fn create(target: &Path) -> Result<(BufWriter<File>, AtomicFile), OutputError> {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let name = target.file_name().and_then(|n| n.to_str()).unwrap_or("output");
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let temp = target.with_file_name(format!(".{name}{PARTIAL_MARK}{}-{n}", std::process::id()));
        let file =
            File::create(&temp).map_err(|e| OutputError::Io(format!("{}: cannot create: {e}", temp.display())))?;
        Ok((BufWriter::new(file), AtomicFile { temp, target: target.to_path_buf(), committed: false }))
    }

    /// Flushes and syncs `writer` (which must be the one `create` returned), then renames the
    /// temporary file over the target.
    pub fn commit(mut self, writer: BufWriter<File>) -> Result<(), OutputError> {
        let at = |e: std::io::Error| OutputError::Io(format!("{}: {e}", self.target.display()));
        let file = writer.into_inner().map_err(|e| at(e.into_error()))?;
        file.sync_all().map_err(at)?;
        drop(file);
        std::fs::rename(&self.temp, &self.target).map_err(at)?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Asks the kernel to start writing `len` bytes of `file` from `offset` to disk without
/// waiting, so that the sync at `commit` finds less left to do (a no-op off Linux).
pub fn start_writeback(file: &File, offset: u64, len: u64) {
    #[cfg(target_os = "linux")]
    {
        use std::os::fd::AsRawFd;
        // SAFETY: a plain system call on an open descriptor; its failure only loses the hint.
        unsafe {
            libc::sync_file_range(file.as_raw_fd(), offset as i64, len as i64, libc::SYNC_FILE_RANGE_WRITE);
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (file, offset, len);
}

/// Writes `bytes` to `path` atomically.
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_with(path, |w| w.write_all(bytes).map_err(|e| OutputError::Io(e.to_string())))
}

/// Writes `path` atomically with `f` filling the file.
pub fn write_with(
    path: &Path,
    f: impl FnOnce(&mut BufWriter<File>) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let (mut w, guard) = AtomicFile::create(path)?;
    f(&mut w).map_err(|e| e.at(path))?;
    guard.commit(w)
}

#[cfg(test)]
mod tests {
    use crate::output::atomic::*;

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = std::env::temp_dir().join(format!("daylit-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.txt");
        write(&target, b"old").unwrap();
        let e = write_with(&target, |w| {
            w.write_all(b"half of the new").unwrap();
            Err(OutputError::Interrupted)
        })
        .unwrap_err();
        assert!(e.to_string().contains("interrupted"));
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        write(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains(PARTIAL_MARK))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
