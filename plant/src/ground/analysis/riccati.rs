//! Continuous algebraic Riccati equation (CARE) of the LQR design (§6.3):
//! `A^T P + P A - P B R^-1 B^T P + Q = 0`, gain `K = R^-1 B^T P`, control `u = -K z`.
//!
//! # Method: Newton-Kleinman from a Bass stabilizing gain
//! 1. **Initial stabilizing gain (Bass).** With `beta > max Re s(A)`, the Lyapunov solution `Z` of
//!    `(A + beta I) Z + Z (A + beta I)^T = 2 B B^T` is positive definite for a controllable pair, and
//!    `K0 = B^T Z^-1` places every pole of `A - B K0` on `Re s = -beta` exactly (from
//!    `(A - B K0) Z + Z (A - B K0)^T = -2 beta Z`). Several `beta` are tried; the first that yields a
//!    stabilizing `K0` is kept.
//! 2. **Newton-Kleinman.** With `A_k = A - B K_k`, solve the Lyapunov equation
//!    `A_k^T P_k + P_k A_k + Q + K_k^T R K_k = 0`, then `K_{k+1} = R^-1 B^T P_k`. From a stabilizing
//!    gain every iterate is stabilizing, `P_k` decreases monotonically to the stabilizing solution,
//!    and convergence is quadratic near it (Kleinman 1968).
//!
//! # Why this route is robust here
//! The planar model's debris mode is barely controllable and unweighted: the Hamiltonian has
//! eigenvalues within 1.4e-6 of the imaginary axis (`paper-parameters.md`, "numerical trap"). A
//! Hamiltonian-Schur or sign-function method must separate stable from unstable eigenvalues across
//! that gap (sign-function iterations converge slowly there). Newton-Kleinman never separates
//! eigenvalues: it only solves Lyapunov equations for stable closed loops, and the dense Kronecker
//! solver ([`super::lyapunov`]) stays accurate down to that damping (conditioning about
//! `||A|| / 2.8e-6`). The result is checked by the relative residual ([`riccati_residual`]) and by the
//! closed-loop poles.

use nalgebra::DMatrix;

use super::AnalysisError;
use super::eigen::eigenvalues;
use super::lyapunov::solve_lyapunov;

/// Maximum Newton-Kleinman iterations (each halves the excess of `P` far from the solution, then
/// converges quadratically).
pub const MAX_NEWTON_ITERATIONS: usize = 200;
/// Stop when the relative change of `P` between two iterations falls below this.
const NEWTON_TOLERANCE: f64 = 1e-15;
/// Below this relative change, an iteration that does not improve on the previous one means the
/// iteration has reached rounding level.
const STAGNATION_TOLERANCE: f64 = 1e-10;
/// A solution whose relative residual exceeds this is reported as an error, not returned.
const ACCEPT_RESIDUAL: f64 = 1e-8;
/// Shifts `beta` (1/s, multiplied by `max(1, max Re s(A))`) tried for the Bass initial gain.
const BASS_SHIFTS: [f64; 6] = [0.05, 0.2, 1.0, 0.01, 5.0, 0.002];

/// Solution of a CARE.
#[derive(Debug, Clone, PartialEq)]
pub struct CareSolution {
    /// Stabilizing solution `P` (symmetric, n x n).
    pub p: DMatrix<f64>,
    /// Optimal gain `K = R^-1 B^T P` (m x n), for `u = -K z`.
    pub k: DMatrix<f64>,
    /// Relative residual of the CARE, see [`riccati_residual`].
    pub relative_residual: f64,
    /// Newton-Kleinman iterations used.
    pub iterations: usize,
    /// Bass shift `beta` (1/s) of the initial stabilizing gain.
    pub initial_shift: f64,
}

/// Relative residual `||A^T P + P A - P B R^-1 B^T P + Q||_F / (||A^T P|| + ||P A|| + ||P B R^-1 B^T P|| + ||Q||)`.
///
/// # Errors
/// [`AnalysisError::Numerical`] if `R` is singular.
pub fn riccati_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Result<f64, AnalysisError> {
    let rinv = r
        .clone()
        .try_inverse()
        .ok_or(AnalysisError::Numerical("CARE: R is singular"))?;
    let atp = a.transpose() * p;
    let pa = p * a;
    let pbrbp = p * b * &rinv * b.transpose() * p;
    let res = &atp + &pa - &pbrbp + q;
    let scale = atp.norm() + pa.norm() + pbrbp.norm() + q.norm();
    Ok(if scale > 0.0 {
        res.norm() / scale
    } else {
        res.norm()
    })
}

/// Largest real part among the eigenvalues of `m`.
fn spectral_abscissa(m: &DMatrix<f64>) -> Result<f64, AnalysisError> {
    Ok(eigenvalues(m)?
        .iter()
        .map(|s| s.re)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// Bass's stabilizing gain `K0 = B^T Z^-1` for the shift `beta` (see the module doc).
fn bass_gain(a: &DMatrix<f64>, b: &DMatrix<f64>, beta: f64) -> Result<DMatrix<f64>, AnalysisError> {
    let n = a.nrows();
    let shifted_t = (a + DMatrix::<f64>::identity(n, n) * beta).transpose();
    // solve_lyapunov solves X^T Z + Z X + W = 0 with X = (A + beta I)^T, W = -2 B B^T.
    let z = solve_lyapunov(&shifted_t, &(b * b.transpose() * -2.0))?;
    let zinv = z
        .clone()
        .cholesky()
        .map(|c| c.inverse())
        .or_else(|| z.try_inverse())
        .ok_or(AnalysisError::Numerical(
            "Bass: Gramian is singular (pair not controllable)",
        ))?;
    Ok(b.transpose() * zinv)
}

/// Finds a stabilizing initial gain by Bass's method over the shifts of `BASS_SHIFTS`.
fn initial_stabilizing_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, f64), AnalysisError> {
    let abscissa = spectral_abscissa(a)?;
    let base = abscissa.max(0.0);
    for shift in BASS_SHIFTS {
        let beta = base + shift * abscissa.abs().max(1.0);
        let Ok(k0) = bass_gain(a, b, beta) else {
            continue;
        };
        if spectral_abscissa(&(a - b * &k0)).is_ok_and(|cl| cl < 0.0) {
            return Ok((k0, beta));
        }
    }
    Err(AnalysisError::Numerical(
        "no stabilizing initial gain found (pair not stabilizable?)",
    ))
}

/// Solves the CARE by Newton-Kleinman from a Bass stabilizing gain (see the module doc).
///
/// `a` n x n, `b` n x m, `q` n x n symmetric >= 0, `r` m x m symmetric > 0.
///
/// # Errors
/// [`AnalysisError::Numerical`] on dimension mismatch, singular `R`, an unstabilizable pair, a
/// Newton iterate that loses stability, or no convergence in [`MAX_NEWTON_ITERATIONS`].
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution, AnalysisError> {
    let n = a.nrows();
    let m = b.ncols();
    if !a.is_square() || b.nrows() != n || q.shape() != (n, n) || r.shape() != (m, m) {
        return Err(AnalysisError::Numerical("CARE: dimension mismatch"));
    }
    let rinv = r
        .clone()
        .try_inverse()
        .ok_or(AnalysisError::Numerical("CARE: R is singular"))?;
    let (mut k, initial_shift) = initial_stabilizing_gain(a, b)?;
    let mut p_prev: Option<DMatrix<f64>> = None;
    let mut prev_change = f64::INFINITY;
    let mut iterations = 0;
    for iteration in 1..=MAX_NEWTON_ITERATIONS {
        iterations = iteration;
        let ak = a - b * &k;
        let w = q + k.transpose() * r * &k;
        let p = solve_lyapunov(&ak, &w)?;
        k = &rinv * b.transpose() * &p;
        let change = p_prev.as_ref().map_or(f64::INFINITY, |prev| {
            (&p - prev).norm() / p.norm().max(f64::MIN_POSITIVE)
        });
        // Converged, or stagnating at rounding level (the change no longer decreases).
        let stagnating = change < STAGNATION_TOLERANCE && change >= prev_change;
        p_prev = Some(p);
        if change < NEWTON_TOLERANCE || stagnating {
            break;
        }
        prev_change = change;
    }
    let p = p_prev.ok_or(AnalysisError::Numerical("CARE: no Newton iteration ran"))?;
    let relative_residual = riccati_residual(a, b, q, r, &p)?;
    if relative_residual.is_nan() || relative_residual >= ACCEPT_RESIDUAL {
        return Err(AnalysisError::Numerical(
            "CARE: Newton-Kleinman did not converge",
        ));
    }
    Ok(CareSolution {
        p,
        k,
        relative_residual,
        iterations,
        initial_shift,
    })
}

/// Smallest `|Re s|` over the eigenvalues of the Hamiltonian `[[A, -B R^-1 B^T], [-Q, -A^T]]`: how
/// close the problem is to the imaginary axis (about 1.4e-6 for the nominal LQR, the debris mode).
///
/// # Errors
/// [`AnalysisError::Numerical`] if `R` is singular or the eigenvalues fail.
pub fn hamiltonian_min_abs_real(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<f64, AnalysisError> {
    let n = a.nrows();
    let rinv = r
        .clone()
        .try_inverse()
        .ok_or(AnalysisError::Numerical("CARE: R is singular"))?;
    let g = b * rinv * b.transpose();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    Ok(eigenvalues(&h)?
        .iter()
        .map(|s| s.re.abs())
        .fold(f64::INFINITY, f64::min))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_closed_form() {
        // A = [[0,1],[0,0]], B = [0,1]^T, Q = I, R = 1: P = [[sqrt3, 1], [1, sqrt3]], K = [1, sqrt3].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        let sol = solve_care(&a, &b, &q, &r);
        assert!(sol.is_ok(), "{sol:?}");
        let Ok(sol) = sol else { return };
        let s3 = 3.0_f64.sqrt();
        let p_exact = DMatrix::from_row_slice(2, 2, &[s3, 1.0, 1.0, s3]);
        assert!((&sol.p - &p_exact).amax() < 1e-9, "{}", sol.p);
        assert!((sol.k[(0, 0)] - 1.0).abs() < 1e-9);
        assert!((sol.k[(0, 1)] - s3).abs() < 1e-9);
        assert!(sol.relative_residual < 1e-12);
    }

    #[test]
    fn scalar_unstable_plant() {
        // a = 1, b = 1, q = 1, r = 1: 2p - p^2 + 1 = 0 -> p = 1 + sqrt2, k = p, pole 1 - k = -sqrt2.
        let one = DMatrix::from_element(1, 1, 1.0);
        let sol = solve_care(&one, &one, &one, &one);
        let Ok(sol) = sol else {
            panic!("{sol:?}");
        };
        let p = 1.0 + 2.0_f64.sqrt();
        assert!((sol.p[(0, 0)] - p).abs() < 1e-12);
        assert!((sol.k[(0, 0)] - p).abs() < 1e-12);
    }

    #[test]
    fn uncontrollable_unstable_is_an_error() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        assert!(solve_care(&a, &b, &q, &r).is_err());
    }
}
