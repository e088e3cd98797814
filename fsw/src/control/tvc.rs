//! TVC law (§4.4, §6.3): per channel `delta = -K z` on the planar state
//! `z = [x, psi, theta, alpha, x', psi', theta', alpha']` of [`crate::reference`], plus an
//! optional integral on the attitude `psi` (restoring, same sense as `Kp`), saturated at the
//! deflection limit, with anti-windup by conditional integration and a bound on the integral
//! term.
//!
//! With the baseline gains `[Kz, -Kp, 0, 0, Kzd, -Kd, 0, 0]` this is
//! `delta = Kp psi + Kd psi' - Kz x - Kzd x'`. Sign: by the [`interfaces::ActuatorFrame`]
//! convention a positive `delta` gives the lateral force `-F delta` along `e_lat` at the pivot,
//! `l1` aft of the centre of mass (the paper's `B = -F [1, l1]`), so `psi > 0` (aft end toward
//! `+e_lat`) gives `delta > 0`, which turns the aft end back toward `-e_lat`.
//!
//! Rate: every minor cycle of the boost (20 ms, [`crate::schedule`]; chosen by
//! [`super::law`]). Inputs: the planar state `z` per channel (m, rad, rad, rad, m/s, rad/s,
//! rad/s, rad/s), measured in the boost reference frame; gains (rad per unit of each state),
//! integral gain (1/s), limit (rad), cycle (s). Output ([`TvcOutput`]): deflection commands
//! `[channel y (in-plane), channel z (out-of-plane)]`, rad, and the saturation flag.

use interfaces::TVC_GAIN_LEN;

use crate::math::clamp_sym;
use crate::reference::state;

/// Output of one minor cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TvcOutput {
    /// Deflection commands `[channel y, channel z]`, rad.
    pub delta_rad: [f64; 2],
    /// A channel hit the limit (or its input was not finite and was zeroed).
    pub saturated: bool,
}

/// Gains and limits of one minor cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TvcConfig<'a> {
    /// `K` of `delta = -K z`, the same for both channels (axial symmetry, §4.4).
    pub gains: &'a [f64; TVC_GAIN_LEN],
    /// Integral gain on `psi`, rad per (rad s).
    pub ki_per_s: f64,
    /// Deflection limit, rad.
    pub limit_rad: f64,
    /// Minor cycle, s.
    pub dt_s: f64,
}

/// The TVC law with its integrator state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TvcLaw {
    /// `integral of psi dt` per channel, rad s.
    integral_rad_s: [f64; 2],
}

impl TvcLaw {
    /// Zero integrator.
    pub const fn new() -> Self {
        Self {
            integral_rad_s: [0.0; 2],
        }
    }

    /// Zeroes the integrator (boost start).
    pub fn reset(&mut self) {
        self.integral_rad_s = [0.0; 2];
    }

    /// Integrator state per channel, rad s.
    pub fn integral_rad_s(&self) -> [f64; 2] {
        self.integral_rad_s
    }

    /// One minor cycle on the planar states `z` of both channels.
    pub fn step(&mut self, z: &[[f64; TVC_GAIN_LEN]; 2], c: &TvcConfig<'_>) -> TvcOutput {
        let mut out = TvcOutput::default();
        for ((zc, integ), d) in z
            .iter()
            .zip(self.integral_rad_s.iter_mut())
            .zip(out.delta_rad.iter_mut())
        {
            let p: f64 = -c
                .gains
                .iter()
                .zip(zc.iter())
                .fold(0.0, |acc, (k, x)| acc + k * x);
            let psi = zc[state::PSI];
            if !(p.is_finite() && psi.is_finite()) {
                *d = 0.0;
                out.saturated = true;
                continue;
            }
            if c.ki_per_s > 0.0 {
                let candidate = *integ + psi * c.dt_s;
                let u = p + c.ki_per_s * candidate;
                // Integrate unless it drives further into saturation.
                let winds_up = (u > c.limit_rad && psi > 0.0) || (u < -c.limit_rad && psi < 0.0);
                if !winds_up {
                    *integ = candidate;
                }
                *integ = clamp_sym(*integ, c.limit_rad / c.ki_per_s).0;
            }
            let (delta, sat) = clamp_sym(p + c.ki_per_s * *integ, c.limit_rad);
            *d = delta;
            out.saturated |= sat;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASELINE: [f64; 8] = [0.004, -1.76, 0.0, 0.0, 0.064, -1.425, 0.0, 0.0];

    fn cfg(ki: f64) -> TvcConfig<'static> {
        TvcConfig {
            gains: &BASELINE,
            ki_per_s: ki,
            limit_rad: 0.1,
            dt_s: 0.02,
        }
    }

    #[test]
    fn baseline_gains_give_the_pd_law() {
        let mut law = TvcLaw::new();
        let z = [
            [3.0, 0.01, 0.5, 0.2, -0.4, 0.002, 0.1, 0.3],
            [-2.0, -0.005, 0.0, 0.0, 0.1, 0.004, 0.0, 0.0],
        ];
        let out = law.step(&z, &cfg(0.0));
        for (zc, d) in z.iter().zip(out.delta_rad.iter()) {
            let expected = 1.76 * zc[1] + 1.425 * zc[5] - 0.004 * zc[0] - 0.064 * zc[4];
            assert!((d - expected).abs() < 1e-15, "{d} vs {expected}");
        }
        assert!(!out.saturated);
        // Channel y: 0.0176 + 0.00285 - 0.012 + 0.0256.
        assert!((out.delta_rad[0] - 0.03405).abs() < 1e-15);
    }

    #[test]
    fn saturates_at_the_limit() {
        let mut law = TvcLaw::new();
        let z = [
            [0.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, -0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        let out = law.step(&z, &cfg(0.0));
        assert_eq!(out.delta_rad, [0.1, -0.1]);
        assert!(out.saturated);
    }

    #[test]
    fn integral_adds_and_does_not_wind_up() {
        let mut law = TvcLaw::new();
        let small = [[0.0, 0.001, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]; 2];
        let a = law.step(&small, &cfg(0.5)).delta_rad[0];
        let b = law.step(&small, &cfg(0.5)).delta_rad[0];
        assert!(b > a && a > 1.76 * 0.001);
        // Saturated for a long time: the integral stops growing.
        let big = [[0.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]; 2];
        for _ in 0..10_000 {
            law.step(&big, &cfg(0.5));
        }
        let frozen = law.integral_rad_s()[0];
        assert!(frozen < 0.01, "integral wound up to {frozen}");
        // Coming back: the command leaves saturation as soon as the error reverses.
        let back = [[0.0, -0.01, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]; 2];
        let out = law.step(&back, &cfg(0.5));
        assert!(out.delta_rad[0] < 0.0 && !out.saturated);
    }

    /// The whole chain: attitude -> measured psi -> law -> thrust by the ActuatorFrame
    /// convention (component along -y_body is F sin(delta_y), along -z_body F sin(delta_z), at
    /// the pivot l1 aft) -> the torque turns the aft end back, the force is -F delta along e_lat.
    #[test]
    fn tvc_sign_turns_the_aft_end_back() {
        use crate::math::{Quat, Vec3, quat_from_axes};
        use crate::navigation::drift::Drift;
        use crate::reference::{BoostReference, Measurement};
        let f = BoostReference::capture(
            &Vec3::new(7.0e6, 1.0e6, 3.0e5),
            &Vec3::new(-900.0, 7.4e3, 800.0),
            0.0,
        )
        .unwrap()
        .frame_at(3.0);
        let (thrust, l1) = (2400.0, 1.0);
        let drift = Drift::new();
        let zero = Vec3::zeros();
        for ch in [0usize, 1] {
            for psi in [0.05_f64, -0.05] {
                let e_lat = f.lateral()[ch];
                // Aft vector a = cos(psi)(-e1) + sin(psi) e_lat, nose x_b = -a.
                let x_b = f.e1 * crate::trig::cos(psi) - e_lat * crate::trig::sin(psi);
                let q = if ch == 0 {
                    quat_from_axes(&x_b, &f.e3.cross(&x_b), &f.e3)
                } else {
                    quat_from_axes(&x_b, &f.e2, &x_b.cross(&f.e2))
                };
                let meas = |q: &Quat| {
                    f.measure(&Measurement {
                        q_eci_from_body: q,
                        rate_body_rad_s: &zero,
                        drift: &drift,
                        tether: None,
                    })
                };
                let s = meas(&q);
                assert!((s.z[ch][state::PSI] - psi).abs() < 1e-12);
                let out = TvcLaw::new().step(&s.z, &cfg(0.0));
                let delta = out.delta_rad[ch];
                assert!(delta * psi > 0.0, "psi {psi} gives delta {delta}");
                let force_body = if ch == 0 {
                    Vec3::new(crate::trig::cos(delta), -crate::trig::sin(delta), 0.0) * thrust
                } else {
                    Vec3::new(crate::trig::cos(delta), 0.0, -crate::trig::sin(delta)) * thrust
                };
                // The deflection's lateral force is -F sin(delta) along e_lat (B = -F [1, l1]),
                // cos(psi) for the body's tilt.
                let deflected = force_body - Vec3::x() * (thrust * crate::trig::cos(delta));
                let lateral = (q * deflected).dot(&e_lat);
                assert!(
                    (lateral + thrust * crate::trig::sin(delta) * crate::trig::cos(psi)).abs()
                        < 1e-9
                );
                let torque_body = Vec3::new(-l1, 0.0, 0.0).cross(&force_body);
                // A small rotation about the torque axis (from rest) reduces |psi|.
                let q2 = q * Quat::from_scaled_axis(torque_body * 1.0e-6);
                let psi2 = meas(&q2).z[ch][state::PSI];
                assert!(
                    psi2.abs() < psi.abs() && psi2 * psi > 0.0,
                    "channel {ch}: psi {psi} -> {psi2}"
                );
            }
        }
    }

    #[test]
    fn non_finite_state_gives_zero() {
        let mut law = TvcLaw::new();
        let z = [[f64::NAN; 8], [0.0; 8]];
        let out = law.step(&z, &cfg(0.5));
        assert_eq!(out.delta_rad, [0.0, 0.0]);
        assert!(out.saturated);
        assert!(law.integral_rad_s()[0].is_finite());
    }
}
