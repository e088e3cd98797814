//! `plant iip-check SCENARIO` (§5.4): the flight's IIP at the cut-off against the bench's
//! propagated impact over a sweep of orbit phase, cut-off delta-v and ballistic coefficient.
//!
//! Each case is flown on the ground to its cut-off ([`crate::ground::deorbit`]); there the
//! flight's own function ([`fsw::iip::predict`], the scenario's correction table and the case's
//! ballistic coefficient, the AVUM's state with its tail-off increment) is evaluated and set
//! against the bench's re-entry propagation ([`crate::sim::reentry`]) of the same state.

use crate::ground::deorbit::{Case, cutoff};
use crate::scenario::Scenario;
use crate::sim::reentry::{ReentryConfig, impact_report, propagate, surface_distance_m};

/// Orbit phase offsets of the sweep, deg.
pub const PHASES_DEG: [f64; 3] = [-2.0, 0.0, 2.0];
/// Cut-off delta-v factors of the sweep.
pub const DV_SCALES: [f64; 3] = [0.95, 1.0, 1.05];
/// Ballistic coefficient factors of the sweep (both bodies).
pub const BC_SCALES: [f64; 3] = [0.8, 1.0, 1.2];

/// One case's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckRow {
    /// The case.
    pub case: Case,
    /// AVUM: IIP at the cut-off to the propagated impact, km (`None`: no IIP or no impact).
    pub avum_km: Option<f64>,
    /// Debris: the same, km.
    pub debris_km: Option<f64>,
    /// AVUM impact, geodetic latitude and longitude, deg.
    pub avum_impact_deg: Option<(f64, f64)>,
}

/// The sweep of scenario `s`: every combination of [`PHASES_DEG`], [`DV_SCALES`] and
/// [`BC_SCALES`].
pub fn sweep(s: &Scenario) -> Vec<CheckRow> {
    let p = s.param_table();
    let era = s.reentry.earth_rotation_angle_t0_deg.to_radians();
    let mut rows = Vec::new();
    for &phase_deg in &PHASES_DEG {
        for &dv_scale in &DV_SCALES {
            for &bc_scale in &BC_SCALES {
                let case = Case {
                    phase_deg,
                    dv_scale,
                    bc_scale,
                    ..Case::NOMINAL
                };
                let mut row = CheckRow {
                    case,
                    avum_km: None,
                    debris_km: None,
                    avum_impact_deg: None,
                };
                if let Some(c) = cutoff(s, &case) {
                    for (k, (state, bc)) in
                        [(c.avum, c.avum_bc_kg_m2), (c.debris, c.debris_bc_kg_m2)]
                            .into_iter()
                            .enumerate()
                    {
                        let iip = fsw::iip::predict(
                            &state.pos_eci_m,
                            &state.vel_eci_mps,
                            state.t_s,
                            &fsw::iip::IipConfig {
                                table: &p.iip_table,
                                entry_alt_m: p.iip_entry_altitude_m,
                                era_t0_rad: p.earth_rotation_angle_t0_rad,
                                ballistic_coeff_kg_m2: bc,
                            },
                        );
                        let cfg = ReentryConfig {
                            drag: s.reentry.drag,
                            density_scale: s.reentry.density_scale,
                            ..ReentryConfig::nominal(bc, s.reentry.tolerance_m, era)
                        };
                        let Ok(tr) = propagate(&state, &cfg) else {
                            continue;
                        };
                        let imp = impact_report(&tr, &cfg, (-90.0, 90.0), s.reentry.iip_pass);
                        let km = iip.ok().map(|i| {
                            surface_distance_m(
                                i.lat_rad.to_degrees(),
                                i.lon_rad.to_degrees(),
                                imp.lat_deg,
                                imp.lon_deg,
                            ) / 1e3
                        });
                        if k == 0 {
                            row.avum_km = km;
                            row.avum_impact_deg = Some((imp.lat_deg, imp.lon_deg));
                        } else {
                            row.debris_km = km;
                        }
                    }
                }
                rows.push(row);
            }
        }
    }
    rows
}

/// The worst error of a sweep, km (infinite if a case has no IIP or no impact).
pub fn worst_km(rows: &[CheckRow]) -> f64 {
    rows.iter()
        .flat_map(|r| [r.avum_km, r.debris_km])
        .map(|e| e.unwrap_or(f64::INFINITY))
        .fold(0.0, f64::max)
}
