//! Earth gravity: central term plus J2 (EGM-96 / WGS-84 values), and the gravity-gradient torque.

use nalgebra::{Matrix3, Vector3};

/// Earth's gravitational parameter, m^3/s^2 (WGS-84).
pub const MU_M3_S2: f64 = 3.986_004_418e14;
/// Earth's equatorial radius, m (WGS-84).
pub const RE_M: f64 = 6_378_137.0;
/// Second zonal harmonic (EGM-96, unnormalized).
pub const J2: f64 = 1.082_626_68e-3;
/// Earth's rotation rate, rad/s (WGS-84).
pub const OMEGA_EARTH_RAD_S: f64 = 7.292_115e-5;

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

    #[test]
    fn j2_weakens_gravity_over_the_pole() {
        let g = GravityModel { j2: true };
        let at_pole = g.accel_eci_mps2(&Vector3::new(0.0, 0.0, 7.0e6));
        let central = MU_M3_S2 / 49.0e12;
        // Radial part of -grad U, U = -mu/r [1 - J2 (Re/r)^2 P2(sin lat)]: g_r = -mu/r^2 [1 - 3/2 J2
        // (Re/r)^2 (3 sin^2(lat) - 1)];
        // over the pole J2 removes 3 J2 (Re/r)^2 of central gravity, 2.7e-3 relative at 7000 km.
        let expected = central * (1.0 - 3.0 * J2 * (RE_M / 7.0e6).powi(2));
        assert!((at_pole.z.abs() - expected).abs() < 1e-12 * expected);
    }
}
