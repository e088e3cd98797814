//! The boost reference frame: the OLG predefined linear pitch law of §4.3, and the planar
//! state of §6.2 measured in it.
//!
//! Captured at boost start from navigation: `n = unit(r x v)` (orbit normal),
//! `e1_0 = -unit(v)` (retrograde thrust direction); then `e1(t)` is `e1_0` rotated about `n`
//! by `w0 (t - t0)` with `w0 = |r x v| / |r|^2` (the pitch rate that follows the local
//! horizontal of a circular orbit), `e3 = n`, `e2 = e3 x e1`.
//!
//! Per channel (y: in-plane, lateral axis `e2`; z: out-of-plane, lateral axis `e3`) the state
//! `z = [x, psi, theta, alpha, x', psi', theta', alpha']` of `reference/paper-parameters.md`:
//! `psi = atan2(-x_b . e_lat, x_b . e1)`, the angle of the aft vector `-x_b` from `-e1`
//! toward `+e_lat`; `theta` the same angle for the tether direction `u = unit(r_debris -
//! r_avum)`; rates by exact differentiation with the body rates, the relative velocity and
//! the rotation of the frame; `x`, `x'` the drift of §4.2; `alpha = alpha' = 0` (the debris
//! attitude is not measured; its gain is refused unless zero, see [`crate::params`]).

use crate::math::{Quat, Vec3, arr3, rotate_about, unit, v3};
use crate::navigation::drift::Drift;

/// Index of each state in the planar state vector `z`.
pub mod state {
    /// Drift, m.
    pub const X: usize = 0;
    /// Launcher attitude, rad.
    pub const PSI: usize = 1;
    /// Tether angle, rad.
    pub const THETA: usize = 2;
    /// Debris attitude, rad.
    pub const ALPHA: usize = 3;
    /// Drift rate, m/s.
    pub const X_DOT: usize = 4;
    /// Attitude rate, rad/s.
    pub const PSI_DOT: usize = 5;
    /// Tether angle rate, rad/s.
    pub const THETA_DOT: usize = 6;
    /// Debris attitude rate, rad/s.
    pub const ALPHA_DOT: usize = 7;
}

/// Channel index: in-plane (lateral axis `e2`, TVC channel y).
pub const CHANNEL_Y: usize = 0;
/// Channel index: out-of-plane (lateral axis `e3`, TVC channel z).
pub const CHANNEL_Z: usize = 1;

/// Why a reference could not be captured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceError {
    /// Position or velocity not usable (zero, parallel or non-finite).
    Degenerate,
}

/// The reference frame at one instant, ECI unit vectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefFrame {
    /// Reference thrust direction (retrograde), ECI.
    pub e1: Vec3,
    /// In-plane lateral axis `e3 x e1`, ECI.
    pub e2: Vec3,
    /// Orbit normal, ECI.
    pub e3: Vec3,
    /// Rotation rate of `e1`, `e2` about `e3`, rad/s.
    pub w0_rad_s: f64,
}

impl RefFrame {
    /// The frame `dt_s` later (rotated about `e3` by `w0 dt`).
    pub fn advanced(&self, dt_s: f64) -> Self {
        let angle = self.w0_rad_s * dt_s;
        let e1 = rotate_about(&self.e1, &self.e3, angle);
        Self {
            e1,
            e2: self.e3.cross(&e1),
            e3: self.e3,
            w0_rad_s: self.w0_rad_s,
        }
    }

    /// Lateral axis of each channel.
    pub fn lateral(&self) -> [Vec3; 2] {
        [self.e2, self.e3]
    }

    /// Time derivative of `e1`, ECI.
    fn e1_dot(&self) -> Vec3 {
        self.e2 * self.w0_rad_s
    }

    /// Time derivative of each channel's lateral axis, ECI.
    fn lateral_dot(&self) -> [Vec3; 2] {
        [-self.e1 * self.w0_rad_s, Vec3::zeros()]
    }

    /// Angle of the direction `a` from `-e1` toward `+e_lat` of each channel, and its rate
    /// for `a' = a_dot`.
    fn angles(&self, a: &Vec3, a_dot: &Vec3) -> [(f64, f64); 2] {
        let lat = self.lateral();
        let lat_dot = self.lateral_dot();
        let e1_dot = self.e1_dot();
        let mut out = [(0.0, 0.0); 2];
        for ((o, e), ed) in out.iter_mut().zip(lat.iter()).zip(lat_dot.iter()) {
            let s = a.dot(e);
            let c = -a.dot(&self.e1);
            let s_dot = a_dot.dot(e) + a.dot(ed);
            let c_dot = -(a_dot.dot(&self.e1) + a.dot(&e1_dot));
            let den = s * s + c * c;
            let rate = if den > 0.0 {
                (c * s_dot - s * c_dot) / den
            } else {
                0.0
            };
            *o = (libm::atan2(s, c), rate);
        }
        out
    }

    /// The planar state of both channels and the roll error.
    pub fn measure(&self, m: &Measurement<'_>) -> PlanarState {
        let x_b = m.q_eci_from_body * Vec3::x();
        let y_b = m.q_eci_from_body * Vec3::y();
        let z_b = m.q_eci_from_body * Vec3::z();
        let w_eci = m.q_eci_from_body * m.rate_body_rad_s;
        let aft = -x_b;
        let psi = self.angles(&aft, &w_eci.cross(&aft));
        let theta = m
            .tether
            .and_then(|(d, d_dot)| {
                let n = d.norm();
                let u = unit(&d)?;
                let u_dot = (d_dot - u * d_dot.dot(&u)) / n;
                Some(self.angles(&u, &u_dot))
            })
            .unwrap_or([(0.0, 0.0); 2]);
        let mut z = [[0.0; 8]; 2];
        for (ch, zc) in z.iter_mut().enumerate() {
            let (p, pd) = psi.get(ch).copied().unwrap_or((0.0, 0.0));
            let (t, td) = theta.get(ch).copied().unwrap_or((0.0, 0.0));
            zc[state::X] = m.drift.drift_m.get(ch).copied().unwrap_or(0.0);
            zc[state::X_DOT] = m.drift.drift_rate_mps.get(ch).copied().unwrap_or(0.0);
            zc[state::PSI] = p;
            zc[state::PSI_DOT] = pd;
            zc[state::THETA] = t;
            zc[state::THETA_DOT] = td;
        }
        PlanarState {
            z,
            roll_error_rad: roll_error(&y_b, &z_b, &self.e3),
        }
    }
}

/// Roll error: rotation about the body x axis of the body z axis away from `e3_target`
/// (positive about `+x_b`), rad.
pub fn roll_error(y_b: &Vec3, z_b: &Vec3, e3_target: &Vec3) -> f64 {
    libm::atan2(e3_target.dot(y_b), e3_target.dot(z_b))
}

/// What the planar state is measured from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<'a> {
    /// IRS attitude, body to ECI.
    pub q_eci_from_body: &'a Quat,
    /// IRS body rates, rad/s.
    pub rate_body_rad_s: &'a Vec3,
    /// Drift since boost start.
    pub drift: &'a Drift,
    /// Debris minus AVUM position and velocity, ECI (m, m/s), if the debris is tracked.
    pub tether: Option<(Vec3, Vec3)>,
}

/// The measured planar state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanarState {
    /// `z` per channel `[y, z]`, indexed by [`state`].
    pub z: [[f64; 8]; 2],
    /// Roll error about the body x axis relative to `e3`, rad.
    pub roll_error_rad: f64,
}

/// The thrust axis `e1_0` a boost started from `(r, v)` (ECI) begins on: retrograde,
/// `-unit(v)` made exactly orthogonal to the orbit normal (v may carry a radial component; it
/// is in-plane), unit, ECI.
pub fn initial_thrust_axis(r_eci_m: &Vec3, v_eci_mps: &Vec3) -> Result<Vec3, ReferenceError> {
    let n = unit(&r_eci_m.cross(v_eci_mps)).ok_or(ReferenceError::Degenerate)?;
    let e1 = unit(&-v_eci_mps).ok_or(ReferenceError::Degenerate)?;
    unit(&(e1 - n * e1.dot(&n))).ok_or(ReferenceError::Degenerate)
}

/// The reference captured at boost start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoostReference {
    /// Capture time, s.
    pub t0_s: f64,
    /// `e1` at capture, ECI.
    pub e1_0: [f64; 3],
    /// Orbit normal, ECI.
    pub n: [f64; 3],
    /// Pitch rate of the law, rad/s.
    pub w0_rad_s: f64,
}

impl BoostReference {
    /// Captures the reference from the navigated state at `t0_s`.
    pub fn capture(r_eci_m: &Vec3, v_eci_mps: &Vec3, t0_s: f64) -> Result<Self, ReferenceError> {
        let h = r_eci_m.cross(v_eci_mps);
        let n = unit(&h).ok_or(ReferenceError::Degenerate)?;
        let e1 = initial_thrust_axis(r_eci_m, v_eci_mps)?;
        let r2 = r_eci_m.norm_squared();
        let w0 = h.norm() / r2;
        if !(w0.is_finite() && t0_s.is_finite()) {
            return Err(ReferenceError::Degenerate);
        }
        Ok(Self {
            t0_s,
            e1_0: arr3(&e1),
            n: arr3(&n),
            w0_rad_s: w0,
        })
    }

    /// The frame at `t_s`.
    pub fn frame_at(&self, t_s: f64) -> RefFrame {
        let e3 = v3(&self.n);
        let e1_0 = v3(&self.e1_0);
        RefFrame {
            e1: e1_0,
            e2: e3.cross(&e1_0),
            e3,
            w0_rad_s: self.w0_rad_s,
        }
        .advanced(t_s - self.t0_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::quat_from_axes;

    fn frame() -> RefFrame {
        let r = Vec3::new(7.178e6, 0.0, 0.0);
        let v = Vec3::new(0.0, 7.45e3, 0.0);
        BoostReference::capture(&r, &v, 100.0)
            .unwrap()
            .frame_at(100.0)
    }

    #[test]
    fn capture_axes() {
        let f = frame();
        assert!((f.e1 - -Vec3::y()).norm() < 1e-15);
        assert!((f.e3 - Vec3::z()).norm() < 1e-15);
        assert!((f.e2 - Vec3::x()).norm() < 1e-15);
        assert!((f.w0_rad_s - 7.45e3 / 7.178e6).abs() < 1e-15);
    }

    #[test]
    fn frame_follows_the_local_horizontal() {
        let r = Vec3::new(7.178e6, 0.0, 0.0);
        let v = Vec3::new(0.0, 7.45e3, 0.0);
        let rf = BoostReference::capture(&r, &v, 0.0).unwrap();
        let quarter = core::f64::consts::FRAC_PI_2 / rf.w0_rad_s;
        // A quarter orbit later the velocity points along -x: e1 along +x.
        assert!((rf.frame_at(quarter).e1 - Vec3::x()).norm() < 1e-12);
    }

    #[test]
    fn aligned_body_measures_zero_and_tilts_measure_their_sign() {
        let f = frame();
        let drift = Drift::new();
        let zero = Vec3::zeros();
        let q = quat_from_axes(&f.e1, &f.e2, &f.e3);
        let s = f.measure(&Measurement {
            q_eci_from_body: &q,
            rate_body_rad_s: &zero,
            drift: &drift,
            tether: None,
        });
        assert!(s.z[0][state::PSI].abs() < 1e-15 && s.z[1][state::PSI].abs() < 1e-15);
        assert!(s.roll_error_rad.abs() < 1e-15);
        // Body co-rotating with the reference: zero attitude rate in channel y.
        let w = Vec3::new(0.0, 0.0, f.w0_rad_s);
        let s = f.measure(&Measurement {
            q_eci_from_body: &q,
            rate_body_rad_s: &w,
            drift: &drift,
            tether: None,
        });
        assert!(s.z[0][state::PSI_DOT].abs() < 1e-15);

        // Aft end tilted toward +e2 by 0.1 rad: nose toward -e2.
        let a = 0.1_f64;
        let x_b = f.e1 * crate::trig::cos(a) - f.e2 * crate::trig::sin(a);
        let q = quat_from_axes(&x_b, &f.e3.cross(&x_b), &f.e3);
        let s = f.measure(&Measurement {
            q_eci_from_body: &q,
            rate_body_rad_s: &zero,
            drift: &drift,
            tether: None,
        });
        assert!((s.z[0][state::PSI] - a).abs() < 1e-12);
        assert!(s.z[1][state::PSI].abs() < 1e-12);

        // Debris behind and 10 m toward +e3 at 1 km: theta_z = 0.01.
        let d = -f.e1 * 1000.0 + f.e3 * 10.0;
        let s = f.measure(&Measurement {
            q_eci_from_body: &q,
            rate_body_rad_s: &zero,
            drift: &drift,
            tether: Some((d, f.e3 * 1.0)),
        });
        assert!((s.z[1][state::THETA] - libm::atan2(10.0, 1000.0)).abs() < 1e-12);
        assert!((s.z[1][state::THETA_DOT] - 1000.0 / (1000.0 * 1000.0 + 100.0)).abs() < 1e-9);
    }

    #[test]
    fn roll_error_sign() {
        let f = frame();
        let phi = 0.05_f64;
        // Body rolled by +phi about x_b = e1: y_b = cos e2 + sin e3.
        let y_b = f.e2 * crate::trig::cos(phi) + f.e3 * crate::trig::sin(phi);
        let z_b = f.e1.cross(&y_b);
        assert!((roll_error(&y_b, &z_b, &f.e3) - phi).abs() < 1e-12);
    }
}
