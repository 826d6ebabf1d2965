//! File-system helpers: atomic writes (nothing the user saved is ever half-written) and
//! reads bounded by what is really on disk.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// An I/O failure with the file it happened to.
#[derive(Debug, thiserror::Error)]
#[error("{}: {error}", path.display())]
pub struct FileError {
    /// The file (or, for a failed atomic write, the file being replaced).
    pub path: PathBuf,
    /// Shown in the message, so deliberately not `#[source]` (it would print twice).
    pub error: io::Error,
}

impl FileError {
    /// `error`, which happened to `path`.
    pub fn new(path: &Path, error: io::Error) -> Self {
        Self { path: path.to_path_buf(), error }
    }
}

/// Write `bytes` to `path` atomically: a temporary file in the same folder, fsync, rename.
/// A crash mid-write leaves the previous file intact.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    write_atomic_with(path, |file| {
        if fault() == Some(Fault::MidWrite) {
            file.write_all(&bytes[..bytes.len() / 2])?;
            file.sync_all()?;
            std::process::abort();
        }
        file.write_all(bytes)
    })
}

/// Where a save is made to die, for the tests that check what a crash leaves on disk
/// (`VITRINE_FAULT_SAVE=mid-write|before-rename`): the process aborts there, as a SIGKILL
/// or a power cut would stop it, leaving its temporary file behind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fault {
    /// Half of the bytes written to the temporary file.
    MidWrite,
    /// The temporary file whole and synced, not yet renamed over the target.
    BeforeRename,
}

fn fault() -> Option<Fault> {
    match std::env::var("VITRINE_FAULT_SAVE").ok()?.as_str() {
        "mid-write" => Some(Fault::MidWrite),
        "before-rename" => Some(Fault::BeforeRename),
        _ => None,
    }
}

/// Like [`write_atomic`], for writers that stream into the file.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut fs::File) -> io::Result<()>,
) -> Result<(), FileError> {
    let err = |e| FileError::new(path, e);
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".vitrine-")
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(err)?;
    write(tmp.as_file_mut()).map_err(err)?;
    // Temporary files are created private (0600); give the result the permissions of the
    // file it replaces, or the usual 0644 for a new one.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = fs::metadata(path).map(|m| m.permissions().mode() & 0o7777).unwrap_or(0o644);
        tmp.as_file().set_permissions(fs::Permissions::from_mode(mode)).map_err(err)?;
    }
    tmp.as_file().sync_all().map_err(err)?;
    if fault() == Some(Fault::BeforeRename) {
        std::process::abort();
    }
    tmp.persist(path).map_err(|e| err(e.error))?;
    // Make the rename itself durable where the platform allows opening a directory.
    if let Ok(d) = fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Read a whole file. Sizes read from its header are later checked against this length,
/// so allocation is bounded by the file's real size.
pub fn read(path: &Path) -> Result<Vec<u8>, FileError> {
    fs::read(path).map_err(|e| FileError::new(path, e))
}

/// `path` with `suffix` appended to its full file name (`a.ptm` -> `a.ptm.json`).
pub fn with_appended_extension(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_os_string();
    name.push(suffix);
    PathBuf::from(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"second");
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "temporary files left behind");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert_eq!(fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o644);
        }
    }

    #[test]
    fn failed_write_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        write_atomic(&path, b"kept").unwrap();
        let result = write_atomic_with(&path, |f| {
            f.write_all(b"partial")?;
            Err(io::Error::other("crash mid-save"))
        });
        assert!(result.is_err());
        assert_eq!(fs::read(&path).unwrap(), b"kept");
    }

    #[test]
    fn appended_extension() {
        assert_eq!(
            with_appended_extension(Path::new("x/a.ptm"), ".json"),
            PathBuf::from("x/a.ptm.json")
        );
    }
}
