//! The Earth of the bench's re-entry: WGS-84 geodesy with a uniformly rotating Earth, and an
//! atmosphere for 0-1000 km (DESIGN §5, §8).
//!
//! Written independently of the flight program's `fsw::geodesy` (a different latitude
//! algorithm, iterated to convergence rather than a fixed count), so the bench judges the
//! flight program's IIP with its own geometry.

use nalgebra::Vector3;

/// WGS-84 semi-major axis, m (NIMA TR8350.2).
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS-84 semi-minor axis, m.
pub const WGS84_B_M: f64 = WGS84_A_M * (1.0 - WGS84_F);
/// Earth rotation rate (WGS-84), rad/s.
pub const OMEGA_EARTH_RAD_S: f64 = 7.292_115e-5;
/// Mean Earth radius (IUGG, R1 = (2a + b) / 3), m: the sphere on which the bench measures
/// great-circle distances and projects footprints.
pub const MEAN_RADIUS_M: f64 = 6_371_008.8;
/// Standard gravity, m/s^2: the `g0` of a specific impulse and of the US standard atmosphere.
pub const G0_MPS2: f64 = 9.806_65;

/// Geodetic coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    /// Geodetic latitude, rad.
    pub lat_rad: f64,
    /// Longitude east, rad.
    pub lon_rad: f64,
    /// Height above the ellipsoid, m.
    pub alt_m: f64,
}

/// Earth rotation angle at sim time `t_s` from `era_t0_rad` at t = 0.
pub fn earth_rotation_angle_rad(era_t0_rad: f64, t_s: f64) -> f64 {
    era_t0_rad + OMEGA_EARTH_RAD_S * t_s
}

/// ECI to ECEF at Earth rotation angle `era_rad`.
pub fn eci_to_ecef(r: &Vector3<f64>, era_rad: f64) -> Vector3<f64> {
    let (s, c) = era_rad.sin_cos();
    Vector3::new(c * r.x + s * r.y, -s * r.x + c * r.y, r.z)
}

/// ECEF to ECI at Earth rotation angle `era_rad`.
pub fn ecef_to_eci(r: &Vector3<f64>, era_rad: f64) -> Vector3<f64> {
    eci_to_ecef(r, -era_rad)
}

/// ECEF position of geodetic coordinates.
pub fn ecef_from_geodetic(g: &Geodetic) -> Vector3<f64> {
    let e2 = WGS84_F * (2.0 - WGS84_F);
    let (s, c) = g.lat_rad.sin_cos();
    let n = WGS84_A_M / (1.0 - e2 * s * s).sqrt();
    Vector3::new(
        (n + g.alt_m) * c * g.lon_rad.cos(),
        (n + g.alt_m) * c * g.lon_rad.sin(),
        (n * (1.0 - e2) + g.alt_m) * s,
    )
}

/// Geodetic coordinates of an ECEF position: Bowring's parametric-latitude iteration
/// (Bowring 1976), run until the latitude changes by less than 1e-13 rad (at most 10 times;
/// it converges in two or three).
pub fn geodetic_from_ecef(r: &Vector3<f64>) -> Geodetic {
    let (a, b) = (WGS84_A_M, WGS84_B_M);
    let e2 = 1.0 - (b * b) / (a * a);
    let ep2 = (a * a) / (b * b) - 1.0;
    let p = r.x.hypot(r.y);
    let mut beta = (a * r.z).atan2(b * p);
    let mut lat = 0.0;
    for _ in 0..10 {
        let (sb, cb) = beta.sin_cos();
        let new_lat = (r.z + ep2 * b * sb.powi(3)).atan2(p - e2 * a * cb.powi(3));
        let done = (new_lat - lat).abs() < 1e-13;
        lat = new_lat;
        beta = ((1.0 - WGS84_F) * lat.tan()).atan();
        if done {
            break;
        }
    }
    let (s, c) = lat.sin_cos();
    let n = a / (1.0 - e2 * s * s).sqrt();
    // Height along the normal, well conditioned at all latitudes.
    let alt = p * c + r.z * s - a * a / n;
    Geodetic {
        lat_rad: lat,
        lon_rad: r.y.atan2(r.x),
        alt_m: alt,
    }
}

/// Height above the WGS-84 ellipsoid of an ECI (or ECEF) position, m.
pub fn altitude_m(r: &Vector3<f64>) -> f64 {
    geodetic_from_ecef(r).alt_m
}

/// US Standard Atmosphere 1976 layers below 86 km (NOAA/NASA/USAF, 1976, Table 4):
/// base geopotential height (m'), base temperature (K), lapse rate (K/m'), base pressure (Pa).
const USSA76_LAYERS: [(f64, f64, f64, f64); 7] = [
    (0.0, 288.15, -0.0065, 101_325.0),
    (11_000.0, 216.65, 0.0, 22_632.06),
    (20_000.0, 216.65, 0.001, 5_474.889),
    (32_000.0, 228.65, 0.0028, 868.0187),
    (47_000.0, 270.65, 0.0, 110.9063),
    (51_000.0, 270.65, -0.0028, 66.938_87),
    (71_000.0, 214.65, -0.002, 3.956_420),
];
/// USSA76 constants: g0 (m/s^2), effective Earth radius for geopotential height (m),
/// M0 R* ratio `g0 M0 / R*` (K/m'), and `M0 / R*` (kg K / J).
const USSA76_G0: f64 = G0_MPS2;
const USSA76_R0_M: f64 = 6_356_766.0;
const USSA76_M0_KG_MOL: f64 = 0.028_964_4;
const USSA76_R_STAR: f64 = 8.314_32;

/// Above 86 km: the exponential model of Vallado, *Fundamentals of Astrodynamics and
/// Applications* (4th ed., 2013), Table 8-4 (from USSA76 at 0 km, CIRA-72 from 25 to 500 km,
/// CIRA-72 with an exospheric temperature of 1000 K from 500 to 1000 km): base altitude (km),
/// nominal density (kg/m^3), scale height (km). `rho = rho0 exp(-(h - h0) / H)`.
const VALLADO_8_4: [(f64, f64, f64); 21] = [
    (80.0, 1.905e-5, 5.799),
    (90.0, 3.396e-6, 5.382),
    (100.0, 5.297e-7, 5.877),
    (110.0, 9.661e-8, 7.263),
    (120.0, 2.438e-8, 9.473),
    (130.0, 8.484e-9, 12.636),
    (140.0, 3.845e-9, 16.149),
    (150.0, 2.070e-9, 22.523),
    (180.0, 5.464e-10, 29.740),
    (200.0, 2.789e-10, 37.105),
    (250.0, 7.248e-11, 45.546),
    (300.0, 2.418e-11, 53.628),
    (350.0, 9.518e-12, 53.298),
    (400.0, 3.725e-12, 58.515),
    (450.0, 1.585e-12, 60.828),
    (500.0, 6.967e-13, 63.822),
    (600.0, 1.454e-13, 71.835),
    (700.0, 3.614e-14, 88.667),
    (800.0, 1.170e-14, 124.64),
    (900.0, 5.245e-15, 181.05),
    (1000.0, 3.019e-15, 268.00),
];
/// Where the USSA76 layers hand over to the exponential table, m (geometric): the top of the
/// USSA76 constant-molecular-weight region. The two models differ by 3 % there.
pub const ATMOSPHERE_HANDOVER_M: f64 = 86_000.0;

/// Atmospheric density at geometric altitude `alt_m`, kg/m^3: USSA76 below 86 km,
/// Vallado Table 8-4 from 86 to 1000 km and beyond (last scale height), sea-level density
/// below 0.
pub fn density_kg_m3(alt_m: f64) -> f64 {
    if alt_m < ATMOSPHERE_HANDOVER_M {
        let z = alt_m.max(0.0);
        let h = USSA76_R0_M * z / (USSA76_R0_M + z);
        let mut layer = USSA76_LAYERS[0];
        for l in USSA76_LAYERS {
            if h >= l.0 {
                layer = l;
            }
        }
        let (hb, tb, lapse, pb) = layer;
        let gmr = USSA76_G0 * USSA76_M0_KG_MOL / USSA76_R_STAR;
        let t = tb + lapse * (h - hb);
        let p = if lapse == 0.0 {
            pb * (-gmr * (h - hb) / tb).exp()
        } else {
            pb * (tb / t).powf(gmr / lapse)
        };
        p * USSA76_M0_KG_MOL / (USSA76_R_STAR * t)
    } else {
        let h_km = alt_m / 1e3;
        let mut row = VALLADO_8_4[0];
        for r in VALLADO_8_4 {
            if h_km >= r.0 {
                row = r;
            }
        }
        let (h0, rho0, scale) = row;
        rho0 * (-(h_km - h0) / scale).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ussa76_reproduces_its_table() {
        // USSA76 Table I (geometric altitude, density): 0 km 1.2250, 11 km 0.36391,
        // 20 km 8.8910e-2, 50 km 1.0269e-3, 80 km 1.8458e-5.
        for (z, rho) in [
            (0.0, 1.2250),
            (11_000.0, 0.363_91),
            (20_000.0, 8.8910e-2),
            (50_000.0, 1.0269e-3),
            (80_000.0, 1.8458e-5),
        ] {
            let r = density_kg_m3(z);
            // 0.5 %: the table's printed digits and the mean molecular weight taken constant.
            assert!((r / rho - 1.0).abs() < 5e-3, "{z}: {r} vs {rho}");
        }
    }

    #[test]
    fn exponential_table_and_handover() {
        assert!((density_kg_m3(120.0e3) / 2.438e-8 - 1.0).abs() < 1e-12);
        assert!((density_kg_m3(800.0e3) / 1.170e-14 - 1.0).abs() < 1e-12);
        // Continuity at 86 km within the 3 % the two sources differ by there.
        let below = density_kg_m3(ATMOSPHERE_HANDOVER_M - 1.0);
        let above = density_kg_m3(ATMOSPHERE_HANDOVER_M + 1.0);
        assert!((above / below - 1.0).abs() < 0.04, "{below} {above}");
        // Monotonic decrease 0-1000 km.
        let mut prev = f64::INFINITY;
        for k in 0..=1000 {
            let d = density_kg_m3(f64::from(k) * 1e3);
            assert!(d < prev, "{k} km");
            prev = d;
        }
    }

    #[test]
    fn geodetic_round_trip() {
        for lat_deg in [-90.0, -52.0, -10.0, 0.0, 45.0, 89.0] {
            for alt in [0.0, 120e3, 800e3] {
                let g = Geodetic {
                    lat_rad: f64::to_radians(lat_deg),
                    lon_rad: -2.2,
                    alt_m: alt,
                };
                let back = geodetic_from_ecef(&ecef_from_geodetic(&g));
                assert!((back.lat_rad - g.lat_rad).abs() < 1e-11, "{lat_deg} {alt}");
                assert!((back.alt_m - alt).abs() < 1e-4, "{lat_deg} {alt}");
            }
        }
        let r = Vector3::new(7e6, 1e6, -3e6);
        assert!((ecef_to_eci(&eci_to_ecef(&r, 0.7), 0.7) - r).norm() < 1e-6);
    }
}
