//! Earth gravity: central term plus J2 (EGM-96 / WGS-84 values), and the gravity-gradient torque.

use nalgebra::{Matrix3, Vector3};

/// Earth's gravitational parameter, m^3/s^2 (WGS-84).
pub const MU_M3_S2: f64 = 3.986_004_418e14;
/// Earth's equatorial radius, m (WGS-84): the J2 term's reference radius.
pub use crate::sim::earth::WGS84_A_M as RE_M;
/// Second zonal harmonic (EGM-96, unnormalized).
pub const J2: f64 = 1.082_626_68e-3;

/// Gravity model switches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityModel {
    /// Include the J2 term.
    pub j2: bool,
}

impl GravityModel {
    /// Gravitational acceleration at `pos_eci_m`, ECI, m/s^2 (ECI z along Earth's spin axis).
    pub fn accel_eci_mps2(&self, pos_eci_m: &Vector3<f64>) -> Vector3<f64> {
        let r2 = pos_eci_m.norm_squared();
        let r = r2.sqrt();
        let central = -MU_M3_S2 / (r2 * r) * pos_eci_m;
        if !self.j2 {
            return central;
        }
        let (x, y, z) = (pos_eci_m.x, pos_eci_m.y, pos_eci_m.z);
        let zr2 = z * z / r2;
        let k = -1.5 * J2 * MU_M3_S2 * RE_M * RE_M / (r2 * r2 * r);
        central
            + Vector3::new(
                k * x * (1.0 - 5.0 * zr2),
                k * y * (1.0 - 5.0 * zr2),
                k * z * (3.0 - 5.0 * zr2),
            )
    }
}

/// Gravity-gradient torque on a rigid body, body axes, N m: `3 mu / r^3 (n x J n)` with `n` the
/// unit vector to the body from the Earth's centre in body axes (Wie, Space Vehicle Dynamics §6.3).
pub fn gravity_gradient_torque_body_nm(
    r_body_m: &Vector3<f64>,
    inertia_body_kg_m2: &Matrix3<f64>,
) -> Vector3<f64> {
    let r = r_body_m.norm();
    let n = r_body_m / r;
    3.0 * MU_M3_S2 / (r * r * r) * n.cross(&(inertia_body_kg_m2 * n))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Potential of central gravity plus J2, J/kg (`U = -mu/r [1 - J2 (Re/r)^2 P2(sin lat)]`,
    /// Vallado, Fundamentals of Astrodynamics, §8.7).
    fn potential(p: &Vector3<f64>) -> f64 {
        let r = p.norm();
        let s = p.z / r;
        -MU_M3_S2 / r * (1.0 - J2 * (RE_M / r).powi(2) * 0.5 * (3.0 * s * s - 1.0))
    }

    #[test]
    fn j2_weakens_gravity_over_the_pole_and_strengthens_it_at_the_equator() {
        let g = GravityModel { j2: true };
        let r = 7.0e6;
        let central = MU_M3_S2 / (r * r);
        let f = J2 * (RE_M / r).powi(2);
        // Radial gravity from the potential: pole mu/r^2 (1 - 3 J2 (Re/r)^2), equator
        // mu/r^2 (1 + 1.5 J2 (Re/r)^2). 1e-12 relative: a handful of roundings.
        let at_pole = g.accel_eci_mps2(&Vector3::new(0.0, 0.0, r));
        assert!((at_pole.z + central * (1.0 - 3.0 * f)).abs() < 1e-12 * central);
        let at_eq = g.accel_eci_mps2(&Vector3::new(r, 0.0, 0.0));
        assert!((at_eq.x + central * (1.0 + 1.5 * f)).abs() < 1e-12 * central);
    }

    #[test]
    fn acceleration_is_the_gradient_of_the_j2_potential() {
        let g = GravityModel { j2: true };
        let p = Vector3::new(3.1e6, -4.2e6, 4.7e6);
        let h = 1.0;
        let grad = Vector3::from_fn(|i, _| {
            let mut e = Vector3::zeros();
            e[i] = h;
            -(potential(&(p + e)) - potential(&(p - e))) / (2.0 * h)
        });
        let a = g.accel_eci_mps2(&p);
        // Central differences over 1 m: truncation (h/r)^2 ~ 1e-14 relative, cancellation
        // 6e7 J/kg * 1e-16 / 1 m ~ 1e-8 m/s^2 absolute: compare to 1e-7 m/s^2, well under
        // the J2 part (1e-2 m/s^2) that is checked.
        assert!((a - grad).norm() < 1e-7, "{a} vs {grad}");
        let central = GravityModel { j2: false }.accel_eci_mps2(&p);
        assert!((a - central).norm() > 1e-3);
    }
}
