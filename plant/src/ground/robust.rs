//! The robustness analysis of a scenario: its model ([`RobustModel`]: the §6.2
//! parameters, the slosh pendulums of its tanks, the TVC actuator and the command delay) and the
//! laws as it flies them.

use crate::ground::analysis::robust_model::STRUCTURAL_DAMPING_RATIO;
use crate::ground::analysis::robust_model::{RobustModel, SloshPendulum};
use crate::ground::analysis::robustness::Law;
use crate::ground::design::{flight_gain, planar_params};
use crate::scenario::Scenario;
use crate::sim::slosh::SloshTank;

/// The linear pendulum of a tank holding `liquid_kg` ([`SloshTank::first_mode`]).
fn pendulum(tank: Option<SloshTank>, liquid_kg: f64) -> Option<SloshPendulum> {
    let t = tank?;
    let mode = t.first_mode(liquid_kg)?;
    Some(SloshPendulum {
        mass_kg: mode.mass_kg,
        length_m: mode.pendulum_length_m,
        arm_m: t.arm_m,
        damping_ratio: t.damping_ratio,
    })
}

/// The scenario's robustness model at tether tension (the AVUM's liquid: its usable
/// propellant). The delay is the bus delay `run.command_delay_cycles` minor cycles plus half a
/// cycle for the zero-order hold of the command.
pub fn robust_model(scenario: &Scenario) -> RobustModel {
    let dt = scenario.fsw.minor_cycle_s;
    RobustModel {
        params: planar_params(scenario),
        avum_slosh: pendulum(scenario.avum_slosh_tank(), scenario.avum.propellant_kg),
        debris_slosh: pendulum(
            scenario.debris_slosh_tank(),
            scenario.debris.slosh_liquid_kg,
        ),
        structural_damping_ratio: STRUCTURAL_DAMPING_RATIO,
        actuator_natural_freq_rad_s: scenario.tvc.natural_freq_rad_s,
        actuator_damping: scenario.tvc.damping,
        delay_s: (f64::from(scenario.run.command_delay_cycles) + 0.5) * dt,
    }
}

/// The two TVC laws as the scenario flies them: the baseline gains (§4.4) and the LQR gain of
/// `fsw.tvc_gain_paper` (its debris-attitude entries zero: not measured).
pub fn flown_laws(scenario: &Scenario) -> Vec<Law> {
    vec![
        Law {
            name: "baseline".to_string(),
            gain: scenario.baseline_gain_vector(),
        },
        Law {
            name: "LQR".to_string(),
            gain: flight_gain(&scenario.fsw.tvc_gain_paper),
        },
    ]
}
