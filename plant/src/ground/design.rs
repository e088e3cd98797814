//! The link between the ground analysis and the flight: the scenario's planar-model parameters,
//! the flight gain designed from them, and the check that a run flies what was designed (DESIGN §7).

use std::path::Path;

use interfaces::TVC_GAIN_LEN;

use crate::ground::analysis::{self, AnalysisError, LqrWeights, PlanarModelParams};
use crate::scenario::Scenario;

/// Relative difference above which flown and designed gains are said not to match.
pub const GAIN_MATCH_TOLERANCE: f64 = 1e-6;

/// Planar-model parameters (§6.2) of the scenario at tether tension, before the boost.
pub fn planar_params(scenario: &Scenario) -> PlanarModelParams {
    PlanarModelParams {
        thrust_n: scenario.avum.thrust_n,
        launcher_mass_kg: scenario.avum.mass_kg,
        debris_mass_kg: scenario.debris.mass_kg,
        tether_length_m: scenario.tether.length_m,
        launcher_pivot_arm_m: scenario.avum.pivot_arm_m,
        debris_attach_arm_m: scenario.debris.attach_arm_m,
        launcher_inertia_kg_m2: scenario.avum.inertia_pitch_kg_m2,
        debris_inertia_kg_m2: scenario.debris.inertia_pitch_kg_m2,
    }
}

/// LQR weights of the scenario's `[analysis]`.
pub fn lqr_weights(scenario: &Scenario) -> LqrWeights {
    LqrWeights {
        q_diag: scenario.analysis.lqr_q_diag,
        r: scenario.analysis.lqr_r,
    }
}

/// The gain the flight program flies for an LQR design: the debris attitude `alpha` is not
/// measured in flight (§5.2, §6.3: "a null gain will result"), so its two entries are zeroed.
pub fn flight_gain(lqr_gain: &[f64; TVC_GAIN_LEN]) -> [f64; TVC_GAIN_LEN] {
    let mut k = *lqr_gain;
    k[3] = 0.0;
    k[7] = 0.0;
    k
}

/// Designs the flight gain of the scenario.
pub fn designed_flight_gain(scenario: &Scenario) -> Result<[f64; TVC_GAIN_LEN], AnalysisError> {
    let design = analysis::design_lqr(&planar_params(scenario), &lqr_weights(scenario))?;
    Ok(flight_gain(&design.gain))
}

/// `None` when the scenario's `tvc_gain_paper` is the one its analysis designs, else a message.
pub fn gain_mismatch(scenario: &Scenario) -> Option<String> {
    let designed = match designed_flight_gain(scenario) {
        Ok(k) => k,
        Err(e) => return Some(format!("the analysis of this scenario fails ({e})")),
    };
    let flown = scenario.fsw.tvc_gain_paper;
    let worst = flown
        .iter()
        .zip(&designed)
        .map(|(f, d)| (f - d).abs() / d.abs().max(1e-12))
        .fold(0.0, f64::max);
    (worst > GAIN_MATCH_TOLERANCE).then(|| {
        format!(
            "fsw.tvc_gain_paper differs from the gain its [analysis] designs (worst relative \
             difference {worst:.2e}); designed: {designed:?}; run `plant analyze --write-gains`"
        )
    })
}

/// Rewrites the `fsw.tvc_gain_paper = [...]` line with `gain` in the file of the scenario at
/// `path` that sets it (see [`crate::scenario::rewrite_line`]), returning that file,
/// keeping every other line (and its comments) as it was.
pub fn write_gain_into_scenario(
    path: &Path,
    gain: &[f64; TVC_GAIN_LEN],
) -> Result<std::path::PathBuf, String> {
    let values: Vec<String> = gain.iter().map(|g| format!("{g:e}")).collect();
    let new_line = format!(
        "tvc_gain_paper = [{}]   # LQR design of [analysis] by `plant analyze --write-gains` (alpha gains zeroed: not measured)",
        values.join(", ")
    );
    crate::scenario::rewrite_line(path, "fsw.tvc_gain_paper", &new_line)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ground::analysis::linear_model::state_space;
    use crate::ground::analysis::poles::closed_loop_poles;

    use crate::scenario::load_nominal as nominal;

    #[test]
    fn a_changed_weight_is_reported_as_a_mismatch() {
        let mut s = nominal();
        s.analysis.lqr_r *= 2.0;
        assert!(gain_mismatch(&s).is_some_and(|m| m.contains("tvc_gain_paper")));
    }

    /// Zeroing the unmeasured alpha entries must not cost the design its stability: every pole
    /// with the flight gain stays in the left half plane (the debris pole, barely controllable,
    /// within 1e-5 of the axis), and the launcher and slow poles move by under 3 % of |s|
    /// from the full LQR's.
    #[test]
    fn flight_gain_without_alpha_feedback_keeps_the_lqr_poles() {
        let s = nominal();
        let ss = state_space(&planar_params(&s), 0.0).expect("model");
        let design = analysis::design_lqr(&planar_params(&s), &lqr_weights(&s)).expect("design");
        let full = closed_loop_poles(&ss.a, &ss.b, &design.gain).expect("poles");
        let flight = closed_loop_poles(&ss.a, &ss.b, &flight_gain(&design.gain)).expect("poles");
        for p in &flight {
            assert!(p.re < 1e-5, "unstable flight pole {p}");
        }
        for p in full.iter().filter(|p| p.norm() > 1e-3) {
            let nearest = flight
                .iter()
                .map(|q| (q - p).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 0.03 * p.norm(), "pole {p} moved by {nearest}");
        }
    }
}
