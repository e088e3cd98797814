//! Design of the IIP atmospheric correction (§5.4, `plant iip-table`): a least-squares fit,
//! over the campaign envelope of the scenario, of what the flight's ballistic arc misses
//! (the atmosphere, from its entry-interface crossing to the ground), measured with the
//! bench's re-entry propagation ([`crate::sim::reentry`]).
//!
//! Samples: the de-orbits of [`DESIGN_ENVELOPE`] (orbit phase, cut-off delta-v, ballistic
//! coefficient, thrust and inclination offsets, a 5-dimensional Halton sequence so the
//! design is deterministic), each flown on the ground ([`crate::ground::deorbit`]) to its
//! cut-off, both bodies. For each body: the flight's own entry point
//! ([`fsw::iip::entry_point`]) and correction variables ([`fsw::iip::correction_variables`]),
//! and the bench's impact of the same cut-off state; the target is the impact's downrange
//! and crossrange central angles in the frame of the flight's entry point and the flight time
//! from it ([`impact_from_entry`]), so that whatever the arc leaves out (the drag above the
//! entry interface, the arc's own 60 s step) is fitted too. The design box is the samples'
//! range of each variable; the terms are [`interfaces::IIP_POLY_EXPONENTS`], evaluated by
//! the flight's own [`fsw::iip::correction_terms`]; the fit is an SVD least squares.
//! A second, disjoint Halton set checks the fit ([`Design::check_km`]).

use interfaces::{IIP_POLY_TERMS, IIP_POLY_VARS, IipCorrectionTable};
use nalgebra::{DMatrix, DVector};

use crate::ground::deorbit::{Case, Cutoff, cutoff};
use crate::scenario::Scenario;
use crate::scenario::iip_table_file::{IipTableFile, table_file_text};
use crate::sim::reentry::{
    PointMass, ReentryConfig, impact_from_entry, impact_report, propagate, surface_distance_m,
};

/// Half-widths of the design envelope about the scenario's nominal: wider than the sweep it
/// is accepted on (`plant iip-check`: +-2 deg, +-5 %, +-20 %) so that no accepted case sits
/// at the edge of the fit, and thrust and inclination offsets so that the entry speed and the
/// azimuth vary independently of the flight-path angle and the latitude.
pub const DESIGN_ENVELOPE: Case = Case {
    phase_deg: 3.0,
    dv_scale: 0.08,
    bc_scale: 0.25,
    thrust_scale: 0.10,
    inclination_offset_deg: 1.0,
};
/// De-orbits sampled for the fit (two bodies each).
pub const DESIGN_CASES: usize = 240;
/// De-orbits of the check set, drawn after the design's in the same sequence, over the
/// envelope widened by [`DOMAIN_MARGIN`] so that it reaches into the margin beyond the box.
pub const CHECK_CASES: usize = 60;
/// The correction's domain beyond the design box, normalized units (`|xi_k| <= 1 + margin`,
/// [`IipCorrectionTable::domain_margin`]): 10 % of each half-width. The check set, drawn over
/// an envelope as much wider, lands in that shell and the fit holds there
/// ([`Design::check_margin_km`], written in the table's header: a few km, against the window
/// margin's 55 km, where a grazing arc's extrapolation is off by 1000 km); far beyond it (the grazing arcs
/// early in a boost, `-1/fpa` several half-widths out) the polynomials are extrapolated and
/// the flight program does not act on them.
pub const DOMAIN_MARGIN: f64 = 0.1;

/// A designed correction.
#[derive(Debug, Clone)]
pub struct Design {
    /// The table.
    pub table: IipCorrectionTable,
    /// Samples fitted (bodies with an entry and an impact).
    pub samples: usize,
    /// Largest distance between the flight's IIP with this table and the bench's impact on
    /// the design samples, km.
    pub fit_max_km: f64,
    /// Root mean square of the same, km.
    pub fit_rms_km: f64,
    /// Largest distance on the check set's samples inside the design box, km.
    pub check_km: f64,
    /// Largest distance on the check set's samples in the margin beyond the box, km.
    pub check_margin_km: f64,
    /// Check samples inside the domain, and how many of them lie beyond the box.
    pub check_in_domain: (usize, usize),
}

/// The radical inverse of `i` in base `b` (Halton).
fn halton(mut i: usize, b: usize) -> f64 {
    let (mut f, mut x) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        x += f * (i % b) as f64;
        i /= b;
    }
    x
}

/// Case `i` of the envelope's Halton sequence (index from 1).
pub fn envelope_case(i: usize) -> Case {
    envelope_case_widened(i, 1.0)
}

/// Case `i` of the Halton sequence over the envelope widened by `widen` (1: the design's).
fn envelope_case_widened(i: usize, widen: f64) -> Case {
    let e = DESIGN_ENVELOPE;
    let q = |b: usize| widen * (2.0 * halton(i, b) - 1.0);
    Case {
        phase_deg: e.phase_deg * q(2),
        dv_scale: 1.0 + e.dv_scale * q(3),
        // Log-uniform in the ballistic coefficient.
        bc_scale: (1.0 + e.bc_scale).powf(q(5)),
        thrust_scale: 1.0 + e.thrust_scale * q(7),
        inclination_offset_deg: e.inclination_offset_deg * q(11),
    }
}

/// One body of a case: the flight's variables, the target and the truth impact.
struct Sample {
    vars: [f64; IIP_POLY_VARS],
    target: (f64, f64, f64),
    state: PointMass,
    bc: f64,
    impact_deg: (f64, f64),
}

fn samples(s: &Scenario, cases: impl Iterator<Item = Case>) -> Vec<Sample> {
    let entry_alt = s.reentry.entry_altitude_m;
    let era = s.reentry.earth_rotation_angle_t0_deg.to_radians();
    let mut out = Vec::new();
    for c in cases {
        let Some(Cutoff {
            avum,
            debris,
            avum_bc_kg_m2,
            debris_bc_kg_m2,
        }) = cutoff(s, &c)
        else {
            continue;
        };
        for (state, bc) in [(avum, avum_bc_kg_m2), (debris, debris_bc_kg_m2)] {
            let Ok(ei) = fsw::iip::entry_point(&state.pos_eci_m, &state.vel_eci_mps, entry_alt)
            else {
                continue;
            };
            let Some(vars) = fsw::iip::correction_variables(&ei, bc) else {
                continue;
            };
            let cfg = ReentryConfig::nominal(bc, s.reentry.tolerance_m, era);
            let Ok(tr) = propagate(&state, &cfg) else {
                continue;
            };
            let imp = impact_report(&tr, &cfg, (-90.0, 90.0), interfaces::IipPass::Either);
            out.push(Sample {
                vars,
                target: impact_from_entry(
                    &ei.pos_eci_m,
                    &ei.vel_eci_mps,
                    state.t_s + ei.time_of_flight_s,
                    &tr.impact,
                ),
                state,
                bc,
                impact_deg: (imp.lat_deg, imp.lon_deg),
            });
        }
    }
    out
}

/// The flight's IIP of a sample with `table` against its impact, km.
fn error_km(s: &Scenario, table: &IipCorrectionTable, x: &Sample) -> f64 {
    let p = s.param_table();
    let cfg = fsw::iip::IipConfig {
        table,
        entry_alt_m: p.iip_entry_altitude_m,
        era_t0_rad: p.earth_rotation_angle_t0_rad,
        ballistic_coeff_kg_m2: x.bc,
    };
    match fsw::iip::predict(&x.state.pos_eci_m, &x.state.vel_eci_mps, x.state.t_s, &cfg) {
        Ok(i) => {
            surface_distance_m(
                i.lat_rad.to_degrees(),
                i.lon_rad.to_degrees(),
                x.impact_deg.0,
                x.impact_deg.1,
            ) / 1e3
        }
        Err(_) => f64::INFINITY,
    }
}

/// Designs the correction of scenario `s` (see the module doc). `None` if too few of the
/// envelope's de-orbits reach the ground to fit the terms.
pub fn design(s: &Scenario) -> Option<Design> {
    let fit = samples(s, (1..=DESIGN_CASES).map(envelope_case));
    if fit.len() < 2 * IIP_POLY_TERMS {
        return None;
    }
    let mut table = IipCorrectionTable::zero();
    for k in 0..IIP_POLY_VARS {
        let (lo, hi) = fit
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x.vars[k]), b.max(x.vars[k]))
            });
        table.centre[k] = 0.5 * (lo + hi);
        table.inv_half_width[k] = 1.0 / (0.5 * (hi - lo)).max(1.0e-6);
    }
    let a = DMatrix::from_fn(fit.len(), IIP_POLY_TERMS, |i, j| {
        fsw::iip::correction_terms(&table, &fit[i].vars)[j]
    });
    let svd = a.svd(true, true);
    let solve = |f: &dyn Fn(&Sample) -> f64| -> Option<[f64; IIP_POLY_TERMS]> {
        let b = DVector::from_iterator(fit.len(), fit.iter().map(f));
        let x = svd.solve(&b, 1.0e-12).ok()?;
        let mut out = [0.0; IIP_POLY_TERMS];
        out.iter_mut().zip(x.iter()).for_each(|(o, v)| *o = *v);
        Some(out)
    };
    table.downrange_rad = solve(&|x| x.target.0)?;
    table.crossrange_rad = solve(&|x| x.target.1)?;
    table.flight_time_s = solve(&|x| x.target.2)?;
    let errs: Vec<f64> = fit.iter().map(|x| error_km(s, &table, x)).collect();
    table.domain_margin = DOMAIN_MARGIN;
    let check = samples(
        s,
        (DESIGN_CASES + 1..=DESIGN_CASES + CHECK_CASES)
            .map(|i| envelope_case_widened(i, 1.0 + DOMAIN_MARGIN)),
    );
    let excursion = |x: &Sample| fsw::iip::domain_excursion(&table, &x.vars);
    let in_domain: Vec<&Sample> = check
        .iter()
        .filter(|x| excursion(x) <= DOMAIN_MARGIN)
        .collect();
    let worst_km = |beyond: bool| {
        in_domain
            .iter()
            .filter(|x| (excursion(x) > 0.0) == beyond)
            .map(|x| error_km(s, &table, x))
            .fold(0.0, f64::max)
    };
    let (check_km, check_margin_km) = (worst_km(false), worst_km(true));
    Some(Design {
        table,
        samples: fit.len(),
        fit_max_km: errs.iter().copied().fold(0.0, f64::max),
        fit_rms_km: (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt(),
        check_km,
        check_margin_km,
        check_in_domain: (
            in_domain.len(),
            in_domain.iter().filter(|x| excursion(x) > 0.0).count(),
        ),
    })
}

/// The designed table of `s` and its file's text (`source`: the scenario as named on the
/// command line, for the header).
pub fn table_file(s: &Scenario, source: &str) -> Option<(String, Design)> {
    let d = design(s)?;
    let e = DESIGN_ENVELOPE;
    let notes = [
        format!(
            "Envelope: orbit phase +-{} deg, cut-off delta-v +-{} %, ballistic coefficients x/ {}, thrust +-{} %, inclination +-{} deg;",
            e.phase_deg,
            e.dv_scale * 100.0,
            1.0 + e.bc_scale,
            e.thrust_scale * 100.0,
            e.inclination_offset_deg
        ),
        format!(
            "{DESIGN_CASES} de-orbits ({} body samples): IIP to impact max {:.3} km, rms {:.3} km; {CHECK_CASES} more (check, envelope {:.0} % wider):",
            d.samples,
            d.fit_max_km,
            d.fit_rms_km,
            DOMAIN_MARGIN * 100.0
        ),
        format!(
            "{} samples in the domain, in the box max {:.3} km, the {} in the margin (up to {:.3} of a half-width beyond) max {:.3} km.",
            d.check_in_domain.0, d.check_km, d.check_in_domain.1, DOMAIN_MARGIN, d.check_margin_km
        ),
    ];
    let text = table_file_text(&IipTableFile::from_table(&d.table), source, &notes);
    Some((text, d))
}

/// The largest difference between the corrections of tables `a` and `b` over the design
/// samples of `s`: (downrange and crossrange together, m on the mean Earth radius; flight
/// time, s).
pub fn compare_tables(s: &Scenario, a: &IipCorrectionTable, b: &IipCorrectionTable) -> (f64, f64) {
    use crate::sim::earth::MEAN_RADIUS_M as R_MEAN_M;
    let fit = samples(s, (1..=DESIGN_CASES).map(envelope_case));
    fit.iter().fold((0.0_f64, 0.0_f64), |(m, t), x| {
        let (da, ca, ta) = fsw::iip::correction(a, &x.vars);
        let (db, cb, tb) = fsw::iip::correction(b, &x.vars);
        (
            m.max((da - db).hypot(ca - cb) * R_MEAN_M),
            t.max((ta - tb).abs()),
        )
    })
}
