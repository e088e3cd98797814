//! The link over a byte stream (DESIGN §14): the same frames as the iceoryx2 link, each as a
//! `[u16 LE length][frame]` record ([`interfaces::record`], the recording's format), over two
//! named pipes, one each way. The processor-in-the-loop target (the firmware under QEMU,
//! [`super::target`]) reads the bench's frames from one with semihosting file reads and writes
//! its answers to the other.
//!
//! Why pipes and semihosting rather than the board's UART on a chardev socket: the firmware
//! already reads and writes host files by semihosting (its replay), so the target needs no
//! UART driver and no framing code (flash is the binding budget: 61.8 of 64 KiB), and a
//! semihosting read moves a whole record per trap where the CMSDK UART moves a byte per
//! register access. A pipe is reliable and ordered, so the length prefix is the framing: no
//! COBS is needed to find a frame again after a corrupted byte, and each frame still carries
//! its CRC-32, checked by both sides as over iceoryx2.

use std::fs::File;
use std::io::{ErrorKind, Read, Write};
use std::os::fd::AsRawFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use interfaces::frame;
use interfaces::record::{LEN_BYTES, frame_len, prefix};
use interfaces::{Frame, WIRE_CAPACITY};

/// The two pipes of a run, in a directory of their own.
#[derive(Debug, Clone)]
pub struct StreamPaths {
    /// Bench to target.
    pub uplink: PathBuf,
    /// Target to bench.
    pub downlink: PathBuf,
}

impl StreamPaths {
    /// Creates both pipes in `dir` (which must exist).
    pub fn create(dir: &Path) -> std::io::Result<Self> {
        let paths = Self {
            uplink: dir.join("uplink.fifo"),
            downlink: dir.join("downlink.fifo"),
        };
        for p in [&paths.uplink, &paths.downlink] {
            let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes())
                .map_err(|e| std::io::Error::new(ErrorKind::InvalidInput, e))?;
            // SAFETY: `c` is a valid NUL-terminated path.
            if unsafe { libc::mkfifo(c.as_ptr(), 0o600) } != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
        Ok(paths)
    }
}

/// The bench's end of the byte stream.
pub struct StreamLink {
    uplink: File,
    downlink: File,
    /// Bytes received and not yet taken as frames.
    pending: Vec<u8>,
    scratch: Vec<u8>,
    last_len: usize,
    sequence: u32,
}

fn would_block(e: &std::io::Error) -> bool {
    e.kind() == ErrorKind::WouldBlock || e.kind() == ErrorKind::Interrupted
}

impl StreamLink {
    /// Opens both pipes once the target has opened its ends, giving up after `timeout` or as
    /// soon as `alive` says the target is gone (its message).
    pub fn connect(
        paths: &StreamPaths,
        timeout: Duration,
        mut alive: impl FnMut() -> Result<(), String>,
    ) -> Result<Self, String> {
        // The downlink first, without blocking (a reader may open before any writer), so the
        // target's open for writing finds it; then the uplink, retried until the target has
        // opened it for reading (ENXIO until then).
        let downlink = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(&paths.downlink)
            .map_err(|e| format!("cannot open {}: {e}", paths.downlink.display()))?;
        let start = Instant::now();
        let uplink = loop {
            match std::fs::OpenOptions::new()
                .write(true)
                .custom_flags(libc::O_NONBLOCK)
                .open(&paths.uplink)
            {
                Ok(f) => break f,
                Err(e) if e.raw_os_error() == Some(libc::ENXIO) => {
                    alive()?;
                    if start.elapsed() >= timeout {
                        return Err(format!(
                            "the target did not open {} within {:.1} s",
                            paths.uplink.display(),
                            timeout.as_secs_f64()
                        ));
                    }
                    std::thread::sleep(Duration::from_millis(2));
                }
                Err(e) => return Err(format!("cannot open {}: {e}", paths.uplink.display())),
            }
        };
        // Writes block (the target drains the pipe every frame); reads do not.
        set_blocking(&uplink).map_err(|e| format!("{}: {e}", paths.uplink.display()))?;
        Ok(Self {
            uplink,
            downlink,
            pending: Vec::with_capacity(4 * WIRE_CAPACITY),
            scratch: vec![0; WIRE_CAPACITY],
            last_len: 0,
            sequence: 0,
        })
    }

    /// The bytes of the last frame sent.
    pub fn last_sent(&self) -> &[u8] {
        self.scratch.get(..self.last_len).unwrap_or(&[])
    }

    /// Encodes and sends a frame, numbered as the iceoryx2 link numbers them (from 1).
    pub fn send<T: Frame>(&mut self, payload: &T, sim_time_ns: u64) -> Result<(), String> {
        self.sequence = self.sequence.wrapping_add(1);
        let len = frame::encode(payload, self.sequence, sim_time_ns, &mut self.scratch)
            .map_err(|e| format!("encode: {e:?}"))?;
        self.write_record(len)
    }

    /// Sends raw bytes as one frame (a damaged frame of a bus fault).
    pub fn send_raw(&mut self, bytes: &[u8]) -> Result<(), String> {
        let len = bytes.len().min(WIRE_CAPACITY);
        self.scratch[..len].copy_from_slice(&bytes[..len]);
        self.write_record(len)
    }

    /// Writes the first `len` bytes of `scratch` as one record.
    fn write_record(&mut self, len: usize) -> Result<(), String> {
        self.last_len = len;
        let head = prefix(len).ok_or_else(|| format!("a frame of {len} bytes"))?;
        let mut record = [0u8; LEN_BYTES + WIRE_CAPACITY];
        record[..LEN_BYTES].copy_from_slice(&head);
        record[LEN_BYTES..LEN_BYTES + len].copy_from_slice(&self.scratch[..len]);
        self.uplink
            .write_all(&record[..LEN_BYTES + len])
            .map_err(|e| format!("writing to the target: {e}"))
    }

    /// Reads what the target has written so far, without blocking.
    fn pull(&mut self) -> Result<(), String> {
        let mut chunk = [0u8; 8192];
        loop {
            match self.downlink.read(&mut chunk) {
                // No writer (yet, or any more): nothing to read; liveness tells which.
                Ok(0) => return Ok(()),
                Ok(n) => self.pending.extend_from_slice(&chunk[..n]),
                Err(e) if would_block(&e) => return Ok(()),
                Err(e) => return Err(format!("reading from the target: {e}")),
            }
        }
    }

    /// Takes the oldest whole frame received and hands its bytes to `f`; `None` when none is
    /// waiting. A record longer than any frame is a broken stream.
    pub fn receive<R>(&mut self, f: impl FnOnce(&[u8]) -> R) -> Result<Option<R>, String> {
        if self.pending.len() < LEN_BYTES + frame::HEADER_LEN {
            self.pull()?;
        }
        let Some(head) = self.pending.get(..LEN_BYTES) else {
            return Ok(None);
        };
        let mut p = [0u8; LEN_BYTES];
        p.copy_from_slice(head);
        let n = frame_len(p)
            .filter(|n| *n <= WIRE_CAPACITY)
            .ok_or_else(|| {
                format!(
                    "the target sent a record of {} bytes",
                    u16::from_le_bytes(p)
                )
            })?;
        if self.pending.len() < LEN_BYTES + n {
            self.pull()?;
            if self.pending.len() < LEN_BYTES + n {
                return Ok(None);
            }
        }
        let r = f(&self.pending[LEN_BYTES..LEN_BYTES + n]);
        self.pending.drain(..LEN_BYTES + n);
        Ok(Some(r))
    }

    /// Blocks until the target has written something or `timeout` passes.
    pub fn wait(&self, timeout: Duration) -> Result<(), String> {
        let mut fd = libc::pollfd {
            fd: self.downlink.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        };
        let ms = i32::try_from(timeout.as_millis()).unwrap_or(i32::MAX);
        // SAFETY: one valid pollfd for the duration of the call.
        let r = unsafe { libc::poll(&mut fd, 1, ms) };
        if r < 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() != ErrorKind::Interrupted {
                return Err(format!("waiting for the target: {e}"));
            }
        }
        if r > 0 && fd.revents & libc::POLLHUP != 0 && fd.revents & libc::POLLIN == 0 {
            // The target closed its end: nothing will come; the liveness check ends the
            // wait. Sleep instead of spinning on the hang-up.
            std::thread::sleep(timeout.min(Duration::from_millis(5)));
        }
        Ok(())
    }
}

fn set_blocking(f: &File) -> std::io::Result<()> {
    let fd = f.as_raw_fd();
    // SAFETY: fcntl on an open descriptor we own.
    let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
    if flags < 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: as above.
    if unsafe { libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use interfaces::ControlMessage;

    /// Both ends in one process: frames sent arrive whole, in order, each exactly once,
    /// whatever the chunks the pipe cuts them into.
    #[test]
    fn frames_cross_the_pipes_whole_and_in_order() {
        let dir = std::env::temp_dir().join(format!("stream-link-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let paths = StreamPaths::create(&dir).expect("fifos");
        // The "target": echoes every uplink record back on the downlink, a byte at a time.
        let echo_paths = paths.clone();
        let echo = std::thread::spawn(move || {
            let mut up = File::open(&echo_paths.uplink).expect("uplink");
            let mut down = std::fs::OpenOptions::new()
                .write(true)
                .open(&echo_paths.downlink)
                .expect("downlink");
            let mut b = [0u8; 1];
            while let Ok(1) = up.read(&mut b) {
                down.write_all(&b).expect("echo");
            }
        });
        let mut link =
            StreamLink::connect(&paths, Duration::from_secs(5), || Ok(())).expect("connect");
        let mut sent = Vec::new();
        for i in 0..50u32 {
            let msg = ControlMessage::Goodbye { last_cycle: i };
            link.send(&msg, u64::from(i)).expect("send");
            sent.push(link.last_sent().to_vec());
        }
        let mut got = Vec::new();
        let t0 = Instant::now();
        while got.len() < sent.len() && t0.elapsed() < Duration::from_secs(5) {
            match link.receive(|b| b.to_vec()).expect("receive") {
                Some(f) => got.push(f),
                None => link.wait(Duration::from_millis(10)).expect("wait"),
            }
        }
        assert_eq!(got, sent);
        for (i, f) in got.iter().enumerate() {
            let (h, m) = frame::decode::<ControlMessage>(f).expect("decodes");
            assert_eq!(h.sequence, i as u32 + 1);
            assert_eq!(
                m,
                ControlMessage::Goodbye {
                    last_cycle: i as u32
                }
            );
        }
        drop(link);
        echo.join().expect("echo thread");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
