//! Semihosting (ARM "Semihosting for AArch32 and AArch64", v2): the host files, the command
//! line and the exit, over `cortex_m_semihosting::syscall1`. Every call is checked; failures
//! are [`SemiError`] values.

use cortex_m_semihosting::{nr, syscall1};

/// SYS_EXIT_EXTENDED: exit with a reason and a status code (QEMU passes the code on).
const SYS_EXIT_EXTENDED: usize = 0x20;
/// ADP_Stopped_ApplicationExit: the reason for a normal exit with a status.
const ADP_STOPPED_APPLICATION_EXIT: usize = 0x2_0026;
/// Longest semihosting command line read, bytes.
pub const CMDLINE_CAPACITY: usize = 256;
/// Longest host path, bytes (without its NUL).
pub const PATH_CAPACITY: usize = 120;

/// Why a semihosting call failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SemiError {
    /// SYS_GET_CMDLINE failed or the line does not fit.
    CmdLine,
    /// A path is longer than [`PATH_CAPACITY`].
    PathTooLong,
    /// SYS_OPEN refused the file.
    Open,
    /// SYS_READ failed.
    Read,
    /// SYS_WRITE did not write everything.
    Write,
}

/// An open host file.
pub struct HostFile {
    handle: usize,
}

impl HostFile {
    /// Opens `path` with an fopen-like `mode` (`nr::open::*`).
    pub fn open(path: &[u8], mode: usize) -> Result<Self, SemiError> {
        let mut name = [0u8; PATH_CAPACITY + 1];
        name.get_mut(..path.len())
            .ok_or(SemiError::PathTooLong)?
            .copy_from_slice(path);
        let args = [name.as_ptr() as usize, mode, path.len()];
        // SAFETY: the argument block and the NUL-terminated name outlive the call.
        let handle = unsafe { syscall1(nr::OPEN, args.as_ptr() as usize) };
        if handle as isize == -1 {
            return Err(SemiError::Open);
        }
        Ok(Self { handle })
    }

    /// Reads up to `buf.len()` bytes; returns how many (0 at end of file).
    pub fn read(&mut self, buf: &mut [u8]) -> Result<usize, SemiError> {
        let args = [self.handle, buf.as_mut_ptr() as usize, buf.len()];
        // SAFETY: `buf` is valid for writes of `buf.len()` bytes during the call.
        let not_read = unsafe { syscall1(nr::READ, args.as_ptr() as usize) };
        buf.len().checked_sub(not_read).ok_or(SemiError::Read)
    }

    /// Writes all of `bytes`.
    pub fn write_all(&mut self, bytes: &[u8]) -> Result<(), SemiError> {
        let args = [self.handle, bytes.as_ptr() as usize, bytes.len()];
        // SAFETY: `bytes` is valid for reads of `bytes.len()` bytes during the call.
        match unsafe { syscall1(nr::WRITE, args.as_ptr() as usize) } {
            0 => Ok(()),
            _ => Err(SemiError::Write),
        }
    }

    /// Closes the file.
    pub fn close(self) -> Result<(), SemiError> {
        let args = [self.handle];
        // SAFETY: plain handle argument.
        match unsafe { syscall1(nr::CLOSE, args.as_ptr() as usize) } {
            0 => Ok(()),
            _ => Err(SemiError::Write),
        }
    }
}

/// The host's console (":tt"), for the report.
pub fn console() -> Result<HostFile, SemiError> {
    HostFile::open(b":tt", nr::open::W_TRUNC)
}

/// The semihosting command line into `buf`; returns its length.
pub fn cmdline(buf: &mut [u8; CMDLINE_CAPACITY]) -> Result<usize, SemiError> {
    let mut args = [buf.as_mut_ptr() as usize, buf.len()];
    // SAFETY: the block points at `buf`, valid for `buf.len()` bytes; the host writes the
    // line (NUL-terminated) and its length back into the block.
    // The block goes by mutable raw pointer: the host writes into it.
    let status = unsafe { syscall1(nr::GET_CMDLINE, args.as_mut_ptr() as usize) };
    let len = args[1];
    if status != 0 || len >= buf.len() {
        return Err(SemiError::CmdLine);
    }
    Ok(len)
}

/// Ends the emulation with `code` as the exit status of QEMU.
pub fn exit(code: u8) -> ! {
    let args = [ADP_STOPPED_APPLICATION_EXIT, usize::from(code)];
    // SAFETY: plain argument block; the host does not return.
    unsafe {
        syscall1(SYS_EXIT_EXTENDED, args.as_ptr() as usize);
    }
    // Only reached without a semihosting host (real hardware without a debugger).
    loop {
        cortex_m::asm::wfi();
    }
}
