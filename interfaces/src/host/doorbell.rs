//! The lockstep doorbell (DESIGN §2, §9): one "I am about to block" flag per side in a small
//! shared-memory page of the run, so that a sender rings the peer's iceoryx2 event (a system
//! call, and a halted-vCPU wake-up on the far side) only when the peer really sleeps. While the
//! peer spins in its bounded spin phase, a frame costs no system call at all.
//!
//! The protocol is Dekker's: the waiter stores its flag, then (after a sequentially consistent
//! fence) looks for frames once more before it blocks; the sender publishes its frame, then
//! (after a fence) reads the flag. At least one of the two sees the other's store, so a frame
//! is never left unsignalled while its receiver sleeps. A spurious wake-up only costs a loop.
//!
//! The page is `/dev/shm/tdsil-<run id>-doorbell`: both sides create or open it and hold a
//! shared `flock` on it; the bench removes the name once the fsw has booted (both keep their
//! mapping), either side removes it when it goes, and a bench removes pages older than a minute
//! that nobody holds (left by a killed process).

use core::sync::atomic::{AtomicU32, Ordering, fence};
use std::ffi::CString;

use super::side::Side;

/// One side's flag, alone on its cache line.
#[repr(C, align(64))]
struct Slot {
    sleeping: AtomicU32,
}

/// The shared page: the bench's flag, then the fsw's.
#[repr(C)]
struct Page {
    bench: Slot,
    fsw: Slot,
}

const PAGE_BYTES: usize = core::mem::size_of::<Page>();
/// Age after which an unheld page is taken for a dead run's, s.
const STALE_AGE_S: u64 = 60;

/// One process's view of the run's doorbell page.
pub struct Doorbell {
    page: *mut Page,
    fd: libc::c_int,
    name: CString,
    side: Side,
}

// SAFETY: the mapping is only reached through atomics; the fd and name are plain values.
unsafe impl Send for Doorbell {}

fn name_of(run_id: &str) -> Option<CString> {
    CString::new(format!("/tdsil-{run_id}-doorbell")).ok()
}

impl Doorbell {
    /// Creates or opens the doorbell of run `run_id` (a valid run id) for `side`.
    pub fn open(run_id: &str, side: Side) -> Result<Self, String> {
        let name = name_of(run_id).ok_or("run id with a NUL byte")?;
        let os = |what: &str| format!("doorbell {what}: {}", std::io::Error::last_os_error());
        // SAFETY: `name` is a valid C string; the flags and mode are plain values.
        let fd = unsafe { libc::shm_open(name.as_ptr(), libc::O_CREAT | libc::O_RDWR, 0o600) };
        if fd < 0 {
            return Err(os("shm_open"));
        }
        let close = |e: String| {
            // SAFETY: `fd` is ours and open.
            unsafe { libc::close(fd) };
            e
        };
        // Both sides truncate to the same size: the second call changes nothing, and a new
        // page reads as zeros (nobody sleeping).
        // SAFETY: `fd` is an open shared-memory object.
        if unsafe { libc::ftruncate(fd, PAGE_BYTES as libc::off_t) } != 0 {
            return Err(close(os("ftruncate")));
        }
        // SAFETY: as above; a shared lock never blocks against other shared locks.
        if unsafe { libc::flock(fd, libc::LOCK_SH) } != 0 {
            return Err(close(os("flock")));
        }
        // SAFETY: maps PAGE_BYTES of the object, read-write, shared; checked below.
        let ptr = unsafe {
            libc::mmap(
                core::ptr::null_mut(),
                PAGE_BYTES,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                fd,
                0,
            )
        };
        if ptr == libc::MAP_FAILED {
            return Err(close(os("mmap")));
        }
        Ok(Self {
            page: ptr.cast(),
            fd,
            name,
            side,
        })
    }

    fn page(&self) -> &Page {
        // SAFETY: `page` maps a whole, suitably aligned `Page` (mmap returns page-aligned
        // memory) for the life of `self`; its fields are atomics.
        unsafe { &*self.page }
    }

    fn mine(&self) -> &AtomicU32 {
        match self.side {
            Side::Bench => &self.page().bench.sleeping,
            Side::Fsw => &self.page().fsw.sleeping,
        }
    }

    fn peers(&self) -> &AtomicU32 {
        match self.side {
            Side::Bench => &self.page().fsw.sleeping,
            Side::Fsw => &self.page().bench.sleeping,
        }
    }

    /// Announces that this side is about to block. The caller must look for frames once more
    /// after this and before it blocks.
    pub fn going_to_sleep(&self) {
        self.mine().store(1, Ordering::SeqCst);
        fence(Ordering::SeqCst);
    }

    /// This side is awake again.
    pub fn awake(&self) {
        self.mine().store(0, Ordering::SeqCst);
    }

    /// Whether the peer announced it blocks: call after publishing a frame; when true, ring
    /// its event.
    pub fn peer_sleeping(&self) -> bool {
        fence(Ordering::SeqCst);
        self.peers().load(Ordering::SeqCst) != 0
    }

    /// Removes the page's name (both sides keep their mapping); idempotent.
    pub fn unlink(&self) {
        // SAFETY: `name` is a valid C string; ENOENT (already removed) is fine.
        unsafe { libc::shm_unlink(self.name.as_ptr()) };
    }

    /// Removes doorbell pages of dead runs: older than a minute and held by nobody.
    pub fn clean_stale() {
        let Ok(dir) = std::fs::read_dir("/dev/shm") else {
            return;
        };
        for entry in dir.flatten() {
            let file = entry.file_name();
            let Some(file) = file.to_str() else { continue };
            if !(file.starts_with("tdsil-") && file.ends_with("-doorbell")) {
                continue;
            }
            let old = entry
                .metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age.as_secs() >= STALE_AGE_S);
            let Ok(name) = CString::new(format!("/{file}")) else {
                continue;
            };
            if !old {
                continue;
            }
            // SAFETY: valid C string; the fd is closed below.
            let fd = unsafe { libc::shm_open(name.as_ptr(), libc::O_RDWR, 0) };
            if fd < 0 {
                continue;
            }
            // SAFETY: `fd` is open; a non-blocking exclusive lock succeeds only if nobody holds it.
            unsafe {
                if libc::flock(fd, libc::LOCK_EX | libc::LOCK_NB) == 0 {
                    libc::shm_unlink(name.as_ptr());
                }
                libc::close(fd);
            }
        }
    }
}

impl Drop for Doorbell {
    fn drop(&mut self) {
        self.unlink();
        // SAFETY: unmaps what `open` mapped and closes its fd (releasing the flock), once.
        unsafe {
            libc::munmap(self.page.cast(), PAGE_BYTES);
            libc::close(self.fd);
        }
    }
}

/// Gives the CPU to another runnable thread, if any.
pub fn yield_cpu() {
    // SAFETY: no arguments; always succeeds on Linux.
    unsafe { libc::sched_yield() };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_sides_see_each_others_flag_and_the_name_goes() {
        let id = format!("doorbell-test-{}", std::process::id());
        let bench = Doorbell::open(&id, Side::Bench).expect("bench opens");
        let fsw = Doorbell::open(&id, Side::Fsw).expect("fsw opens");
        assert!(!bench.peer_sleeping() && !fsw.peer_sleeping());
        fsw.going_to_sleep();
        assert!(bench.peer_sleeping() && !fsw.peer_sleeping());
        fsw.awake();
        bench.going_to_sleep();
        assert!(fsw.peer_sleeping() && !bench.peer_sleeping());
        let path = format!("/dev/shm/tdsil-{id}-doorbell");
        assert!(std::path::Path::new(&path).exists());
        bench.unlink();
        assert!(!std::path::Path::new(&path).exists());
        // Still shared after the name went.
        assert!(fsw.peer_sleeping());
        drop(fsw);
        drop(bench);
    }
}
