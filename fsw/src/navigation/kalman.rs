//! IRS / GNSS hybridization by a Kalman filter (§5.1, DESIGN §6).
//!
//! State: AVUM position and velocity, ECI (6). The IRS mechanization (sensed increments
//! rotated to ECI plus the gravity model, [`crate::gravity::step`]) is the filter's
//! propagation; the filter carries the covariance of its error and corrects it with each GNSS
//! fix, brought from its epoch to the present through the increment history (the fix
//! latency, DESIGN §8) so the innovation is formed at the current time.
//!
//! No extra states (accelerometer bias, scale factor, clock): with fixes at 1 Hz, a bias of
//! 1e-4 m/s^2 moves the position by 5e-5 m between fixes, 1e5 times under the 5 m fix noise,
//! so it is neither observable in a boost nor worth its RAM; it is absorbed by the process
//! noise. It matters only during a GNSS outage, when the covariance grows with the same
//! process noise and the health flags say the navigation flies on the IRS alone.
//!
//! Process noise: the sensed increment of one minor cycle is in error by `nav_dv_sigma_mps`
//! (1 sigma, per axis), applied as the mechanization applies the increment (velocity
//! `+dv`, position `+dv dt / 2`). Transition: `I + A dt` with `A = [[0, I], [G, 0]]`, `G`
//! the gravity gradient `mu / r^3 (3 u u^T - I)` (J2's share, 1e-3, left out).
//!
//! Innovation check: the normalized innovation squared `nu^T S^-1 nu` against the chi-square
//! gate `nav_gate_chi2` (6 dof); a fix above it is not used. After
//! [`MAX_CONSECUTIVE_REJECTS`] consecutive rejections the filter believes the fixes rather
//! than itself and restarts from the newest one (a diverged estimate, e.g. after an outage
//! longer than the covariance model).

use nalgebra::{Matrix3, Matrix6, Vector6};

use crate::gravity::MU_M3_S2;
use crate::math::{Vec3, finite3};

/// Consecutive gated fixes after which the filter restarts from the fix.
pub const MAX_CONSECUTIVE_REJECTS: u32 = 5;

/// Noise model of the filter (from the parameter table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanConfig {
    /// GNSS position noise, 1 sigma per axis, m.
    pub pos_sigma_m: f64,
    /// GNSS velocity noise, 1 sigma per axis, m/s.
    pub vel_sigma_mps: f64,
    /// Error of one minor cycle's sensed increment, 1 sigma per axis, m/s.
    pub dv_sigma_mps: f64,
    /// Chi-square gate on the 6-dof normalized innovation.
    pub gate_chi2: f64,
}

/// What a fix did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FixOutcome {
    /// First fix: the filter starts from it.
    Initialized,
    /// Used; normalized innovation squared.
    Accepted(f64),
    /// Failed the gate; normalized innovation squared.
    Rejected(f64),
    /// Too many rejections or a non-invertible innovation covariance: restarted from the fix.
    Restarted(f64),
}

/// The filter's covariance and bookkeeping (the state itself lives in the navigation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssKalman {
    /// Covariance, column-major (`Matrix6::from`), so the type can be built in a `const fn`.
    p: [[f64; 6]; 6],
    initialized: bool,
    consecutive_rejects: u32,
    last_nis: f64,
}

impl Default for GnssKalman {
    fn default() -> Self {
        Self::new()
    }
}

fn measurement_cov(cfg: &KalmanConfig) -> Matrix6<f64> {
    let (sp, sv) = (cfg.pos_sigma_m, cfg.vel_sigma_mps);
    Matrix6::from_diagonal(&Vector6::new(
        sp * sp,
        sp * sp,
        sp * sp,
        sv * sv,
        sv * sv,
        sv * sv,
    ))
}

impl GnssKalman {
    /// Not initialized: waits for a fix.
    pub const fn new() -> Self {
        Self {
            p: [[0.0; 6]; 6],
            initialized: false,
            consecutive_rejects: 0,
            last_nis: 0.0,
        }
    }

    /// Forgets everything (a non-finite estimate): the next fix initializes.
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// Whether a fix has initialized the filter.
    pub fn initialized(&self) -> bool {
        self.initialized
    }

    /// Covariance of the position and velocity error, ECI (m^2, m^2/s, m^2/s^2).
    pub fn covariance(&self) -> Matrix6<f64> {
        Matrix6::from(self.p)
    }

    /// Square root of the trace of the position covariance, m.
    pub fn pos_sigma_m(&self) -> f64 {
        let p = self.covariance();
        libm::sqrt(p[(0, 0)] + p[(1, 1)] + p[(2, 2)])
    }

    /// Normalized innovation squared of the last fix.
    pub fn last_nis(&self) -> f64 {
        self.last_nis
    }

    /// Whether the covariance is finite.
    pub fn finite(&self) -> bool {
        self.p.iter().flatten().all(|x| x.is_finite())
    }

    /// Propagates the covariance over `dt_s` about the position `r_eci_m`.
    pub fn predict(&mut self, r_eci_m: &Vec3, dt_s: f64, cfg: &KalmanConfig) {
        if !self.initialized || !finite3(r_eci_m) {
            return;
        }
        let r = r_eci_m.norm();
        if r.is_nan() || r <= 0.0 {
            return;
        }
        let u = r_eci_m / r;
        let k = MU_M3_S2 / (r * r * r);
        let g = (u * u.transpose() * 3.0 - Matrix3::identity()) * k;
        let mut phi = Matrix6::identity();
        phi.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(Matrix3::identity() * dt_s));
        phi.fixed_view_mut::<3, 3>(3, 0).copy_from(&(g * dt_s));
        let s2 = cfg.dv_sigma_mps * cfg.dv_sigma_mps;
        let h = 0.5 * dt_s;
        let mut q = Matrix6::zeros();
        q.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * (s2 * h * h)));
        q.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(Matrix3::identity() * (s2 * h)));
        q.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(Matrix3::identity() * (s2 * h)));
        q.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * s2));
        self.p = (phi * self.covariance() * phi.transpose() + q).into();
    }

    /// Corrects `(r, v)` with the fix `(r_fix, v_fix)` already brought to the present.
    pub fn correct(
        &mut self,
        r: &mut Vec3,
        v: &mut Vec3,
        r_fix: &Vec3,
        v_fix: &Vec3,
        cfg: &KalmanConfig,
    ) -> FixOutcome {
        let rm = measurement_cov(cfg);
        if !(self.initialized && finite3(r) && finite3(v) && self.finite()) {
            *r = *r_fix;
            *v = *v_fix;
            self.p = rm.into();
            self.initialized = true;
            self.consecutive_rejects = 0;
            self.last_nis = 0.0;
            return FixOutcome::Initialized;
        }
        let dr = r_fix - *r;
        let dv = v_fix - *v;
        let nu = Vector6::new(dr.x, dr.y, dr.z, dv.x, dv.y, dv.z);
        let p = self.covariance();
        let s = p + rm;
        let restart = |me: &mut Self, r: &mut Vec3, v: &mut Vec3, nis: f64| {
            *r = *r_fix;
            *v = *v_fix;
            me.p = rm.into();
            me.consecutive_rejects = 0;
            me.last_nis = nis;
            FixOutcome::Restarted(nis)
        };
        let Some(chol) = s.cholesky() else {
            return restart(self, r, v, f64::INFINITY);
        };
        let s_inv_nu = chol.solve(&nu);
        let nis = nu.dot(&s_inv_nu);
        self.last_nis = nis;
        // A NaN innovation fails the gate too.
        if nis.is_nan() || nis > cfg.gate_chi2 {
            self.consecutive_rejects = self.consecutive_rejects.saturating_add(1);
            if self.consecutive_rejects >= MAX_CONSECUTIVE_REJECTS {
                return restart(self, r, v, nis);
            }
            return FixOutcome::Rejected(nis);
        }
        self.consecutive_rejects = 0;
        // K = P S^-1 (S and P symmetric): K^T = S^-1 P.
        let k = chol.solve(&p).transpose();
        let dx = k * nu;
        *r += Vec3::new(dx[0], dx[1], dx[2]);
        *v += Vec3::new(dx[3], dx[4], dx[5]);
        // Joseph form: stays symmetric positive definite in f64 over a long run.
        let ikh = Matrix6::identity() - k;
        self.p = (ikh * p * ikh.transpose() + k * rm * k.transpose()).into();
        FixOutcome::Accepted(nis)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gravity::{self, RE_M};
    use std::vec::Vec;

    /// Gaussian noise for the tests: xorshift64* and Box-Muller (deterministic by seed).
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
            ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn normal(&mut self) -> f64 {
            let (u1, u2) = (self.uniform(), self.uniform());
            libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(core::f64::consts::TAU * u2)
        }
        fn vec3(&mut self, sigma: f64) -> Vec3 {
            Vec3::new(self.normal(), self.normal(), self.normal()) * sigma
        }
    }

    const CFG: KalmanConfig = KalmanConfig {
        pos_sigma_m: 5.0,
        vel_sigma_mps: 0.05,
        dv_sigma_mps: 2.0e-3,
        gate_chi2: 1.0e9,
    };

    /// One run: truth on an 800 km orbit under a 0.24 m/s^2 thrust, the filter fed with noisy
    /// increments (the process noise it models) and noisy 1 Hz fixes. Returns the NEES
    /// `e^T P^-1 e` just before each fix after the first 20 s.
    fn run(seed: u64, duration_s: f64) -> Vec<f64> {
        let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
        let dt = 0.02;
        let r0 = RE_M + 800.0e3;
        let (mut r, mut v) = (
            Vec3::new(r0, 0.0, 0.0),
            Vec3::new(0.0, libm::sqrt(gravity::MU_M3_S2 / r0), 0.0),
        );
        let (mut rh, mut vh) = (r + rng.vec3(5.0), v + rng.vec3(0.05));
        let mut kf = GnssKalman::new();
        let (mut rf, mut vf) = (rh, vh);
        kf.correct(&mut rh, &mut vh, &rf, &vf, &CFG);
        let mut nees = Vec::new();
        let steps = (duration_s / dt) as u32;
        for k in 1..=steps {
            let dv_true = -v.normalize() * (0.24 * dt);
            (r, v) = gravity::step(&r, &v, &dv_true, dt).unwrap();
            let dv_meas = dv_true + rng.vec3(CFG.dv_sigma_mps);
            (rh, vh) = gravity::step(&rh, &vh, &dv_meas, dt).unwrap();
            kf.predict(&rh, dt, &CFG);
            if k % 50 == 0 {
                if f64::from(k) * dt > 20.0 {
                    let e = nalgebra::Vector6::new(
                        rh.x - r.x,
                        rh.y - r.y,
                        rh.z - r.z,
                        vh.x - v.x,
                        vh.y - v.y,
                        vh.z - v.z,
                    );
                    let p_inv = kf.covariance().try_inverse().unwrap();
                    nees.push(e.dot(&(p_inv * e)));
                }
                rf = r + rng.vec3(CFG.pos_sigma_m);
                vf = v + rng.vec3(CFG.vel_sigma_mps);
                kf.correct(&mut rh, &mut vh, &rf, &vf, &CFG);
            }
        }
        nees
    }

    /// Consistency (Bar-Shalom, Li, Kirubarajan, *Estimation with Applications to Tracking
    /// and Navigation*, §5.4.2): over M = 40 Monte-Carlo runs, the run-averaged NEES at each
    /// epoch is chi-square with 6 M = 240 dof over M; its two-sided 99 % interval is
    /// [192.4, 295.7] / 40 = [4.81, 7.39]. Over the 80 epochs of the test, the count outside
    /// it is binomial (n 80, p 0.01): more than 4 has probability 0.1 %, so 4 are allowed.
    /// The overall average must lie within 8 % of 6: for independent epochs its 1-sigma
    /// spread would be 1 % (6 sqrt(2 / 19200)), but the epochs of a run are correlated over the
    /// filter's memory of a few fixes, which widens it about threefold; 8 % is then a
    /// 2.5-sigma bound that a 10 % mis-scaled process or measurement noise fails.
    #[test]
    fn nees_is_chi_square_consistent_over_monte_carlo_runs() {
        const RUNS: u64 = 40;
        let all: Vec<Vec<f64>> = (0..RUNS).map(|s| run(s + 1, 100.0)).collect();
        let epochs = all[0].len();
        assert_eq!(epochs, 80);
        let mut outside = 0;
        let mut total = 0.0;
        for e in 0..epochs {
            let avg = all.iter().map(|r| r[e]).sum::<f64>() / RUNS as f64;
            total += avg;
            if !(4.81..=7.39).contains(&avg) {
                outside += 1;
            }
        }
        let mean = total / epochs as f64;
        std::println!(
            "NEES: mean {mean:.3} (6 expected), {outside} of {epochs} epochs outside 99 %"
        );
        assert!(outside <= 4, "{outside} epochs outside the 99 % interval");
        assert!((mean / 6.0 - 1.0).abs() < 0.08, "mean NEES {mean}");
    }

    #[test]
    fn gate_rejects_a_jump_and_restarts_after_five() {
        let cfg = KalmanConfig {
            gate_chi2: 30.0,
            ..CFG
        };
        let mut kf = GnssKalman::new();
        let (mut r, mut v) = (Vec3::new(7.0e6, 0.0, 0.0), Vec3::new(0.0, 7.5e3, 0.0));
        let (r0, v0) = (r, v);
        assert_eq!(
            kf.correct(&mut r, &mut v, &r0, &v0, &cfg),
            FixOutcome::Initialized
        );
        let bad = r + Vec3::new(500.0, 0.0, 0.0);
        for _ in 0..4 {
            assert!(matches!(
                kf.correct(&mut r, &mut v, &bad, &v0, &cfg),
                FixOutcome::Rejected(_)
            ));
        }
        assert_eq!(r.x, 7.0e6, "a gated fix changes nothing");
        assert!(matches!(
            kf.correct(&mut r, &mut v, &bad, &v0, &cfg),
            FixOutcome::Restarted(_)
        ));
        assert_eq!(r, bad);
    }
}
