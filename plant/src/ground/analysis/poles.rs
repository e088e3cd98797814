//! Poles of the planar model and their labels (§7.1): launcher pendulum, debris pendulum, slow
//! trajectory (drift) modes and rigid (free-free) modes.

use core::f64::consts::PI;

use nalgebra::{Complex, DMatrix};
use serde::Serialize;

use super::AnalysisError;
use super::eigen::eigenvalues;
use super::params::{GainVector, PlanarModelParams, STATE_DIM};

/// Poles with `|s|` below this (rad/s) are rigid (free-free) modes. The open loop's quadruple zero
/// is a Jordan block, so rounding scatters it to about 4e-7 rad/s (an order-4 block turns an
/// `eps`-sized perturbation into its fourth root); the slow trajectory modes sit near 1e-2 rad/s.
pub const RIGID_POLE_TOLERANCE_RAD_S: f64 = 1e-5;
/// Poles with `|s|` below this (rad/s), and not rigid, are slow trajectory (drift) modes.
pub const SLOW_POLE_LIMIT_RAD_S: f64 = 0.05;
/// A pole with `|s|` within this factor of `w1` or `w2` (Eq. 6-7) is labelled with that pendulum.
const PENDULUM_FACTOR: f64 = 3.0;
/// Poles whose `|Im s|` is below this (rad/s) are treated as real.
const REAL_POLE_TOLERANCE_RAD_S: f64 = 1e-9;

/// Which physical mode a pole belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    /// Launcher (AVUM) pendulum mode about the pivot, near `w1` (Eq. 6).
    Launcher,
    /// Debris pendulum mode about its attachment, near `w2` (Eq. 7).
    Debris,
    /// Slow trajectory (drift) mode, `|s| < 0.05 rad/s`.
    SlowTrajectory,
    /// Rigid free-free mode (translation, rotation), `|s|` about zero.
    Rigid,
    /// None of the above.
    Other,
}

impl ModeKind {
    /// Short name for tables.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Launcher => "launcher",
            Self::Debris => "debris",
            Self::SlowTrajectory => "slow trajectory",
            Self::Rigid => "rigid",
            Self::Other => "other",
        }
    }
}

/// One pole with its label, period and damping ratio.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LabelledPole {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
    /// Mode label.
    pub mode: ModeKind,
    /// Natural frequency `|s|` (rad/s).
    pub natural_frequency_rad_s: f64,
    /// Period `2 pi / |Im s|` (s), `None` for a real or rigid pole.
    pub period_s: Option<f64>,
    /// Damping ratio `-Re s / |s|`, `None` for a rigid pole.
    pub damping_ratio: Option<f64>,
}

/// Labels a pole from its natural frequency: rigid, slow, or the nearer (in log distance) of the
/// two pendulum frequencies `w1`, `w2` of Eq. 6-7 if within a factor of 3.
#[must_use]
pub fn label_pole(s: Complex<f64>, launcher_rad_s: f64, debris_rad_s: f64) -> LabelledPole {
    let mag = s.norm();
    let mode = if mag < RIGID_POLE_TOLERANCE_RAD_S {
        ModeKind::Rigid
    } else if mag < SLOW_POLE_LIMIT_RAD_S {
        ModeKind::SlowTrajectory
    } else {
        let d1 = (mag / launcher_rad_s).ln().abs();
        let d2 = (mag / debris_rad_s).ln().abs();
        let limit = PENDULUM_FACTOR.ln();
        if d1 <= d2 && d1 < limit {
            ModeKind::Launcher
        } else if d2 < d1 && d2 < limit {
            ModeKind::Debris
        } else {
            ModeKind::Other
        }
    };
    LabelledPole {
        re: s.re,
        im: s.im,
        mode,
        natural_frequency_rad_s: mag,
        // A rigid pole is zero to rounding: its scattered angle means nothing.
        period_s: (mode != ModeKind::Rigid && s.im.abs() > REAL_POLE_TOLERANCE_RAD_S)
            .then(|| 2.0 * PI / s.im.abs()),
        damping_ratio: (mode != ModeKind::Rigid && mag > 0.0).then(|| -s.re / mag),
    }
}

/// Labels every pole of a set with the model's `w1`, `w2`.
#[must_use]
pub fn label_poles(poles: &[Complex<f64>], p: &PlanarModelParams) -> Vec<LabelledPole> {
    let w1 = p.launcher_frequency_rad_s();
    let w2 = p.debris_frequency_rad_s();
    poles.iter().map(|&s| label_pole(s, w1, w2)).collect()
}

/// Closed-loop state matrix `A - B K` for `delta = -K z`.
#[must_use]
pub fn closed_loop_matrix(a: &DMatrix<f64>, b: &DMatrix<f64>, gain: &GainVector) -> DMatrix<f64> {
    let k = DMatrix::from_row_slice(1, STATE_DIM, gain);
    a - b * k
}

/// Closed-loop poles with `delta = -K z`.
///
/// # Errors
/// [`AnalysisError::Numerical`] if the eigenvalue iteration fails.
pub fn closed_loop_poles(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    gain: &GainVector,
) -> Result<Vec<Complex<f64>>, AnalysisError> {
    eigenvalues(&closed_loop_matrix(a, b, gain))
}

/// `[re, im]` pairs for JSON.
#[must_use]
pub fn to_pairs(poles: &[Complex<f64>]) -> Vec<[f64; 2]> {
    poles.iter().map(|s| [s.re, s.im]).collect()
}

/// Formats one labelled pole set as table rows, one row per real pole or conjugate pair
/// (`re ± im i`), each with mode, `|s|`, period and damping ratio.
#[must_use]
pub fn format_pole_rows(set_name: &str, poles: &[LabelledPole]) -> String {
    use core::fmt::Write as _;
    let mut out = String::new();
    let mut sorted: Vec<&LabelledPole> = poles
        .iter()
        .filter(|p| p.im >= -REAL_POLE_TOLERANCE_RAD_S)
        .collect();
    sorted.sort_by(|x, y| {
        y.natural_frequency_rad_s
            .total_cmp(&x.natural_frequency_rad_s)
    });
    for p in sorted {
        let value = if p.im > REAL_POLE_TOLERANCE_RAD_S {
            format!("{:+.4e} ± {:.4e}i", p.re, p.im)
        } else {
            format!("{:+.4e}", p.re)
        };
        let period = p
            .period_s
            .map_or_else(|| "-".to_string(), |t| format!("{t:.1}"));
        let zeta = p.damping_ratio.map_or_else(
            || "-".to_string(),
            |z| {
                if z.abs() < 1e-3 {
                    format!("{z:+.2e}")
                } else {
                    format!("{z:+.4}")
                }
            },
        );
        let _ = writeln!(
            out,
            "{set_name:<10} {:<16} {value:<30} {:>11.4e} {period:>10} {zeta:>9}",
            p.mode.name(),
            p.natural_frequency_rad_s
        );
    }
    out
}

/// A human table of the open-loop, baseline and LQR pole sets.
#[must_use]
pub fn format_pole_table(
    open_loop: &[LabelledPole],
    baseline: &[LabelledPole],
    lqr: &[LabelledPole],
) -> String {
    let mut out = format!(
        "{:<10} {:<16} {:<30} {:>11} {:>10} {:>9}\n",
        "set", "mode", "pole (1/s)", "|s| rad/s", "period s", "damping"
    );
    out.push_str(&"-".repeat(91));
    out.push('\n');
    out.push_str(&format_pole_rows("open loop", open_loop));
    out.push_str(&format_pole_rows("baseline", baseline));
    out.push_str(&format_pole_rows("LQR", lqr));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels() {
        let l = label_pole(Complex::new(-0.85, 1.58), 1.0, 0.6);
        assert_eq!(l.mode, ModeKind::Launcher);
        assert_eq!(
            label_pole(Complex::new(0.0, 0.6009), 1.0, 0.6).mode,
            ModeKind::Debris
        );
        assert_eq!(
            label_pole(Complex::new(4e-7, 0.0), 1.0, 0.6).mode,
            ModeKind::Rigid
        );
        let s = label_pole(Complex::new(-0.0038, 0.0033), 1.0, 0.6);
        assert_eq!(s.mode, ModeKind::SlowTrajectory);
        let t = s.period_s.unwrap_or_default();
        assert!((t - 2.0 * PI / 0.0033).abs() < 1e-9);
        assert!(s.damping_ratio.unwrap_or_default() > 0.7);
        assert_eq!(
            label_pole(Complex::new(-50.0, 0.0), 1.0, 0.6).mode,
            ModeKind::Other
        );
    }
}
