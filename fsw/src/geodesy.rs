//! WGS-84 geodesy of the flight program (§5.4: the IIP is a WGS-84 latitude and longitude;
//! DESIGN §8: the entry interface is an altitude above the local ellipsoid, not a sphere).
//!
//! ECEF is ECI rotated about z by the Earth rotation angle `era(t) = era_0 + w_E t` (a
//! uniformly rotating Earth; precession, nutation and polar motion are left out: over a
//! de-orbit they move a point by well under the 10 km IIP budget's metre scale).
//! Constants: NIMA TR8350.2 (WGS-84).

use crate::math::Vec3;

/// WGS-84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared, `f (2 - f)`.
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);
/// Earth rotation rate (WGS-84), rad/s.
pub const OMEGA_EARTH_RAD_S: f64 = 7.292_115e-5;
/// Earth rotation angle at sim time `t_s`, rad (not wrapped).
pub fn earth_rotation_angle_rad(era_t0_rad: f64, t_s: f64) -> f64 {
    era_t0_rad + OMEGA_EARTH_RAD_S * t_s
}

/// ECI to ECEF: rotation about z by `era_rad`.
pub fn eci_to_ecef(r_eci: &Vec3, era_rad: f64) -> Vec3 {
    let (s, c) = (crate::trig::sin(era_rad), crate::trig::cos(era_rad));
    Vec3::new(
        c * r_eci.x + s * r_eci.y,
        c * r_eci.y - s * r_eci.x,
        r_eci.z,
    )
}

/// Height above the WGS-84 ellipsoid of a position, m (ECI or ECEF alike: the ellipsoid is
/// symmetric about z). Closed form, no iteration: the distance `r - R` to the ellipsoid along
/// the radial, times the cosine of the angle between the radial and the ellipsoid normal (the
/// deflection `e^2 sin(lat) cos(lat)`, to first order in `e^2`). Against the exact height: under
/// 1 cm up to 200 km, under 0.5 m at 800 km (test); the IIP's entry interface is at 120 km.
pub fn altitude_m(r_m: &Vec3) -> f64 {
    let b_m = WGS84_A_M * (1.0 - WGS84_F);
    let p2 = r_m.x * r_m.x + r_m.y * r_m.y;
    let z2 = r_m.z * r_m.z;
    let r2 = p2 + z2;
    // Radius of the ellipsoid along the radial: 1 / R^2 = cos^2 / a^2 + sin^2 / b^2.
    let q = p2 / (WGS84_A_M * WGS84_A_M) + z2 / (b_m * b_m);
    let r_ell_m = libm::sqrt(r2 / q);
    let deflection2 = WGS84_E2 * WGS84_E2 * (p2 * z2) / (r2 * r2);
    (libm::sqrt(r2) - r_ell_m) * (1.0 - 0.5 * deflection2)
}

/// Geodetic latitude of the point of the ellipsoid surface seen along the unit direction
/// `u` from the Earth's centre: `tan(lat) = tan(lat_geocentric) / (1 - f)^2`.
pub fn surface_geodetic_lat_rad(u: &Vec3) -> f64 {
    let one_f = 1.0 - WGS84_F;
    libm::atan2(u.z, one_f * one_f * libm::sqrt(u.x * u.x + u.y * u.y))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Geodetic coordinates on WGS-84.
    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    struct Geodetic {
        /// Geodetic latitude, rad.
        lat_rad: f64,
        /// Longitude, east positive, rad in (-pi, pi].
        lon_rad: f64,
        /// Height above the ellipsoid, m.
        alt_m: f64,
    }

    /// Reference for the closed-form height: the iterative geodetic latitude and height
    /// (Bowring start, five iterations; the error falls by about `e^2 h / (N + h)` each).
    /// The height uses `p cos(lat) + z sin(lat) - a sqrt(1 - e^2 sin^2 lat)`, well conditioned at
    /// the poles too.
    fn geodetic_from_ecef(r_ecef: &Vec3) -> Geodetic {
        let p = libm::sqrt(r_ecef.x * r_ecef.x + r_ecef.y * r_ecef.y);
        let z = r_ecef.z;
        let mut lat = libm::atan2(z, p * (1.0 - WGS84_E2));
        for _ in 0..5 {
            let (s, c) = (crate::trig::sin(lat), crate::trig::cos(lat));
            let w = libm::sqrt(1.0 - WGS84_E2 * s * s);
            let n = WGS84_A_M / w;
            let alt = p * c + z * s - WGS84_A_M * w;
            lat = libm::atan2(z, p * (1.0 - WGS84_E2 * n / (n + alt)));
        }
        let (s, c) = (crate::trig::sin(lat), crate::trig::cos(lat));
        let w = libm::sqrt(1.0 - WGS84_E2 * s * s);
        Geodetic {
            lat_rad: lat,
            lon_rad: libm::atan2(r_ecef.y, r_ecef.x),
            alt_m: p * c + z * s - WGS84_A_M * w,
        }
    }

    fn ecef_from_geodetic(lat: f64, lon: f64, h: f64) -> Vec3 {
        let (s, c) = (crate::trig::sin(lat), crate::trig::cos(lat));
        let n = WGS84_A_M / libm::sqrt(1.0 - WGS84_E2 * s * s);
        Vec3::new(
            (n + h) * c * crate::trig::cos(lon),
            (n + h) * c * crate::trig::sin(lon),
            (n * (1.0 - WGS84_E2) + h) * s,
        )
    }

    #[test]
    fn geodetic_round_trip_from_ground_to_leo() {
        for &lat_deg in &[-89.9, -60.0, -47.5, -10.0, 0.0, 33.3, 75.0, 90.0] {
            for &h in &[0.0, 120.0e3, 800.0e3] {
                let lat = f64::to_radians(lat_deg);
                let lon = f64::to_radians(-130.0);
                let g = geodetic_from_ecef(&ecef_from_geodetic(lat, lon, h));
                // Millimetre and nano-radian: far below anything the IIP needs.
                assert!((g.alt_m - h).abs() < 1e-3, "{lat_deg} {h}: {}", g.alt_m);
                // The closed form of the flight code: 1 cm to 200 km, 0.5 m at 800 km.
                let tol = if h <= 200.0e3 { 0.01 } else { 0.5 };
                let fast = altitude_m(&ecef_from_geodetic(lat, lon, h));
                assert!((fast - h).abs() < tol, "{lat_deg} {h}: {fast}");
                assert!((g.lat_rad - lat).abs() < 1e-9, "{lat_deg} {h}");
                if lat_deg.abs() < 90.0 {
                    assert!((g.lon_rad - lon).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn surface_latitude_of_a_direction() {
        let lat = f64::to_radians(-47.0);
        let r = ecef_from_geodetic(lat, 0.3, 0.0);
        let u = r / r.norm();
        assert!((surface_geodetic_lat_rad(&u) - lat).abs() < 1e-12);
    }

    #[test]
    fn ecef_rotates_with_the_earth() {
        let r = Vec3::new(7.0e6, 0.0, 1.0e6);
        let quarter = core::f64::consts::FRAC_PI_2;
        let e = eci_to_ecef(&r, quarter);
        // After a quarter turn of the Earth, a fixed inertial point lies at longitude -90 deg.
        assert!((e - Vec3::new(0.0, -7.0e6, 1.0e6)).norm() < 1e-6);
        let t = 86_164.090_5; // sidereal day
        let era = earth_rotation_angle_rad(0.0, t);
        assert!((era - core::f64::consts::TAU).abs() < 1e-4);
    }
}
