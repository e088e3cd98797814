//! The bench's rules between scenario keys, on top of each key's declared range (checked when
//! the file is read) and the flight program's check of the table (DESIGN §10). Each rule is
//! written once, here, and names the key it refuses, where it is set, and why.

use interfaces::params::{
    ENGINE_SETTLE_CYCLES, ParamSpec, THRUST_LOW_FRACTION, THRUST_LOW_PERSIST_CYCLES, scenario_spec,
};

use super::load::range_message;
use super::{GuidanceMode, IgnitionMode, IipCutoffRule, Scenario, ScenarioError, TetherModelName};

/// The declared range of `key`, `[min, max]` in its unit.
fn declared(key: &str) -> (f64, f64) {
    scenario_spec(key).map_or((f64::NAN, f64::NAN), |s| (s.min, s.max))
}

/// Refuses `key = value` unless within `[min, max]` (in the key's unit), saying why.
fn within(
    s: &Scenario,
    key: &str,
    value: f64,
    min: f64,
    max: f64,
    why: &str,
) -> Result<(), ScenarioError> {
    if value >= min && value <= max {
        return Ok(());
    }
    let unit = scenario_spec(key).map_or("", |spec: &ParamSpec| spec.unit);
    Err(s.origins.error(
        key,
        format!("{} ({why})", range_message(key, value, min, max, unit)),
    ))
}

/// Every rule between keys of `s`, first violation first.
pub fn check(s: &Scenario) -> Result<(), ScenarioError> {
    let dt = s.fsw.minor_cycle_s;
    within(
        s,
        "run.integrator_max_step_s",
        s.run.integrator_max_step_s,
        declared("run.integrator_max_step_s").0,
        dt,
        "not above the minor cycle fsw.minor_cycle_s",
    )?;
    within(
        s,
        "orbit.tether_slack_m",
        s.orbit.tether_slack_m,
        0.0,
        0.5 * s.tether.length_m,
        "at most half of tether.length_m",
    )?;
    let a = &s.avum;
    within(
        s,
        "avum.propellant_kg",
        a.propellant_kg,
        0.0,
        0.95 * a.mass_kg,
        "at most 95 % of avum.mass_kg",
    )?;
    within(
        s,
        "avum.inertia_roll_dry_kg_m2",
        a.inertia_roll_dry_kg_m2,
        declared("avum.inertia_roll_dry_kg_m2").0,
        a.inertia_roll_kg_m2,
        "not above the full value avum.inertia_roll_kg_m2",
    )?;
    within(
        s,
        "avum.inertia_pitch_dry_kg_m2",
        a.inertia_pitch_dry_kg_m2,
        declared("avum.inertia_pitch_dry_kg_m2").0,
        a.inertia_pitch_kg_m2,
        "not above the full value avum.inertia_pitch_kg_m2",
    )?;
    // The flight program's thrust-loss monitor looks after ENGINE_SETTLE_CYCLES of boost and
    // declares a loss once the chamber stays below THRUST_LOW_FRACTION for
    // THRUST_LOW_PERSIST_CYCLES: the first-order build-up, from its start (the earliest the
    // boost can be confirmed), must reach that fraction within those cycles.
    let monitor_s = f64::from(ENGINE_SETTLE_CYCLES + THRUST_LOW_PERSIST_CYCLES) * dt;
    let rise_max_s = monitor_s / -(1.0 - THRUST_LOW_FRACTION).ln();
    within(
        s,
        "avum.engine_rise_time_s",
        a.engine_rise_time_s,
        declared("avum.engine_rise_time_s").0,
        rise_max_s,
        &format!(
            "the flight program's thrust-loss monitor wants {:.0} % of the thrust {monitor_s} s \
             into the boost ({} cycles of fsw.minor_cycle_s = {dt} s): a slower build-up \
             ends the flight as an engine fault",
            100.0 * THRUST_LOW_FRACTION,
            ENGINE_SETTLE_CYCLES + THRUST_LOW_PERSIST_CYCLES
        ),
    )?;
    within(
        s,
        "debris.slosh_liquid_kg",
        s.debris.slosh_liquid_kg,
        0.0,
        0.5 * s.debris.mass_kg,
        "at most half of debris.mass_kg",
    )?;
    let half_stroke = 0.5 * s.tvc.limit_rad;
    for (key, offset) in [
        ("tvc.null_offset_y_rad", s.tvc.null_offset_y_rad),
        ("tvc.null_offset_z_rad", s.tvc.null_offset_z_rad),
    ] {
        within(
            s,
            key,
            offset,
            -half_stroke,
            half_stroke,
            "within half of tvc.limit_rad, so the nozzle keeps authority both ways",
        )?;
    }
    if s.tether.model == TetherModelName::Lumped {
        within(
            s,
            "tether.beads",
            f64::from(s.tether.beads),
            1.0,
            declared("tether.beads").1,
            "the lumped model needs at least one bead",
        )?;
    }
    for key in ["sensors.gnss_period_s", "sensors.probe_period_s"] {
        let period_s = if key == "sensors.gnss_period_s" {
            s.sensors.gnss_period_s
        } else {
            s.sensors.probe_period_s
        };
        within(
            s,
            key,
            period_s,
            dt,
            60.0,
            "not below the minor cycle fsw.minor_cycle_s",
        )?;
    }
    if s.fsw.ignition == IgnitionMode::Iip && s.fsw.ignition_iip_lat_deg.is_none() {
        return Err(s.origins.error(
            "fsw.ignition",
            "fsw.ignition = \"iip\" needs fsw.ignition_iip_lat_deg, the IIP latitude of the \
             planned boost at the nominal ignition (printed by `plant ignition-target`)"
                .into(),
        ));
    }
    if s.fsw.iip_cutoff == IipCutoffRule::Aim && s.fsw.iip_aim_lat_deg.is_none() {
        return Err(s.origins.error(
            "fsw.iip_cutoff",
            "fsw.iip_cutoff = \"aim\" needs fsw.iip_aim_lat_deg, the latitude the midpoint of \
             both bodies' IIPs is aimed at (written by `plant aim-point --write`)"
                .into(),
        ));
    }
    if s.fsw.guidance == GuidanceMode::Paper && s.iip_table.is_none() {
        return Err(s.origins.error(
            "fsw.guidance",
            "fsw.guidance = \"paper\" cuts off on the IIP and needs its atmospheric correction: \
             set reentry.iip_table_file (written by `plant iip-table`)"
                .into(),
        ));
    }
    Ok(())
}
