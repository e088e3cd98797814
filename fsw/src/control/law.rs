//! Which control law flies in which mode, and what it falls back to (§4.4, §4.5, §5.2,
//! DESIGN §6): [`select`], the one rule, and [`step`], the control of one minor cycle that
//! applies it. Runs every minor cycle (20 ms, [`crate::schedule`]).
//!
//! The rule ([`select`]):
//! - no IRS attitude and rates this cycle: nothing fires (zero torque, zero deflection);
//! - Unarmed: nothing fires;
//! - StandOff, Tensioning, Ignition, CutOff, Coast: three-axis quaternion PD to the retrograde
//!   target (§4.5) with navigation, rate damping (attitude gain) without it;
//! - Safe: rate damping (attitude gain);
//! - Boost with its reference frame: TVC on the planar state and roll PD (§4.4, §4.5);
//!   without the reference (not captured): rate damping (roll gain), no deflection;
//! - the tether angle `theta` is measured when the debris track (probe) and the AVUM
//!   estimate (navigation) are both valid: it is the direction between the two;
//! - the paper's gains (§5.2, §6.3) fly when the paper's guidance is selected and `theta` is
//!   measured; otherwise the baseline gains (§4.4), which need no `theta`. The paper's law on
//!   an unmeasured `theta` would fly a loop nobody designed (its `theta` gains on a zero).
//!   A paper-guidance boost on the baseline gains raises `BASELINE_FALLBACK`.
//!
//! Inputs: IRS attitude (body to ECI) and body rates (rad/s); navigated AVUM and debris
//! position and velocity (ECI, m and m/s), each only when valid; the boost reference frame
//! (ECI unit vectors); the drift (m, m/s). Outputs: TVC deflection commands per channel
//! (rad), RACS on-times per thruster (s from the cycle start), the planar state (m, rad, m/s,
//! rad/s) and roll error (rad) for the telemetry.

use interfaces::{FlightMode, GuidanceMode, ParamTable, RACS_THRUSTERS};

use crate::control::pwm::{PwmConfig, modulate};
use crate::control::racs::{rate_damping, retrograde_target, roll_pd, three_axis};
use crate::control::tvc::{TvcConfig, TvcLaw};
use crate::math::{Quat, Vec3};
use crate::navigation::drift::Drift;
use crate::reference::{Measurement, PlanarState, RefFrame};

/// The RACS law of one cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RacsLaw {
    /// No torque.
    Off,
    /// Quaternion-feedback PD on three axes to the retrograde target (§4.5).
    ThreeAxis,
    /// Roll PD about the boost reference (§4.5).
    RollPd,
    /// Rate damping with the three-axis derivative gain `racs_att_kd_nm_s_per_rad`.
    DampAttitude,
    /// Rate damping with the roll derivative gain `racs_roll_kd_nm_s_per_rad`.
    DampRoll,
}

/// The TVC gain set of one cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TvcGains {
    /// `tvc_gain_baseline` (§4.4): attitude and drift feedback.
    Baseline,
    /// `tvc_gain_paper` (§5.2, §6.3): adds the tether angle `theta`.
    Paper,
}

/// What is usable this cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Available {
    /// IRS attitude and rates.
    pub irs: bool,
    /// AVUM navigation estimate.
    pub nav: bool,
    /// Debris track from the probe.
    pub probe: bool,
    /// Boost reference frame captured.
    pub reference: bool,
}

/// The laws [`select`] chose for one cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Selection {
    /// RACS law.
    pub racs: RacsLaw,
    /// TVC gain set; `None`: no deflection.
    pub tvc: Option<TvcGains>,
    /// Measure the tether angle `theta` from the debris and AVUM estimates.
    pub theta_measured: bool,
    /// The paper's guidance is selected but the boost flies the baseline gains.
    pub baseline_fallback: bool,
}

/// The rule of the module header: laws of mode `mode` under guidance `guidance` with the
/// sources `a`.
pub const fn select(mode: FlightMode, guidance: GuidanceMode, a: Available) -> Selection {
    let boost = matches!(mode, FlightMode::Boost);
    let theta_measured = boost && a.probe && a.nav;
    let paper = matches!(guidance, GuidanceMode::Paper);
    let gains = if paper && theta_measured {
        TvcGains::Paper
    } else {
        TvcGains::Baseline
    };
    let (racs, tvc) = if !a.irs {
        (RacsLaw::Off, None)
    } else {
        match mode {
            FlightMode::Unarmed => (RacsLaw::Off, None),
            FlightMode::StandOff
            | FlightMode::Tensioning
            | FlightMode::Ignition
            | FlightMode::CutOff
            | FlightMode::Coast => {
                if a.nav {
                    (RacsLaw::ThreeAxis, None)
                } else {
                    (RacsLaw::DampAttitude, None)
                }
            }
            FlightMode::Safe => (RacsLaw::DampAttitude, None),
            FlightMode::Boost => {
                if a.reference {
                    (RacsLaw::RollPd, Some(gains))
                } else {
                    (RacsLaw::DampRoll, None)
                }
            }
        }
    };
    Selection {
        racs,
        tvc,
        theta_measured: theta_measured && a.irs && a.reference,
        baseline_fallback: boost && paper && !theta_measured,
    }
}

/// A body's navigated position (ECI, m) and velocity (ECI, m/s).
pub type BodyState = (Vec3, Vec3);

/// The inputs of one control cycle.
#[derive(Debug, Clone, Copy)]
pub struct ControlInputs<'a> {
    /// IRS attitude (body to ECI) and body rates (rad/s), if usable this cycle.
    pub irs: Option<(&'a Quat, &'a Vec3)>,
    /// Navigated AVUM state, if navigation is valid.
    pub avum: Option<BodyState>,
    /// Navigated debris state, if the probe track is valid.
    pub debris: Option<BodyState>,
    /// Boost reference frame at this cycle, if captured.
    pub reference: Option<RefFrame>,
    /// Drift since boost start.
    pub drift: &'a Drift,
}

/// What the control of one cycle produced, for the commands and the telemetry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// TVC deflection commands `[channel y, channel z]`, rad.
    pub tvc_cmd_rad: [f64; 2],
    /// RACS on-times, s from the cycle start.
    pub racs_on_time_s: [f64; RACS_THRUSTERS],
    /// A TVC channel hit its limit.
    pub tvc_saturated: bool,
    /// Planar state (Boost) and roll error.
    pub planar: PlanarState,
}

/// The control of one minor cycle: [`select`], then the chosen laws, with the TVC
/// integrator `tvc_law`.
pub fn step(
    tvc_law: &mut TvcLaw,
    p: &ParamTable,
    sel: &Selection,
    i: &ControlInputs<'_>,
) -> ControlOutput {
    let mut out = ControlOutput::default();
    let Some((q, w)) = i.irs else {
        return out;
    };
    let torque = match sel.racs {
        RacsLaw::Off => Vec3::zeros(),
        RacsLaw::DampAttitude => rate_damping(w, p.racs_att_kd_nm_s_per_rad),
        RacsLaw::DampRoll => rate_damping(w, p.racs_roll_kd_nm_s_per_rad),
        RacsLaw::ThreeAxis => match i.avum.and_then(|(r, v)| retrograde_target(&r, &v)) {
            Some(t) => {
                let r = three_axis(
                    q,
                    w,
                    &t,
                    p.racs_att_kp_nm_per_rad,
                    p.racs_att_kd_nm_s_per_rad,
                );
                out.planar.roll_error_rad = r.roll_error_rad;
                r.torque_body_nm
            }
            // A navigated state without an orbit plane (zero velocity): no target.
            None => rate_damping(w, p.racs_att_kd_nm_s_per_rad),
        },
        RacsLaw::RollPd => {
            if let Some(frame) = i.reference {
                let tether = match (sel.theta_measured, i.debris, i.avum) {
                    (true, Some((r_d, v_d)), Some((r_a, v_a))) => Some((r_d - r_a, v_d - v_a)),
                    _ => None,
                };
                out.planar = frame.measure(&Measurement {
                    q_eci_from_body: q,
                    rate_body_rad_s: w,
                    drift: i.drift,
                    tether,
                });
            }
            roll_pd(
                out.planar.roll_error_rad,
                w,
                p.racs_roll_kp_nm_per_rad,
                p.racs_roll_kd_nm_s_per_rad,
            )
        }
    };
    if let Some(g) = sel.tvc {
        let gains = match g {
            TvcGains::Baseline => &p.tvc_gain_baseline,
            TvcGains::Paper => &p.tvc_gain_paper,
        };
        let tvc = tvc_law.step(
            &out.planar.z,
            &TvcConfig {
                gains,
                ki_per_s: p.tvc_integral_gain_per_s,
                limit_rad: p.tvc_limit_rad,
                dt_s: p.minor_cycle_s,
            },
        );
        out.tvc_cmd_rad = tvc.delta_rad;
        out.tvc_saturated = tvc.saturated;
    }
    out.racs_on_time_s = modulate(&torque, &PwmConfig::from_params(p));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODES: [FlightMode; 8] = [
        FlightMode::Unarmed,
        FlightMode::StandOff,
        FlightMode::Tensioning,
        FlightMode::Ignition,
        FlightMode::Boost,
        FlightMode::CutOff,
        FlightMode::Coast,
        FlightMode::Safe,
    ];

    /// Every mode x probe x navigation (x IRS x reference x guidance), against the rule of
    /// the module header written out case by case.
    #[test]
    fn every_case_of_the_rule() {
        let mut cases = 0;
        for mode in MODES {
            for guidance in [GuidanceMode::Baseline, GuidanceMode::Paper] {
                for bits in 0..16u8 {
                    let a = Available {
                        irs: bits & 1 != 0,
                        nav: bits & 2 != 0,
                        probe: bits & 4 != 0,
                        reference: bits & 8 != 0,
                    };
                    let s = select(mode, guidance, a);
                    let paper = guidance == GuidanceMode::Paper;
                    let boost = mode == FlightMode::Boost;
                    let ctx = (mode, guidance, a);
                    // The fallback flag: a paper boost without theta (probe or navigation lost),
                    // whatever the IRS and the reference.
                    assert_eq!(
                        s.baseline_fallback,
                        boost && paper && !(a.probe && a.nav),
                        "{ctx:?}"
                    );
                    let (racs, tvc, theta) = match mode {
                        _ if !a.irs => (RacsLaw::Off, None, false),
                        FlightMode::Unarmed => (RacsLaw::Off, None, false),
                        FlightMode::Safe => (RacsLaw::DampAttitude, None, false),
                        FlightMode::Boost if !a.reference => (RacsLaw::DampRoll, None, false),
                        FlightMode::Boost => {
                            let theta = a.probe && a.nav;
                            let gains = if paper && theta {
                                TvcGains::Paper
                            } else {
                                TvcGains::Baseline
                            };
                            (RacsLaw::RollPd, Some(gains), theta)
                        }
                        _ if a.nav => (RacsLaw::ThreeAxis, None, false),
                        _ => (RacsLaw::DampAttitude, None, false),
                    };
                    assert_eq!(s.racs, racs, "{ctx:?}");
                    assert_eq!(s.tvc, tvc, "{ctx:?}");
                    assert_eq!(s.theta_measured, theta, "{ctx:?}");
                    // The paper's gains never fly on an unmeasured theta, and fly whenever the
                    // paper's guidance has it.
                    assert_eq!(
                        s.tvc == Some(TvcGains::Paper),
                        paper && s.theta_measured,
                        "{ctx:?}"
                    );
                    cases += 1;
                }
            }
        }
        assert_eq!(cases, 8 * 2 * 16);
    }

    /// The case the two earlier copies of the rule disagreed on: a paper boost with the probe
    /// but without navigation flies the baseline gains and says so.
    #[test]
    fn paper_boost_without_navigation_flies_the_baseline() {
        let a = Available {
            irs: true,
            nav: false,
            probe: true,
            reference: true,
        };
        let s = select(FlightMode::Boost, GuidanceMode::Paper, a);
        assert_eq!(s.tvc, Some(TvcGains::Baseline));
        assert!(s.baseline_fallback && !s.theta_measured);
    }
}
