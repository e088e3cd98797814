//! The flight program's own consistency checks of the parameter table, on top of
//! [`ParamTable::check`] (DESIGN §1, STYLE 12): what this implementation needs beyond the
//! ranges every user of the table shares.

use interfaces::{ParamError, ParamField, ParamTable};

use crate::reference::state;

/// Shortest and longest guidance cycle the executive accepts, s.
pub const GUIDANCE_PERIOD_RANGE_S: (f64, f64) = (0.1, 10.0);
/// Longest time inputs may be held before the flight program degrades, s.
pub const MAX_HOLD_S: f64 = 1.0;
/// Shortest ignition timeout, in minor cycles (the thrust must be confirmed on
/// [`crate::flight_manager::IGNITION_CONFIRM_CYCLES`] consecutive cycles).
pub const MIN_IGNITION_TIMEOUT_CYCLES: f64 = 4.0;

/// The refusal of a table uploaded after stand-off: no ignition time is acceptable then.
pub const IN_FLIGHT_REFUSAL: ParamError = ParamError {
    field: ParamField::IgnitionTime,
    min: f64::INFINITY,
    max: f64::INFINITY,
};

fn refuse(field: ParamField, min: f64, max: f64) -> ParamError {
    ParamError { field, min, max }
}

/// Everything [`ParamTable::check`] checks, then this flight program's own rules.
pub fn validate(p: &ParamTable) -> Result<(), ParamError> {
    p.check()?;
    let dt = p.minor_cycle_s;
    let (lo, hi) = GUIDANCE_PERIOD_RANGE_S;
    let div = f64::from(p.guidance_divider);
    let div_min = libm::ceil(lo / dt);
    let div_max = libm::floor(hi / dt);
    if !(div >= div_min && div <= div_max) {
        return Err(refuse(ParamField::GuidanceDivider, div_min, div_max));
    }
    let stale_max = libm::floor(MAX_HOLD_S / dt);
    if f64::from(p.max_stale_cycles) > stale_max {
        return Err(refuse(ParamField::MaxStaleCycles, 1.0, stale_max));
    }
    let timeout_min = MIN_IGNITION_TIMEOUT_CYCLES * dt;
    if p.ignition_timeout_s < timeout_min {
        return Err(refuse(ParamField::IgnitionTimeout, timeout_min, 60.0));
    }
    // The debris attitude is not measured: a gain on it would be silently dropped.
    for (field, k) in [
        (ParamField::TvcGainBaseline, &p.tvc_gain_baseline),
        (ParamField::TvcGainPaper, &p.tvc_gain_paper),
    ] {
        if k[state::ALPHA] != 0.0 || k[state::ALPHA_DOT] != 0.0 {
            return Err(refuse(field, 0.0, 0.0));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::nominal_params;

    #[test]
    fn nominal_passes_and_each_rule_refuses() {
        assert_eq!(validate(&nominal_params()), Ok(()));
        let mut p = nominal_params();
        p.guidance_divider = 2;
        assert_eq!(validate(&p).unwrap_err().field, ParamField::GuidanceDivider);
        let mut p = nominal_params();
        p.max_stale_cycles = 100;
        assert_eq!(validate(&p).unwrap_err().field, ParamField::MaxStaleCycles);
        let mut p = nominal_params();
        p.ignition_timeout_s = 0.05 + 0.01;
        assert_eq!(validate(&p).unwrap_err().field, ParamField::IgnitionTimeout);
        let mut p = nominal_params();
        p.tvc_gain_paper[3] = 0.1;
        assert_eq!(validate(&p).unwrap_err().field, ParamField::TvcGainPaper);
        let mut p = nominal_params();
        p.minor_cycle_s = f64::NAN;
        assert_eq!(validate(&p).unwrap_err().field, ParamField::MinorCycle);
    }

    #[test]
    fn accel_bias_fields_are_ranged_and_zero_is_the_six_state_filter() {
        let mut p = nominal_params();
        p.nav_accel_bias_sigma_mps2 = -1.0e-4;
        assert_eq!(
            validate(&p).unwrap_err().field,
            ParamField::NavAccelBiasSigma
        );
        let mut p = nominal_params();
        p.nav_accel_bias_walk_mps2_per_sqrt_s = f64::NAN;
        assert_eq!(
            validate(&p).unwrap_err().field,
            ParamField::NavAccelBiasWalk
        );
        let mut p = nominal_params();
        p.nav_accel_bias_walk_mps2_per_sqrt_s = 2.0e-3;
        assert_eq!(
            validate(&p).unwrap_err().field,
            ParamField::NavAccelBiasWalk
        );
        let mut p = nominal_params();
        p.nav_accel_bias_sigma_mps2 = 0.0;
        p.nav_accel_bias_walk_mps2_per_sqrt_s = 0.0;
        assert_eq!(validate(&p), Ok(()));
    }
}
