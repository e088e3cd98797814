//! Ground design of the IIP ignition (§5.4, `plant ignition-target`): the latitude at which
//! the IIP of the planned boost, applied as an impulse, lies when the stack is at its nominal
//! ignition point.
//!
//! The flight program ignites when its own prediction of that IIP (its navigated state plus
//! `cutoff_delta_v_mps` retrograde, through its IIP function) reaches this latitude, so an
//! orbit early or late along the track ignites early or late by as much. The trigger is a
//! calibration of the flight's own function, so it is computed with it (`fsw::iip::predict`,
//! the parameter table's correction table): the scenario's initial AVUM state coasted under
//! central gravity plus J2 to `ignition_time_s`, the impulse along the boost's initial thrust
//! axis (retrograde, `fsw::reference::initial_thrust_axis`). The bench's own re-entry propagation of the same state is
//! reported beside it: the two differ by about 40 km on the nominal, because the correction
//! table is computed for the boost's footprint (entry near the window, DESIGN §8), not for
//! an impulse landing 37 deg uprange; calibrated on the bench's value, the nominal would
//! ignite 6 s early.

use std::path::Path;

use nalgebra::Vector3;

use crate::scenario::Scenario;
use crate::sim::dynamics::gravity::{GravityModel, RE_M};
use crate::sim::initial::circular_orbit;
use crate::sim::reentry::{self, PointMass, ReentryConfig, ReentryError};

/// Coast integration step, s (RK4; the coast lasts tens of seconds, error far below a metre).
const COAST_STEP_S: f64 = 1.0;

/// The designed trigger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IgnitionTarget {
    /// The AVUM's state at the nominal ignition (coast from t = 0).
    pub at_ignition: PointMass,
    /// The flight's IIP of the impulsive boost, geodetic latitude, deg:
    /// `fsw.ignition_iip_lat_deg`.
    pub iip_lat_deg: f64,
    /// Its longitude, deg.
    pub iip_lon_deg: f64,
    /// The bench's re-entry propagation of the same impulsive boost: latitude, deg.
    pub propagated_lat_deg: f64,
    /// Longitude, deg.
    pub propagated_lon_deg: f64,
}

/// Why no trigger could be designed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TargetError {
    /// The flight's IIP function found no impact of the planned boost.
    Flight(fsw::iip::IipError),
    /// The bench's re-entry propagation found none.
    Reentry(ReentryError),
}

impl std::fmt::Display for TargetError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Flight(e) => write!(f, "the flight IIP of the planned boost: {e:?}"),
            Self::Reentry(e) => write!(f, "the re-entry of the planned boost: {e}"),
        }
    }
}

pub(crate) fn coast(start: &PointMass, t_end_s: f64) -> PointMass {
    let g = GravityModel { j2: true };
    let f = |r: &Vector3<f64>, v: &Vector3<f64>| (*v, g.accel_eci_mps2(r));
    let mut s = *start;
    // Bounded: a day of coast at most (the scenario's ignition time range).
    for _ in 0..(86_400.0 / COAST_STEP_S) as u32 + 2 {
        let h = (t_end_s - s.t_s).min(COAST_STEP_S);
        if h <= 0.0 {
            break;
        }
        let (r, v) = (s.pos_eci_m, s.vel_eci_mps);
        let k1 = f(&r, &v);
        let k2 = f(&(r + k1.0 * (0.5 * h)), &(v + k1.1 * (0.5 * h)));
        let k3 = f(&(r + k2.0 * (0.5 * h)), &(v + k2.1 * (0.5 * h)));
        let k4 = f(&(r + k3.0 * h), &(v + k3.1 * h));
        s = PointMass {
            t_s: s.t_s + h,
            pos_eci_m: r + (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0) * (h / 6.0),
            vel_eci_mps: v + (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1) * (h / 6.0),
        };
    }
    s
}

/// The trigger of the scenario's nominal mission.
pub fn ignition_target(s: &Scenario) -> Result<IgnitionTarget, TargetError> {
    let o = &s.orbit;
    let (r, v) = circular_orbit(
        RE_M + o.altitude_m,
        o.inclination_deg.to_radians(),
        o.raan_deg.to_radians(),
        o.arg_latitude_deg.to_radians(),
    );
    let start = PointMass {
        t_s: 0.0,
        pos_eci_m: r,
        vel_eci_mps: v,
    };
    let at_ignition = coast(&start, s.fsw.ignition_time_s);
    // The flight's own boost axis (fsw::reference), so both sides aim the same impulse.
    let e1 = fsw::reference::initial_thrust_axis(&at_ignition.pos_eci_m, &at_ignition.vel_eci_mps)
        .map_err(|_| TargetError::Flight(fsw::iip::IipError::NonFinite))?;
    let after = PointMass {
        vel_eci_mps: at_ignition.vel_eci_mps + e1 * s.fsw.cutoff_delta_v_mps,
        ..at_ignition
    };
    let p = s.param_table();
    let flight = fsw::iip::predict(
        &after.pos_eci_m,
        &after.vel_eci_mps,
        after.t_s,
        &fsw::iip::IipConfig {
            table: &p.iip_table,
            entry_alt_m: p.iip_entry_altitude_m,
            era_t0_rad: p.earth_rotation_angle_t0_rad,
            ballistic_coeff_kg_m2: p.ballistic_coeff_avum_kg_m2,
        },
    )
    .map_err(TargetError::Flight)?;
    let cfg = ReentryConfig::nominal(
        s.reentry.avum_ballistic_coeff_kg_m2,
        s.reentry.tolerance_m,
        s.reentry.earth_rotation_angle_t0_deg.to_radians(),
    );
    let tr = reentry::propagate(&after, &cfg).map_err(TargetError::Reentry)?;
    let window = (s.fsw.iip_lat_min_deg, s.fsw.iip_lat_max_deg);
    let impact = reentry::impact_report(&tr, &cfg, window, s.reentry.iip_pass);
    Ok(IgnitionTarget {
        at_ignition,
        iip_lat_deg: flight.lat_rad.to_degrees(),
        iip_lon_deg: flight.lon_rad.to_degrees(),
        propagated_lat_deg: impact.lat_deg,
        propagated_lon_deg: impact.lon_deg,
    })
}

/// Rewrites the `ignition_iip_lat_deg = ...` line of the scenario file at `path`, keeping
/// every other line as it was.
pub fn write_target_into_scenario(path: &Path, lat_deg: f64) -> Result<std::path::PathBuf, String> {
    let new_line = format!(
        "ignition_iip_lat_deg = {lat_deg:.6}   # IIP of the planned boost at the nominal ignition: `plant ignition-target --write`"
    );
    crate::scenario::rewrite_line(path, "fsw.ignition_iip_lat_deg", &new_line)
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::scenario::load_nominal as nominal;

    #[test]
    fn coast_keeps_the_circular_radius_and_follows_the_mean_motion() {
        let s = nominal();
        let o = &s.orbit;
        let r0 = RE_M + o.altitude_m;
        let (r, v) = circular_orbit(r0, 1.7, 1.2, 0.3);
        let start = PointMass {
            t_s: 0.0,
            pos_eci_m: r,
            vel_eci_mps: v,
        };
        let end = coast(&start, 100.5);
        assert!((end.t_s - 100.5).abs() < 1e-12);
        // Angle swept: the mean motion sqrt(mu / r^3) to J2's share (1e-3 relative).
        let angle = r.angle(&end.pos_eci_m);
        let n = (crate::sim::dynamics::gravity::MU_M3_S2 / r0.powi(3)).sqrt();
        assert!((angle / (n * 100.5) - 1.0).abs() < 3e-3, "{angle}");
        assert!((end.pos_eci_m.norm() / r0 - 1.0).abs() < 1e-3);
    }

    #[test]
    fn the_trigger_moves_with_the_orbit_phase() {
        // Starting further along the orbit, the same ignition time puts the impulsive IIP
        // further along the ground track: southward on the descending pass.
        let s = nominal();
        let mut later = s.clone();
        later.orbit.arg_latitude_deg += 1.0;
        let (a, b) = (
            ignition_target(&s).unwrap(),
            ignition_target(&later).unwrap(),
        );
        let moved = b.iip_lat_deg - a.iip_lat_deg;
        assert!(moved < -0.5 && moved > -1.5, "{moved} deg");
    }
}
