//! The health of the TVC loop at one point of the unknowns: closed-loop poles, gain margins of
//! the loop broken at the actuator (from the eigenvalues, the loop gain scaled), phase and delay
//! margins (from `L(jw)` with the exact delay). What [`super::robustness`] sweeps.

use nalgebra::Complex;
use serde::Serialize;

use super::AnalysisError;
use super::eigen::eigenvalues;
use super::nichols::log_space;
use super::params::GainVector;
use super::robust_model::{AssembledLoop, RobustModel, loop_transfer_exact};

/// Gain margin floor, both ways (dB).
pub const GAIN_MARGIN_FLOOR_DB: f64 = 6.0;
/// Phase margin floor (deg).
pub const PHASE_MARGIN_FLOOR_DEG: f64 = 30.0;
/// A pole with a real part above this (1/s) counts as unstable: rounding of the rigid modes'
/// neighbourhood is far below it, the slowest physical mode's rate (1e-3 1/s) far above.
pub const UNSTABLE_RE_TOLERANCE: f64 = 1e-7;
/// Loop-gain factors scanned for the gain margins (log-spaced between these).
const GAIN_SCAN: (f64, f64, usize) = (1e-2, 1e2, 41);
/// Bisection steps on a gain factor, an unknown's factor or a frequency.
pub(super) const BISECTIONS: usize = 40;
/// Frequency grid of the phase margin (rad/s), log-spaced, plus a refinement around each
/// lightly damped open-loop mode.
const FREQ_GRID: (f64, f64, usize) = (1e-3, 1e2, 1500);
/// Points in the ±5 % band around each open-loop mode.
const MODE_POINTS: usize = 200;

/// The loop's health at one point of the unknowns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopHealth {
    /// Largest real part of the closed-loop poles (1/s).
    pub spectral_abscissa: f64,
    /// Largest real part over the poles faster than 0.05 rad/s (the attitude and pendulum modes).
    pub fast_abscissa: f64,
    /// Closed-loop poles with a real part above [`UNSTABLE_RE_TOLERANCE`].
    pub unstable_poles: usize,
    /// Whether no more poles are unstable than at the law's nominal point.
    pub stable: bool,
    /// Factor the loop gain may rise by before one more pole goes unstable (dB); `None`: none
    /// up to 40 dB (or unstable here).
    pub gain_margin_up_db: Option<f64>,
    /// Factor it may fall by (dB, positive); `None`: none down to -40 dB.
    pub gain_margin_down_db: Option<f64>,
    /// Smallest |phase margin| over the gain crossovers (deg); `None`: no crossover.
    pub phase_margin_deg: Option<f64>,
    /// Its crossover frequency (rad/s).
    pub phase_margin_freq_rad_s: Option<f64>,
    /// Extra pure delay the loop tolerates (s): the least phase lag to a crossover's critical
    /// point over its frequency.
    pub delay_margin_s: Option<f64>,
}

impl LoopHealth {
    /// Whether every margin is above its floor (and the loop stable).
    #[must_use]
    pub fn margins_ok(&self) -> bool {
        self.stable
            && self
                .gain_margin_up_db
                .is_none_or(|g| g >= GAIN_MARGIN_FLOOR_DB)
            && self
                .gain_margin_down_db
                .is_none_or(|g| g >= GAIN_MARGIN_FLOOR_DB)
            && self
                .phase_margin_deg
                .is_none_or(|p| p >= PHASE_MARGIN_FLOOR_DEG)
    }
}

fn count_unstable(poles: &[Complex<f64>]) -> usize {
    poles
        .iter()
        .filter(|s| s.re > UNSTABLE_RE_TOLERANCE)
        .count()
}

/// Number of unstable closed-loop poles at loop-gain factor `g`.
pub(super) fn unstable_at(lp: &AssembledLoop, g: f64) -> Result<usize, AnalysisError> {
    Ok(count_unstable(&lp.poles(g)?))
}

/// The first factor from 1 along `factors` at which more than `allowed` poles are unstable,
/// refined by bisection in log; `None` if none.
fn first_unstable_gain(
    lp: &AssembledLoop,
    factors: &[f64],
    allowed: usize,
) -> Result<Option<f64>, AnalysisError> {
    let mut prev = 1.0;
    for &g in factors {
        if unstable_at(lp, g)? > allowed {
            let (mut ok, mut bad) = (prev, g);
            for _ in 0..BISECTIONS {
                let mid = (ok * bad).sqrt();
                if unstable_at(lp, mid)? > allowed {
                    bad = mid;
                } else {
                    ok = mid;
                }
            }
            return Ok(Some((ok * bad).sqrt()));
        }
        prev = g;
    }
    Ok(None)
}

fn wrap_deg(x: f64) -> f64 {
    let y = (x + 180.0).rem_euclid(360.0) - 180.0;
    if y <= -180.0 { y + 360.0 } else { y }
}

/// A gain crossover `|L(jw)| = 1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossover {
    /// Frequency (rad/s).
    pub freq_rad_s: f64,
    /// `180 + arg L`, wrapped to (-180, 180] (deg).
    pub phase_margin_deg: f64,
}

/// The frequency grid for `L(jw)`: [`FREQ_GRID`] plus a ±5 % band around each open-loop plant
/// mode's frequency.
fn grid(lp: &AssembledLoop) -> Result<Vec<f64>, AnalysisError> {
    let mut g = log_space(FREQ_GRID.0, FREQ_GRID.1, FREQ_GRID.2);
    for s in eigenvalues(&lp.plant_a)? {
        let w = s.norm();
        if s.im > 1e-3 && w > FREQ_GRID.0 && w < FREQ_GRID.1 {
            g.extend(log_space(0.95 * w, 1.05 * w, MODE_POINTS));
        }
    }
    g.sort_by(f64::total_cmp);
    Ok(g)
}

/// Every gain crossover of `L(jw)` on the grid, refined by bisection on `ln |L|`.
///
/// # Errors
/// [`AnalysisError::Numerical`] if the plant's eigenvalues fail.
pub fn crossovers(
    model: &RobustModel,
    lp: &AssembledLoop,
    gain: &GainVector,
) -> Result<Vec<Crossover>, AnalysisError> {
    let lmag = |w: f64| loop_transfer_exact(model, lp, gain, w).map(|l| l.norm().ln());
    let mut out = Vec::new();
    let g = grid(lp)?;
    let mut prev: Option<(f64, f64)> = None;
    for &w in &g {
        let Some(m) = lmag(w) else {
            prev = None;
            continue;
        };
        if let Some((w0, m0)) = prev
            && (m0 < 0.0) != (m < 0.0)
        {
            let (mut lo, mut hi) = (w0, w);
            let lo_neg = m0 < 0.0;
            for _ in 0..BISECTIONS {
                let mid = (lo * hi).sqrt();
                match lmag(mid) {
                    Some(mm) if (mm < 0.0) == lo_neg => lo = mid,
                    Some(_) => hi = mid,
                    None => break,
                }
            }
            let wc = (lo * hi).sqrt();
            if let Some(l) = loop_transfer_exact(model, lp, gain, wc) {
                out.push(Crossover {
                    freq_rad_s: wc,
                    phase_margin_deg: wrap_deg(180.0 + l.arg().to_degrees()),
                });
            }
        }
        prev = Some((w, m));
    }
    Ok(out)
}

/// The loop's health for `model` flown with `gain`; `allowed_unstable` is the number of unstable
/// poles of the law's nominal point.
///
/// # Errors
/// [`AnalysisError`] on bad parameters or a failed eigenvalue computation.
pub fn evaluate(
    model: &RobustModel,
    gain: &GainVector,
    allowed_unstable: usize,
) -> Result<LoopHealth, AnalysisError> {
    let lp = model.assemble(gain)?;
    let poles = lp.poles(1.0)?;
    let unstable = count_unstable(&poles);
    let stable = unstable <= allowed_unstable;
    let abscissa = poles.iter().map(|s| s.re).fold(f64::NEG_INFINITY, f64::max);
    let fast = poles
        .iter()
        .filter(|s| s.norm() >= super::poles::SLOW_POLE_LIMIT_RAD_S)
        .map(|s| s.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let (mut up, mut down) = (None, None);
    if stable {
        let scan = log_space(GAIN_SCAN.0, GAIN_SCAN.1, GAIN_SCAN.2);
        let ups: Vec<f64> = scan.iter().copied().filter(|&g| g > 1.0).collect();
        let downs: Vec<f64> = scan.iter().rev().copied().filter(|&g| g < 1.0).collect();
        up = first_unstable_gain(&lp, &ups, allowed_unstable)?.map(|g| 20.0 * g.log10());
        down = first_unstable_gain(&lp, &downs, allowed_unstable)?.map(|g| -20.0 * g.log10());
    }
    let cross = crossovers(model, &lp, gain)?;
    let pm = cross.iter().min_by(|a, b| {
        a.phase_margin_deg
            .abs()
            .total_cmp(&b.phase_margin_deg.abs())
    });
    let delay = cross
        .iter()
        .map(|c| {
            let lag = if c.phase_margin_deg > 0.0 {
                c.phase_margin_deg
            } else {
                c.phase_margin_deg + 360.0
            };
            lag.to_radians() / c.freq_rad_s
        })
        .fold(None, |acc: Option<f64>, t| {
            Some(acc.map_or(t, |a| a.min(t)))
        });
    Ok(LoopHealth {
        spectral_abscissa: abscissa,
        fast_abscissa: fast,
        unstable_poles: unstable,
        stable,
        gain_margin_up_db: up,
        gain_margin_down_db: down,
        phase_margin_deg: pm.map(|c| c.phase_margin_deg.abs()),
        phase_margin_freq_rad_s: pm.map(|c| c.freq_rad_s),
        delay_margin_s: if stable { delay } else { None },
    })
}

#[cfg(test)]
mod tests {
    use nalgebra::{Complex, DMatrix, DVector};

    use super::*;
    use crate::ground::analysis::params::PlanarModelParams;
    use crate::ground::analysis::robust_model::{STRUCTURAL_DAMPING_RATIO, SloshPendulum};
    use crate::ground::analysis::{LqrWeights, design_lqr};

    /// The nominal with both slosh pendulums of `config/slosh.toml`, the TVC and the delay.
    fn model() -> RobustModel {
        RobustModel {
            params: PlanarModelParams::nominal(),
            avum_slosh: Some(SloshPendulum {
                mass_kg: 205.1,
                length_m: 0.272,
                arm_m: -0.2,
                damping_ratio: 0.005,
            }),
            debris_slosh: Some(SloshPendulum {
                mass_kg: 172.5,
                length_m: 0.323,
                arm_m: 0.0,
                damping_ratio: 0.005,
            }),
            structural_damping_ratio: STRUCTURAL_DAMPING_RATIO,
            actuator_natural_freq_rad_s: 25.0,
            actuator_damping: 0.7,
            delay_s: 0.03,
        }
    }

    fn lqr_as_flown() -> GainVector {
        let design = design_lqr(&PlanarModelParams::nominal(), &LqrWeights::paper());
        let mut k = design.map(|d| d.gain).unwrap_or([0.0; 8]);
        k[3] = 0.0;
        k[7] = 0.0;
        k
    }

    /// The point checked independently: the debris 30 % lighter than designed, with slosh (the
    /// worst corner of the declared knowledge for the LQR's gain reduction margin).
    fn point() -> RobustModel {
        let mut m = model();
        m.params.debris_mass_kg *= 0.7;
        m
    }

    /// Number of zeros of `det(sI - A)` in the right half plane by the argument principle along
    /// the imaginary axis (no eigenvalue solver): `deg = n`, so the phase of `det(jw I - A)` turns
    /// by `pi (n_left - n_right)` as `w` goes from -inf to +inf.
    fn right_half_plane_count(a: &DMatrix<f64>) -> usize {
        let n = a.nrows();
        let det_arg = |w: f64| {
            let m = DMatrix::from_fn(n, n, |i, j| {
                let d = if i == j {
                    Complex::new(0.0, w)
                } else {
                    Complex::new(0.0, 0.0)
                };
                d - Complex::new(a[(i, j)], 0.0)
            });
            m.lu().determinant().arg()
        };
        // Symmetric log grid: the phase of det changes by at most ~pi/50 between points around
        // the slowest damped pole (|Re| ~ 3e-3 at 0.6-1.2 rad/s needs steps of 1e-4 there).
        let pos = log_space(1e-6, 1e6, 400_000);
        let mut ws: Vec<f64> = pos.iter().rev().map(|w| -w).collect();
        ws.push(0.0);
        ws.extend(pos.iter().copied());
        let mut total = 0.0;
        let mut prev = det_arg(ws[0]);
        for &w in &ws[1..] {
            let a1 = det_arg(w);
            let mut d = a1 - prev;
            while d > core::f64::consts::PI {
                d -= 2.0 * core::f64::consts::PI;
            }
            while d < -core::f64::consts::PI {
                d += 2.0 * core::f64::consts::PI;
            }
            total += d;
            prev = a1;
        }
        // The ends at |w| = 1e6 miss pi/2 per root beyond; all roots are well inside.
        let turns = total / core::f64::consts::PI;
        let right = (n as f64 - turns) / 2.0;
        assert!(
            (right - right.round()).abs() < 0.05,
            "winding {turns} for n = {n}"
        );
        right.round() as usize
    }

    #[test]
    fn one_point_poles_match_an_independent_eigen_solution() {
        let k = lqr_as_flown();
        let lp = point().assemble(&k).unwrap_or_else(|e| panic!("{e}"));
        let ours = lp.poles(1.0).unwrap_or_else(|e| panic!("{e}"));
        // Independent: nalgebra's complex Schur form (single-shift QR on the complex matrix),
        // without the balancing the analysis applies before its real double-shift QR.
        let cl = lp.closed_loop(1.0);
        let n = cl.nrows();
        let cm = DMatrix::from_fn(n, n, |i, j| Complex::new(cl[(i, j)], 0.0));
        let schur = nalgebra::linalg::Schur::try_new(cm, 1e-15, 100_000)
            .unwrap_or_else(|| panic!("complex Schur did not converge"));
        let (_, t) = schur.unpack();
        let theirs: Vec<Complex<f64>> = t.diagonal().iter().copied().collect();
        assert_eq!(theirs.len(), ours.len());
        for s in &ours {
            let nearest = theirs
                .iter()
                .map(|x| (x - s).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 1e-7 * (1.0 + s.norm()),
                "{s}: nearest {nearest:e}"
            );
        }
        let max_re = |v: &[Complex<f64>]| v.iter().map(|s| s.re).fold(f64::NEG_INFINITY, f64::max);
        assert!((max_re(&ours) - max_re(&theirs)).abs() < 1e-9);
        let h = evaluate(&point(), &k, 0).unwrap_or_else(|e| panic!("{e}"));
        assert!((h.spectral_abscissa - max_re(&theirs)).abs() < 1e-9);
        // The stability verdict without any eigenvalue: the argument principle.
        assert_eq!(right_half_plane_count(&cl), h.unstable_poles);
        assert_eq!(h.unstable_poles, 0);
        // At the gain factor the analysis calls its gain reduction margin, just below it the
        // loop has one more unstable pair: check it the same way.
        let g = 10f64.powf(-(h.gain_margin_down_db.unwrap_or(0.0) + 0.2) / 20.0);
        assert_eq!(right_half_plane_count(&lp.closed_loop(g)), 2);
    }

    #[test]
    fn one_point_phase_and_delay_margins_match_a_brute_force_sweep() {
        let k = lqr_as_flown();
        let m = point();
        let h = evaluate(&m, &k, 0).unwrap_or_else(|e| panic!("{e}"));
        // Independent loop: the whole open loop (plant and actuator) as one state space without
        // the delay's approximant, L(jw) = K (jw I - A)^-1 B e^{-jw tau}, on a dense grid with
        // no refinement: the crossover nearest |L| = 1 on each side of each sign change.
        let undelayed = RobustModel { delay_s: 0.0, ..m };
        let lp = undelayed.assemble(&k).unwrap_or_else(|e| panic!("{e}"));
        let n = lp.a.nrows();
        let l_of = |w: f64| {
            let mm = DMatrix::from_fn(n, n, |i, j| {
                let d = if i == j {
                    Complex::new(0.0, w)
                } else {
                    Complex::new(0.0, 0.0)
                };
                d - Complex::new(lp.a[(i, j)], 0.0)
            });
            let rhs = DVector::from_fn(n, |i, _| Complex::new(lp.b[(i, 0)], 0.0));
            let x = mm
                .lu()
                .solve(&rhs)
                .unwrap_or_else(|| panic!("singular at {w}"));
            let l: Complex<f64> = (0..n).map(|i| x[i] * lp.k[(0, i)]).sum();
            l * Complex::new(0.0, -w * m.delay_s).exp()
        };
        let ws = log_space(1e-3, 1e2, 1_000_000);
        let mut best_pm = f64::INFINITY;
        let mut best_delay = f64::INFINITY;
        let mut prev = l_of(ws[0]);
        for &w in &ws[1..] {
            let l = l_of(w);
            if (prev.norm() < 1.0) != (l.norm() < 1.0) {
                let pm = (180.0 + l.arg().to_degrees() + 180.0).rem_euclid(360.0) - 180.0;
                best_pm = best_pm.min(pm.abs());
                let lag = if pm > 0.0 { pm } else { pm + 360.0 };
                best_delay = best_delay.min(lag.to_radians() / w);
            }
            prev = l;
        }
        let pm = h.phase_margin_deg.unwrap_or(f64::NAN);
        assert!(
            (pm - best_pm).abs() < 0.05,
            "analysis {pm} deg, brute force {best_pm} deg"
        );
        let dm = h.delay_margin_s.unwrap_or(f64::NAN);
        assert!(
            (dm / best_delay - 1.0).abs() < 1e-3,
            "analysis {dm} s, brute force {best_delay} s"
        );
    }

    #[test]
    fn the_nominal_without_slosh_keeps_the_reports_margins() {
        // With no actuator, delay, slosh or hinge damping the model is §6.2's: its LQR gain
        // reduction margin is the Nichols analysis' 10.07 dB (`plant analyze`), with no gain
        // increase limit.
        let m = RobustModel {
            avum_slosh: None,
            debris_slosh: None,
            structural_damping_ratio: 0.0,
            actuator_natural_freq_rad_s: f64::INFINITY,
            delay_s: 0.0,
            ..model()
        };
        let design = design_lqr(&PlanarModelParams::nominal(), &LqrWeights::paper());
        let k = design.map(|d| d.gain).unwrap_or([0.0; 8]);
        let h = evaluate(&m, &k, 0).unwrap_or_else(|e| panic!("{e}"));
        let down = h.gain_margin_down_db.unwrap_or(f64::NAN);
        assert!((down - 10.07).abs() < 0.01, "{down}");
        assert!(h.gain_margin_up_db.is_none(), "{h:?}");
        // (Its phase margin is not compared: on the undamped model |L| is infinite at the debris
        // pole on the axis, which the robustness model's hinge damping keeps off it.)
    }
}
