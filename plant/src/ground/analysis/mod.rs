//! Ground analysis (DESIGN §7, paper §6.2-§7.1): the linearized planar model of §6.2 (Eq. 1-7, corrected
//! as in `shared/reference/paper-parameters.md`), LQR synthesis by the continuous algebraic Riccati
//! equation (§6.3), open- and closed-loop poles for the baseline (§4.4) and LQR gains (§7.1), the
//! Nichols plot of the TVC loop with its margins (Fig. 2), and a mass schedule over the boost.
//!
//! Self-contained: depends on nalgebra (`std`), serde (derive), serde_json (tests), plotters
//! (`bitmap_backend`, `bitmap_encoder`, `svg_backend`, `line_series`, `point_series`, `ab_glyph`) and
//! dejavu (the TTF embedded for the plot labels, so no system font is needed), and in the crate only
//! on the plot font and figure writer ([`crate::ground::fonts`], [`crate::ground::plot_out`]) and,
//! for the robustness analysis' slosh, nothing: its pendulums come in as numbers
//! (`crate::ground::robust` builds them from a scenario).
//!
//! Entry points: [`analyze`] / [`analyze_with`] build an [`AnalysisReport`] (serde `Serialize`; its
//! JSON starts with `open_loop`, `baseline`, `lqr`, `lqr_gain`, `riccati_residual`), [`format_report`]
//! prints it, [`write_plots`] writes the Nichols charts, [`design_at_mass`] redesigns the LQR at
//! another launcher mass.
//!
//! Conventions: state `z = [x, psi, theta, alpha, x', psi', theta', alpha']` (m, rad, m/s, rad/s),
//! TVC deflection `delta` (rad), `delta = -K z`.

pub mod eigen;
pub mod linear_model;
pub mod loop_health;
pub mod lyapunov;
pub mod nichols;
pub mod params;
pub mod plot;
pub mod poles;
pub mod report;
pub mod riccati;
pub mod robust_model;
pub mod robustness;
pub mod robustness_plot;
pub mod schedule;

pub use params::{GainVector, LqrWeights, PlanarModelParams, baseline_gain, paper_baseline_gain};
pub use plot::{write_nichols_plots, write_plots};
pub use report::{AnalysisOptions, AnalysisReport, analyze, analyze_with, format_report};
pub use schedule::{LqrDesign, design_at_mass, design_lqr};

/// Errors of the ground analysis.
#[derive(Debug, Clone, PartialEq)]
pub enum AnalysisError {
    /// A parameter or weight is out of its range.
    InvalidParameter {
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// A numerical step failed.
    Numerical(&'static str),
    /// A plot could not be written.
    Plot {
        /// The file or directory.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl core::fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::InvalidParameter {
                field,
                value,
                reason,
            } => {
                write!(f, "invalid parameter `{field}` = {value}: {reason}")
            }
            Self::Numerical(what) => write!(f, "numerical failure: {what}"),
            Self::Plot { path, message } => {
                write!(f, "cannot write plot {}: {message}", path.display())
            }
        }
    }
}

impl std::error::Error for AnalysisError {}

#[cfg(test)]
mod tests;
