//! Sine and cosine, rad, for the arguments a flight has (|x| < 2^20 pi/2, about 1.6e6 rad):
//! bit for bit `libm` 0.2.16's `sin` and `cos` (FreeBSD msun / musl: the same argument
//! reduction, Cody-Waite in up to three steps, and the same kernels), without their reduction
//! of huge arguments (Payne-Hanek, `rem_pio2_large`, and its tables), which no angle of a
//! flight reaches. That reduction was 3 KB of the firmware's 64 KiB of flash; an argument
//! beyond the range, or an infinite or NaN one, gives NaN, which every output check of the
//! core refuses. The code and its constants are libm's (MIT licence, Copyright (c) 2018
//! Jorge Aparicio; from FreeBSD's msun, Copyright (C) 1993 Sun Microsystems), the constants
//! as their bits.

const TO_INT: f64 = 1.5 / f64::EPSILON;
const INV_PIO2: f64 = f64::from_bits(0x3fe4_5f30_6dc9_c883);
const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
const PIO2_1T: f64 = f64::from_bits(0x3dd0_b461_1a62_6331);
const PIO2_2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000);
const PIO2_2T: f64 = f64::from_bits(0x3ba3_198a_2e03_7073);
const PIO2_3: f64 = f64::from_bits(0x3ba3_198a_2e00_0000);
const PIO2_3T: f64 = f64::from_bits(0x397b_839a_2520_49c1);

const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3f81_1111_1110_f8a6);
const S3: f64 = f64::from_bits(0xbf2a_01a0_19c1_61d5);
const S4: f64 = f64::from_bits(0x3ec7_1de3_57b1_fe7d);
const S5: f64 = f64::from_bits(0xbe5a_e5e6_8a2b_9ceb);
const S6: f64 = f64::from_bits(0x3de5_d93a_5acf_d57c);

const C1: f64 = f64::from_bits(0x3fa5_5555_5555_554c);
const C2: f64 = f64::from_bits(0xbf56_c16c_16c1_5177);
const C3: f64 = f64::from_bits(0x3efa_01a0_19cb_1590);
const C4: f64 = f64::from_bits(0xbe92_7e4f_809c_52ad);
const C5: f64 = f64::from_bits(0x3e21_ee9e_bdb4_b1c4);
const C6: f64 = f64::from_bits(0xbda8_fae9_be88_38d4);

/// The high word of |x|.
fn high_word(x: f64) -> u32 {
    (x.to_bits() >> 32) as u32 & 0x7fff_ffff
}

/// sin on [-pi/4, pi/4] of `x + y` (`y` the tail of a reduced argument when `iy` is 1).
fn k_sin(x: f64, y: f64, iy: i32) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    if iy == 0 {
        x + v * (S1 + z * r)
    } else {
        x - ((z * (0.5 * y - v * r) - y) - v * S1)
    }
}

/// cos on [-pi/4, pi/4] of `x + y`.
fn k_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// `x = n pi/2 + (y0 + y1)` with |y0 + y1| <= pi/4, for |x| < 2^20 pi/2.
fn medium(x: f64, ix: u32) -> (i32, f64, f64) {
    let tmp = x * INV_PIO2 + TO_INT;
    let f_n = tmp - TO_INT;
    let n = f_n as i32;
    let mut r = x - f_n * PIO2_1;
    let mut w = f_n * PIO2_1T;
    let mut y0 = r - w;
    let ey = (y0.to_bits() >> 52) as i32 & 0x7ff;
    let ex = (ix >> 20) as i32;
    if ex - ey > 16 {
        let t = r;
        w = f_n * PIO2_2;
        r = t - w;
        w = f_n * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        let ey = (y0.to_bits() >> 52) as i32 & 0x7ff;
        if ex - ey > 49 {
            let t = r;
            w = f_n * PIO2_3;
            r = t - w;
            w = f_n * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    (n, y0, y1)
}

/// One step of `k` times pi/2 off `x` (sign from `x`): the small cases of the reduction.
fn near(x: f64, k: f64, n: i32) -> (i32, f64, f64) {
    if x.is_sign_negative() {
        let z = x + k * PIO2_1;
        let y0 = z + k * PIO2_1T;
        (-n, y0, (z - y0) + k * PIO2_1T)
    } else {
        let z = x - k * PIO2_1;
        let y0 = z - k * PIO2_1T;
        (n, y0, (z - y0) - k * PIO2_1T)
    }
}

/// The reduction of `x` (|x| above pi/4, finite), or `None` beyond 2^20 pi/2.
fn rem_pio2(x: f64) -> Option<(i32, f64, f64)> {
    let ix = high_word(x);
    Some(if ix <= 0x400f_6a7a {
        // |x| ~<= 5pi/4; near pi/2 (and pi) the medium case avoids the cancellation.
        if (ix & 0xfffff) == 0x921fb {
            medium(x, ix)
        } else if ix <= 0x4002_d97c {
            near(x, 1.0, 1)
        } else {
            near(x, 2.0, 2)
        }
    } else if ix <= 0x401c_463b {
        // |x| ~<= 9pi/4.
        if ix <= 0x4015_fdbc {
            if ix == 0x4012_d97c {
                medium(x, ix)
            } else {
                near(x, 3.0, 3)
            }
        } else if ix == 0x4019_21fb {
            medium(x, ix)
        } else {
            near(x, 4.0, 4)
        }
    } else if ix < 0x4139_21fb {
        medium(x, ix)
    } else {
        return None;
    })
}

/// sin(x), x in rad; NaN for |x| >= 2^20 pi/2, infinities and NaN.
pub fn sin(x: f64) -> f64 {
    let ix = high_word(x);
    if ix <= 0x3fe9_21fb {
        if ix < 0x3e50_0000 {
            return x;
        }
        return k_sin(x, 0.0, 0);
    }
    match rem_pio2(x) {
        Some((n, y0, y1)) => match n & 3 {
            0 => k_sin(y0, y1, 1),
            1 => k_cos(y0, y1),
            2 => -k_sin(y0, y1, 1),
            _ => -k_cos(y0, y1),
        },
        None => f64::NAN,
    }
}

/// cos(x), x in rad; NaN for |x| >= 2^20 pi/2, infinities and NaN.
pub fn cos(x: f64) -> f64 {
    let ix = high_word(x);
    if ix <= 0x3fe9_21fb {
        if ix < 0x3e46_a09e && x as i32 == 0 {
            return 1.0;
        }
        return k_cos(x, 0.0);
    }
    match rem_pio2(x) {
        Some((n, y0, y1)) => match n & 3 {
            0 => k_cos(y0, y1),
            1 => -k_sin(y0, y1, 1),
            2 => -k_cos(y0, y1),
            _ => k_sin(y0, y1, 1),
        },
        None => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bit for bit libm's, over the range: every power-of-two scale with random mantissas,
    /// the multiples of pi/4 and their neighbours (where the reduction cancels), signed zeros
    /// and tiny arguments.
    #[test]
    fn sin_and_cos_are_libms_bit_for_bit_over_the_flight_range() {
        let mut xs: Vec<f64> = vec![0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e-9, -1e-9, 0.5];
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        for e in -30..21 {
            for _ in 0..400 {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let m = 1.0 + (state >> 11) as f64 / (1u64 << 53) as f64;
                let x = m * libm::ldexp(1.0, e);
                xs.push(x);
                xs.push(-x);
            }
        }
        for k in -4000..4000 {
            let x = f64::from(k) * core::f64::consts::FRAC_PI_4;
            for d in -3i64..=3 {
                xs.push(f64::from_bits(x.to_bits().wrapping_add_signed(d)));
            }
        }
        let limit = libm::ldexp(core::f64::consts::FRAC_PI_2, 20);
        for x in xs.into_iter().filter(|x| x.abs() < limit * 0.999) {
            assert_eq!(sin(x).to_bits(), libm::sin(x).to_bits(), "sin({x:e})");
            assert_eq!(cos(x).to_bits(), libm::cos(x).to_bits(), "cos({x:e})");
        }
    }

    #[test]
    fn beyond_the_range_and_non_finite_arguments_give_nan() {
        for x in [1e7, -1e7, 1e300, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            assert!(sin(x).is_nan() && cos(x).is_nan(), "{x}");
        }
    }
}
