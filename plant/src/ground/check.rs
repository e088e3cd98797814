//! `plant check` (DESIGN §10, §2): what a GNC engineer wants to know of a scenario before
//! flying it: masses, the planned boost, the modes and the integration step of the step rule
//! ([`crate::scenario::step_rule`]).

use crate::scenario::step_rule::{
    ACCURACY_LIMIT, RK4_STABILITY_LIMIT, StabilityError, bead_chain_modes, epsilon,
    pendulum_freq_rad_s, stability,
};
use crate::scenario::{GuidanceName, IgnitionName, Scenario, TetherModelName};
use crate::sim::dynamics::world::G0_MPS2;

/// The planned boost of `s`, by the rocket equation on AVUM and the debris together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoostPlan {
    /// Effective exhaust velocity `Isp g0`, m/s.
    pub exhaust_velocity_mps: f64,
    /// Delta-v the usable propellant gives AVUM and the debris, m/s.
    pub capacity_mps: f64,
    /// Planned delta-v (`fsw.cutoff_delta_v_mps`), m/s.
    pub planned_mps: f64,
    /// Propellant the planned delta-v burns, kg.
    pub propellant_kg: f64,
    /// Boost duration to the planned delta-v, the build-up's lag included, s.
    pub duration_s: f64,
    /// Planned ignition time, s.
    pub ignition_s: f64,
    /// Expected delta-v cut-off time, s.
    pub cutoff_s: f64,
}

/// The planned boost of `s` (the delta-v cut-off: the baseline's, and the paper guidance's
/// fallback; the paper's IIP cut-off comes near it by design).
pub fn boost_plan(s: &Scenario) -> BoostPlan {
    let p = s.plant_params();
    let c = p.isp_s * G0_MPS2;
    let m0 = p.avum_mass_kg + p.debris_mass_kg;
    let usable = p.avum_mass_kg - p.avum_dry_mass_kg;
    let planned = s.fsw.cutoff_delta_v_mps;
    let propellant_kg = m0 * -(-planned / c).exp_m1();
    // Full thrust burns it in m c / F; the build-up loses F tau of impulse, made up at the end.
    let duration_s = propellant_kg * c / p.thrust_n + p.engine_rise_time_s;
    BoostPlan {
        exhaust_velocity_mps: c,
        capacity_mps: c * (m0 / (m0 - usable)).ln(),
        planned_mps: planned,
        propellant_kg,
        duration_s,
        ignition_s: s.fsw.ignition_time_s,
        cutoff_s: s.fsw.ignition_time_s + duration_s,
    }
}

/// The text `plant check` prints for a valid scenario `s` (read from `name`), or the stability
/// rule's refusal.
pub fn report(s: &Scenario, name: &str) -> Result<String, StabilityError> {
    use std::fmt::Write;
    let st = stability(s)?;
    let p = s.plant_params();
    let mut o = String::new();
    let (m1, m1_dry, m2) = (p.avum_mass_kg, p.avum_dry_mass_kg, p.debris_mass_kg);
    let (e_ign, e_dry) = (epsilon(m1, m2), epsilon(m1_dry, m2));
    let f = p.thrust_n;
    // Writing into a String cannot fail.
    let mut line = |text: String| {
        let _ = writeln!(o, "{text}");
    };
    line(format!("plant check: {name} is valid"));
    line("masses".into());
    line(format!("  AVUM wet mass = {m1:.1} kg"));
    line(format!(
        "  AVUM dry mass = {m1_dry:.1} kg (usable propellant {:.1} kg)",
        m1 - m1_dry
    ));
    line(format!("  debris mass = {m2:.1} kg"));
    line(format!("  eps = m2/(m1+m2) at ignition = {e_ign:.4}"));
    line(format!("  eps = m2/(m1+m2) at depletion = {e_dry:.4}"));
    line(format!(
        "pendulum modes (Eq. 6-7, thrust {f:.1} N, l1 {:.3} m -> {:.3} m, l2 {:.3} m)",
        p.pivot_arm_m, p.pivot_arm_dry_m, p.debris_attach_arm_m
    ));
    let w1 = pendulum_freq_rad_s(f, e_ign, p.pivot_arm_m, p.avum_inertia_kg_m2[1]);
    let w1d = pendulum_freq_rad_s(f, e_dry, p.pivot_arm_dry_m, p.avum_dry_inertia_kg_m2[1]);
    let w2 = pendulum_freq_rad_s(f, e_ign, p.debris_attach_arm_m, p.debris_inertia_kg_m2[1]);
    let w2d = pendulum_freq_rad_s(f, e_dry, p.debris_attach_arm_m, p.debris_inertia_kg_m2[1]);
    line(format!(
        "  w1 at ignition = {w1:.4} rad/s (J1 {:.1} kg m^2)",
        p.avum_inertia_kg_m2[1]
    ));
    line(format!(
        "  w1 at depletion = {w1d:.4} rad/s (J1 {:.1} kg m^2)",
        p.avum_dry_inertia_kg_m2[1]
    ));
    line(format!(
        "  w2 at ignition = {w2:.4} rad/s (J2 {:.1} kg m^2)",
        p.debris_inertia_kg_m2[1]
    ));
    line(format!("  w2 at depletion = {w2d:.4} rad/s"));
    let t = &p.tether;
    line(format!(
        "tether ({}, L {} m, EA {:.4e} N: k = {:.4e} N/m, c = {:.4e} N s/m)",
        match s.tether.model {
            TetherModelName::Massless => "massless".to_string(),
            TetherModelName::Lumped => format!("lumped, {} beads", s.tether.beads),
        },
        t.length_m,
        s.tether.axial_stiffness_n,
        t.stiffness_n_per_m,
        t.damping_n_s_per_m
    ));
    for when in ["at ignition", "at depletion"] {
        if let Some(m) = st
            .modes
            .iter()
            .find(|m| m.name == format!("tether axial mode {when}"))
        {
            line(format!(
                "  axial frequency {when} = {:.4} rad/s, damping ratio {:.4}",
                m.natural_freq_rad_s, m.damping_ratio
            ));
        }
    }
    if let Some((omega, lambda)) = bead_chain_modes(t) {
        line(format!(
            "  bead chain highest mode = {omega:.4e} rad/s, damping root {lambda:.4e} 1/s, \
             bead {:.4} kg",
            t.bead_mass_kg()
        ));
    }
    line(format!(
        "  static stretch under full thrust at ignition = {:.4} m (tension {:.1} N)",
        f * e_ign / t.stiffness_n_per_m,
        f * e_ign
    ));
    line(format!(
        "integration (RK4, limit h |lambda| <= {ACCURACY_LIMIT}; unstable above {RK4_STABILITY_LIMIT})"
    ));
    line(format!(
        "  run.integrator_max_step_s = {} s, step used = {:.4e} s",
        st.max_step_s, st.step_s
    ));
    if let Some(why) = &st.step_reduced_by {
        line(format!("  step reduced: {why}"));
    }
    for m in &st.modes {
        line(format!(
            "  {}: |lambda| = {:.4} 1/s, h |lambda| = {:.4} ({} {})",
            m.name, m.eigen_magnitude_per_s, m.h_lambda, m.key, "sets it"
        ));
    }
    if let Some(m) = st.fastest() {
        line(format!(
            "  fastest mode: {} at h |lambda| = {:.4}; largest stable step (run.integrator_max_step_s) = {:.4e} s",
            m.name, m.h_lambda, st.largest_step_s
        ));
    }
    for l in &st.lags {
        line(format!(
            "  {} time constant = {} s ({}): {}",
            l.name, l.time_constant_s, l.key, l.handling
        ));
    }
    line(format!(
        "  TVC bandwidth = {:.4} rad/s ({:.3} Hz), damping {}, limits {} rad, {} rad/s",
        p.tvc_natural_freq_rad_s,
        p.tvc_natural_freq_rad_s / std::f64::consts::TAU,
        p.tvc_damping,
        p.tvc_limit_rad,
        p.tvc_rate_limit_rad_s
    ));
    let b = boost_plan(s);
    line(format!(
        "boost (rocket equation on AVUM + debris, Isp {} s: c = {:.2} m/s)",
        p.isp_s, b.exhaust_velocity_mps
    ));
    line(format!(
        "  delta-v capacity = {:.3} m/s, planned delta-v = {:.3} m/s, margin = {:.3} m/s{}",
        b.capacity_mps,
        b.planned_mps,
        b.capacity_mps - b.planned_mps,
        if b.capacity_mps < b.planned_mps {
            " (WARNING: the propellant cannot give the planned delta-v)"
        } else {
            ""
        }
    ));
    line(format!(
        "  propellant for the planned delta-v = {:.2} kg",
        b.propellant_kg
    ));
    match s.fsw.ignition {
        IgnitionName::Time => line(format!(
            "  planned ignition = {:.2} s (timed)",
            b.ignition_s
        )),
        IgnitionName::Iip => line(format!(
            "  planned ignition = {:.2} s (on the IIP: when the planned boost's IIP reaches {} \
             deg, within {} s of it)",
            b.ignition_s,
            s.fsw
                .ignition_iip_lat_deg
                .map_or("?".to_string(), |v| v.to_string()),
            s.fsw.ignition_window_s
        )),
    }
    line(format!(
        "  expected boost duration = {:.2} s (build-up lag included), boost_max_duration_s {} s",
        b.duration_s, s.fsw.boost_max_duration_s
    ));
    line(format!(
        "  expected delta-v cut-off = {:.2} s{}",
        b.cutoff_s,
        match s.fsw.guidance {
            GuidanceName::Baseline => "",
            GuidanceName::Paper => " (the paper guidance cuts off on the IIP, near it)",
        }
    ));
    let margin = s.fsw.iip_window_margin_deg;
    line(format!(
        "IIP window = [{}, {}] deg latitude, margin = {} deg (cut-off aims in [{}, {}] deg), {} pass",
        s.fsw.iip_lat_min_deg,
        s.fsw.iip_lat_max_deg,
        margin,
        s.fsw.iip_lat_min_deg + margin,
        s.fsw.iip_lat_max_deg - margin,
        format!("{:?}", s.reentry.iip_pass).to_lowercase()
    ));
    line(format!(
        "modes: guidance = {}, ignition = {}, tether tensioned by the engine (§5.3)",
        format!("{:?}", s.fsw.guidance).to_lowercase(),
        format!("{:?}", s.fsw.ignition).to_lowercase()
    ));
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nominal() -> Scenario {
        crate::scenario::load_nominal()
    }

    #[test]
    fn the_planned_boost_is_the_rocket_equations() {
        let s = nominal();
        let b = boost_plan(&s);
        let c = 315.0 * G0_MPS2;
        assert!((b.capacity_mps - c * (10_000.0_f64 / 9050.0).ln()).abs() < 1e-9);
        let prop = 10_000.0 * (1.0 - (-s.fsw.cutoff_delta_v_mps / c).exp());
        assert!((b.propellant_kg - prop).abs() < 1e-9);
        assert!((b.cutoff_s - (10.0 + prop * c / 2400.0 + 0.3)).abs() < 1e-9);
    }
}
