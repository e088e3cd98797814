//! Mass scheduling (DESIGN §6): the AVUM burns about half its mass during the boost (m1 from
//! 2000 kg to about 1050 kg), which moves `eps`, `w1` and every pole. This module redesigns the LQR
//! at a given launcher mass and evaluates fixed gains there.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::AnalysisError;
use super::linear_model::{StateSpace, state_space};
use super::nichols::{LoopMargins, frequency_grid, loop_margins, nichols_curve};
use super::params::{GainVector, LqrWeights, PlanarModelParams};
use super::poles::{LabelledPole, closed_loop_poles, label_poles};
use super::riccati::solve_care;

/// End-of-boost launcher mass as a fraction of the mass at tether tension used when no end mass is
/// given (2000 kg -> 1050 kg: "AVUM burns about half its mass", DESIGN §6).
pub const DEFAULT_END_MASS_FRACTION: f64 = 0.525;

/// An LQR design (§6.3) on the planar model at one launcher mass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LqrDesign {
    /// Launcher mass `m1` of the design (kg).
    pub launcher_mass_kg: f64,
    /// Launcher inertia used (kg m^2): `J1(m) = J1_0 * m / m1_0`.
    pub launcher_inertia_kg_m2: f64,
    /// `eps = m2 / (m1 + m2)` (Eq. 5).
    pub eps: f64,
    /// `w1` from Eq. 6 (rad/s).
    pub launcher_frequency_rad_s: f64,
    /// `w2` from Eq. 7 (rad/s).
    pub debris_frequency_rad_s: f64,
    /// Optimal gain on `z`, `delta = -K z`.
    pub gain: GainVector,
    /// Relative CARE residual.
    pub riccati_residual: f64,
    /// Newton-Kleinman iterations.
    pub newton_iterations: usize,
    /// Open-loop poles at this mass.
    pub open_loop: Vec<LabelledPole>,
    /// Closed-loop poles with the gain.
    pub poles: Vec<LabelledPole>,
}

/// Poles and margins of a fixed gain on the model at some mass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GainEvaluation {
    /// Closed-loop poles.
    pub poles: Vec<LabelledPole>,
    /// Loop margins (undamped model).
    pub margins: LoopMargins,
}

/// One point of the mass schedule: the redesigned LQR, the nominal LQR gain flown at this mass and
/// the baseline gain at this mass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MassPoint {
    /// LQR redesigned at this mass.
    pub redesign: LqrDesign,
    /// Margins of the redesigned gain.
    pub redesign_margins: LoopMargins,
    /// The nominal-mass LQR gain evaluated at this mass (what an unscheduled law would fly).
    pub nominal_lqr_gain: GainEvaluation,
    /// The baseline gain evaluated at this mass.
    pub baseline_gain: GainEvaluation,
}

/// The LQR cost matrices `Q = diag(q_diag)`, `R = [r]`.
#[must_use]
pub fn weight_matrices(weights: &LqrWeights) -> (DMatrix<f64>, DMatrix<f64>) {
    (
        DMatrix::from_diagonal(&DVector::from_row_slice(&weights.q_diag)),
        DMatrix::from_element(1, 1, weights.r),
    )
}

/// Designs the LQR gain on the undamped planar model of `params`.
///
/// # Errors
/// [`AnalysisError`] on bad parameters or weights, or a failed Riccati solve.
pub fn design_lqr(
    params: &PlanarModelParams,
    weights: &LqrWeights,
) -> Result<LqrDesign, AnalysisError> {
    params.validate()?;
    weights.validate()?;
    let StateSpace { a, b } = state_space(params, 0.0)?;
    let (q, r) = weight_matrices(weights);
    let sol = solve_care(&a, &b, &q, &r)?;
    let gain: GainVector = core::array::from_fn(|i| sol.k[(0, i)]);
    if gain.iter().any(|g| !g.is_finite()) {
        return Err(AnalysisError::Numerical("LQR gain is not finite"));
    }
    let open_loop = label_poles(&super::eigen::eigenvalues(&a)?, params);
    let poles = label_poles(&closed_loop_poles(&a, &b, &gain)?, params);
    Ok(LqrDesign {
        launcher_mass_kg: params.launcher_mass_kg,
        launcher_inertia_kg_m2: params.launcher_inertia_kg_m2,
        eps: params.eps(),
        launcher_frequency_rad_s: params.launcher_frequency_rad_s(),
        debris_frequency_rad_s: params.debris_frequency_rad_s(),
        gain,
        riccati_residual: sol.relative_residual,
        newton_iterations: sol.iterations,
        open_loop,
        poles,
    })
}

/// Designs the LQR at launcher mass `launcher_mass_kg` (kg), the inertia scaled as
/// `J1(m) = J1_0 * m / m1_0` (see [`PlanarModelParams::at_launcher_mass`]).
///
/// # Errors
/// [`AnalysisError`] on a bad mass, parameters or weights, or a failed Riccati solve.
pub fn design_at_mass(
    params: &PlanarModelParams,
    weights: &LqrWeights,
    launcher_mass_kg: f64,
) -> Result<LqrDesign, AnalysisError> {
    design_lqr(&params.at_launcher_mass(launcher_mass_kg)?, weights)
}

/// Closed-loop poles and margins of a fixed `gain` on the undamped model of `params`.
///
/// # Errors
/// [`AnalysisError`] on bad parameters or a failed eigenvalue computation.
pub fn evaluate_gain(
    params: &PlanarModelParams,
    gain: &GainVector,
) -> Result<GainEvaluation, AnalysisError> {
    super::params::validate_gain(gain)?;
    let StateSpace { a, b } = state_space(params, 0.0)?;
    let ol = super::eigen::eigenvalues(&a)?;
    let poles = label_poles(&closed_loop_poles(&a, &b, gain)?, params);
    let modes: Vec<f64> = ol.iter().filter(|s| s.im > 1e-3).map(|s| s.im).collect();
    let grid = frequency_grid(&modes);
    let curve = nichols_curve(&a, &b, gain, &grid);
    let margins = loop_margins(&a, &b, gain, &curve)?;
    Ok(GainEvaluation { poles, margins })
}

/// The mass schedule at `masses_kg`: redesign, nominal LQR gain and baseline gain at each mass.
///
/// # Errors
/// [`AnalysisError`] on a bad mass or a failed design.
pub fn mass_schedule(
    params: &PlanarModelParams,
    weights: &LqrWeights,
    nominal_lqr_gain: &GainVector,
    baseline_gain: &GainVector,
    masses_kg: &[f64],
) -> Result<Vec<MassPoint>, AnalysisError> {
    let mut out = Vec::with_capacity(masses_kg.len());
    for &m in masses_kg {
        let p = params.at_launcher_mass(m)?;
        let redesign = design_lqr(&p, weights)?;
        let redesign_margins = evaluate_gain(&p, &redesign.gain)?.margins;
        out.push(MassPoint {
            redesign,
            redesign_margins,
            nominal_lqr_gain: evaluate_gain(&p, nominal_lqr_gain)?,
            baseline_gain: evaluate_gain(&p, baseline_gain)?,
        });
    }
    Ok(out)
}
