//! Ground design of the aim point (§5.4, DESIGN §8, `plant aim-point`): where both GNCs put
//! the footprint, and the planned delta-v that puts it there.
//!
//! The aim is the centre of the admissible window: the midpoint of the AVUM's and the
//! debris' impacts at the window's central latitude, which leaves the footprint the same room
//! on both sides (on a near-polar track the window's along-track length is the same anywhere,
//! so the centre is where it is widest around the footprint). The planned delta-v
//! (`fsw.cutoff_delta_v_mps`: the baseline's cut-off, "the predicted DV computed on ground"
//! of §5.4, the IIP ignition's impulse and the centre of the IIP correction's design box) is
//! the one whose de-orbit lands that midpoint there: the ground boost of
//! [`crate::ground::deorbit`] (0.4 s of cut-off from the SIL run) to the cut-off, each body's
//! arc by the bench's re-entry propagation, the delta-v found by bisection (the impacts move
//! uprange monotonically with it). The paper's IIP cut-off aims on board at the same
//! latitude with its own IIPs (`fsw.iip_cutoff = "aim"`); without the debris' IIP it aims the
//! AVUM's at the latitude plus the AVUM's offset from the midpoint at the designed cut-off.

use std::path::{Path, PathBuf};

use crate::ground::deorbit::{Case, cutoff};
use crate::scenario::Scenario;
use crate::sim::dynamics::world::G0_MPS2;
use crate::sim::reentry::{ReentryConfig, ReentryError, impact_report, propagate};

/// Bisection steps: the bracket of a few hundred m/s halved to well under 1e-6 m/s.
const BISECTION_STEPS: u32 = 60;

/// The designed aim.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AimPoint {
    /// Latitude the midpoint of both impacts is aimed at, deg: `fsw.iip_aim_lat_deg`.
    pub aim_lat_deg: f64,
    /// Planned delta-v that lands the midpoint there, m/s: `fsw.cutoff_delta_v_mps`.
    pub delta_v_mps: f64,
    /// AVUM's impact latitude minus the midpoint's at that delta-v, deg:
    /// `fsw.iip_aim_avum_offset_deg`.
    pub avum_offset_deg: f64,
    /// Impact latitudes at that delta-v, deg: AVUM, debris.
    pub impacts_lat_deg: (f64, f64),
    /// Propellant that delta-v burns, kg, of the AVUM's `avum.propellant_kg`.
    pub propellant_kg: f64,
}

/// The impact latitudes of both bodies after a ground de-orbit of `delta_v_mps`, deg; `None`
/// when a body does not come down (too little delta-v).
fn impacts_lat_deg(s: &Scenario, delta_v_mps: f64) -> Result<Option<(f64, f64)>, String> {
    let case = Case {
        dv_scale: delta_v_mps / s.fsw.cutoff_delta_v_mps,
        ..Case::NOMINAL
    };
    let c = cutoff(s, &case).ok_or("the ground de-orbit is degenerate")?;
    let era = s.reentry.earth_rotation_angle_t0_deg.to_radians();
    let window = (s.fsw.iip_lat_min_deg, s.fsw.iip_lat_max_deg);
    let mut lat = [0.0; 2];
    for (out, (state, bc)) in lat
        .iter_mut()
        .zip([(c.avum, c.avum_bc_kg_m2), (c.debris, c.debris_bc_kg_m2)])
    {
        let cfg = ReentryConfig::nominal(bc, s.reentry.tolerance_m, era);
        let tr = match propagate(&state, &cfg) {
            Ok(tr) => tr,
            Err(ReentryError::NoImpact) => return Ok(None),
            Err(e) => return Err(format!("the re-entry after {delta_v_mps:.1} m/s: {e}")),
        };
        *out = impact_report(&tr, &cfg, window, s.reentry.iip_pass).lat_deg;
    }
    Ok(Some((lat[0], lat[1])))
}

/// The aim of scenario `s`: see the module doc. Refused when the delta-v that centres the
/// footprint is more than the AVUM's propellant gives the stack.
pub fn aim_point(s: &Scenario) -> Result<AimPoint, String> {
    let aim_lat_deg = 0.5 * (s.fsw.iip_lat_min_deg + s.fsw.iip_lat_max_deg);
    let ve_mps = s.avum.isp_s * G0_MPS2;
    let m0_kg = s.avum.mass_kg + s.debris.mass_kg;
    let dv_max_mps = ve_mps * (m0_kg / (m0_kg - s.avum.propellant_kg)).ln();
    // Northward on the descending pass as the delta-v grows: the midpoint's distance past
    // the aim, in the direction it moves (positive once beyond).
    let sign = match s.reentry.iip_pass {
        interfaces::IipPass::Ascending => -1.0,
        _ => 1.0,
    };
    // A body that stays up is short of the aim.
    let past_aim = |dv: f64| -> Result<f64, String> {
        Ok(match impacts_lat_deg(s, dv)? {
            Some((a, d)) => sign * (0.5 * (a + d) - aim_lat_deg),
            None => f64::NEG_INFINITY,
        })
    };
    let (mut lo, mut hi) = (0.5 * s.fsw.cutoff_delta_v_mps, dv_max_mps);
    if past_aim(hi)? < 0.0 {
        return Err(format!(
            "all the propellant (avum.propellant_kg = {} kg: {dv_max_mps:.1} m/s for the \
             stack) does not bring the footprint's centre to the window's centre, {aim_lat_deg} deg",
            s.avum.propellant_kg
        ));
    }
    if past_aim(lo)? > 0.0 {
        return Err(format!(
            "half the planned delta-v ({lo:.1} m/s) already lands the footprint past the \
             window's centre, {aim_lat_deg} deg: the orbit or the ignition is far from the nominal"
        ));
    }
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if past_aim(mid)? < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let delta_v_mps = 0.5 * (lo + hi);
    let (a, d) = impacts_lat_deg(s, delta_v_mps)?
        .ok_or_else(|| format!("no impact after {delta_v_mps:.1} m/s"))?;
    Ok(AimPoint {
        aim_lat_deg,
        delta_v_mps,
        avum_offset_deg: a - 0.5 * (a + d),
        impacts_lat_deg: (a, d),
        propellant_kg: m0_kg * (1.0 - (-delta_v_mps / ve_mps).exp()),
    })
}

/// The scenario lines `--write` sets: key and line.
pub fn scenario_lines(a: &AimPoint) -> [(&'static str, String); 3] {
    const BY: &str = "`plant aim-point --write`";
    [
        (
            "fsw.cutoff_delta_v_mps",
            format!(
                "cutoff_delta_v_mps = {:.3}   # centres the footprint on the window: {BY}",
                a.delta_v_mps
            ),
        ),
        (
            "fsw.iip_aim_lat_deg",
            format!(
                "iip_aim_lat_deg = {:.6}   # the window's centre: {BY}",
                a.aim_lat_deg
            ),
        ),
        (
            "fsw.iip_aim_avum_offset_deg",
            format!(
                "iip_aim_avum_offset_deg = {:.6}   # AVUM impact from the midpoint: {BY}",
                a.avum_offset_deg
            ),
        ),
    ]
}

/// Rewrites the aim's lines of the scenario at `path` (each where the scenario sets it),
/// keeping every other line.
pub fn write_into_scenario(path: &Path, a: &AimPoint) -> Result<Vec<PathBuf>, String> {
    scenario_lines(a)
        .iter()
        .map(|(key, line)| crate::scenario::rewrite_line(path, key, line))
        .collect()
}

/// The designed values the scenario carries that differ from its design, one line each
/// (`plant/tests/designed_values.rs`); empty when it does not aim (`fsw.iip_cutoff`
/// `window_entry`).
pub fn stale_values(s: &Scenario) -> Result<Vec<String>, String> {
    if s.fsw.iip_cutoff != interfaces::IipCutoffRule::Aim {
        return Ok(Vec::new());
    }
    let a = aim_point(s)?;
    let mut stale = Vec::new();
    // Written with 3 and 6 decimals: a change to the orbit, masses, engine or window moves
    // them by far more.
    let mut check = |key: &str, written: f64, designed: f64, tol: f64| {
        if (written - designed).abs() >= tol {
            stale.push(format!("{key} = {written}, designed {designed:.6}"));
        }
    };
    check(
        "fsw.cutoff_delta_v_mps",
        s.fsw.cutoff_delta_v_mps,
        a.delta_v_mps,
        1e-3,
    );
    check(
        "fsw.iip_aim_lat_deg",
        s.fsw.iip_aim_lat_deg.unwrap_or(f64::NAN),
        a.aim_lat_deg,
        1e-5,
    );
    check(
        "fsw.iip_aim_avum_offset_deg",
        s.fsw.iip_aim_avum_offset_deg,
        a.avum_offset_deg,
        1e-4,
    );
    Ok(stale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_designed_delta_v_centres_both_impacts_on_the_window() {
        let s = crate::scenario::load_nominal();
        let a = aim_point(&s).unwrap();
        let (avum, debris) = a.impacts_lat_deg;
        // Checked again by an independent evaluation at the designed delta-v.
        let (a2, d2) = impacts_lat_deg(&s, a.delta_v_mps).unwrap().unwrap();
        assert_eq!((a2, d2), (avum, debris));
        assert!(
            (0.5 * (avum + debris) - (-47.5)).abs() < 1e-6,
            "{avum} {debris}"
        );
        // The debris lands downrange (south) of the AVUM; both well inside the window.
        assert!(debris < avum && debris > -54.0 && avum < -41.0);
        assert!((a.avum_offset_deg - 0.5 * (avum - debris)).abs() < 1e-12);
        assert!(a.propellant_kg < s.avum.propellant_kg);
        // More delta-v moves the footprint north (uprange on the descending pass).
        let (a3, _) = impacts_lat_deg(&s, a.delta_v_mps + 5.0).unwrap().unwrap();
        assert!(a3 > avum);
    }

    #[test]
    fn an_aim_beyond_the_propellant_is_refused_naming_it() {
        let mut s = crate::scenario::load_nominal();
        s.avum.propellant_kg = 500.0;
        let e = aim_point(&s).unwrap_err();
        assert!(e.contains("avum.propellant_kg = 500 kg"), "{e}");
    }
}
