//! The `fsw` core on a Cortex-M4F (QEMU `mps2-an386`), fed a recorded uplink (DESIGN §1, §9; README.md here).
//!
//! Boot: paint the stack, read the semihosting command line `PROG INPUT OUTPUT [MAX_CYCLES |
//! pil]`. Then each `[u16 LE length][frame]` record of INPUT (the bench's `plant run --record`)
//! goes through [`fsw::replay::Replay`], the same driver as the host's `fsw --replay`, and every
//! frame the core answers with is written to OUTPUT in the same record format. With `pil`
//! (processor in the loop, `plant run --fsw-target qemu`), INPUT and OUTPUT are the bench's
//! byte streams (named pipes) and the answers to each frame are written out before the next
//! frame is read: the bench flies the plant on them in lockstep. The end reports the
//! counts, the worst instruction counts of a minor and of a guidance cycle, and the stack
//! high-water mark on the console, and exits QEMU with a status ([`Status`]).
//!
//! No allocator is linked: everything is on the stack or in `.bss`.
#![no_std]
#![no_main]

mod meter;
mod semi;
mod stack;

use cortex_m_rt::{ExceptionFrame, entry, exception};
use cortex_m_semihosting::nr;
use fsw::replay::{Fed, IN_CAPACITY, Replay, ReplayError};
use interfaces::record::{LEN_BYTES, frame_len};

use crate::meter::Meter;
use crate::semi::{CMDLINE_CAPACITY, HostFile, SemiError};

/// The read buffer holds one whole record of the largest frame the core decodes (a parameter
/// table), and is refilled in as large chunks as it has room for (fewer semihosting traps). The
/// frames are decoded where they lie: no second frame buffer.
const READ_CAPACITY: usize = LEN_BYTES + IN_CAPACITY;
/// Host writes are gathered up to this size.
const WRITE_CHUNK: usize = 256;

/// Exit status of the firmware (QEMU's exit code).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Status {
    /// The whole recording (or MAX_CYCLES) replayed.
    Ok = 0,
    /// The command line is missing or malformed.
    Usage = 2,
    /// The input cannot be opened.
    OpenInput = 3,
    /// The input cannot be read, ends inside a record, or holds a record longer than any
    /// frame the core decodes.
    ReadInput = 4,
    /// The output cannot be created or written.
    WriteOutput = 5,
    /// A frame the core produced does not encode (non-finite field).
    Encode = 6,
    /// The stack ran into `.bss`.
    StackOverflow = 7,
    /// A panic (none expected: no flight path panics).
    Panic = 8,
    /// A hard fault.
    HardFault = 9,
}

/// Buffered reader of the recording.
struct Input {
    file: HostFile,
    buf: [u8; READ_CAPACITY],
    pos: usize,
    len: usize,
}

/// Why no record could be read.
enum ReadError {
    /// The host read failed, or the file ends inside a record.
    Read,
    /// A record declares an empty frame, or one longer than any the core decodes.
    Length,
}

impl Input {
    /// Makes at least `n` (<= `READ_CAPACITY`) unread bytes available from `pos`; `Ok(false)`
    /// at a clean end of file before any of them.
    fn fill(&mut self, n: usize) -> Result<bool, ReadError> {
        if self.len - self.pos >= n {
            return Ok(true);
        }
        self.buf.copy_within(self.pos..self.len, 0);
        self.len -= self.pos;
        self.pos = 0;
        while self.len < n {
            let free = self.buf.get_mut(self.len..).ok_or(ReadError::Read)?;
            let got = self.file.read(free).map_err(|_| ReadError::Read)?;
            if got == 0 {
                return if self.len == 0 {
                    Ok(false)
                } else {
                    Err(ReadError::Read)
                };
            }
            self.len += got;
        }
        Ok(true)
    }

    /// The next record's frame, `Ok(None)` at a clean end of file.
    fn next_frame(&mut self) -> Result<Option<&[u8]>, ReadError> {
        if !self.fill(LEN_BYTES)? {
            return Ok(None);
        }
        let prefix = self
            .buf
            .get(self.pos..self.pos + LEN_BYTES)
            .and_then(|p| <[u8; LEN_BYTES]>::try_from(p).ok())
            .ok_or(ReadError::Read)?;
        let n = frame_len(prefix)
            .filter(|n| *n <= IN_CAPACITY)
            .ok_or(ReadError::Length)?;
        self.pos += LEN_BYTES;
        if !self.fill(n)? {
            return Err(ReadError::Read);
        }
        let frame = self
            .buf
            .get(self.pos..self.pos + n)
            .ok_or(ReadError::Read)?;
        self.pos += n;
        Ok(Some(frame))
    }
}

/// Buffered writer of the output.
struct Output {
    file: HostFile,
    buf: [u8; WRITE_CHUNK],
    len: usize,
    bytes: u32,
}

impl Output {
    fn write(&mut self, bytes: &[u8]) -> Result<(), SemiError> {
        if self.len + bytes.len() > self.buf.len() {
            self.flush()?;
        }
        if bytes.len() > self.buf.len() {
            self.file.write_all(bytes)?;
        } else {
            self.buf[self.len..self.len + bytes.len()].copy_from_slice(bytes);
            self.len += bytes.len();
        }
        self.bytes = self.bytes.saturating_add(bytes.len() as u32);
        Ok(())
    }

    fn flush(&mut self) -> Result<(), SemiError> {
        let pending = &self.buf[..self.len];
        self.len = 0;
        self.file.write_all(pending)
    }
}

/// Longest report line, bytes (the instruction-count line with 9-digit counts is ~170).
const LINE_CAPACITY: usize = 256;

/// A report line built without `core::fmt` (which would cost flash).
struct Line {
    buf: [u8; LINE_CAPACITY],
    len: usize,
}

impl Line {
    fn new() -> Self {
        Self {
            buf: [0; LINE_CAPACITY],
            len: 0,
        }
    }
    fn text(&mut self, s: &str) -> &mut Self {
        for &b in s.as_bytes() {
            if self.len < self.buf.len() {
                self.buf[self.len] = b;
                self.len += 1;
            }
        }
        self
    }
    fn num(&mut self, mut v: u64) -> &mut Self {
        let mut digits = [0u8; 20];
        let mut n = 0;
        loop {
            let (q, r) = meter::div_rem_u64(v, 10);
            digits[n] = b'0' + r as u8;
            n += 1;
            v = q;
            if v == 0 {
                break;
            }
        }
        while n > 0 {
            n -= 1;
            let d = [digits[n]];
            // ASCII digits are valid UTF-8.
            self.text(core::str::from_utf8(&d).unwrap_or("?"));
        }
        self
    }
    fn print(&mut self) {
        // A line cut at the capacity still ends with its newline.
        self.len = self.len.min(LINE_CAPACITY - 1);
        self.text("\n");
        if let Ok(mut tt) = semi::console() {
            let _ = tt.write_all(&self.buf[..self.len]);
            let _ = tt.close();
        }
        self.len = 0;
    }
}

/// The semihosting arguments: input path, output path, cycle limit, processor in the loop.
struct Args<'a> {
    input: &'a [u8],
    output: &'a [u8],
    max_cycles: u32,
    /// Write the answers to each frame out at once (the bench waits for them).
    in_the_loop: bool,
}

fn parse_args(line: &[u8]) -> Option<Args<'_>> {
    let mut words = line
        .split(|b| *b == b' ' || *b == 0)
        .filter(|w| !w.is_empty());
    let _program = words.next()?;
    let input = words.next()?;
    let output = words.next()?;
    let mut in_the_loop = false;
    let max_cycles = match words.next() {
        None => u32::MAX,
        Some(b"pil") => {
            in_the_loop = true;
            u32::MAX
        }
        Some(w) => {
            let mut v: u32 = 0;
            for &b in w {
                if !b.is_ascii_digit() {
                    return None;
                }
                v = v.checked_mul(10)?.checked_add(u32::from(b - b'0'))?;
            }
            v
        }
    };
    Some(Args {
        input,
        output,
        max_cycles,
        in_the_loop,
    })
}

#[entry]
fn main() -> ! {
    stack::paint();
    let status = run();
    let (used, available) = stack::high_water();
    Line::new()
        .text("firmware: stack high-water ")
        .num(used as u64)
        .text(" of ")
        .num(available as u64)
        .text(" bytes; Replay state ")
        .num(core::mem::size_of::<Replay>() as u64)
        .text(" bytes")
        .print();
    if status == Status::Ok && used >= available {
        semi::exit(Status::StackOverflow as u8);
    }
    semi::exit(status as u8)
}

#[inline(never)]
fn run() -> Status {
    let Some(peripherals) = cortex_m::Peripherals::take() else {
        return Status::Panic;
    };
    let mut meter = Meter::new(peripherals.SYST);
    meter.calibrate();

    let mut line_buf = [0u8; CMDLINE_CAPACITY];
    let Ok(len) = semi::cmdline(&mut line_buf) else {
        return Status::Usage;
    };
    let Some(args) = parse_args(&line_buf[..len]) else {
        Line::new()
            .text("firmware: usage: PROG INPUT OUTPUT [MAX_CYCLES | pil] on the semihosting command line")
            .print();
        return Status::Usage;
    };
    let Ok(file) = HostFile::open(args.input, nr::open::R_BINARY) else {
        return Status::OpenInput;
    };
    let mut input = Input {
        file,
        buf: [0; READ_CAPACITY],
        pos: 0,
        len: 0,
    };
    let Ok(file) = HostFile::open(args.output, nr::open::W_TRUNC_BINARY) else {
        return Status::WriteOutput;
    };
    let mut output = Output {
        file,
        buf: [0; WRITE_CHUNK],
        len: 0,
        bytes: 0,
    };

    let mut replay = Replay::new();
    let mut status = Status::Ok;
    let mut ended = "end of recording";
    loop {
        if replay.stats().cycles >= args.max_cycles {
            ended = "cycle limit";
            break;
        }
        let frame = match input.next_frame() {
            Ok(Some(frame)) => frame,
            Ok(None) => break,
            Err(ReadError::Read | ReadError::Length) => {
                status = Status::ReadInput;
                break;
            }
        };
        let mut sink = |record: &[u8]| output.write(record);
        let fed = replay.feed(frame, &mut meter, &mut sink);
        if args.in_the_loop && output.flush().is_err() {
            status = Status::WriteOutput;
            break;
        }
        match fed {
            Ok(Fed::Shutdown) => {
                ended = "shutdown";
                break;
            }
            Ok(_) => {}
            Err(ReplayError::Encode(_)) => {
                status = Status::Encode;
                break;
            }
            Err(ReplayError::Sink(_)) => {
                status = Status::WriteOutput;
                break;
            }
        }
    }
    if output.flush().is_err() && status == Status::Ok {
        status = Status::WriteOutput;
    }
    let bytes_out = output.bytes;
    if output.file.close().is_err() && status == Status::Ok {
        status = Status::WriteOutput;
    }
    let _ = input.file.close();

    report(&replay, &meter, bytes_out, ended);
    status
}

/// The closing report lines (their buffers in a stack frame of their own, not the replay's).
#[inline(never)]
fn report(replay: &Replay, meter: &Meter, bytes_out: u32, ended: &str) {
    let s = replay.stats();
    Line::new()
        .text("firmware: ")
        .num(u64::from(s.frames_in))
        .text(" frames in, ")
        .num(u64::from(s.cycles))
        .text(" cycles (")
        .num(u64::from(s.rejected))
        .text(" rejected, ")
        .num(u64::from(s.guidance_cycles))
        .text(" guidance), ")
        .num(u64::from(s.frames_out))
        .text(" frames out (")
        .num(u64::from(bytes_out))
        .text(" bytes), ended on ")
        .text(ended)
        .print();
    Line::new()
        .text("firmware: instructions per cycle: worst minor ")
        .num(meter.instructions(meter.worst_minor.0))
        .text(" (cycle ")
        .num(u64::from(meter.worst_minor.1))
        .text("), worst guidance ")
        .num(meter.instructions(meter.worst_guidance.0))
        .text(" (cycle ")
        .num(u64::from(meter.worst_guidance.1))
        .text("), mean ")
        .num(meter::div_rem_u64(meter.instructions_total(), u64::from(s.cycles.max(1))).0)
        .text("; SysTick ticks per 1000 instructions ")
        .num(u64::from(meter.ticks_per_kinsn))
        .print();
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    semi::exit(Status::Panic as u8)
}

/// The device interrupt vectors: the replay enables none, so one entry (IRQ 0) pointing at the
/// default handler stands for the table (cortex-m-rt requires a non-empty one).
#[unsafe(link_section = ".vector_table.interrupts")]
#[unsafe(no_mangle)]
pub static __INTERRUPTS: [unsafe extern "C" fn(); 1] = [default_irq];

/// Handler of an interrupt that cannot happen (none is enabled).
unsafe extern "C" fn default_irq() {
    semi::exit(Status::HardFault as u8)
}

#[exception]
unsafe fn HardFault(_frame: &ExceptionFrame) -> ! {
    semi::exit(Status::HardFault as u8)
}
