//! Gravity model of the navigation: central term plus J2 (Vallado, *Fundamentals of
//! Astrodynamics*, §8.7), ECI with z on the Earth's pole; and the second-order (Heun)
//! integration step used for every propagation in the core.

use crate::math::{Vec3, finite3};

/// Earth gravitational parameter (WGS-84 / EGM96), m^3/s^2.
pub const MU_M3_S2: f64 = 3.986_004_418e14;
/// Earth equatorial radius (WGS-84), m.
pub const RE_M: f64 = 6_378_137.0;
/// Second zonal harmonic, unnormalized.
pub const J2: f64 = 1.082_626_68e-3;
/// Below this radius a navigated position is not credible (under the polar radius).
pub const MIN_RADIUS_M: f64 = 6.0e6;

/// Why gravity could not be evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GravityError {
    /// Position not finite.
    NonFinite,
    /// Position inside the Earth.
    BelowMinimumRadius,
}

/// Gravitational acceleration at `r_eci_m`, ECI, m/s^2.
pub fn accel_eci(r_eci_m: &Vec3) -> Result<Vec3, GravityError> {
    if !finite3(r_eci_m) {
        return Err(GravityError::NonFinite);
    }
    let r2 = r_eci_m.norm_squared();
    if r2 < MIN_RADIUS_M * MIN_RADIUS_M {
        return Err(GravityError::BelowMinimumRadius);
    }
    // One division and one square root (soft double on the Cortex-M4F).
    let inv_r2 = 1.0 / r2;
    let k = MU_M3_S2 * inv_r2 * libm::sqrt(inv_r2);
    let z2_r2 = (r_eci_m.z * r_eci_m.z) * inv_r2;
    let j = 1.5 * J2 * (RE_M * RE_M) * inv_r2;
    let fxy = 1.0 + j * (1.0 - 5.0 * z2_r2);
    let fz = 1.0 + j * (3.0 - 5.0 * z2_r2);
    Ok(Vec3::new(
        -k * r_eci_m.x * fxy,
        -k * r_eci_m.y * fxy,
        -k * r_eci_m.z * fz,
    ))
}

/// One Heun step of `dt_s` under gravity plus a sensed velocity increment `dv_eci_mps`
/// spread evenly over the step. Returns the new position and velocity.
pub fn step(
    r_eci_m: &Vec3,
    v_eci_mps: &Vec3,
    dv_eci_mps: &Vec3,
    dt_s: f64,
) -> Result<(Vec3, Vec3), GravityError> {
    let g0 = accel_eci(r_eci_m)?;
    let half_dt = 0.5 * dt_s;
    let r_pred = r_eci_m + v_eci_mps * dt_s + (g0 * dt_s + dv_eci_mps) * half_dt;
    let g1 = accel_eci(&r_pred)?;
    let v1 = v_eci_mps + (g0 + g1) * half_dt + dv_eci_mps;
    let r1 = r_eci_m + (v_eci_mps + v1) * half_dt;
    if finite3(&r1) && finite3(&v1) {
        Ok((r1, v1))
    } else {
        Err(GravityError::NonFinite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_term_at_equator() {
        let r = Vec3::new(RE_M + 800.0e3, 0.0, 0.0);
        let g = accel_eci(&r).unwrap();
        let central = MU_M3_S2 / r.x / r.x;
        // J2 increases the pull at the equator by 1.5 J2 (Re/r)^2.
        let expected = central * (1.0 + 1.5 * J2 * (RE_M / r.x) * (RE_M / r.x));
        assert!((g.x + expected).abs() < 1e-12 * expected);
        assert_eq!(g.y, 0.0);
        assert_eq!(g.z, 0.0);
    }

    #[test]
    fn circular_orbit_keeps_its_radius() {
        // Polar orbit plane x-z would feel J2 along the orbit; use the equatorial plane where
        // the J2-augmented circular speed is exact.
        let r0 = RE_M + 800.0e3;
        let g = accel_eci(&Vec3::new(r0, 0.0, 0.0)).unwrap().norm();
        let v0 = libm::sqrt(g * r0);
        let (mut r, mut v) = (Vec3::new(r0, 0.0, 0.0), Vec3::new(0.0, v0, 0.0));
        for _ in 0..(6000 * 50) {
            (r, v) = step(&r, &v, &Vec3::zeros(), 0.02).unwrap();
        }
        assert!(
            (r.norm() - r0).abs() < 0.5,
            "radius drift {}",
            r.norm() - r0
        );
    }

    #[test]
    fn refuses_nonsense() {
        assert_eq!(
            accel_eci(&Vec3::zeros()),
            Err(GravityError::BelowMinimumRadius)
        );
        assert_eq!(
            accel_eci(&Vec3::new(f64::NAN, 0.0, 0.0)),
            Err(GravityError::NonFinite)
        );
    }
}
