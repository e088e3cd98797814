//! IRS / GNSS hybridization by a Kalman filter (§5.1, DESIGN §6).
//!
//! State (9): AVUM position and velocity, ECI (6), and the accelerometer bias, body axes (3).
//! The IRS mechanization (sensed increments less the estimated bias, rotated to ECI by the IRS
//! attitude, plus the gravity model, [`crate::gravity::step`]) is the filter's propagation;
//! the filter carries the covariance of its error and corrects position, velocity and bias
//! with each GNSS fix, brought from its epoch to the present through the increment history
//! (the fix latency, DESIGN §8) so the innovation is formed at the current time. Position and
//! velocity live in the navigation, whose mechanization they are; the bias estimate lives
//! here ([`GnssKalman::accel_bias_body_mps2`]) and the mechanization reads it.
//!
//! Why a bias state: a navigation-grade accelerometer keeps a bias of some 5e-4 m/s^2
//! (50 micro-g) per axis for a whole run (the bench's realistic IRS, `plant/src/sim/sensors.rs`).
//! Without a state for it, it had to be absorbed by inflating the increment noise fivefold
//! (2e-4 m/s per 20 ms against the instrument's 3.8e-5), which made the filter forget the IRS
//! within some 35 s and lag the bias by `b * 35 s` in velocity; in a GNSS outage the error
//! then grows as `0.5 b t^2` plus that lag (30 m after 200 s for 1.5 sigma per axis, test
//! below). Estimated, the bias is observable through the velocity fixes: its sigma falls from
//! 5e-4 to 1.7e-4 m/s^2 in 100 s and 4e-5 in 300 s, then holds at some 3e-5 where its random
//! walk balances the fixes; the increment noise is the instrument's own; an outage costs the
//! residual only (2 to 4 m after 200 s).
//!
//! Why the body frame: the accelerometers are fixed to the body, so the bias is constant in
//! body axes and turns in ECI with the vehicle (roll during the boost, the pitch law); the
//! transition rotates it with the IRS attitude of the cycle, `C = C_eci_from_body`. Along the
//! thrust axis the estimate also takes the scale-factor error times the thrust acceleration
//! (1e-4 x 0.25 m/s^2), across it the misalignment of the gyro drift times the thrust
//! acceleration (2.4e-4 rad after 1000 s at 0.05 deg/h: 6e-5 m/s^2); both vary slowly, hence
//! the random walk.
//!
//! Transition over a minor cycle `dt`, error state `e = x_hat - x`: the Heun step of the
//! mechanization linearized, `e_r += e_v dt - C e_b dt^2 / 2`, `e_v += G e_r dt - C e_b dt`,
//! `e_b` constant, with `G` the gravity gradient `mu / r^3 (3 u u^T - I)` (J2's share, 1e-3,
//! left out). `Phi P Phi^T` is formed block by block, 15 products of `Phi` with a 9-vector,
//! no 9x9 matrix product (the bias rows of `Phi` are those of the identity).
//!
//! Process noise: the sensed increment of one minor cycle is in error by `nav_dv_sigma_mps`
//! (1 sigma, per axis: the white noise and quantization of the instrument), applied as the
//! mechanization applies the increment (velocity `+dv`, position `+dv dt / 2`); the bias walks
//! by `nav_accel_bias_walk_mps2_per_sqrt_s`. At the first fix the covariance is the fix noise
//! for position and velocity and `nav_accel_bias_sigma_mps2` (the instrument's bias, 1 sigma
//! per axis) for the bias, whose estimate starts at zero. A zero prior and walk leave the bias
//! state inert: the 6-state filter.
//!
//! Correction: `H = [I_6 0]`, innovation covariance `S = H P H^T + R` (6x6), factored
//! `S = L L^T`. With `W = L^-1 [H P | nu] = [U | z]` the gain is `K = U^T L^-1`, so the
//! correction is `K nu = U^T z`, the updated covariance `P - K S K^T = P - U^T U` (symmetric by
//! construction) and the normalized innovation squared `nu^T S^-1 nu = z^T z`: one forward
//! substitution of a 6x10 block instead of a 9x6 gain and 9x9 Joseph products. The Joseph form
//! guards against a gain that is not the optimal one for `P`; this one is, up to rounding.
//!
//! Innovation check: the normalized innovation squared against the chi-square gate
//! `nav_gate_chi2` (6 dof); a fix above it is not used. After [`MAX_CONSECUTIVE_REJECTS`]
//! consecutive rejections the filter believes the fixes rather than itself and restarts from
//! the newest one, the bias at zero with its prior (a diverged estimate, e.g. after an outage
//! longer than the covariance model).

use nalgebra::{ArrayStorage, Matrix3, SMatrix, SVector, Vector6};

use crate::gravity::MU_M3_S2;
use crate::math::{Quat, Vec3, arr3, finite3, v3};

/// Consecutive gated fixes after which the filter restarts from the fix.
pub const MAX_CONSECUTIVE_REJECTS: u32 = 5;
/// States: position (ECI, m), velocity (ECI, m/s), accelerometer bias (body, m/s^2).
pub const STATES: usize = 9;
/// Covariance of the states, in the order of [`STATES`].
pub type Covariance = SMatrix<f64, STATES, STATES>;
/// Columns of the block the correction factors: the measured rows of `P`, and the innovation.
const AUGMENTED: usize = STATES + 1;

/// Noise model of the filter (from the parameter table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanConfig {
    /// GNSS position noise, 1 sigma per axis, m.
    pub pos_sigma_m: f64,
    /// GNSS velocity noise, 1 sigma per axis, m/s.
    pub vel_sigma_mps: f64,
    /// White error of one minor cycle's sensed increment, 1 sigma per axis, m/s.
    pub dv_sigma_mps: f64,
    /// Prior of the accelerometer bias, 1 sigma per body axis, m/s^2.
    pub accel_bias_sigma_mps2: f64,
    /// Random walk of the accelerometer bias, 1 sigma per body axis, m/s^2 per sqrt(s).
    pub accel_bias_walk_mps2_per_sqrt_s: f64,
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

/// The filter's covariance, its bias estimate and bookkeeping (position and velocity live in
/// the navigation, whose mechanization they are).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssKalman {
    /// Covariance of the error of `[r, v, b]`.
    p: Covariance,
    /// Estimated accelerometer bias, body axes, m/s^2 (what the IRS adds to the specific force).
    bias_body_mps2: [f64; 3],
    initialized: bool,
    consecutive_rejects: u32,
    last_nis: f64,
}

impl Default for GnssKalman {
    fn default() -> Self {
        Self::new()
    }
}

/// A 3x3 matrix by columns.
type Cols3 = [[f64; 3]; 3];

/// `m x`, written out: nalgebra's generic product costs twice the soft-double operations.
fn mul3(m: &Cols3, x: f64, y: f64, z: f64) -> [f64; 3] {
    let [[a, d, g], [b, e, h], [c, f, i]] = *m;
    [
        a * x + b * y + c * z,
        d * x + e * y + f * z,
        g * x + h * y + i * z,
    ]
}

/// The transition of one minor cycle (module doc), applied to one column of a 9-row matrix.
struct Transition {
    dt_s: f64,
    /// Gravity gradient times `dt`, 1/s.
    g_dt: Cols3,
    /// Body-to-ECI rotation times `dt`, s (zero without an IRS increment: no bias enters).
    c_dt: Cols3,
}

impl Transition {
    fn apply(&self, x: [f64; STATES]) -> [f64; STATES] {
        let [r0, r1, r2, v0, v1, v2, b0, b1, b2] = x;
        let [c0, c1, c2] = mul3(&self.c_dt, b0, b1, b2);
        let [g0, g1, g2] = mul3(&self.g_dt, r0, r1, r2);
        let dt = self.dt_s;
        [
            r0 + (v0 - 0.5 * c0) * dt,
            r1 + (v1 - 0.5 * c1) * dt,
            r2 + (v2 - 0.5 * c2) * dt,
            v0 + g0 - c0,
            v1 + g1 - c1,
            v2 + g2 - c2,
            b0,
            b1,
            b2,
        ]
    }

    /// `P := Phi P Phi^T` for a symmetric `P`, in place, as `Phi (Phi P)^T`. The bias rows
    /// of `Phi` are those of the identity, so the bias columns of `Phi P Phi^T` are those of
    /// `Phi P`: after the transpose they sit in the bias rows, and the second product needs the
    /// 6 position and velocity columns only. The lower triangle is the one to use (the caller
    /// adds the noise to it and mirrors it).
    fn propagate(&self, p: &mut Covariance) {
        self.apply_to_columns(p, STATES);
        p.transpose_mut();
        self.apply_to_columns(p, 6);
    }

    /// `Phi` applied to the first `n` columns of `m`, in place (one code path for both products).
    fn apply_to_columns(&self, m: &mut Covariance, n: usize) {
        for c in m.data.0.iter_mut().take(n) {
            *c = self.apply(*c);
        }
    }
}

impl GnssKalman {
    /// Not initialized: waits for a fix.
    pub const fn new() -> Self {
        Self {
            p: Covariance::from_array_storage(ArrayStorage([[0.0; STATES]; STATES])),
            bias_body_mps2: [0.0; 3],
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

    /// Covariance of the position, velocity (ECI) and bias (body) errors (m, m/s, m/s^2).
    pub fn covariance(&self) -> Covariance {
        self.p
    }

    /// Estimated accelerometer bias, body axes, m/s^2 (zero before the first fix): the
    /// mechanization subtracts `bias * dt` from each sensed increment.
    pub fn accel_bias_body_mps2(&self) -> Vec3 {
        v3(&self.bias_body_mps2)
    }

    /// Square root of the trace of the position covariance, m.
    pub fn pos_sigma_m(&self) -> f64 {
        let [c0, c1, c2, ..] = &self.p.data.0;
        libm::sqrt(c0[0] + c1[1] + c2[2])
    }

    /// Normalized innovation squared of the last fix.
    pub fn last_nis(&self) -> f64 {
        self.last_nis
    }

    /// Whether the covariance and the bias estimate are finite.
    pub fn finite(&self) -> bool {
        // Over the contiguous storage and without an early exit (all 81 entries are read in
        // the usual all-finite case anyway): a loop the compiler can unroll and vectorize,
        // where nalgebra's strided iterator with `all` is a branch per entry.
        let p_finite = self
            .p
            .as_slice()
            .iter()
            .fold(true, |ok, x| ok & x.is_finite());
        p_finite && finite3(&self.accel_bias_body_mps2())
    }

    /// Propagates the covariance over `dt_s` about the position `r_eci_m`, the increment of
    /// the cycle sensed at the attitude `q_eci_from_body` (`None`: no increment used).
    pub fn predict(
        &mut self,
        r_eci_m: &Vec3,
        q_eci_from_body: Option<&Quat>,
        dt_s: f64,
        cfg: &KalmanConfig,
    ) {
        if !self.initialized || !finite3(r_eci_m) {
            return;
        }
        let r = r_eci_m.norm();
        if r.is_nan() || r <= 0.0 {
            return;
        }
        let u = r_eci_m / r;
        let k_dt = MU_M3_S2 / (r * r * r) * dt_s;
        let g_dt = (u * u.transpose() * 3.0 - Matrix3::identity()) * k_dt;
        let c_dt = q_eci_from_body.map_or(Matrix3::zeros(), |q| {
            q.to_rotation_matrix().into_inner() * dt_s
        });
        let t = Transition {
            dt_s,
            g_dt: g_dt.into(),
            c_dt: c_dt.into(),
        };
        let p = &mut self.p;
        t.propagate(p);
        // Process noise (module doc), on the lower triangle, then mirrored.
        let s2 = cfg.dv_sigma_mps * cfg.dv_sigma_mps;
        let h = 0.5 * dt_s;
        let walk = cfg.accel_bias_walk_mps2_per_sqrt_s;
        let (pos, vel, bias) = (s2 * h * h, s2, walk * walk * dt_s);
        let q_diag = [pos, pos, pos, vel, vel, vel, bias, bias, bias];
        p.set_diagonal(&(p.diagonal() + SVector::<f64, STATES>::from(q_diag)));
        let mut vp = p.fixed_view_mut::<3, 3>(3, 0);
        vp.set_diagonal(&(vp.diagonal() + Vec3::repeat(s2 * h)));
        p.fill_upper_triangle_with_lower_triangle();
    }

    /// Starts from a fix: position and velocity errors those of the fix, bias zero with its
    /// prior.
    fn start(&mut self, cfg: &KalmanConfig) {
        let (sp, sv, sb) = (
            cfg.pos_sigma_m,
            cfg.vel_sigma_mps,
            cfg.accel_bias_sigma_mps2,
        );
        let d = [sp, sp, sp, sv, sv, sv, sb, sb, sb].map(|s| s * s);
        self.p = Covariance::from_diagonal(&d.into());
        self.bias_body_mps2 = [0.0; 3];
        self.consecutive_rejects = 0;
    }

    /// Corrects `(r, v)` and the bias with the fix `(r_fix, v_fix)` already brought to the
    /// present.
    pub fn correct(
        &mut self,
        r: &mut Vec3,
        v: &mut Vec3,
        r_fix: &Vec3,
        v_fix: &Vec3,
        cfg: &KalmanConfig,
    ) -> FixOutcome {
        let restart = |me: &mut Self, r: &mut Vec3, v: &mut Vec3, nis: f64| {
            *r = *r_fix;
            *v = *v_fix;
            me.start(cfg);
            me.last_nis = nis;
        };
        if !(self.initialized && finite3(r) && finite3(v) && self.finite()) {
            restart(self, r, v, 0.0);
            self.initialized = true;
            return FixOutcome::Initialized;
        }
        let p = &self.p;
        let (sp, sv) = (cfg.pos_sigma_m, cfg.vel_sigma_mps);
        let rm = Vector6::new(sp, sp, sp, sv, sv, sv).map(|s| s * s);
        let s = p.fixed_view::<6, 6>(0, 0) + nalgebra::Matrix6::from_diagonal(&rm);
        // W = L^-1 [H P | nu] (module doc).
        let mut w = SMatrix::<f64, 6, AUGMENTED>::zeros();
        w.fixed_view_mut::<6, STATES>(0, 0)
            .copy_from(&p.fixed_view::<6, STATES>(0, 0));
        w.fixed_view_mut::<3, 1>(0, STATES).copy_from(&(r_fix - *r));
        w.fixed_view_mut::<3, 1>(3, STATES).copy_from(&(v_fix - *v));
        let factored = s
            .cholesky()
            .is_some_and(|c| c.l_dirty().solve_lower_triangular_mut(&mut w));
        if !factored {
            restart(self, r, v, f64::INFINITY);
            return FixOutcome::Restarted(f64::INFINITY);
        }
        let nis = w.fixed_view::<6, 1>(0, STATES).norm_squared();
        self.last_nis = nis;
        // A NaN innovation fails the gate too.
        if nis.is_nan() || nis > cfg.gate_chi2 {
            self.consecutive_rejects = self.consecutive_rejects.saturating_add(1);
            if self.consecutive_rejects >= MAX_CONSECUTIVE_REJECTS {
                restart(self, r, v, nis);
                return FixOutcome::Restarted(nis);
            }
            return FixOutcome::Rejected(nis);
        }
        self.consecutive_rejects = 0;
        // [U z]^T [U z]: U^T U (the covariance reduction) and U^T z (the correction).
        let g = w.tr_mul(&w);
        let dx = g.fixed_view::<STATES, 1>(0, STATES);
        *r += dx.fixed_rows::<3>(0);
        *v += dx.fixed_rows::<3>(3);
        self.bias_body_mps2 = arr3(&(self.accel_bias_body_mps2() + dx.fixed_rows::<3>(6)));
        self.p -= g.fixed_view::<STATES, STATES>(0, 0);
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
            libm::sqrt(-2.0 * libm::log(u1)) * crate::trig::cos(core::f64::consts::TAU * u2)
        }
        fn vec3(&mut self, sigma: f64) -> Vec3 {
            Vec3::new(self.normal(), self.normal(), self.normal()) * sigma
        }
    }

    const DT: f64 = 0.02;
    /// The nominal-sensors IRS and GNSS (config/nominal-sensors.toml), no gate.
    const CFG: KalmanConfig = KalmanConfig {
        pos_sigma_m: 5.0,
        vel_sigma_mps: 0.05,
        dv_sigma_mps: 3.8e-5,
        accel_bias_sigma_mps2: 5.0e-4,
        accel_bias_walk_mps2_per_sqrt_s: 2.0e-6,
        gate_chi2: 1.0e9,
    };

    /// [`CFG`] with the scenario's default gate (6 dof: P(chi2 > 30) = 4e-5).
    const GATED: KalmanConfig = KalmanConfig {
        gate_chi2: 30.0,
        ..CFG
    };

    /// A LEO position and velocity, ECI (m, m/s), for the gate and bias tests.
    const LEO_STATE: (Vec3, Vec3) = (Vec3::new(7.0e6, 0.0, 0.0), Vec3::new(0.0, 7.5e3, 0.0));

    /// A 6-state filter: no bias state, the bias absorbed by an inflated increment noise
    /// (2e-4 m/s per increment), against which the bias state is compared.
    const CFG_6: KalmanConfig = KalmanConfig {
        dv_sigma_mps: 2.0e-4,
        accel_bias_sigma_mps2: 0.0,
        accel_bias_walk_mps2_per_sqrt_s: 0.0,
        ..CFG
    };
    /// A body-frame bias of 1.5 sigma of the nominal IRS on each axis.
    const BIAS_BODY_MPS2: [f64; 3] = [7.5e-4, -7.5e-4, 4.0e-4];

    /// Truth on an 800 km orbit under a 0.24 m/s^2 retrograde thrust, an IRS with white
    /// increment noise and a constant body-frame bias, the mechanization of the navigation
    /// (bias estimate subtracted, rotated to ECI, gravity step) and the filter.
    struct Sim {
        rng: Rng,
        cfg: KalmanConfig,
        t_s: f64,
        r: Vec3,
        v: Vec3,
        rh: Vec3,
        vh: Vec3,
        q: Quat,
        /// Body rate, body axes, rad/s (the body turns: the bias turns in ECI).
        rate_body_rad_s: Vec3,
        bias_body_mps2: Vec3,
        thrust_mps2: f64,
        kf: GnssKalman,
    }

    impl Sim {
        fn new(seed: u64, cfg: KalmanConfig, bias_body_mps2: Vec3, rate_body_rad_s: Vec3) -> Self {
            let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
            let r0 = RE_M + 800.0e3;
            let r = Vec3::new(r0, 0.0, 0.0);
            let v = Vec3::new(0.0, libm::sqrt(gravity::MU_M3_S2 / r0), 0.0);
            let q = Quat::from_scaled_axis(Vec3::new(0.3, -1.1, 0.7));
            let mut s = Self {
                rh: r,
                vh: v,
                rng: Rng(0),
                cfg,
                t_s: 0.0,
                r,
                v,
                q,
                rate_body_rad_s,
                bias_body_mps2,
                thrust_mps2: 0.24,
                kf: GnssKalman::new(),
            };
            // The first fix initializes.
            s.rh = r + rng.vec3(CFG.pos_sigma_m);
            s.vh = v + rng.vec3(CFG.vel_sigma_mps);
            s.rng = rng;
            let (rf, vf) = (s.rh, s.vh);
            assert_eq!(
                s.kf.correct(&mut s.rh, &mut s.vh, &rf, &vf, &cfg),
                FixOutcome::Initialized
            );
            s
        }

        /// One minor cycle.
        fn step(&mut self) {
            self.q *= Quat::from_scaled_axis(self.rate_body_rad_s * DT);
            let dv_true = -self.v.normalize() * (self.thrust_mps2 * DT);
            (self.r, self.v) = gravity::step(&self.r, &self.v, &dv_true, DT).unwrap();
            let dv_body = self.q.inverse() * dv_true
                + self.bias_body_mps2 * DT
                + self.rng.vec3(CFG.dv_sigma_mps);
            let dv_eci = self.q * (dv_body - self.kf.accel_bias_body_mps2() * DT);
            self.kf.predict(&self.rh, Some(&self.q), DT, &self.cfg);
            (self.rh, self.vh) = gravity::step(&self.rh, &self.vh, &dv_eci, DT).unwrap();
            self.t_s += DT;
        }

        /// A noisy fix of the present state.
        fn fix(&mut self) -> FixOutcome {
            let rf = self.r + self.rng.vec3(CFG.pos_sigma_m);
            let vf = self.v + self.rng.vec3(CFG.vel_sigma_mps);
            self.kf
                .correct(&mut self.rh, &mut self.vh, &rf, &vf, &self.cfg)
        }

        /// `duration_s` of 1 Hz fixes (`fixes`) or none; `each_second` sees the state just
        /// before each fix epoch.
        fn fly(&mut self, duration_s: f64, fixes: bool, mut each_second: impl FnMut(&Self)) {
            let steps = libm::round(duration_s / DT) as u32;
            for k in 1..=steps {
                self.step();
                if k % 50 == 0 {
                    each_second(self);
                    if fixes {
                        self.fix();
                    }
                }
            }
        }

        /// Estimate minus truth: position, velocity, bias.
        fn error(&self) -> SVector<f64, STATES> {
            let (er, ev) = (self.rh - self.r, self.vh - self.v);
            let eb = self.kf.accel_bias_body_mps2() - self.bias_body_mps2;
            SVector::from([er.x, er.y, er.z, ev.x, ev.y, ev.z, eb.x, eb.y, eb.z])
        }

        fn nees(&self) -> f64 {
            let e = self.error();
            let p_inv = self.kf.covariance().try_inverse().unwrap();
            e.dot(&(p_inv * e))
        }

        fn bias_sigma(&self) -> Vec3 {
            let p = self.kf.covariance();
            Vec3::new(p[(6, 6)], p[(7, 7)], p[(8, 8)]).map(libm::sqrt)
        }
    }

    const TUMBLE_RAD_S: Vec3 = Vec3::new(0.01, 0.02, -0.015);

    /// Chi-square quantile with `k` dof at the standard normal quantile `z` (Wilson and
    /// Hilferty 1931; relative error under 1e-3 for `k` in the hundreds).
    fn chi2_quantile(k: f64, z: f64) -> f64 {
        let a = 2.0 / (9.0 * k);
        k * libm::pow(1.0 - a + z * libm::sqrt(a), 3.0)
    }

    /// Consistency (Bar-Shalom, Li, Kirubarajan, *Estimation with Applications to Tracking
    /// and Navigation*, §5.4.2), 9 states: M = 200 Monte-Carlo runs of 300 s, each with its
    /// own constant body-frame bias drawn from the filter's prior, in a body tumbling at
    /// 0.03 rad/s (the bias turns in ECI: a bias taken in the wrong frame, `C^T` for `C`, or
    /// left out, fails by far). At each epoch (just before a fix, after 20 s) the run-averaged
    /// NEES is chi-square with 9 M = 1800 dof over M, its two-sided 99 % interval [8.25, 9.79].
    /// The errors of a run are correlated over the filter's memory, hundreds of seconds with
    /// the instrument's own noise, so the 280 epochs do not excurse independently: over six
    /// independent sets of 200 runs, 0 to 5 of them fell outside and the overall mean lay
    /// within 3.5 % of 9 (8.71 to 9.21); 14 (5 %) and 8 % are allowed. A GNSS noise mis-scaled
    /// by 10 % in the filter moves the mean by 14 % to 16 % and puts every epoch outside.
    #[test]
    fn nees_is_chi_square_consistent_over_monte_carlo_runs() {
        const RUNS: u64 = 200;
        // The truth is constant: no walk in the model either.
        let cfg = KalmanConfig {
            accel_bias_walk_mps2_per_sqrt_s: 0.0,
            ..CFG
        };
        let mut all: Vec<Vec<f64>> = Vec::new();
        for seed in 1..=RUNS {
            let mut rng = Rng(seed.wrapping_mul(0xd1b5_4a32_d192_ed03) | 1);
            let bias = rng.vec3(cfg.accel_bias_sigma_mps2);
            let mut sim = Sim::new(seed, cfg, bias, TUMBLE_RAD_S);
            let mut nees = Vec::new();
            sim.fly(300.0, true, |s| {
                if s.t_s > 20.5 {
                    nees.push(s.nees());
                }
            });
            all.push(nees);
        }
        let epochs = all[0].len();
        assert_eq!(epochs, 280);
        let m = RUNS as f64;
        let z99 = 2.5758;
        let (lo, hi) = (
            chi2_quantile(9.0 * m, -z99) / m,
            chi2_quantile(9.0 * m, z99) / m,
        );
        assert!(
            (lo - 8.25).abs() < 0.01 && (hi - 9.79).abs() < 0.01,
            "{lo} {hi}"
        );
        let mut outside = 0;
        let mut total = 0.0;
        for e in 0..epochs {
            let avg = all.iter().map(|r| r[e]).sum::<f64>() / m;
            total += avg;
            if !(lo..=hi).contains(&avg) {
                outside += 1;
            }
        }
        let mean = total / epochs as f64;
        std::println!(
            "NEES: mean {mean:.3} (9 expected), {outside} of {epochs} epochs outside the 99 % \
             interval [{lo:.2}, {hi:.2}]"
        );
        assert!(outside <= 14, "{outside} epochs outside the 99 % interval");
        assert!((mean / 9.0 - 1.0).abs() < 0.08, "mean NEES {mean}");
    }

    /// The bias is observable through the fixes: from the prior 5e-4 m/s^2, after 300 s of
    /// 1 Hz fixes, with the body tumbling, sigma is under 1e-4 on each axis (seen: 6.1e-5 to
    /// 7.4e-5) and the estimate within 3 sigma of a bias of 1.5 prior sigma (seen: 0.4 to
    /// 1.5 sigma, from errors of 1.5 sigma of the prior at the start).
    #[test]
    fn bias_is_estimated_from_the_fixes() {
        let truth = Vec3::from(BIAS_BODY_MPS2);
        let mut sim = Sim::new(7, CFG, truth, TUMBLE_RAD_S);
        let sigma0 = sim.bias_sigma();
        assert!((sigma0 - Vec3::repeat(CFG.accel_bias_sigma_mps2)).norm() < 1e-15);
        sim.fly(300.0, true, |_| {});
        let est = sim.kf.accel_bias_body_mps2();
        let sigma = sim.bias_sigma();
        let err = est - truth;
        let show = |x: &Vec3| std::format!("[{:.2e}, {:.2e}, {:.2e}]", x.x, x.y, x.z);
        std::println!(
            "bias after 300 s: estimate {}, truth {}, error {}, sigma {} (prior {})",
            show(&est),
            show(&truth),
            show(&err),
            show(&sigma),
            show(&sigma0)
        );
        for i in 0..3 {
            assert!(sigma[i] < 1.0e-4, "axis {i}: sigma {}", sigma[i]);
            assert!(
                err[i].abs() < 3.0 * sigma[i],
                "axis {i}: {} sigma",
                err[i] / sigma[i]
            );
        }
    }

    /// A GNSS outage after 600 s of fixes: the IRS alone for 200 s at a constant attitude.
    /// Without fixes, the position error grows from its value at the outage start as
    /// `e_r0 + e_v0 t + 0.5 C (b - b_hat) t^2` plus the integrated white noise (3 sigma 4 m,
    /// `sqrt(3) sigma_dv sqrt(t^3 / (3 dt))`; the gravity gradient's share is 0.1 m): with the
    /// 6-state filter ([`CFG_6`]: `b_hat = 0`, the inflated noise) `0.5 |C b| t^2` is 22.7 m and
    /// its velocity lags by 0.04 m/s at the outage start, 30 m in all; with the bias estimated
    /// the residual is some 5e-5 m/s^2 and the error 2 to 4 m. Three seeds, each checked.
    #[test]
    fn estimated_bias_keeps_a_gnss_outage_short_of_the_half_b_t_squared_drift() {
        const OUTAGE_S: f64 = 200.0;
        let truth = Vec3::from(BIAS_BODY_MPS2);
        let noise_3sigma =
            3.0 * libm::sqrt(3.0) * CFG.dv_sigma_mps * libm::sqrt(OUTAGE_S.powi(3) / (3.0 * DT));
        for seed in [3, 4, 5] {
            let mut end_error = [0.0; 2];
            for (slot, cfg) in end_error.iter_mut().zip([CFG, CFG_6]) {
                let mut sim = Sim::new(seed, cfg, truth, Vec3::zeros());
                sim.fly(600.0, true, |_| {});
                let e0 = sim.error();
                let c = sim.q.to_rotation_matrix().into_inner();
                let residual_bias = truth - sim.kf.accel_bias_body_mps2();
                sim.fly(OUTAGE_S, false, |_| {});
                let e = sim.error();
                let er = Vec3::new(e[0], e[1], e[2]);
                let expected = Vec3::new(e0[0], e0[1], e0[2])
                    + Vec3::new(e0[3], e0[4], e0[5]) * OUTAGE_S
                    + c * residual_bias * (0.5 * OUTAGE_S * OUTAGE_S);
                let sigma = sim.kf.pos_sigma_m();
                std::println!(
                    "seed {seed}, bias sigma {:.0e}: |e_r| {:.2} m after the outage, \
                     expected {:.2} m, 0.5 |C b_res| t^2 {:.2} m, filter sigma {sigma:.2} m",
                    cfg.accel_bias_sigma_mps2,
                    er.norm(),
                    expected.norm(),
                    0.5 * residual_bias.norm() * OUTAGE_S * OUTAGE_S,
                );
                assert!(
                    (er - expected).norm() < noise_3sigma,
                    "{:.2} m from the expectation",
                    (er - expected).norm()
                );
                if cfg.accel_bias_sigma_mps2 > 0.0 {
                    // The 6-state filter's sigma is not consistent with its error; this one is.
                    assert!(er.norm() < 3.0 * sigma, "{} m, sigma {sigma} m", er.norm());
                }
                *slot = er.norm();
            }
            let [with_bias, without] = end_error;
            assert!(
                without > 0.5 * 0.5 * truth.norm() * OUTAGE_S * OUTAGE_S,
                "6-state: {without} m"
            );
            assert!(without > 5.0 * with_bias, "{without} m vs {with_bias} m");
        }
    }

    /// The block-wise propagation against the dense `Phi P Phi^T + Q` of the module doc.
    #[test]
    fn predict_is_the_dense_transition() {
        let mut rng = Rng(11);
        let a = Covariance::from_fn(|_, _| rng.normal());
        let p0 = a * a.transpose() + Covariance::identity();
        let mut kf = GnssKalman::new();
        kf.initialized = true;
        kf.p = p0;
        let r = Vec3::new(6.0e6, 2.0e6, -3.0e6);
        let q = Quat::from_scaled_axis(Vec3::new(0.4, -0.2, 1.3));
        let dt = 0.02;
        kf.predict(&r, Some(&q), dt, &CFG);
        let u = r.normalize();
        let g = (u * u.transpose() * 3.0 - Matrix3::identity()) * (MU_M3_S2 / r.norm().powi(3));
        let c = q.to_rotation_matrix().into_inner();
        let i3 = Matrix3::identity();
        let mut phi = Covariance::identity();
        phi.fixed_view_mut::<3, 3>(0, 3).copy_from(&(i3 * dt));
        phi.fixed_view_mut::<3, 3>(0, 6)
            .copy_from(&(-c * (0.5 * dt * dt)));
        phi.fixed_view_mut::<3, 3>(3, 0).copy_from(&(g * dt));
        phi.fixed_view_mut::<3, 3>(3, 6).copy_from(&(-c * dt));
        let s2 = CFG.dv_sigma_mps * CFG.dv_sigma_mps;
        let w2 = CFG.accel_bias_walk_mps2_per_sqrt_s.powi(2);
        let mut qn = Covariance::zeros();
        qn.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(i3 * (s2 * 0.25 * dt * dt)));
        qn.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(i3 * (s2 * 0.5 * dt)));
        qn.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(i3 * (s2 * 0.5 * dt)));
        qn.fixed_view_mut::<3, 3>(3, 3).copy_from(&(i3 * s2));
        qn.fixed_view_mut::<3, 3>(6, 6).copy_from(&(i3 * (w2 * dt)));
        let dense = phi * p0 * phi.transpose() + qn;
        let p = kf.covariance();
        assert_eq!(p, p.transpose(), "exactly symmetric");
        assert!(
            (p - dense).norm() < 1e-12 * dense.norm(),
            "{}",
            (p - dense).norm()
        );
    }

    #[test]
    fn one_non_finite_covariance_entry_anywhere_makes_the_filter_non_finite() {
        let mut kf = GnssKalman::new();
        kf.start(&GATED);
        assert!(kf.finite());
        for at in 0..STATES * STATES {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut k = kf;
                k.p.as_mut_slice()[at] = bad;
                assert!(!k.finite(), "entry {at} = {bad}");
            }
        }
        let mut k = kf;
        k.bias_body_mps2[2] = f64::NAN;
        assert!(!k.finite());
    }

    #[test]
    fn bias_walks_and_a_zero_prior_leaves_it_out() {
        let cfg = GATED;
        let mut kf = GnssKalman::new();
        let (mut r, mut v) = LEO_STATE;
        let (r0, v0) = (r, v);
        kf.correct(&mut r, &mut v, &r0, &v0, &cfg);
        let q = Quat::from_scaled_axis(Vec3::z() * core::f64::consts::FRAC_PI_2);
        for _ in 0..50 {
            kf.predict(&r, Some(&q), DT, &cfg);
        }
        let p = kf.covariance();
        let walk = cfg.accel_bias_walk_mps2_per_sqrt_s;
        let grown = p[(6, 6)] - cfg.accel_bias_sigma_mps2 * cfg.accel_bias_sigma_mps2;
        assert!((grown / (walk * walk * 1.0) - 1.0).abs() < 1e-9, "{grown}");
        // The bias couples into the velocity through the attitude: about body x, which this
        // attitude turns onto ECI y.
        assert!(p[(4, 6)] < 0.0 && p[(3, 6)].abs() < 1e-3 * p[(4, 6)].abs());
        // The 6-state filter: the bias covariance stays zero and a fix leaves the bias alone.
        let mut kf6 = GnssKalman::new();
        kf6.correct(&mut r, &mut v, &r0, &v0, &CFG_6);
        for _ in 0..50 {
            kf6.predict(&r, Some(&q), DT, &CFG_6);
        }
        let r_off = r0 + Vec3::new(3.0, -2.0, 1.0);
        let v_off = v0 + Vec3::new(0.01, 0.02, -0.03);
        assert!(matches!(
            kf6.correct(&mut r, &mut v, &r_off, &v_off, &CFG_6),
            FixOutcome::Accepted(_)
        ));
        assert_eq!(kf6.accel_bias_body_mps2(), Vec3::zeros());
        let p6 = kf6.covariance();
        assert!(p6.fixed_view::<3, STATES>(6, 0).iter().all(|&x| x == 0.0));
    }

    #[test]
    fn gate_rejects_a_jump_and_restarts_after_five() {
        let cfg = GATED;
        let mut kf = GnssKalman::new();
        let (mut r, mut v) = LEO_STATE;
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
