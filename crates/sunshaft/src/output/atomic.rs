//! Atomic file output: never leave a half-written output file.
//!
//! An output is written to a temporary file in the same folder as the target, flushed, synced to
//! disk and then renamed onto the target. A rename within one file system replaces the target in
//! one step, so a reader sees either the old file or the complete new one. If anything fails, the
//! temporary is removed and the target is left as it was.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::{Error, Result};

/// Numbers the temporaries made by this process, so concurrent writes never share a name.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes a file atomically: `write` fills a temporary file in the same folder (named like
/// `.NAME.tmp-<pid>-<n>`), which is flushed, synced and renamed onto `path` only if `write`
/// succeeds; on any error the temporary is removed and `path` is untouched.
///
/// The new file gets the default permissions of a newly created file. If `path` is a symbolic
/// link, the link itself is replaced by the file.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut BufWriter<File>) -> Result<()>) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    write(file.writer())?;
    file.commit()
}

/// A file written atomically over time (e.g. a deep image streamed scanline by scanline):
/// [`AtomicFile::create`] opens the temporary, [`AtomicFile::writer`] writes (and seeks) in
/// it, [`AtomicFile::commit`] syncs it and renames it onto the target. Dropped without a
/// commit (an error, a panic), it removes the temporary and leaves the target as it was.
pub struct AtomicFile {
    path: PathBuf,
    folder: PathBuf,
    writer: BufWriter<File>,
    guard: TempGuard,
}

impl AtomicFile {
    /// Opens a new temporary for `path` (see [`write_atomic`] for its name and checks).
    pub fn create(path: &Path) -> Result<AtomicFile> {
        let folder = check_target(path)?;
        let (tmp_path, file) = create_temporary(path, &folder)?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            folder,
            writer: BufWriter::new(file),
            guard: TempGuard { path: tmp_path, armed: true },
        })
    }

    /// The temporary's writer (it also seeks).
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        &mut self.writer
    }

    /// Flushes and syncs the temporary and renames it onto the target.
    pub fn commit(self) -> Result<()> {
        let AtomicFile { path, folder, writer, mut guard } = self;
        let file = writer.into_inner().map_err(|e| Error::io(&path, e.into_error()))?;
        file.sync_all().map_err(|e| Error::io(&path, e))?;
        drop(file);
        fs::rename(&guard.path, &path).map_err(|e| Error::io(&path, e))?;
        guard.armed = false;
        // Make the rename itself durable. Best effort: not every platform or file system can
        // sync a folder, and the file is already complete and in place.
        if let Ok(dir) = File::open(&folder) {
            let _ = dir.sync_all();
        }
        Ok(())
    }
}

/// Checks, before an expensive render, that `path` can be written: its folder exists and is
/// writable (try creating and removing a temporary file there) and `path` is not a directory.
/// Error names the path.
pub fn check_writable(path: &Path) -> Result<()> {
    let folder = check_target(path)?;
    let (tmp_path, file) = create_temporary(path, &folder)?;
    drop(file);
    fs::remove_file(&tmp_path).map_err(|e| Error::io(path, e))
}

/// Deletes the temporary file at `path` when dropped, while `armed`.
struct TempGuard {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if self.armed {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Checks that `path` names a file (not a directory) in an existing folder; returns the folder.
fn check_target(path: &Path) -> Result<PathBuf> {
    let output_error = |msg: String| Error::Output { path: path.to_path_buf(), msg };
    if path.file_name().is_none() {
        return Err(output_error("not a file name".to_string()));
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    match fs::metadata(&folder) {
        Ok(meta) if meta.is_dir() => {}
        Ok(_) => {
            return Err(output_error(format!("{} is not a folder", folder.display())));
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(output_error(format!("folder {} does not exist", folder.display())));
        }
        Err(e) => return Err(Error::io(path, e)),
    }
    match fs::metadata(path) {
        Ok(meta) if meta.is_dir() => Err(output_error("is a directory".to_string())),
        Ok(_) => Ok(folder),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(folder),
        Err(e) => Err(Error::io(path, e)),
    }
}

/// Creates a new, empty temporary `.NAME.tmp-<pid>-<n>` in `folder` for the target `path`,
/// after removing the temporaries of `path` that a killed process left ([`remove_stale`]).
fn create_temporary(path: &Path, folder: &Path) -> Result<(PathBuf, File)> {
    let name = path.file_name().map(|n| n.to_string_lossy()).unwrap_or_default();
    let pid = std::process::id();
    remove_stale(folder, &name, pid);
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp_path = folder.join(format!(".{name}.tmp-{pid}-{n}"));
        match OpenOptions::new().write(true).create_new(true).open(&tmp_path) {
            Ok(file) => return Ok((tmp_path, file)),
            // A leftover from an earlier process with the same id: try the next number.
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(Error::io(path, e)),
        }
    }
}

/// Removes this process's temporaries of `path` (an interrupted run's, before it exits:
/// exiting runs no destructor).
pub fn remove_own_temporaries(path: &Path) {
    let folder = path.parent().filter(|f| !f.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let prefix = format!(".{name}.tmp-{}-", std::process::id());
    if let Ok(entries) = fs::read_dir(folder) {
        for entry in entries.flatten() {
            if entry.file_name().to_str().is_some_and(|n| n.starts_with(&prefix)) {
                let _ = fs::remove_file(entry.path());
            }
        }
    }
}

/// Removes `.NAME.tmp-<pid>-<n>` files in `folder` whose process no longer runs: a process
/// killed (SIGKILL, a power cut) while it wrote `NAME` cannot remove its temporary, and the
/// next write of the same output does. Only where a process's liveness can be seen
/// (`/proc/<pid>` on Linux); elsewhere, and for any process that may still run (this one,
/// or one with that id now), the file stays.
fn remove_stale(folder: &Path, name: &str, own_pid: u32) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let prefix = format!(".{name}.tmp-");
    let Ok(entries) = fs::read_dir(folder) else {
        return;
    };
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some(rest) = file_name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let Some(pid) = rest.split_once('-').and_then(|(p, n)| n.parse::<u64>().ok().and(p.parse::<u32>().ok())) else {
            continue;
        };
        if pid != own_pid && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// The names of all entries in `dir`.
    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    }

    #[test]
    fn a_dead_process_temporaries_are_removed_by_the_next_write() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.exr");
        // A process id that cannot run (above Linux's limit of 2²²), this process's own, and
        // another output's temporary.
        let dead = dir.path().join(".out.exr.tmp-4294967295-0");
        let own = dir.path().join(format!(".out.exr.tmp-{}-999", std::process::id()));
        let other = dir.path().join(".other.exr.tmp-4294967295-0");
        for p in [&dead, &own, &other] {
            fs::write(p, "partial").unwrap();
        }
        write_atomic(&path, |w| w.write_all(b"new").map_err(|e| Error::io("x", e))).unwrap();
        let left = entries(dir.path());
        if Path::new("/proc/self").exists() {
            assert!(!left.contains(&".out.exr.tmp-4294967295-0".to_string()), "{left:?}");
        }
        assert!(own.exists() && other.exists(), "{left:?}");
    }

    #[test]
    fn success_writes_the_content() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        write_atomic(&path, |w| w.write_all(b"hello").map_err(|e| Error::io("x", e))).unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"hello");
        assert_eq!(entries(dir.path()), ["out.txt"]);
        // Overwriting replaces the whole content.
        write_atomic(&path, |w| w.write_all(b"hi").map_err(|e| Error::io("x", e))).unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"hi");
        assert_eq!(entries(dir.path()), ["out.txt"]);
    }

    #[test]
    fn failing_write_leaves_nothing_behind() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        let result = write_atomic(&path, |w| {
            w.write_all(b"partial").unwrap();
            Err(Error::Invalid("boom".into()))
        });
        assert!(matches!(result, Err(Error::Invalid(_))));
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn failing_write_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.txt");
        fs::write(&path, b"old").unwrap();
        let result = write_atomic(&path, |w| {
            w.write_all(b"new but broken").unwrap();
            Err(Error::Invalid("boom".into()))
        });
        assert!(result.is_err());
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert_eq!(entries(dir.path()), ["out.txt"]);
    }

    #[test]
    fn missing_folder_is_an_error_naming_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("missing").join("out.exr");
        for err in [check_writable(&path).unwrap_err(), write_atomic(&path, |_| Ok(())).unwrap_err()] {
            let msg = err.to_string();
            assert!(msg.contains(&path.display().to_string()), "{msg}");
            assert!(msg.contains("does not exist"), "{msg}");
        }
        assert!(!path.exists());
    }

    #[test]
    fn directory_target_is_an_error_naming_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub");
        fs::create_dir(&path).unwrap();
        for err in [check_writable(&path).unwrap_err(), write_atomic(&path, |_| Ok(())).unwrap_err()] {
            let msg = err.to_string();
            assert!(msg.contains(&path.display().to_string()), "{msg}");
            assert!(msg.contains("directory"), "{msg}");
        }
        assert_eq!(entries(dir.path()), ["sub"]);
    }

    #[test]
    fn check_writable_accepts_a_good_path_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.exr");
        check_writable(&path).unwrap();
        assert!(entries(dir.path()).is_empty());
        fs::write(&path, b"existing").unwrap();
        check_writable(&path).unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"existing");
    }

    #[cfg(unix)]
    #[test]
    fn check_writable_rejects_a_read_only_folder() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let ro = dir.path().join("ro");
        fs::create_dir(&ro).unwrap();
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
        // Root (as in CI containers) ignores permission bits: then there is nothing to test.
        let probe = ro.join("probe");
        let enforced = File::create(&probe).is_err();
        let _ = fs::remove_file(&probe);
        if enforced {
            let path = ro.join("out.exr");
            let msg = check_writable(&path).unwrap_err().to_string();
            assert!(msg.contains(&path.display().to_string()), "{msg}");
        } else {
            eprintln!("skipped: permission bits are not enforced (running as root?)");
        }
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
    }
}
