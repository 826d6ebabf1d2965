//! Outputs that cannot hurt inputs and never appear half-written.
//!
//! - [`refuse_overlap`]: a command's outputs against its inputs and the files those name
//!   (a glTF's buffers, images and IES profiles; a scene's artwork, its sidecar, the fixture
//!   library and IES files; a capture's photographs), compared after resolving links, `.`
//!   and `..` (the existing part of a path is canonicalised, the rest taken as written)
//!   and, where both exist, by device and inode (hard links).
//! - [`Staged`]: an output of several files (an RTI and its sidecar, a board and its JSON,
//!   lights and their plot, a report's or a synthetic capture's folder) that appears whole
//!   or not at all. Each file is written to a temporary name beside where it goes
//!   (`.vitrine-PID-*.tmp`, [`crate::fsutil::temp_prefix`]) and renamed into place only
//!   when every file is written; a new folder is built under a temporary name beside it
//!   and renamed into place. A failure removes every temporary file, every folder the
//!   output created, and puts back any file already replaced; what a killed run left is
//!   removed by the next output in that folder ([`crate::fsutil::sweep_debris`]).

use std::fs;
use std::io::{self, Write};
use std::path::{Component, Path, PathBuf};

use crate::fsutil::{self, FileError};

/// Why an output was refused.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output is one of the command's inputs, or a file an input names.
    #[error(
        "{}: this output is {what} {}{}; nothing written: choose another output path",
        output.display(),
        input.display(),
        resolved_note(output, input)
    )]
    Overlap {
        /// The output as given.
        output: PathBuf,
        /// The input as given or as its file names it.
        input: PathBuf,
        /// What the input is: "the input", "the scene's artwork", "the glTF's buffer".
        what: String,
    },
    /// Two outputs of one command are the same file.
    #[error(
        "{} and {} are the same file; nothing written: give the outputs different paths",
        first.display(),
        second.display()
    )]
    SameOutput {
        /// The first output.
        first: PathBuf,
        /// The second.
        second: PathBuf,
    },
    /// A file could not be written; nothing of the output was left behind.
    #[error(transparent)]
    File(#[from] FileError),
}

fn resolved_note(output: &Path, input: &Path) -> String {
    let r = resolve(output);
    if output != input && r == resolve(input) && r != output && r != input {
        format!(" (both are {})", r.display())
    } else {
        String::new()
    }
}

/// One input of a command, and what it is (for the message that refuses an output over it).
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    /// The file, as given or as the file naming it resolves it.
    pub path: PathBuf,
    /// "the input", "the scene's artwork", "the glTF's buffer".
    pub what: String,
}

impl Input {
    /// `path`, described as `what`.
    pub fn new(path: impl Into<PathBuf>, what: impl Into<String>) -> Self {
        Self { path: path.into(), what: what.into() }
    }
}

/// `path` made absolute, with links, `.` and `..` resolved as far as the path exists: each
/// existing prefix is canonicalised, the part that does not exist yet is taken as written
/// (`..` there removing the name before it).
pub fn resolve(path: &Path) -> PathBuf {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().map(|d| d.join(path)).unwrap_or_else(|_| path.to_path_buf())
    };
    let mut out = PathBuf::new();
    let mut existing = true;
    for c in abs.components() {
        match c {
            Component::Prefix(_) | Component::RootDir => out.push(c.as_os_str()),
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            Component::Normal(name) => {
                out.push(name);
                if existing {
                    match out.canonicalize() {
                        Ok(c) => out = c,
                        Err(_) => existing = false,
                    }
                }
            }
        }
    }
    out
}

/// Whether `a` and `b` are one file: the same resolved path, or (both existing) the same
/// device and inode.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if resolve(a) == resolve(b) {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ma), Ok(mb)) = (fs::metadata(a), fs::metadata(b)) {
            return ma.dev() == mb.dev() && ma.ino() == mb.ino();
        }
    }
    false
}

/// Refuse any output that is one of `inputs` (or the same file as one), or two outputs that
/// are one file. Call it before any work, and before anything is written.
pub fn refuse_overlap(outputs: &[&Path], inputs: &[Input]) -> Result<(), OutputError> {
    for (i, out) in outputs.iter().enumerate() {
        for input in inputs {
            if same_file(out, &input.path) {
                return Err(OutputError::Overlap {
                    output: out.to_path_buf(),
                    input: input.path.clone(),
                    what: input.what.clone(),
                });
            }
        }
        for other in &outputs[i + 1..] {
            if same_file(out, other) {
                return Err(OutputError::SameOutput {
                    first: out.to_path_buf(),
                    second: other.to_path_buf(),
                });
            }
        }
    }
    Ok(())
}

/// An RTI file and its sidecar (`FILE.json`, where there is one); for a folder in
/// Relight's web format, its `info.json`, plane files and sidecar.
pub fn rti_inputs(path: &Path, what: &str) -> Vec<Input> {
    if crate::rti::web::is_web(path) {
        let folder = if path.is_dir() { path.to_path_buf() } else { fsutil::folder_of(path) };
        let mut v = vec![Input::new(folder.join("info.json"), what)];
        if let Ok(entries) = fs::read_dir(&folder) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with("plane_") || name == "vitrine.json" {
                    v.push(Input::new(e.path(), format!("{name} of {what}")));
                }
            }
        }
        return v;
    }
    let mut v = vec![Input::new(path, what)];
    let sidecar = crate::rti::Sidecar::path_for(path);
    if sidecar.exists() {
        v.push(Input::new(sidecar, format!("the sidecar of {what}")));
    }
    v
}

/// A scene's file, the fixture library beside it, its artwork (and sidecar) and every IES
/// file its fixtures or the library name.
pub fn scene_inputs(scene: &crate::scene::Scene) -> Vec<Input> {
    use crate::scene::document::{LightFile, PhotometryFile};
    use crate::scene::model::{library_path, load_library, LibraryLight};
    let mut v = vec![Input::new(&scene.path, "the scene")];
    let dir = scene.path.parent().unwrap_or(Path::new(""));
    let lib = library_path(&scene.path);
    let mut ies = Vec::new();
    for f in &scene.document.fixtures {
        if let LightFile::Track(t) = &f.light {
            if let PhotometryFile::Ies(rel) | PhotometryFile::Ldt(rel) = &t.photometry {
                ies.push(dir.join(rel));
            }
        }
    }
    if lib.is_file() {
        if let Ok(l) = load_library(&lib) {
            for e in &l.fixtures {
                if let LibraryLight::Track {
                    photometry: PhotometryFile::Ies(rel) | PhotometryFile::Ldt(rel),
                    ..
                } = &e.light
                {
                    ies.push(dir.join(rel));
                }
            }
        }
        v.push(Input::new(lib, "the scene's fixture library"));
    }
    v.extend(ies.into_iter().map(|p| Input::new(p, "a photometric file of the scene")));
    // Every work's capture or photograph, not only the one lit.
    for (i, a) in scene.artworks.iter().enumerate() {
        if let Some(rti) = &a.rti {
            let what = if i == scene.selected {
                "the scene's artwork".to_string()
            } else {
                format!("the scene's artwork '{}'", a.id)
            };
            v.extend(rti_inputs(rti, &what));
        }
    }
    v
}

/// A glTF (`.gltf`, `.glb`) and the files it names: buffers, images and EXT_lights_ies
/// profiles (relative URIs, percent-decoded, and `file:` URIs). A file that does not
/// parse as glTF gives itself alone (the import says why).
pub fn gltf_inputs(path: &Path) -> Vec<Input> {
    let mut v = vec![Input::new(path, "the glTF")];
    let Ok(gltf) = crate::scene::gltf_import::read_document(path) else { return v };
    let base = path.parent().unwrap_or(Path::new(""));
    let doc = &gltf.document;
    let mut named = |uri: &str, what: &str| {
        if let Some(p) = crate::scene::gltf_import::uri_file(base, uri) {
            v.push(Input::new(p, what));
        }
    };
    for b in doc.buffers() {
        if let gltf::buffer::Source::Uri(uri) = b.source() {
            named(uri, "the glTF's buffer");
        }
    }
    for i in doc.images() {
        if let gltf::image::Source::Uri { uri, .. } = i.source() {
            named(uri, "the glTF's image");
        }
    }
    let ies = doc
        .extension_value("EXT_lights_ies")
        .and_then(|e| e.get("lights"))
        .and_then(|l| l.as_array())
        .cloned()
        .unwrap_or_default();
    for l in ies {
        if let Some(uri) = l.get("uri").and_then(|u| u.as_str()) {
            named(uri, "the glTF's IES profile");
        }
    }
    v
}

/// A capture's `.lp` file and the photographs it lists (the `.lp` alone where it does not
/// parse; the fit says why).
pub fn capture_inputs(lp: &Path) -> Vec<Input> {
    use crate::rti::capture::Capture;
    let mut v = vec![Input::new(lp, "the capture's .lp")];
    if let Ok(entries) = Capture::read_lp(lp) {
        v.extend(
            Capture::image_paths(lp, &entries)
                .into_iter()
                .map(|p| Input::new(p, "a photograph of the capture")),
        );
    }
    v
}

/// Check that each output can be a file: not a folder, in a folder that exists. Call it
/// before the work, so that a long run does not end in a refusal.
pub fn check_file_targets(outputs: &[&Path]) -> Result<(), FileError> {
    for out in outputs {
        if out.is_dir() {
            return Err(FileError::new(out, is_a_folder()));
        }
        let parent = fsutil::folder_of(out);
        if !parent.is_dir() {
            return Err(FileError::new(
                out,
                io::Error::new(
                    io::ErrorKind::NotFound,
                    format!(
                        "the folder {} {}; create it first",
                        parent.display(),
                        if parent.exists() { "is a file, not a folder" } else { "does not exist" }
                    ),
                ),
            ));
        }
    }
    Ok(())
}

/// Check that `dir` can be a folder output: a folder, or nothing yet.
pub fn check_folder_target(dir: &Path) -> Result<(), FileError> {
    if dir.exists() && !dir.is_dir() {
        return Err(FileError::new(dir, not_a_folder()));
    }
    Ok(())
}

fn is_a_folder() -> io::Error {
    io::Error::new(
        io::ErrorKind::IsADirectory,
        "is a folder, not a file: remove it or choose another output path",
    )
}

fn not_a_folder() -> io::Error {
    io::Error::new(
        io::ErrorKind::NotADirectory,
        "is a file, not a folder: this output is a folder; choose another path",
    )
}

/// One file written under a temporary name, waiting to be renamed into place.
struct Pending {
    file: tempfile::NamedTempFile,
    target: PathBuf,
}

/// A new folder built under a temporary name beside where it goes.
struct NewFolder {
    tmp: tempfile::TempDir,
    target: PathBuf,
}

/// An output of several files that appears whole or not at all (see the module docs).
/// Add files with [`Staged::add`] or [`Staged::add_with`], then [`Staged::commit`]; dropped
/// without a commit (an error on the way), it leaves nothing behind.
pub struct Staged {
    pending: Vec<Pending>,
    folder: Option<NewFolder>,
    /// The folder names are relative to (an existing output folder), if any.
    base: Option<PathBuf>,
    /// Folders created for this output, in the order made; removed on failure.
    made: Vec<PathBuf>,
    /// Files never to be written over.
    guard: Vec<Input>,
    /// Folders already cleared of dead runs' debris by this output.
    swept: Vec<PathBuf>,
    done: bool,
}

impl Staged {
    /// Files at the paths given to [`Staged::add`].
    pub fn files() -> Self {
        Self {
            pending: Vec::new(),
            folder: None,
            base: None,
            made: Vec::new(),
            guard: Vec::new(),
            swept: Vec::new(),
            done: false,
        }
    }

    /// Files in the folder `dir`, named relative to it. A folder that exists keeps what
    /// else is in it; one that does not is built under a temporary name beside it (its
    /// missing parents created, and removed again on failure).
    pub fn folder(dir: &Path) -> Result<Self, FileError> {
        let mut s = Self::files();
        if dir.is_dir() {
            s.base = Some(dir.to_path_buf());
            return Ok(s);
        }
        check_folder_target(dir)?;
        let parent = fsutil::folder_of(dir);
        s.make_dirs(&parent).map_err(|e| FileError::new(dir, e))?;
        let name = dir.file_name().map_or("output".into(), |n| n.to_string_lossy().into_owned());
        let prefix = format!("{}{name}-", crate::fsutil::temp_prefix());
        let mut b = tempfile::Builder::new();
        b.prefix(&prefix).suffix(".tmp");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // A folder as `mkdir` makes it (the umask applies), not tempfile's private 0700.
            b.permissions(fs::Permissions::from_mode(0o777));
        }
        fsutil::sweep_debris(&parent, false);
        let tmp = b.tempdir_in(&parent).map_err(|e| FileError::new(dir, e))?;
        s.base = Some(tmp.path().to_path_buf());
        s.folder = Some(NewFolder { tmp, target: dir.to_path_buf() });
        Ok(s)
    }

    /// Refuse, at [`Staged::add`], any file that is one of `inputs`.
    pub fn guard(mut self, inputs: Vec<Input>) -> Self {
        self.guard = inputs;
        self
    }

    /// Create `dir` and its missing parents, remembering each one made.
    fn make_dirs(&mut self, dir: &Path) -> io::Result<()> {
        let mut missing = Vec::new();
        let mut d = Some(dir);
        while let Some(p) = d {
            if p.as_os_str().is_empty() || p.is_dir() {
                break;
            }
            missing.push(p.to_path_buf());
            d = p.parent();
        }
        for p in missing.into_iter().rev() {
            match fs::create_dir(&p) {
                Ok(()) => self.made.push(p),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && p.is_dir() => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }

    /// Write `bytes` as `name` (relative to the folder of [`Staged::folder`]); returns the
    /// path the file will have.
    pub fn add(&mut self, name: &Path, bytes: &[u8]) -> Result<PathBuf, FileError> {
        self.add_with(name, |f| f.write_all(bytes))
    }

    /// Like [`Staged::add`], for writers that stream into the file.
    pub fn add_with(
        &mut self,
        name: &Path,
        write: impl FnOnce(&mut fs::File) -> io::Result<()>,
    ) -> Result<PathBuf, FileError> {
        let target = match (&self.folder, &self.base) {
            (Some(f), _) => f.target.join(name),
            (None, Some(b)) => b.join(name),
            (None, None) => name.to_path_buf(),
        };
        for input in &self.guard {
            if same_file(&target, &input.path) {
                return Err(FileError::new(
                    &target,
                    io::Error::new(
                        io::ErrorKind::AlreadyExists,
                        format!(
                            "this output is {} {}; nothing written: choose another output path",
                            input.what,
                            input.path.display()
                        ),
                    ),
                ));
            }
        }
        let err = |e| FileError::new(&target, e);
        if let Some(f) = &self.folder {
            // Inside the temporary folder everything is this output's own.
            let path = f.tmp.path().join(name);
            if let Some(p) = path.parent() {
                fs::create_dir_all(p).map_err(err)?;
            }
            let mut file = fs::File::create(&path).map_err(err)?;
            write(&mut file).map_err(err)?;
            file.sync_all().map_err(err)?;
            return Ok(target);
        }
        // Write through a link to the file it points to, keeping the link.
        let real = fsutil::resolve_link(&target)?;
        if real.is_dir() {
            return Err(err(is_a_folder()));
        }
        let dir = fsutil::folder_of(&real);
        if self.base.is_some() {
            self.make_dirs(&dir).map_err(err)?;
        }
        if !self.swept.contains(&dir) {
            fsutil::sweep_debris(&dir, false);
            self.swept.push(dir.clone());
        }
        let mut tmp = tempfile::Builder::new()
            .prefix(&crate::fsutil::temp_prefix())
            .suffix(".tmp")
            .tempfile_in(&dir)
            .map_err(err)?;
        write(tmp.as_file_mut()).map_err(err)?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode =
                fs::metadata(&real).map(|m| m.permissions().mode() & 0o7777).unwrap_or(0o644);
            tmp.as_file().set_permissions(fs::Permissions::from_mode(mode)).map_err(err)?;
        }
        tmp.as_file().sync_all().map_err(err)?;
        self.pending.retain(|p| p.target != real);
        self.pending.push(Pending { file: tmp, target: real });
        Ok(target)
    }

    /// Put every file in place: rename each over its target (an existing target kept
    /// aside under a hard link until all are in, and put back if a later rename fails), or
    /// rename the new folder into place.
    pub fn commit(mut self) -> Result<(), FileError> {
        crate::fsutil::fault_before_rename();
        let pending = std::mem::take(&mut self.pending);
        let mut placed: Vec<(PathBuf, Option<tempfile::NamedTempFile<()>>)> = Vec::new();
        for Pending { file, target } in pending {
            let dir = fsutil::folder_of(&target);
            let backup = if target.is_file() {
                tempfile::Builder::new()
                    .prefix(&crate::fsutil::temp_prefix())
                    .suffix(".tmp")
                    .make_in(&dir, |p| fs::hard_link(&target, p))
                    .ok()
            } else {
                None
            };
            if let Err(e) = file.persist(&target) {
                for (t, b) in placed.into_iter().rev() {
                    match b {
                        Some(b) => {
                            let _ = b.persist(&t);
                        }
                        None => {
                            let _ = fs::remove_file(&t);
                        }
                    }
                }
                return Err(FileError::new(&target, e.error));
            }
            if let Ok(d) = fs::File::open(&dir) {
                let _ = d.sync_all();
            }
            placed.push((target, backup));
        }
        if let Some(NewFolder { tmp, target }) = self.folder.take() {
            fs::rename(tmp.path(), &target).map_err(|e| FileError::new(&target, e))?;
            let _ = tmp.keep();
            if let Ok(d) = fs::File::open(fsutil::folder_of(&target)) {
                let _ = d.sync_all();
            }
        }
        self.done = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if self.done {
            return;
        }
        // Temporary files and folder first (their drops delete them), then the folders
        // this output made, deepest first; a folder something else has filled stays.
        self.pending.clear();
        self.folder = None;
        for d in self.made.iter().rev() {
            let _ = fs::remove_dir(d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn links_and_dot_dot_resolve_to_the_input() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("a.hdr");
        fs::write(&input, b"x").unwrap();
        fs::create_dir(dir.path().join("sub")).unwrap();
        let inputs = [Input::new(&input, "the input")];
        let via_dots = dir.path().join("sub/../a.hdr");
        assert!(refuse_overlap(&[&via_dots], &inputs).is_err());
        #[cfg(unix)]
        {
            let link = dir.path().join("link.hdr");
            std::os::unix::fs::symlink(&input, &link).unwrap();
            let e = refuse_overlap(&[&link], &inputs).unwrap_err().to_string();
            assert!(e.contains("link.hdr") && e.contains("a.hdr"), "{e}");
            let hard = dir.path().join("hard.hdr");
            fs::hard_link(&input, &hard).unwrap();
            assert!(refuse_overlap(&[&hard], &inputs).is_err());
            // A linked folder on the way to a file that does not exist yet.
            std::os::unix::fs::symlink(dir.path(), dir.path().join("back")).unwrap();
            let new = dir.path().join("back/sub/../new.png");
            assert_eq!(resolve(&new), resolve(&dir.path().join("new.png")));
        }
        let other = dir.path().join("b.hdr");
        assert!(refuse_overlap(&[&other], &inputs).is_ok());
        assert!(refuse_overlap(&[&other, &dir.path().join("sub/../b.hdr")], &[]).is_err());
    }

    #[test]
    fn a_failed_file_leaves_nothing_and_keeps_what_was_there() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.txt");
        fs::write(&a, b"old").unwrap();
        let mut s = Staged::files();
        s.add(&a, b"new").unwrap();
        assert!(s.add_with(&dir.path().join("b.txt"), |_| Err(io::Error::other("full"))).is_err());
        drop(s);
        assert_eq!(fs::read(&a).unwrap(), b"old");
        assert_eq!(names(dir.path()), ["a.txt"]);
    }

    #[test]
    fn a_failed_rename_puts_the_replaced_file_back() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.txt");
        let b = dir.path().join("b.txt");
        fs::write(&a, b"old").unwrap();
        let mut s = Staged::files();
        s.add(&a, b"new").unwrap();
        s.add(&b, b"new").unwrap();
        // A folder appears at b's path after it was staged: its rename fails.
        fs::create_dir(&b).unwrap();
        fs::write(b.join("keep"), b"x").unwrap();
        assert!(s.commit().is_err());
        assert_eq!(fs::read(&a).unwrap(), b"old");
        assert_eq!(names(dir.path()), ["a.txt", "b.txt"]);
    }

    #[test]
    fn a_new_folder_appears_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("x/y/out");
        let mut s = Staged::folder(&out).unwrap();
        s.add(Path::new("plots/p.png"), b"1").unwrap();
        assert!(!out.exists());
        drop(s);
        assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
        let mut s = Staged::folder(&out).unwrap();
        let p = s.add(Path::new("plots/p.png"), b"1").unwrap();
        s.add(Path::new("r.json"), b"2").unwrap();
        s.commit().unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"1");
        assert_eq!(names(&out), ["plots", "r.json"]);
        assert_eq!(names(&dir.path().join("x/y")), ["out"]);
    }

    #[test]
    fn an_existing_folder_keeps_its_files_and_loses_new_subfolders_on_failure() {
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join("mine.txt"), b"x").unwrap();
        let mut s = Staged::folder(dir.path()).unwrap();
        s.add(Path::new("plots/a.png"), b"1").unwrap();
        assert!(s.add_with(Path::new("r.json"), |_| Err(io::Error::other("full"))).is_err());
        drop(s);
        assert_eq!(names(dir.path()), ["mine.txt"]);
        let guarded = Staged::folder(dir.path())
            .unwrap()
            .guard(vec![Input::new(dir.path().join("mine.txt"), "the input")]);
        let mut guarded = guarded;
        let e = guarded.add(Path::new("mine.txt"), b"y").unwrap_err().to_string();
        assert!(e.contains("mine.txt") && e.contains("the input"), "{e}");
        assert_eq!(fs::read(dir.path().join("mine.txt")).unwrap(), b"x");
    }
}
