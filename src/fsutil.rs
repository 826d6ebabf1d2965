//! File-system helpers: atomic writes (nothing the user saved is ever half-written), saves
//! that cannot lose another's (a folder lock, and a check that a document's file has not
//! changed since it was read), and reads bounded by what is really on disk.

use std::cell::RefCell;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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

/// Write `bytes` to `path` atomically: a temporary file in the same folder, fsync, rename,
/// under the folder's lock ([`write_atomic_with`]). A crash mid-write leaves the previous
/// file intact.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    write_atomic_with(path, |file| write_bytes(file, bytes))
}

/// `bytes` into `file`, where a save may be made to die halfway ([`Fault::MidWrite`]).
fn write_bytes(file: &mut fs::File, bytes: &[u8]) -> io::Result<()> {
    if fault() == Some(Fault::MidWrite) {
        file.write_all(&bytes[..bytes.len() / 2])?;
        file.sync_all()?;
        std::process::abort();
    }
    file.write_all(bytes)
}

/// Where a save is made to die, for the tests that check what a crash leaves on disk
/// (`VITRINE_FAULT_SAVE=mid-write|before-rename`): the process aborts there, as a SIGKILL
/// or a power cut would stop it, leaving its temporary file behind (the next save to the
/// same file removes it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fault {
    /// Half of the bytes written to the temporary file.
    MidWrite,
    /// The temporary file whole and synced, not yet renamed over the target.
    BeforeRename,
}

/// Die here if `VITRINE_FAULT_SAVE=before-rename` asks to: for outputs that stage their
/// files elsewhere ([`crate::output::Staged`]) and rename them in at the end.
pub fn fault_before_rename() {
    if fault() == Some(Fault::BeforeRename) {
        std::process::abort();
    }
}

fn fault() -> Option<Fault> {
    match std::env::var("VITRINE_FAULT_SAVE").ok()?.as_str() {
        "mid-write" => Some(Fault::MidWrite),
        "before-rename" => Some(Fault::BeforeRename),
        _ => None,
    }
}

/// Like [`write_atomic`], for writers that stream into the file.
///
/// `path` may be a symlink: its target is written and the link stays a link. The folder
/// is locked for the write (an advisory `flock` on the folder, waited for up to 10 s), so
/// saves of one folder from several processes or threads take turns; the temporary file
/// has a name derived from the target (`.NAME.vitrine.tmp`), so one a killed save left is
/// removed by the next save of the same file. Where the folder cannot be locked (a file
/// system without locks), the temporary file gets a unique random name instead, as a
/// killed save then cannot be told from a running one.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut fs::File) -> io::Result<()>,
) -> Result<(), FileError> {
    let target = resolve_link(path)?;
    let lock = FolderLock::acquire(&target, path)?;
    write_locked(&lock, &target, path, write)
}

/// The contents of a file as they were read, kept with a document loaded from it so that
/// a save can tell whether the file changed on disk since ([`save_if_unchanged`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Snapshot(Option<std::sync::Arc<[u8]>>);

impl Snapshot {
    /// The file at `path` as it is now (through a symlink, its target's); no file, an
    /// unreadable one or a folder counts as absent.
    pub fn of(path: &Path) -> Self {
        Self(fs::read(path).ok().map(Into::into))
    }

    /// The bytes read, `None` where there was no file.
    pub fn bytes(&self) -> Option<&[u8]> {
        self.0.as_deref()
    }

    /// A snapshot of `bytes`, as read from a file.
    fn from_bytes(bytes: &[u8]) -> Self {
        Self(Some(bytes.into()))
    }
}

/// Read `path` whole and keep what was read, to save it later with [`save_if_unchanged`].
pub fn read_snapshot(path: &Path) -> Result<(Vec<u8>, Snapshot), FileError> {
    let bytes = read(path)?;
    let snapshot = Snapshot::from_bytes(&bytes);
    Ok((bytes, snapshot))
}

/// Why a [`save_if_unchanged`] wrote nothing.
#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    /// Reading, locking or writing failed.
    #[error(transparent)]
    File(#[from] FileError),
    /// The file is not what was read from it: someone else saved it since.
    #[error(
        "{}: not saved: the file changed on disk since it was read; save as another file, \
         or reload it and redo the edits",
        path.display()
    )]
    Changed {
        /// The file, as the caller named it.
        path: PathBuf,
    },
}

/// Write `bytes` to `path` atomically, as [`write_atomic`] does, only if the file is still
/// what `expected` says was read from it (or still absent): compared byte for byte under
/// the folder's lock, so no save between the check and the rename can be lost. Returns
/// the snapshot of what is on disk now, for the next save.
pub fn save_if_unchanged(
    path: &Path,
    expected: &Snapshot,
    bytes: &[u8],
) -> Result<Snapshot, SaveError> {
    let target = resolve_link(path)?;
    let lock = FolderLock::acquire(&target, path)?;
    let now = match fs::read(&target) {
        Ok(b) => Some(b),
        Err(e) if e.kind() == io::ErrorKind::NotFound => None,
        Err(e) => return Err(FileError::new(path, e).into()),
    };
    if now.as_deref() != expected.bytes() {
        return Err(SaveError::Changed { path: path.to_path_buf() });
    }
    write_locked(&lock, &target, path, |f| write_bytes(f, bytes))?;
    Ok(Snapshot::from_bytes(bytes))
}

/// Read, change and write back the file at `path` under one lock of its folder: `change`
/// gets the bytes on disk and returns the bytes to write and a value to return (or an
/// error, and nothing is written). Two updates of one file at once therefore both land,
/// one after the other.
pub fn update<T, E: From<FileError>>(
    path: &Path,
    change: impl FnOnce(&[u8]) -> Result<(Vec<u8>, T), E>,
) -> Result<T, E> {
    let target = resolve_link(path)?;
    let lock = FolderLock::acquire(&target, path)?;
    let bytes = fs::read(&target).map_err(|e| FileError::new(path, e))?;
    let (new, value) = change(&bytes)?;
    write_locked(&lock, &target, path, |f| write_bytes(f, &new))?;
    Ok(value)
}

/// Symbolic links followed to the file they name (which may not exist yet), so that a save
/// replaces the target and keeps the link. Errors name `path`.
pub fn resolve_link(path: &Path) -> Result<PathBuf, FileError> {
    let mut p = path.to_path_buf();
    // Linux's own limit on links followed (ELOOP).
    for _ in 0..40 {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = fs::read_link(&p).map_err(|e| FileError::new(path, e))?;
                p = match p.parent() {
                    Some(dir) if to.is_relative() => dir.join(to),
                    _ => to,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(FileError::new(path, io::Error::other("too many levels of symbolic links")))
}

/// The folder a file is in (`.` for a bare name).
pub fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// How long a save waits for another save of the same folder before giving up.
const LOCK_WAIT: Duration = Duration::from_secs(10);

/// An exclusive advisory lock (`flock`) on the folder of a file being saved, held until
/// dropped and released by the system if the process dies. The folder, not the file, is
/// locked: a save replaces the file by rename, so a lock on the file would be on the old
/// one, and a file that does not exist yet has nothing to lock; the folder stays, and
/// locking it creates nothing. A thread that holds the lock and saves again in the same
/// folder does not wait for itself.
struct FolderLock(LockState);

enum LockState {
    /// The folder, opened and locked by this value; its canonical path, while it is held.
    Locked { _folder: fs::File, canonical: PathBuf },
    /// This thread holds the folder's lock already, further up its stack.
    Reentrant,
    /// The folder could not be opened or locked (a file system without locks).
    Unlocked,
}

thread_local! {
    /// The folders this thread has locked.
    static HELD: RefCell<Vec<PathBuf>> = const { RefCell::new(Vec::new()) };
}

impl FolderLock {
    /// Lock the folder of `target`, waiting up to [`LOCK_WAIT`] for another save; errors
    /// name `path`.
    fn acquire(target: &Path, path: &Path) -> Result<Self, FileError> {
        let dir = folder_of(target);
        let canonical = fs::canonicalize(&dir).map_err(|e| FileError::new(path, e))?;
        if HELD.with(|h| h.borrow().contains(&canonical)) {
            return Ok(Self(LockState::Reentrant));
        }
        let Ok(folder) = fs::File::open(&dir) else {
            return Ok(Self(LockState::Unlocked));
        };
        let deadline = Instant::now() + LOCK_WAIT;
        let mut pause = Duration::from_millis(1);
        loop {
            match folder.try_lock() {
                Ok(()) => break,
                Err(fs::TryLockError::WouldBlock) if Instant::now() < deadline => {
                    std::thread::sleep(pause);
                    pause = (pause * 2).min(Duration::from_millis(20));
                }
                Err(fs::TryLockError::WouldBlock) => {
                    return Err(FileError::new(
                        path,
                        io::Error::other(format!(
                            "not saved: another save in {} has held its lock for {} s; \
                             try again when it is done",
                            dir.display(),
                            LOCK_WAIT.as_secs()
                        )),
                    ))
                }
                Err(fs::TryLockError::Error(_)) => return Ok(Self(LockState::Unlocked)),
            }
        }
        HELD.with(|h| h.borrow_mut().push(canonical.clone()));
        Ok(Self(LockState::Locked { _folder: folder, canonical }))
    }

    /// Saves of the folder take turns (so a temporary name derived from the target is
    /// safe to reuse and to clear).
    fn serialised(&self) -> bool {
        !matches!(self.0, LockState::Unlocked)
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        if let LockState::Locked { canonical, .. } = &self.0 {
            HELD.with(|h| h.borrow_mut().retain(|c| c != canonical));
        }
        // Closing the folder (dropping `_folder`) releases the lock.
    }
}

/// The temporary file a save of `target` writes before renaming it into place:
/// `.NAME.vitrine.tmp` beside it (the name cut to stay within file-name limits).
fn temp_path(target: &Path, path: &Path) -> Result<PathBuf, FileError> {
    let name = target.file_name().ok_or_else(|| {
        FileError::new(path, io::Error::other("not a file name: name the file to write"))
    })?;
    let mut name = name.to_string_lossy().into_owned();
    if name.len() > 200 {
        let cut = (0..=200).rev().find(|&i| name.is_char_boundary(i)).unwrap_or(0);
        name.truncate(cut);
    }
    Ok(folder_of(target).join(format!(".{name}.vitrine.tmp")))
}

/// Write `target` (no link) through a temporary file beside it, under `lock`; errors name
/// `path`. A temporary file left by a killed save of the same target is removed first.
fn write_locked(
    lock: &FolderLock,
    target: &Path,
    path: &Path,
    write: impl FnOnce(&mut fs::File) -> io::Result<()>,
) -> Result<(), FileError> {
    let err = |e| FileError::new(path, e);
    let dir = folder_of(target);
    if lock.serialised() {
        sweep_debris(&dir, true);
        let tmp = temp_path(target, path)?;
        match fs::remove_file(&tmp) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(err(e)),
            _ => {}
        }
        let mut options = fs::OpenOptions::new();
        options.write(true).create_new(true);
        #[cfg(unix)]
        std::os::unix::fs::OpenOptionsExt::mode(&mut options, 0o600);
        let mut file = options.open(&tmp).map_err(err)?;
        let written = write(&mut file)
            .and_then(|()| finish(&file, target))
            .and_then(|()| fs::rename(&tmp, target));
        if let Err(e) = written {
            drop(file);
            let _ = fs::remove_file(&tmp);
            return Err(err(e));
        }
    } else {
        sweep_debris(&dir, false);
        let mut tmp = tempfile::Builder::new()
            .prefix(&temp_prefix())
            .suffix(".tmp")
            .tempfile_in(&dir)
            .map_err(err)?;
        write(tmp.as_file_mut()).map_err(err)?;
        finish(tmp.as_file(), target).map_err(err)?;
        tmp.persist(target).map_err(|e| err(e.error))?;
    }
    // Make the rename itself durable where the platform allows opening a directory.
    if let Ok(d) = fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// The name prefix of every temporary file or folder a run of this process makes beside
/// an output and renames into place when it is whole (`.vitrine-PID-…tmp`): the process id
/// tells what a killed run left behind from what a running one is still writing, so the
/// next save in the folder ([`sweep_debris`]) can remove it.
pub fn temp_prefix() -> String {
    format!(".vitrine-{}-", std::process::id())
}

/// Remove from `dir` what killed saves left: `.vitrine-PID-….tmp` files and folders of
/// processes that are no longer running, and, where `locked` (the caller holds the
/// folder's lock, so no save of it is under way), every `.NAME.vitrine.tmp`. Where a
/// process cannot be looked up (no `/proc`), nothing of the first kind is removed. Errors
/// are ignored: debris that cannot be removed is left for the next save.
pub fn sweep_debris(dir: &Path, locked: bool) {
    let Ok(entries) = fs::read_dir(dir) else { return };
    let proc = Path::new("/proc/self");
    let can_look_up = proc.exists();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(stem) = name.strip_suffix(".tmp") else { continue };
        let stale = if let Some(rest) = stem.strip_prefix(".vitrine-") {
            let pid = rest.split('-').next().unwrap_or("");
            can_look_up
                && !pid.is_empty()
                && pid.bytes().all(|b| b.is_ascii_digit())
                && pid != std::process::id().to_string()
                && !Path::new("/proc").join(pid).exists()
        } else {
            locked && stem.starts_with('.') && stem.ends_with(".vitrine")
        };
        if stale {
            let path = entry.path();
            match entry.file_type() {
                Ok(t) if t.is_dir() => {
                    let _ = fs::remove_dir_all(&path);
                }
                Ok(_) => {
                    let _ = fs::remove_file(&path);
                }
                Err(_) => {}
            }
        }
    }
}

/// The temporary file written whole: give it the permissions of the file it replaces (it
/// was created private, 0600), or the usual 0644 for a new one, and sync it.
fn finish(file: &fs::File, target: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = fs::metadata(target).map(|m| m.permissions().mode() & 0o7777).unwrap_or(0o644);
        file.set_permissions(fs::Permissions::from_mode(mode))?;
    }
    #[cfg(not(unix))]
    let _ = target;
    file.sync_all()?;
    if fault() == Some(Fault::BeforeRename) {
        std::process::abort();
    }
    Ok(())
}

/// Read a whole file. Sizes read from its header are later checked against this length,
/// so allocation is bounded by the file's real size.
pub fn read(path: &Path) -> Result<Vec<u8>, FileError> {
    fs::read(path).map_err(|e| FileError::new(path, e))
}

/// A file opened with at most its first `most` bytes read: the file (positioned after
/// them), its metadata (a pipe or device is not `is_file`, and has no length to check a
/// header against) and the bytes. The one way headers are read without the payload.
pub fn read_prefix(path: &Path, most: u64) -> Result<(fs::File, fs::Metadata, Vec<u8>), FileError> {
    use std::io::Read;
    let err = |e| FileError::new(path, e);
    let mut f = fs::File::open(path).map_err(err)?;
    let meta = f.metadata().map_err(err)?;
    let mut prefix = Vec::new();
    (&mut f).take(most).read_to_end(&mut prefix).map_err(err)?;
    Ok((f, meta, prefix))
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
    fn a_killed_save_leaves_one_temporary_file_the_next_save_clears() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        // What a save killed before its rename leaves.
        let tmp = temp_path(&path, &path).unwrap();
        fs::write(&tmp, b"half").unwrap();
        write_atomic(&path, b"whole").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"whole");
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "the leftover temporary file is still there");
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn debris_of_dead_processes_is_swept_and_a_running_ones_kept() {
        let dir = tempfile::tempdir().unwrap();
        // Process ids stop at 2^22 on Linux: this one never runs.
        let dead = dir.path().join(".vitrine-999999999-a1b2.tmp");
        let dead_folder = dir.path().join(".vitrine-999999999-report-c3.tmp");
        let ours = dir.path().join(format!("{}z9.tmp", temp_prefix()));
        let named = dir.path().join(".scene.json.vitrine.tmp");
        let unrelated = dir.path().join(".vitrine-notes.txt");
        for f in [&dead, &ours, &named, &unrelated] {
            fs::write(f, b"x").unwrap();
        }
        fs::create_dir(&dead_folder).unwrap();
        fs::write(dead_folder.join("truth.json"), b"{}").unwrap();
        sweep_debris(dir.path(), false);
        assert!(!dead.exists() && !dead_folder.exists());
        assert!(ours.exists() && named.exists() && unrelated.exists());
        // Under the folder's lock no save is running: a save's own temporary goes too.
        sweep_debris(dir.path(), true);
        assert!(!named.exists() && ours.exists() && unrelated.exists());
    }

    #[cfg(unix)]
    #[test]
    fn saves_through_a_symlink_write_its_target() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.txt");
        fs::write(&real, b"old").unwrap();
        let link = dir.path().join("link.txt");
        std::os::unix::fs::symlink("real.txt", &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(fs::read(&real).unwrap(), b"new");
        // A dangling link: its target is created.
        let dangling = dir.path().join("dangling.txt");
        std::os::unix::fs::symlink("made.txt", &dangling).unwrap();
        write_atomic(&dangling, b"made").unwrap();
        assert_eq!(fs::read(dir.path().join("made.txt")).unwrap(), b"made");
        // A loop is an error naming the link, not a hang.
        let a = dir.path().join("loop-a");
        std::os::unix::fs::symlink("loop-b", &a).unwrap();
        std::os::unix::fs::symlink("loop-a", dir.path().join("loop-b")).unwrap();
        let e = write_atomic(&a, b"x").unwrap_err().to_string();
        assert!(e.contains("loop-a") && e.contains("symbolic links"), "{e}");
    }

    #[test]
    fn a_save_refuses_a_file_changed_since_it_was_read() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("doc.json");
        fs::write(&path, b"read").unwrap();
        let (_, snapshot) = read_snapshot(&path).unwrap();
        fs::write(&path, b"theirs").unwrap();
        let e = save_if_unchanged(&path, &snapshot, b"mine").unwrap_err();
        assert!(matches!(e, SaveError::Changed { .. }), "{e}");
        assert_eq!(fs::read(&path).unwrap(), b"theirs");
        // Unchanged: saved, and the new snapshot is what a later save expects.
        let now = Snapshot::of(&path);
        let next = save_if_unchanged(&path, &now, b"mine").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"mine");
        save_if_unchanged(&path, &next, b"mine again").unwrap();
        // A file expected absent that appeared is a change too.
        let new = dir.path().join("new.json");
        let absent = Snapshot::of(&new);
        fs::write(&new, b"theirs").unwrap();
        assert!(save_if_unchanged(&new, &absent, b"mine").is_err());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 2, "temporary files left behind");
    }

    #[test]
    fn updates_from_many_threads_all_land_and_nested_saves_do_not_wait_for_themselves() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("count.txt");
        fs::write(&path, b"0").unwrap();
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| {
                    for _ in 0..10 {
                        update(&path, |b| {
                            let n: u32 = std::str::from_utf8(b).unwrap().parse().unwrap();
                            // A save in the same folder while this one holds its lock.
                            write_atomic(&dir.path().join("other.txt"), b"x")?;
                            Ok::<_, FileError>(((n + 1).to_string().into_bytes(), ()))
                        })
                        .unwrap();
                    }
                });
            }
        });
        assert_eq!(fs::read(&path).unwrap(), b"40");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 2, "temporary files left behind");
    }

    #[test]
    fn appended_extension() {
        assert_eq!(
            with_appended_extension(Path::new("x/a.ptm"), ".json"),
            PathBuf::from("x/a.ptm.json")
        );
    }
}
