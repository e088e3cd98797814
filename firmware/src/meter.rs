//! Instructions per core cycle, from the SysTick under QEMU `-icount shift=0`.
//!
//! With `-icount shift=0` QEMU's virtual clock advances exactly 1 ns per guest instruction,
//! and the SysTick (processor clock source, the board's 25 MHz) counts that virtual clock, so
//! one tick is 40 instructions. Rather than trust the constant, [`Meter::calibrate`] times a
//! loop of known length. DWT CYCCNT is not emulated by QEMU for M-profile (reads 0), and
//! semihosting SYS_CLOCK/SYS_ELAPSED read the host's clock, not the guest's.

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;

/// SysTick is a 24-bit down-counter.
const SYST_MASK: u32 = 0x00FF_FFFF;
/// Iterations of the calibration loop (2 instructions each).
const CALIBRATION_LOOPS: u32 = 1_000_000;

/// Worst and total cycle costs, in SysTick ticks.
pub struct Meter {
    syst: SYST,
    started: u32,
    /// Ticks per 1000 instructions, from the calibration.
    pub ticks_per_kinsn: u32,
    /// Worst minor cycle without guidance, ticks, and its index (from 0, in run order).
    pub worst_minor: (u32, u32),
    /// Worst cycle with guidance, ticks, and its index.
    pub worst_guidance: (u32, u32),
    /// All cycles, ticks.
    pub total: u64,
    count: u32,
}

impl Meter {
    /// Starts the SysTick free-running on the processor clock.
    pub fn new(mut syst: SYST) -> Self {
        syst.disable_interrupt();
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(SYST_MASK);
        syst.clear_current();
        syst.enable_counter();
        Self {
            syst,
            started: 0,
            ticks_per_kinsn: 0,
            worst_minor: (0, 0),
            worst_guidance: (0, 0),
            total: 0,
            count: 0,
        }
    }

    fn now(&self) -> u32 {
        let _ = &self.syst;
        SYST::get_current()
    }

    fn since(&self, start: u32) -> u32 {
        start.wrapping_sub(self.now()) & SYST_MASK
    }

    /// Times `CALIBRATION_LOOPS` iterations of a two-instruction loop.
    pub fn calibrate(&mut self) {
        let start = self.now();
        let n = CALIBRATION_LOOPS;
        // SAFETY: a register-only countdown loop.
        unsafe {
            core::arch::asm!(
                "2:",
                "subs {n}, #1",
                "bne 2b",
                n = inout(reg) n => _,
                options(nomem, nostack),
            );
        }
        let ticks = self.since(start);
        let insns = u64::from(2 * CALIBRATION_LOOPS);
        self.ticks_per_kinsn =
            u32::try_from(div_rem_u64(u64::from(ticks) * 1000, insns).0).unwrap_or(0);
    }

    /// Instructions of all cycles so far.
    pub fn instructions_total(&self) -> u64 {
        match self.ticks_per_kinsn {
            0 => 0,
            k => div_rem_u64(self.total * 1000, u64::from(k)).0,
        }
    }

    /// Ticks to instructions (0 if the SysTick did not count).
    pub fn instructions(&self, ticks: u32) -> u64 {
        match self.ticks_per_kinsn {
            0 => 0,
            k => div_rem_u64(u64::from(ticks) * 1000, u64::from(k)).0,
        }
    }
}

impl fsw::replay::CycleMeter for Meter {
    fn start(&mut self) {
        self.started = self.now();
    }

    fn stop(&mut self, guidance: bool) {
        let ticks = self.since(self.started);
        let worst = if guidance {
            &mut self.worst_guidance
        } else {
            &mut self.worst_minor
        };
        if ticks > worst.0 {
            *worst = (ticks, self.count);
        }
        self.total += u64::from(ticks);
        self.count = self.count.wrapping_add(1);
    }
}

/// `(n / d, n % d)` by shift-and-subtract (`(0, n)` for `d == 0`): the reports' only 64-bit
/// divisions, kept out of compiler-builtins' 1 KB `u64_div_rem` to fit the flash budget.
pub fn div_rem_u64(n: u64, d: u64) -> (u64, u64) {
    if d == 0 {
        return (0, n);
    }
    let (mut q, mut r) = (0u64, 0u64);
    for bit in (0..64).rev() {
        r = (r << 1) | ((n >> bit) & 1);
        if r >= d {
            r -= d;
            q |= 1 << bit;
        }
    }
    (q, r)
}
