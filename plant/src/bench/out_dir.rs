//! The output directory of a run: refused when it already holds a run (unless `--force`), and
//! held by one run at a time through a lock file (`flock`, released by the kernel even when the
//! holder is killed), whose text names the holder ([`DirLock`], which a campaign takes on its
//! directory too); likewise a run id ([`RunIdLock`]). Also: the names of the files a run writes,
//! outputs refused when they are an input or another output ([`refuse_overlaps`]), and files
//! written whole or not at all ([`write_atomically`]), never through a symbolic link.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

use interfaces::host::files::shown;

use super::error::RunError;
pub use super::summary::{SUMMARY_FILE, TELEMETRY_FILE, TIMING_FILE};

/// Name of the lock file inside the output directory (of a run or a campaign).
pub const LOCK_FILE: &str = ".plant-run.lock";
/// `plant plot`'s figure of the run.
pub const FIG3_FILE: &str = "fig3.png";
/// The console of the QEMU target (`--fsw-target qemu`).
pub const TARGET_CONSOLE_FILE: &str = "target-console.txt";

/// Every file a run (or `plant plot` on it) writes into its output directory: `--force`
/// removes them all, so that none of an earlier run outlives the new one.
pub const RUN_OUTPUTS: [&str; 5] = [
    SUMMARY_FILE,
    TELEMETRY_FILE,
    TIMING_FILE,
    FIG3_FILE,
    TARGET_CONSOLE_FILE,
];

/// Files that mark a directory as holding a run.
pub const RUN_FILES: [&str; 2] = [SUMMARY_FILE, TELEMETRY_FILE];

/// A directory held through its lock file ([`LOCK_FILE`]); the lock file goes when this
/// drops.
#[derive(Debug)]
pub struct DirLock {
    lock_path: PathBuf,
    lock: Option<File>,
}

/// The output directory, held for the run.
#[derive(Debug)]
pub struct OutDir {
    dir: PathBuf,
    _lock: DirLock,
}

fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    a.dev() == b.dev() && a.ino() == b.ino()
}

/// Why a lock file could not be taken.
enum LockError {
    /// Another live process holds it: its text, naming the holder.
    Held(String),
    /// The file keeps being replaced under us (another run starting there).
    Unstable,
    /// The lock file is a symbolic link: never followed.
    Link,
    /// The system refused.
    Io(std::io::Error),
}

/// Takes the lock file `path` (created, never through a symbolic link) for this process's life
/// and writes `holder` into it. A holder that ends removes its lock file: if it did so between
/// our open and our lock, the file we locked is no longer the one at the path, and we try again.
fn take_lock(path: &Path, holder: &str) -> Result<File, LockError> {
    let mut attempts = 0;
    let mut file = loop {
        attempts += 1;
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
            .open(path)
            .map_err(|e| {
                if e.raw_os_error() == Some(libc::ELOOP) {
                    LockError::Link
                } else {
                    LockError::Io(e)
                }
            })?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut text = String::new();
                let _ = (&mut file).take(1024).read_to_string(&mut text);
                let text = text.trim();
                return Err(LockError::Held(if text.is_empty() {
                    "holder unknown".to_string()
                } else {
                    text.to_string()
                }));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(LockError::Io(e)),
        }
        let ours = file.metadata().map_err(LockError::Io)?;
        match std::fs::symlink_metadata(path) {
            Ok(at_path) if same_file(&ours, &at_path) => break file,
            _ if attempts < 5 => continue,
            Ok(_) | Err(_) => return Err(LockError::Unstable),
        }
    };
    // Held from here: a failure to name the holder (a full disk) removes the lock file.
    if let Err(e) = file
        .set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| file.write_all(holder.as_bytes()))
        .and_then(|()| file.flush())
    {
        let _ = std::fs::remove_file(path);
        return Err(LockError::Io(e));
    }
    Ok(file)
}

/// A run id held by one run at a time on this machine: a lock file in the temporary directory
/// naming the holder's pid and output directory, so a second run of the same id is refused
/// before it creates anything (its link services would clash with the first's).
#[derive(Debug)]
pub struct RunIdLock {
    path: PathBuf,
    lock: Option<File>,
}

impl RunIdLock {
    /// Takes run id `run_id` for a run writing into `out_dir` (exit 2 naming the holder when
    /// another run has it).
    pub fn take(run_id: &str, out_dir: &Path) -> Result<Self, RunError> {
        let path = std::env::temp_dir().join(format!("tdsil-run-id-{run_id}.lock"));
        let holder = format!(
            "plant pid {}, output directory {}",
            std::process::id(),
            shown(out_dir)
        );
        match take_lock(&path, &holder) {
            Ok(file) => Ok(Self {
                path,
                lock: Some(file),
            }),
            Err(LockError::Held(holder)) => Err(RunError::Usage(format!(
                "--run-id {run_id} is in use by another run ({holder}); choose another --run-id"
            ))),
            Err(LockError::Unstable) => Err(RunError::Usage(format!(
                "--run-id {run_id}: its lock file {} keeps changing: another run of that id is starting",
                shown(&path)
            ))),
            Err(LockError::Link) => Err(RunError::Usage(format!(
                "--run-id {run_id}: its lock file {} is a symbolic link: remove it",
                shown(&path)
            ))),
            Err(LockError::Io(e)) => Err(RunError::OutputIo(format!(
                "--run-id {run_id}: lock file {}: {e}",
                shown(&path)
            ))),
        }
    }
}

impl Drop for RunIdLock {
    fn drop(&mut self) {
        // Remove while still holding the lock, then release it (closing the file).
        let _ = std::fs::remove_file(&self.path);
        drop(self.lock.take());
    }
}

impl DirLock {
    /// Creates `dir` if needed and takes its lock, writing `holder` (who holds it: a pid and
    /// what it does) into the lock file; exit 2 naming the holder when another process has
    /// it, whatever the caller's `--force` or `--resume`.
    pub fn take(dir: &Path, holder: &str) -> Result<Self, RunError> {
        std::fs::create_dir_all(dir).map_err(|e| {
            RunError::OutputIo(format!(
                "cannot create the output directory {}: {e}",
                shown(dir)
            ))
        })?;
        let lock_path = dir.join(LOCK_FILE);
        match take_lock(&lock_path, holder) {
            Ok(file) => Ok(Self {
                lock_path,
                lock: Some(file),
            }),
            Err(LockError::Held(holder)) => Err(RunError::Usage(format!(
                "output directory {} is in use by another run ({holder}); choose another --out",
                shown(dir)
            ))),
            Err(LockError::Unstable) => Err(RunError::Usage(format!(
                "output directory {}: its lock file keeps changing: another run is starting there",
                shown(dir)
            ))),
            Err(LockError::Link) => Err(RunError::Usage(format!(
                "output directory {}: its lock file {LOCK_FILE} is a symbolic link: remove it, or choose another --out",
                shown(dir)
            ))),
            Err(LockError::Io(e)) => Err(RunError::OutputIo(format!(
                "lock file {}: {e}",
                shown(&lock_path)
            ))),
        }
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // Remove while still holding the lock, then release it (closing the file).
        let _ = std::fs::remove_file(&self.lock_path);
        drop(self.lock.take());
    }
}

impl OutDir {
    /// Creates `dir` if needed, takes its lock (exit 2 naming the holder when another run has
    /// it), and refuses a directory that holds a run unless `force`. A run file that is a
    /// symbolic link counts as present (`--force` removes the link, never its target).
    pub fn claim(dir: &Path, force: bool, run_id: &str) -> Result<Self, RunError> {
        let lock = DirLock::take(
            dir,
            &format!("plant pid {}, run id {run_id}", std::process::id()),
        )?;
        let held = Self {
            dir: dir.to_path_buf(),
            _lock: lock,
        };
        let present: Vec<&str> = RUN_FILES
            .into_iter()
            .filter(|f| std::fs::symlink_metadata(dir.join(f)).is_ok())
            .collect();
        if !present.is_empty() {
            if !force {
                return Err(RunError::Usage(format!(
                    "output directory {} already holds a run ({}): pass --force to overwrite it, or choose another --out",
                    shown(dir),
                    present.join(", ")
                )));
            }
            for f in RUN_OUTPUTS {
                let p = dir.join(f);
                if std::fs::symlink_metadata(&p).is_ok() {
                    std::fs::remove_file(&p).map_err(|e| {
                        RunError::OutputIo(format!("--force: cannot remove {}: {e}", shown(&p)))
                    })?;
                }
            }
        }
        Ok(held)
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }
}

/// A file a command reads or writes, and what it is to the user (`--record`, `the scenario`).
pub type NamedPath<'a> = (&'a str, &'a Path);

/// Refuses an output that is one of `inputs` or another of `outputs` (the same file once
/// resolved, or the same inode: [`interfaces::host::paths::same_file`]), naming both: writing
/// it would destroy the input, or two writers would interleave in one file.
pub fn refuse_overlaps(outputs: &[NamedPath<'_>], inputs: &[NamedPath<'_>]) -> Result<(), String> {
    use interfaces::host::paths::same_file;
    for (i, (what, path)) in outputs.iter().enumerate() {
        if let Some((in_what, in_path)) = inputs.iter().find(|(_, p)| same_file(path, p)) {
            return Err(format!(
                "{what} {} is {in_what} {}: writing it would destroy an input; choose another path",
                shown(path),
                shown(in_path)
            ));
        }
        if let Some((other, other_path)) =
            outputs.iter().skip(i + 1).find(|(_, p)| same_file(path, p))
        {
            return Err(format!(
                "{what} {} is {other} {}: two outputs would be written into one file; choose another path",
                shown(path),
                shown(other_path)
            ));
        }
    }
    Ok(())
}

/// Creates (or truncates) the output file at `path`, never through a symbolic link
/// ([`interfaces::host::files::create_output`]): the one way an output file is created.
pub fn create_output(path: &Path) -> std::io::Result<File> {
    Ok(interfaces::host::files::create_output(path)?)
}

/// Writes `bytes` to `path` whole or not at all: into `NAME.tmp` beside it, then renamed over
/// it; on a failure (a full disk) the temporary file goes and `path` is as it was.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    let tmp = path.with_file_name(name);
    let written = create_output(&tmp)
        .and_then(|mut f| f.write_all(bytes))
        .and_then(|()| std::fs::rename(&tmp, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("out-dir-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn force_removes_every_file_of_the_earlier_run() {
        let dir = scratch("force");
        for f in RUN_OUTPUTS {
            std::fs::write(dir.join(f), "earlier run").unwrap();
        }
        std::fs::write(dir.join("notes.txt"), "the user's").unwrap();
        let held = OutDir::claim(&dir, true, "force-test").unwrap();
        for f in RUN_OUTPUTS {
            assert!(!dir.join(f).exists(), "{f} of the earlier run is left");
        }
        assert!(dir.join("notes.txt").exists(), "a file no run writes stays");
        drop(held);
        assert!(!dir.join(LOCK_FILE).exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_held_directory_is_refused_naming_its_holder() {
        let dir = scratch("held");
        let first = DirLock::take(&dir, "plant campaign pid 1234").unwrap();
        let e = DirLock::take(&dir, "another").unwrap_err();
        assert!(
            matches!(&e, RunError::Usage(m) if m.contains("plant campaign pid 1234")),
            "{e}"
        );
        let e = OutDir::claim(&dir, true, "x").unwrap_err();
        assert!(
            matches!(&e, RunError::Usage(m) if m.contains("in use")),
            "{e}"
        );
        drop(first);
        assert!(
            !dir.join(LOCK_FILE).exists(),
            "the lock file goes with its holder"
        );
        assert!(DirLock::take(&dir, "next").is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_output_that_is_an_input_or_another_output_is_refused() {
        let dir = scratch("overlap");
        let scenario = dir.join("s.toml");
        std::fs::write(&scenario, "x").unwrap();
        let telemetry = dir.join("out").join(TELEMETRY_FILE);
        std::fs::create_dir_all(dir.join("out")).unwrap();
        let spelt = dir.join("out/../s.toml");
        let e =
            refuse_overlaps(&[("--record", &spelt)], &[("the scenario", &scenario)]).unwrap_err();
        assert!(
            e.contains("--record") && e.contains("the scenario") && e.contains("s.toml"),
            "{e}"
        );
        let record = dir.join("out/./telemetry.csv");
        let e = refuse_overlaps(
            &[("the telemetry", &telemetry), ("--record", &record)],
            &[("the scenario", &scenario)],
        )
        .unwrap_err();
        assert!(e.contains("--record") && e.contains("the telemetry"), "{e}");
        let other = dir.join("rec.bin");
        assert!(
            refuse_overlaps(
                &[("the telemetry", &telemetry), ("--record", &other)],
                &[("the scenario", &scenario)],
            )
            .is_ok()
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_atomic_write_replaces_whole_and_leaves_no_temporary() {
        let dir = scratch("atomic");
        let path = dir.join("runs.csv");
        write_atomically(&path, b"one\n").unwrap();
        write_atomically(&path, b"two\n").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two\n");
        assert!(!dir.join("runs.csv.tmp").exists());
        // A write that cannot happen (no such directory) leaves nothing.
        assert!(write_atomically(&dir.join("none/runs.csv"), b"x").is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
