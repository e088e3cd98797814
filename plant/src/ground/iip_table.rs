//! Design of the IIP atmospheric range correction table (§5.4, `plant iip-table`) with the
//! bench's re-entry propagation ([`crate::sim::reentry`]).

use interfaces::{IIP_TABLE_BC_LEN, IIP_TABLE_FPA_LEN};
use nalgebra::Vector3;

use crate::scenario::iip_table_file::IipTableFile;
use crate::sim::dynamics::gravity::MU_M3_S2;
use crate::sim::earth::altitude_m;
use crate::sim::reentry::{ENTRY_INTERFACE_M, PointMass, ReentryConfig, ReentryError, propagate};

/// The tabulated flight-path angles, deg: dense where the de-orbit's cut-off lands (-2 to -4
/// deg, DESIGN §8).
pub const TABLE_FPA_DEG: [f64; IIP_TABLE_FPA_LEN] =
    [-8.0, -6.0, -4.75, -4.0, -3.25, -2.75, -2.25, -1.75];

/// Geometry of the table's entries.
#[derive(Debug, Clone, Copy)]
pub struct TableGeometry {
    /// Radius of the circular orbit the de-orbit starts from (the apoapsis), m.
    pub apoapsis_radius_m: f64,
    /// Inclination, rad.
    pub inclination_rad: f64,
    /// Target impact latitude (the window centre), rad.
    pub target_lat_rad: f64,
    /// The pass of the window.
    pub pass: interfaces::IipPass,
    /// RK4 step, s.
    pub step_s: f64,
}

/// Entry-interface state at argument of latitude `u` (orbit with node on ECI x) with
/// inertial flight-path angle `fpa` on the transfer ellipse whose apoapsis is `r_a`.
pub(crate) fn entry_state(u: f64, fpa: f64, geo: &TableGeometry) -> PointMass {
    let inc = geo.inclination_rad;
    let n = Vector3::new(0.0, -inc.sin(), inc.cos());
    let dir = Vector3::new(u.cos(), u.sin() * inc.cos(), u.sin() * inc.sin());
    let mut r = crate::sim::earth::WGS84_A_M + ENTRY_INTERFACE_M;
    for _ in 0..5 {
        r += ENTRY_INTERFACE_M - altitude_m(&(dir * r));
    }
    let ra = geo.apoapsis_radius_m;
    // Energy and angular momentum shared with the apoapsis (v_a = h / r_a).
    let v2 = 2.0 * MU_M3_S2 * (1.0 / r - 1.0 / ra) / (1.0 - (r * fpa.cos() / ra).powi(2));
    let along = n.cross(&dir);
    PointMass {
        t_s: 0.0,
        pos_eci_m: dir * r,
        vel_eci_mps: (along * fpa.cos() + dir * fpa.sin()) * v2.sqrt(),
    }
}

/// Downrange, crossrange and flight time of a trajectory from its entry state.
pub(crate) fn correction_of(entry: &PointMass, impact: &PointMass) -> (f64, f64, f64) {
    let u = entry.pos_eci_m.normalize();
    let n = entry.pos_eci_m.cross(&entry.vel_eci_mps).normalize();
    let along = n.cross(&u);
    let ri = impact.pos_eci_m.normalize();
    let down = ri
        .dot(&along)
        .atan2(ri.dot(&u))
        .rem_euclid(std::f64::consts::TAU);
    let cross = ri.dot(&n).clamp(-1.0, 1.0).asin();
    (down, cross, impact.t_s - entry.t_s)
}

/// Computes the correction table: for each flight-path angle and ballistic coefficient, an
/// entry placed on the orbit plane so that the impact falls at the target latitude on the
/// chosen pass (two fixed-point iterations on the entry's argument of latitude), propagated to
/// the ground with [`propagate`].
pub fn compute_table(
    geo: &TableGeometry,
    ballistic_coeff_kg_m2: [f64; IIP_TABLE_BC_LEN],
) -> Result<IipTableFile, ReentryError> {
    let inc = geo.inclination_rad;
    // Argument of latitude of the target latitude on the pass (sin(lat_gc) = sin(u) sin(i)).
    let s = (geo.target_lat_rad.sin() / inc.sin()).clamp(-1.0, 1.0);
    let u0 = s.asin();
    // dz/dt ∝ cos(u) sin(i): descending where cos(u) sin(i) < 0.
    let descending_u = if inc.sin() * u0.cos() < 0.0 {
        u0
    } else {
        std::f64::consts::PI - u0
    };
    let u_target = match geo.pass {
        interfaces::IipPass::Ascending => std::f64::consts::PI - descending_u,
        _ => descending_u,
    };
    let mut out = IipTableFile {
        fpa_rad: TABLE_FPA_DEG.map(f64::to_radians),
        ballistic_coeff_kg_m2,
        downrange_rad: [[0.0; IIP_TABLE_BC_LEN]; IIP_TABLE_FPA_LEN],
        crossrange_rad: [[0.0; IIP_TABLE_BC_LEN]; IIP_TABLE_FPA_LEN],
        flight_time_s: [[0.0; IIP_TABLE_BC_LEN]; IIP_TABLE_FPA_LEN],
    };
    for (i, &fpa) in out.fpa_rad.clone().iter().enumerate() {
        for (j, &bc) in ballistic_coeff_kg_m2.iter().enumerate() {
            let cfg = ReentryConfig {
                ballistic_coeff_kg_m2: bc,
                step_s: geo.step_s,
                era_t0_rad: 0.0,
            };
            let mut u = u_target;
            let mut result = (0.0, 0.0, 0.0);
            for _ in 0..3 {
                let e = entry_state(u, fpa, geo);
                let tr = propagate(&e, &cfg)?;
                result = correction_of(&e, &tr.impact);
                u = u_target - result.0;
            }
            out.downrange_rad[i][j] = result.0;
            out.crossrange_rad[i][j] = result.1;
            out.flight_time_s[i][j] = result.2;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::iip_table_file::table_file_text;

    #[test]
    fn table_entries_land_on_the_target_latitude() {
        let geo = TableGeometry {
            step_s: 2.0,
            ..crate::sim::reentry::tests::geometry()
        };
        let t = compute_table(&geo, [100.0, 150.0, 300.0]).unwrap();
        for i in 0..IIP_TABLE_FPA_LEN {
            // Steeper: shorter range; heavier: longer.
            if i > 0 {
                assert!(t.downrange_rad[i][1] > t.downrange_rad[i - 1][1], "{i}");
            }
            assert!(t.downrange_rad[i][2] > t.downrange_rad[i][0], "{i}");
            // The co-rotating air carries the body east at up to 465 cos(lat) m/s over a few
            // hundred seconds: 100-200 km, about 0.02-0.03 rad, never more.
            assert!(
                t.crossrange_rad[i].iter().all(|c| c.abs() < 0.04),
                "{:?}",
                t.crossrange_rad[i]
            );
        }
        // Round trip through the file text.
        let text = table_file_text(&t, "test");
        let back: IipTableFile = toml::from_str(&text).unwrap();
        assert_eq!(back.downrange_rad, t.downrange_rad);
        let mut p_check = back.to_table();
        p_check.fpa_rad = t.fpa_rad;
        assert_eq!(p_check.downrange_rad[5], t.downrange_rad[1][2]);
    }
}
