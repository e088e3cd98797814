//! Stack high-water mark by painting: at boot every word between the end of `.bss`
//! (`__sheap`, cortex-m-rt) and the current stack pointer is set to [`PAINT`]; at the end the
//! lowest word no longer holding it marks the deepest the stack went (it grows down from
//! `_stack_start`, the top of RAM).

/// The paint pattern.
const PAINT: u32 = 0x5AC4_F00D;
/// Words left unpainted below the painter's own frame.
const GUARD_BYTES: usize = 64;

unsafe extern "C" {
    static mut __sheap: u32;
    static _stack_start: u32;
}

fn bottom() -> usize {
    (&raw const __sheap) as usize
}

fn top() -> usize {
    (&raw const _stack_start) as usize
}

/// Paints the free stack; call first thing in `main`.
#[inline(never)]
pub fn paint() {
    let sp = cortex_m::register::msp::read() as usize;
    let end = sp.saturating_sub(GUARD_BYTES);
    let mut at = bottom();
    while at + 4 <= end {
        // SAFETY: [__sheap, sp - GUARD) is RAM below the live stack, used by nothing else
        // (no heap is linked).
        unsafe { core::ptr::write_volatile(at as *mut u32, PAINT) };
        at += 4;
    }
}

/// Stack bytes ever used, and the bytes available (from `__sheap` to the top of RAM).
pub fn high_water() -> (usize, usize) {
    let mut at = bottom();
    let top = top();
    // SAFETY: reads of painted RAM words below the live stack.
    while at < top && unsafe { core::ptr::read_volatile(at as *const u32) } == PAINT {
        at += 4;
    }
    (top - at, top - bottom())
}
