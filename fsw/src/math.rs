//! Small vector and attitude helpers on nalgebra fixed-size types.
//!
//! Transcendentals go through `libm` so the host and the Cortex-M4F agree bit for bit
//! (STYLE 15); square roots are IEEE correctly rounded everywhere. No fused multiply-add.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// A 3-vector of `f64`.
pub type Vec3 = Vector3<f64>;
/// A unit quaternion (Hamilton), here always body to ECI.
pub type Quat = UnitQuaternion<f64>;

/// Below this norm a vector has no usable direction.
pub const MIN_NORM: f64 = 1.0e-12;

/// Vector from a wire array.
pub fn v3(a: &[f64; 3]) -> Vec3 {
    Vector3::new(a[0], a[1], a[2])
}

/// Wire array from a vector.
pub fn arr3(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// True when every component is finite.
pub fn finite3(v: &Vec3) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

/// The unit vector along `v`, if `v` is finite and not (nearly) zero.
pub fn unit(v: &Vec3) -> Option<Vec3> {
    let n = v.norm();
    if n.is_finite() && n > MIN_NORM {
        Some(v / n)
    } else {
        None
    }
}

/// A unit quaternion from the wire (`[w, x, y, z]`, scalar first), renormalized.
/// `None` if not finite or if its norm is far from 1 (a corrupt sample).
pub fn quat_from_wire(q: &[f64; 4]) -> Option<Quat> {
    const NORM_TOLERANCE: f64 = 0.1;
    let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
    let n = raw.norm();
    if n.is_finite() && (n - 1.0).abs() < NORM_TOLERANCE {
        Some(UnitQuaternion::new_unchecked(Quaternion::new(
            q[0] / n,
            q[1] / n,
            q[2] / n,
            q[3] / n,
        )))
    } else {
        None
    }
}

/// The body-to-ECI attitude whose body x, y, z axes are the given orthonormal ECI vectors.
pub fn quat_from_axes(x: &Vec3, y: &Vec3, z: &Vec3) -> Quat {
    let m = Matrix3::from_columns(&[*x, *y, *z]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// `v` rotated by `angle_rad` about the unit axis `k` (Rodrigues).
pub fn rotate_about(v: &Vec3, k: &Vec3, angle_rad: f64) -> Vec3 {
    let c = crate::trig::cos(angle_rad);
    let s = crate::trig::sin(angle_rad);
    v * c + k.cross(v) * s + k * (k.dot(v) * (1.0 - c))
}

/// `x` clamped to `[-limit, limit]`, with whether it was clamped. NaN gives `(0, true)`.
pub fn clamp_sym(x: f64, limit: f64) -> (f64, bool) {
    if x.is_nan() {
        (0.0, true)
    } else if x > limit {
        (limit, true)
    } else if x < -limit {
        (-limit, true)
    } else {
        (x, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_round_trip_of_axes() {
        let x = Vec3::new(0.0, 1.0, 0.0);
        let y = Vec3::new(-1.0, 0.0, 0.0);
        let z = Vec3::new(0.0, 0.0, 1.0);
        let q = quat_from_axes(&x, &y, &z);
        assert!((q * Vec3::x() - x).norm() < 1e-15);
        assert!((q * Vec3::y() - y).norm() < 1e-15);
        assert!((q * Vec3::z() - z).norm() < 1e-15);
    }

    #[test]
    fn bad_quaternions_are_refused() {
        assert!(quat_from_wire(&[0.0; 4]).is_none());
        assert!(quat_from_wire(&[f64::NAN, 0.0, 0.0, 0.0]).is_none());
        assert!(quat_from_wire(&[1.0, 0.0, 0.0, 0.0]).is_some());
    }

    #[test]
    fn rodrigues_quarter_turn() {
        let v = rotate_about(&Vec3::x(), &Vec3::z(), core::f64::consts::FRAC_PI_2);
        assert!((v - Vec3::y()).norm() < 1e-15);
    }
}
