//! The flight program's acceptance of a parameter table (DESIGN §1, §10): the one check every
//! user of the table shares ([`ParamTable::check`], declared once in `interfaces`), which the
//! bench also runs before it starts anything, and no new table once in flight.

use interfaces::{ParamError, ParamField};

/// The refusal of a table uploaded after stand-off.
pub const IN_FLIGHT_REFUSAL: ParamError = ParamError {
    field: ParamField::UploadInFlight,
    value: 1.0,
    min: 0.0,
    max: 0.0,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::nominal_params;
    use interfaces::ParamTable;

    fn validate(p: &ParamTable) -> Result<(), ParamError> {
        p.check()
    }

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
