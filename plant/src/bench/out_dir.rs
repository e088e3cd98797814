//! The output directory of a run: refused when it already holds a run (unless `--force`), and
//! held by one run at a time through a lock file (`flock`, released by the kernel even when the
//! holder is killed), whose text names the holder.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use super::run::RunError;

/// Name of the lock file inside the output directory.
pub const LOCK_FILE: &str = ".plant-run.lock";

/// Files that mark a directory as holding a run.
pub const RUN_FILES: [&str; 2] = ["summary.json", "telemetry.csv"];

/// Files of an earlier run that `--force` removes (so none of them outlives the new run).
const STALE_FILES: [&str; 3] = ["summary.json", "telemetry.csv", "fig3.png"];

/// The output directory, held for the run; the lock file goes when this drops.
#[derive(Debug)]
pub struct OutDir {
    dir: PathBuf,
    lock_path: PathBuf,
    lock: Option<File>,
}

fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    a.dev() == b.dev() && a.ino() == b.ino()
}

impl OutDir {
    /// Creates `dir` if needed, takes its lock (exit 2 naming the holder when another run has
    /// it), and refuses a directory that holds a run unless `force`.
    pub fn claim(dir: &Path, force: bool, run_id: &str) -> Result<Self, RunError> {
        std::fs::create_dir_all(dir).map_err(|e| {
            RunError::OutputIo(format!(
                "cannot create the output directory {}: {e}",
                dir.display()
            ))
        })?;
        let lock_path = dir.join(LOCK_FILE);
        let io = |e: std::io::Error| {
            RunError::OutputIo(format!("lock file {}: {e}", lock_path.display()))
        };
        // A run that ends removes its lock file: if it did so between our open and our lock,
        // the file we locked is no longer the one at the path, and we try again.
        let mut attempts = 0;
        let mut file = loop {
            attempts += 1;
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&lock_path)
                .map_err(io)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    let holder = holder.trim();
                    return Err(RunError::Usage(format!(
                        "output directory {} is in use by another run ({}); choose another --out",
                        dir.display(),
                        if holder.is_empty() {
                            "holder unknown"
                        } else {
                            holder
                        }
                    )));
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
            }
            let ours = file.metadata().map_err(io)?;
            match std::fs::metadata(&lock_path) {
                Ok(at_path) if same_file(&ours, &at_path) => break file,
                _ if attempts < 5 => continue,
                Ok(_) | Err(_) => {
                    return Err(RunError::Usage(format!(
                        "output directory {}: its lock file keeps changing: another run is starting there",
                        dir.display()
                    )));
                }
            }
        };
        let holder = format!("plant pid {}, run id {run_id}", std::process::id());
        file.set_len(0)
            .and_then(|()| file.rewind())
            .and_then(|()| file.write_all(holder.as_bytes()))
            .and_then(|()| file.flush())
            .map_err(io)?;
        let held = Self {
            dir: dir.to_path_buf(),
            lock_path: lock_path.clone(),
            lock: Some(file),
        };
        let present: Vec<&str> = RUN_FILES
            .into_iter()
            .filter(|f| dir.join(f).exists())
            .collect();
        if !present.is_empty() {
            if !force {
                return Err(RunError::Usage(format!(
                    "output directory {} already holds a run ({}): pass --force to overwrite it, or choose another --out",
                    dir.display(),
                    present.join(", ")
                )));
            }
            for f in STALE_FILES {
                let p = dir.join(f);
                if p.exists() {
                    std::fs::remove_file(&p).map_err(|e| {
                        RunError::OutputIo(format!("--force: cannot remove {}: {e}", p.display()))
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

impl Drop for OutDir {
    fn drop(&mut self) {
        // Remove while still holding the lock, then release it (closing the file).
        let _ = std::fs::remove_file(&self.lock_path);
        drop(self.lock.take());
    }
}
