//! Initial state of a scenario: both bodies on the same circular orbit, the debris ahead of AVUM
//! along the track with the tether between them (DESIGN §4, §8).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::scenario::Scenario;
use crate::sim::dynamics::gravity::{MU_M3_S2, RE_M};
use crate::sim::dynamics::{BodyInit, World};

/// Position and velocity on a circular orbit of radius `radius_m`, ECI.
pub fn circular_orbit(
    radius_m: f64,
    inclination_rad: f64,
    raan_rad: f64,
    arg_latitude_rad: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let (so, co) = raan_rad.sin_cos();
    let (si, ci) = inclination_rad.sin_cos();
    let (su, cu) = arg_latitude_rad.sin_cos();
    let r = radius_m * Vector3::new(co * cu - so * su * ci, so * cu + co * su * ci, su * si);
    let v = (MU_M3_S2 / radius_m).sqrt()
        * Vector3::new(-co * su - so * cu * ci, -so * su + co * cu * ci, cu * si);
    (r, v)
}

/// Attitude with body x against the velocity (retrograde) and body z along the orbit normal.
pub fn retrograde_attitude(
    pos_eci_m: &Vector3<f64>,
    vel_eci_mps: &Vector3<f64>,
) -> UnitQuaternion<f64> {
    let x = -vel_eci_mps.normalize();
    let z = pos_eci_m.cross(vel_eci_mps).normalize();
    let y = z.cross(&x);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[x, y, z],
    )))
}

/// The world at t = 0 for `scenario`.
pub fn initial_world(scenario: &Scenario) -> World {
    let params = scenario.plant_params();
    let o = &scenario.orbit;
    let radius_m = RE_M + o.altitude_m;
    let (inc, raan, u) = (
        o.inclination_deg.to_radians(),
        o.raan_deg.to_radians(),
        o.arg_latitude_deg.to_radians(),
    );
    let (r_a, v_a) = circular_orbit(radius_m, inc, raan, u);
    let gap_m = scenario.tether.length_m - o.tether_slack_m;
    // Centre-to-centre arc: pivot arm, attachment gap and debris arm are all along the track.
    let arc_m = scenario.avum.pivot_arm_m + gap_m + scenario.debris.attach_arm_m;
    let (r_d, v_d) = circular_orbit(radius_m, inc, raan, u + arc_m / radius_m);
    let tumble_axis = Vector3::new(0.0, 0.6, 0.8);
    let avum = BodyInit {
        pos_eci_m: r_a,
        vel_eci_mps: v_a,
        q_eci_from_body: retrograde_attitude(&r_a, &v_a),
        rate_body_rad_s: Vector3::zeros(),
    };
    let debris = BodyInit {
        pos_eci_m: r_d,
        vel_eci_mps: v_d,
        q_eci_from_body: retrograde_attitude(&r_d, &v_d),
        rate_body_rad_s: tumble_axis * scenario.debris.tumble_rate_deg_s.to_radians(),
    };
    World::new(params, avum, debris, scenario.run.integrator_max_step_s)
}
