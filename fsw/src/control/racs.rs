//! RACS attitude laws (§4.5): roll PD during the boost, quaternion-feedback PD on three axes
//! in the ballistic phases (Wie, Weiss and Arapostathis, "Quaternion feedback regulator for
//! spacecraft eigenaxis rotations", JGCD 1989), rate damping in Safe. Torques in body axes;
//! [`super::pwm`] turns them into pulses.
//!
//! Rate: every minor cycle (20 ms, [`crate::schedule`]; which law, [`super::law`]). Inputs:
//! IRS attitude (body to ECI) and body rates (rad/s), the target attitude (target to ECI)
//! and rate (ECI, rad/s) from the navigated AVUM state (ECI, m and m/s), roll error (rad),
//! gains (N m/rad, N m s/rad). Output: torque demand, body axes, N m; [`super::pwm`] makes
//! it on-times per thruster (s from the cycle start) over the same cycle.

use crate::math::{Quat, Vec3, quat_from_axes, unit};
use crate::reference::roll_error;

/// A three-axis attitude target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeTarget {
    /// Target body-to-ECI attitude.
    pub q_eci_from_target: Quat,
    /// Angular rate of the target, ECI, rad/s.
    pub rate_eci_rad_s: Vec3,
}

/// The stand-off / ballistic target from the navigated state: body x (nose) along `-v`,
/// body z along the orbit normal `unit(r x v)`, rotating with the orbit at `|r x v| / |r|^2`.
pub fn retrograde_target(r_eci_m: &Vec3, v_eci_mps: &Vec3) -> Option<AttitudeTarget> {
    let h = r_eci_m.cross(v_eci_mps);
    let z = unit(&h)?;
    let x0 = unit(&-v_eci_mps)?;
    let x = unit(&(x0 - z * x0.dot(&z)))?;
    let y = z.cross(&x);
    let w0 = h.norm() / r_eci_m.norm_squared();
    if !w0.is_finite() {
        return None;
    }
    Some(AttitudeTarget {
        q_eci_from_target: quat_from_axes(&x, &y, &z),
        rate_eci_rad_s: z * w0,
    })
}

/// Three-axis law output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThreeAxis {
    /// Torque, body axes, N m.
    pub torque_body_nm: Vec3,
    /// Roll error about body x relative to the target z axis, rad.
    pub roll_error_rad: f64,
}

/// Quaternion-feedback PD: `torque = -kp 2 q_e sign(q_e0) - kd (w - w_ref)`, with
/// `q_e = q_target^-1 q_body` (the factor 2 makes `kp` a gain per radian of small error).
pub fn three_axis(
    q_eci_from_body: &Quat,
    rate_body_rad_s: &Vec3,
    target: &AttitudeTarget,
    kp_nm_per_rad: f64,
    kd_nm_s_per_rad: f64,
) -> ThreeAxis {
    let q_err = target.q_eci_from_target.inverse() * q_eci_from_body;
    let sign = if q_err.w < 0.0 { -1.0 } else { 1.0 };
    let v = q_err.imag() * (2.0 * sign);
    let w_ref_body = q_eci_from_body.inverse() * target.rate_eci_rad_s;
    let torque = -v * kp_nm_per_rad - (rate_body_rad_s - w_ref_body) * kd_nm_s_per_rad;
    let y_b = q_eci_from_body * Vec3::y();
    let z_b = q_eci_from_body * Vec3::z();
    let z_t = target.q_eci_from_target * Vec3::z();
    ThreeAxis {
        torque_body_nm: torque,
        roll_error_rad: roll_error(&y_b, &z_b, &z_t),
    }
}

/// Roll PD of the boost: torque about body x, `-kp roll_error - kd roll_rate`.
pub fn roll_pd(roll_error_rad: f64, rate_body_rad_s: &Vec3, kp: f64, kd: f64) -> Vec3 {
    Vec3::new(-kp * roll_error_rad - kd * rate_body_rad_s.x, 0.0, 0.0)
}

/// Rate damping of Safe mode: `-kd w`.
pub fn rate_damping(rate_body_rad_s: &Vec3, kd: f64) -> Vec3 {
    -rate_body_rad_s * kd
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rotate_about;

    #[test]
    fn target_axes() {
        let r = Vec3::new(7.0e6, 0.0, 0.0);
        let v = Vec3::new(0.0, 7.5e3, 0.0);
        let t = retrograde_target(&r, &v).unwrap();
        assert!((t.q_eci_from_target * Vec3::x() + Vec3::y()).norm() < 1e-15);
        assert!((t.q_eci_from_target * Vec3::z() - Vec3::z()).norm() < 1e-15);
        assert!(retrograde_target(&r, &Vec3::zeros()).is_none());
    }

    #[test]
    fn small_error_gives_restoring_torque_per_radian() {
        let target = AttitudeTarget {
            q_eci_from_target: Quat::identity(),
            rate_eci_rad_s: Vec3::zeros(),
        };
        // Body rotated by +0.01 rad about body y.
        let x = rotate_about(&Vec3::x(), &Vec3::y(), 0.01);
        let z = rotate_about(&Vec3::z(), &Vec3::y(), 0.01);
        let q = quat_from_axes(&x, &Vec3::y(), &z);
        let out = three_axis(&q, &Vec3::zeros(), &target, 100.0, 0.0);
        assert!(
            (out.torque_body_nm.y + 1.0).abs() < 1e-4,
            "{:?}",
            out.torque_body_nm
        );
        assert!(out.torque_body_nm.x.abs() < 1e-12 && out.torque_body_nm.z.abs() < 1e-12);
        // Same attitude with the opposite quaternion sign: same torque.
        let neg = Quat::new_unchecked(-q.into_inner());
        let out2 = three_axis(&neg, &Vec3::zeros(), &target, 100.0, 0.0);
        assert!((out2.torque_body_nm - out.torque_body_nm).norm() < 1e-15);
    }

    #[test]
    fn roll_and_damping_oppose_the_motion() {
        let t = roll_pd(0.1, &Vec3::new(0.02, 0.0, 0.0), 50.0, 100.0);
        assert!((t.x + 7.0).abs() < 1e-12);
        let d = rate_damping(&Vec3::new(0.01, -0.02, 0.03), 10.0);
        assert!((d - Vec3::new(-0.1, 0.2, -0.3)).norm() < 1e-15);
    }
}
