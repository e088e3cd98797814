//! The ground-analysis report (DESIGN §7, paper §7.1): poles of the open loop, the baseline gains (§4.4) and the
//! LQR gain (§6.3, §7.1), margins, the comparison with the paper's §7.1 table and the mass schedule.

use core::fmt::Write as _;

use nalgebra::Complex;
use serde::Serialize;

use super::AnalysisError;
use super::eigen::{eigenvalue_backward_error, eigenvalues};
use super::linear_model::{StateSpace, state_space};
use super::nichols::LoopMargins;
use super::params::{GainVector, LqrWeights, PlanarModelParams, validate_gain};
use super::poles::{
    LabelledPole, ModeKind, closed_loop_matrix, format_pole_table, label_poles, to_pairs,
};
use super::riccati::hamiltonian_min_abs_real;
use super::schedule::{
    DEFAULT_END_MASS_FRACTION, MassPoint, design_lqr, evaluate_gain, mass_schedule, weight_matrices,
};

/// Default damping ratio added to the pendulum modes for the Nichols plots only (Fig. 2 note).
pub const DEFAULT_PLOT_DAMPING_RATIO: f64 = 0.005;

/// Name of the Riccati method, recorded in the report.
pub const RICCATI_METHOD: &str =
    "Newton-Kleinman from a Bass stabilizing gain, Kronecker/LU Lyapunov solves";

/// Options of [`analyze_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisOptions {
    /// Damping ratio added to the pendulum modes for the Nichols plots only.
    pub plot_damping_ratio: f64,
    /// Launcher masses (kg) of the mass schedule; `None`: start, middle and end of boost with the end
    /// at [`DEFAULT_END_MASS_FRACTION`] of the nominal mass. An empty list skips the schedule.
    pub schedule_masses_kg: Option<Vec<f64>>,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            plot_damping_ratio: DEFAULT_PLOT_DAMPING_RATIO,
            schedule_masses_kg: None,
        }
    }
}

/// Labelled pole sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LabelledPoleSets {
    /// Open loop.
    pub open_loop: Vec<LabelledPole>,
    /// Baseline gains (§4.4).
    pub baseline: Vec<LabelledPole>,
    /// LQR gain (§6.3).
    pub lqr: Vec<LabelledPole>,
}

/// Margins of both laws (undamped model).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginSets {
    /// Baseline gains.
    pub baseline: LoopMargins,
    /// LQR gain.
    pub lqr: LoopMargins,
}

/// Diagnostics of the Riccati solve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RiccatiDiagnostics {
    /// Method used.
    pub method: String,
    /// Newton-Kleinman iterations.
    pub newton_iterations: usize,
    /// Smallest `|Re|` of the Hamiltonian eigenvalues (1/s): distance of the problem to the axis.
    pub hamiltonian_min_abs_real: f64,
    /// Largest real part of the LQR closed-loop poles (1/s), must be < 0.
    pub lqr_spectral_abscissa: f64,
    /// Largest relative backward error of the computed poles, all three sets.
    pub max_pole_backward_error: f64,
}

/// One row of the comparison with the paper's §7.1 table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoleComparison {
    /// "open loop", "baseline" or "LQR".
    pub case: &'static str,
    /// Mode name.
    pub mode: &'static str,
    /// The paper's pole `[re, im]` (upper half plane).
    pub paper: [f64; 2],
    /// Ours, the nearest pole of the set.
    pub ours: [f64; 2],
    /// `|s_ours - s_paper| / |s_paper|` in percent (complex distance relative to the paper's
    /// magnitude, so a zero real part is compared on the same footing as the imaginary part).
    pub error_percent: f64,
}

/// The poles of the paper's §7.1 (`paper-parameters.md`, "Reproduction targets"), upper half plane.
pub const PAPER_POLES: [(&str, &str, [f64; 2]); 10] = [
    ("open loop", "launcher", [0.0, 1.0]),
    ("open loop", "debris", [0.0, 0.6]),
    ("baseline", "launcher", [-0.85, 1.58]),
    ("baseline", "debris", [0.0, 0.6]),
    ("baseline", "slow", [-0.0058, 0.0174]),
    ("baseline", "slow, unstable", [0.0028, 0.0167]),
    ("LQR", "launcher", [-0.84, 0.97]),
    ("LQR", "debris", [0.0, 0.6]),
    ("LQR", "slow", [-0.0038, 0.0033]),
    ("LQR", "slow", [-0.0045, 0.013]),
];

/// The full report; its JSON starts with the fields of DESIGN §7
/// (`open_loop`, `baseline`, `lqr`, `lqr_gain`, `riccati_residual`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalysisReport {
    /// Open-loop poles `[re, im]`.
    pub open_loop: Vec<[f64; 2]>,
    /// Closed-loop poles with the baseline gains, `[re, im]`.
    pub baseline: Vec<[f64; 2]>,
    /// Closed-loop poles with the LQR gain, `[re, im]`.
    pub lqr: Vec<[f64; 2]>,
    /// LQR gain on `z = [x, psi, theta, alpha, x', psi', theta', alpha']`, `delta = -K z`.
    pub lqr_gain: GainVector,
    /// Relative Riccati residual.
    pub riccati_residual: f64,
    /// The baseline gain analysed (same convention).
    pub baseline_gain: GainVector,
    /// Model parameters.
    pub params: PlanarModelParams,
    /// LQR weights.
    pub weights: LqrWeights,
    /// `eps` (Eq. 5).
    pub eps: f64,
    /// `w1` (Eq. 6, rad/s).
    pub launcher_frequency_rad_s: f64,
    /// `w2` (Eq. 7, rad/s).
    pub debris_frequency_rad_s: f64,
    /// Labelled poles with period and damping.
    pub modes: LabelledPoleSets,
    /// Gain and phase margins.
    pub margins: MarginSets,
    /// Riccati diagnostics.
    pub riccati: RiccatiDiagnostics,
    /// Comparison with the paper's §7.1.
    pub paper_comparison: Vec<PoleComparison>,
    /// Damping ratio added for the Nichols plots only.
    pub plot_damping_ratio: f64,
    /// The mass schedule (start, middle and end of boost by default).
    pub mass_schedule: Vec<MassPoint>,
}

/// Runs the analysis with [`AnalysisOptions::default`].
///
/// # Errors
/// [`AnalysisError::InvalidParameter`] naming a bad field, or [`AnalysisError::Numerical`].
pub fn analyze(
    params: &PlanarModelParams,
    weights: &LqrWeights,
    baseline: GainVector,
) -> Result<AnalysisReport, AnalysisError> {
    analyze_with(params, weights, baseline, &AnalysisOptions::default())
}

fn nearest(poles: &[Complex<f64>], target: [f64; 2]) -> Option<Complex<f64>> {
    let t = Complex::new(target[0], target[1]);
    poles
        .iter()
        .copied()
        .min_by(|x, y| (x - t).norm().total_cmp(&(y - t).norm()))
}

/// Compares pole sets with [`PAPER_POLES`].
#[must_use]
pub fn compare_with_paper(
    open_loop: &[Complex<f64>],
    baseline: &[Complex<f64>],
    lqr: &[Complex<f64>],
) -> Vec<PoleComparison> {
    PAPER_POLES
        .iter()
        .filter_map(|&(case, mode, paper)| {
            let set = match case {
                "open loop" => open_loop,
                "baseline" => baseline,
                _ => lqr,
            };
            let ours = nearest(set, paper)?;
            let p = Complex::new(paper[0], paper[1]);
            Some(PoleComparison {
                case,
                mode,
                paper,
                ours: [ours.re, ours.im],
                error_percent: 100.0 * (ours - p).norm() / p.norm(),
            })
        })
        .collect()
}

/// Runs the analysis: linear model (§6.2), LQR (§6.3), poles (§7.1), margins (Fig. 2), schedule.
///
/// # Errors
/// [`AnalysisError::InvalidParameter`] naming a bad field, or [`AnalysisError::Numerical`].
pub fn analyze_with(
    params: &PlanarModelParams,
    weights: &LqrWeights,
    baseline: GainVector,
    options: &AnalysisOptions,
) -> Result<AnalysisReport, AnalysisError> {
    params.validate()?;
    weights.validate()?;
    validate_gain(&baseline)?;
    let StateSpace { a, b } = state_space(params, 0.0)?;
    let design = design_lqr(params, weights)?;
    let ol = eigenvalues(&a)?;
    let a_bl = closed_loop_matrix(&a, &b, &baseline);
    let a_lqr = closed_loop_matrix(&a, &b, &design.gain);
    let bl = eigenvalues(&a_bl)?;
    let lq = eigenvalues(&a_lqr)?;
    let max_be = [(&a, &ol), (&a_bl, &bl), (&a_lqr, &lq)]
        .iter()
        .flat_map(|(m, set)| set.iter().map(|&s| eigenvalue_backward_error(m, s)))
        .fold(0.0, f64::max);
    let lqr_spectral_abscissa = lq.iter().map(|s| s.re).fold(f64::NEG_INFINITY, f64::max);
    if lqr_spectral_abscissa.is_nan() || lqr_spectral_abscissa >= 0.0 {
        return Err(AnalysisError::Numerical("LQR closed loop is not stable"));
    }
    let (q, r) = weight_matrices(weights);
    let masses = match &options.schedule_masses_kg {
        Some(list) => list.clone(),
        None => {
            let m0 = params.launcher_mass_kg;
            let m_end = m0 * DEFAULT_END_MASS_FRACTION;
            vec![m0, 0.5 * (m0 + m_end), m_end]
        }
    };
    Ok(AnalysisReport {
        open_loop: to_pairs(&ol),
        baseline: to_pairs(&bl),
        lqr: to_pairs(&lq),
        lqr_gain: design.gain,
        riccati_residual: design.riccati_residual,
        baseline_gain: baseline,
        params: *params,
        weights: *weights,
        eps: params.eps(),
        launcher_frequency_rad_s: params.launcher_frequency_rad_s(),
        debris_frequency_rad_s: params.debris_frequency_rad_s(),
        modes: LabelledPoleSets {
            open_loop: label_poles(&ol, params),
            baseline: label_poles(&bl, params),
            lqr: label_poles(&lq, params),
        },
        margins: MarginSets {
            baseline: evaluate_gain(params, &baseline)?.margins,
            lqr: evaluate_gain(params, &design.gain)?.margins,
        },
        riccati: RiccatiDiagnostics {
            method: RICCATI_METHOD.to_string(),
            newton_iterations: design.newton_iterations,
            hamiltonian_min_abs_real: hamiltonian_min_abs_real(&a, &b, &q, &r)?,
            lqr_spectral_abscissa,
            max_pole_backward_error: max_be,
        },
        paper_comparison: compare_with_paper(&ol, &bl, &lq),
        plot_damping_ratio: options.plot_damping_ratio,
        mass_schedule: mass_schedule(params, weights, &design.gain, &baseline, &masses)?,
    })
}

fn opt(x: Option<f64>, unit: &str) -> String {
    x.map_or_else(|| "none".to_string(), |v| format!("{v:.2} {unit}"))
}

/// Three significant digits (frequencies), `none` if absent.
pub(super) fn fmt_sig(x: Option<f64>, unit: &str) -> String {
    x.map_or_else(
        || "none".to_string(),
        |v| {
            let digits = if v == 0.0 || !v.is_finite() {
                0
            } else {
                (2 - v.abs().log10().floor() as i32).clamp(0, 8) as usize
            };
            format!("{v:.digits$} {unit}")
        },
    )
}

fn format_margins(name: &str, m: &LoopMargins) -> String {
    let mut out = format!(
        "{name}:
"
    );
    let _ = writeln!(
        out,
        "  phase margin {} at {}",
        opt(m.phase_margin_deg, "deg"),
        fmt_sig(m.phase_margin_freq_rad_s, "rad/s")
    );
    let _ = writeln!(
        out,
        "  gain reduction margin {}",
        m.gain_reduction_margin_db.map_or_else(
            || "none (no (2k+1)180° crossing above 0 dB)".to_string(),
            |g| format!(
                "{g:.2} dB at {}",
                fmt_sig(m.gain_reduction_margin_freq_rad_s, "rad/s")
            ),
        )
    );
    let _ = writeln!(
        out,
        "  gain increase margin {}",
        m.gain_increase_margin_db.map_or_else(
            || "infinite (no (2k+1)180° crossing below 0 dB)".to_string(),
            |g| format!(
                "{g:.2} dB at {}",
                fmt_sig(m.gain_increase_margin_freq_rad_s, "rad/s")
            ),
        )
    );
    let crossings: Vec<String> = m
        .gain_crossings
        .iter()
        .map(|c| {
            format!(
                "{} PM {:+.1}°",
                fmt_sig(Some(c.freq_rad_s), "rad/s"),
                c.phase_margin_deg
            )
        })
        .collect();
    let _ = writeln!(out, "  all gain crossovers: {}", crossings.join(", "));
    let _ = writeln!(
        out,
        "  closed-loop stable gain factors (eigenvalues): {}",
        m.stable_gain_range_db.map_or_else(
            || "none: the closed loop is unstable at the nominal gain".to_string(),
            |[lo, hi]| format!("[{lo:+.2}, {hi:+.2}] dB (±60 dB = end of scan)"),
        )
    );
    out
}

fn gain_line(g: &GainVector) -> String {
    g.iter()
        .map(|v| format!("{v:+.5e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A human summary: the pole table, the paper comparison, gains, residual, margins and schedule.
#[must_use]
pub fn format_report(r: &AnalysisReport) -> String {
    let mut out = format_pole_table(&r.modes.open_loop, &r.modes.baseline, &r.modes.lqr);
    out.push_str("\npaper §7.1 | ours | error (|s - s_paper| / |s_paper|)\n");
    for c in &r.paper_comparison {
        let _ = writeln!(
            out,
            "{:<9} {:<15} {:+.4} {:+.4}i | {:+.5} {:+.5}i | {:.2} %",
            c.case, c.mode, c.paper[0], c.paper[1], c.ours[0], c.ours[1], c.error_percent
        );
    }
    let _ = writeln!(
        out,
        "\nLQR gain K (delta = -K z, z = [x, psi, theta, alpha, x', psi', theta', alpha']):"
    );
    let _ = writeln!(out, "  [{}]", gain_line(&r.lqr_gain));
    let _ = writeln!(
        out,
        "Riccati: {}; relative residual {:.3e}; {} iterations; Hamiltonian min |Re| {:.3e}; max pole backward error {:.1e}",
        r.riccati.method,
        r.riccati_residual,
        r.riccati.newton_iterations,
        r.riccati.hamiltonian_min_abs_real,
        r.riccati.max_pole_backward_error
    );
    out.push_str("\nMargins (loop broken at the actuator, L = K (sI - A)^-1 B, undamped model):\n");
    out.push_str(&format_margins("baseline", &r.margins.baseline));
    out.push_str(&format_margins("LQR", &r.margins.lqr));
    if !r.mass_schedule.is_empty() {
        out.push_str("\nMass schedule (J1 scaled with m1):\n");
        for mp in &r.mass_schedule {
            let d = &mp.redesign;
            let launcher = |poles: &[LabelledPole]| {
                poles
                    .iter()
                    .find(|p| p.mode == ModeKind::Launcher && p.im > 0.0)
                    .map_or_else(
                        || "-".to_string(),
                        |p| format!("{:+.3} ± {:.3}i", p.re, p.im),
                    )
            };
            let slow_abscissa = |poles: &[LabelledPole]| {
                poles
                    .iter()
                    .filter(|p| p.mode == ModeKind::SlowTrajectory)
                    .map(|p| p.re)
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            let _ = writeln!(
                out,
                "m1 = {:7.1} kg: eps {:.4}, w1 {:.3} rad/s, w2 {:.3} rad/s | redesign launcher {} slow max Re {:+.2e} res {:.1e} | nominal LQR gain: launcher {} slow max Re {:+.2e} PM {} | baseline stable {}",
                d.launcher_mass_kg,
                d.eps,
                d.launcher_frequency_rad_s,
                d.debris_frequency_rad_s,
                launcher(&d.poles),
                slow_abscissa(&d.poles),
                d.riccati_residual,
                launcher(&mp.nominal_lqr_gain.poles),
                slow_abscissa(&mp.nominal_lqr_gain.poles),
                opt(mp.nominal_lqr_gain.margins.phase_margin_deg, "deg"),
                mp.baseline_gain.margins.closed_loop_stable,
            );
            let _ = writeln!(out, "    redesigned K = [{}]", gain_line(&d.gain));
        }
    }
    out
}
