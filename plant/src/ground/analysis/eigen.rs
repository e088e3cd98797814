//! Eigenvalues of small dense nonsymmetric real matrices: diagonal balancing (Parlett-Reinsch) then
//! nalgebra's real Schur decomposition (Francis double-shift QR), with a backward-error check.

use nalgebra::{Complex, DMatrix, DVector};

use super::AnalysisError;

/// Maximum number of balancing sweeps (each sweep scales every row/column pair at most once).
const MAX_BALANCE_SWEEPS: usize = 64;
/// Maximum number of QR iterations allowed to nalgebra's Schur decomposition.
const MAX_SCHUR_ITERATIONS: usize = 10_000;

/// Parlett-Reinsch balancing (radix 2, off-diagonal 1-norms, bounded sweeps): returns
/// `(D^-1 A D, d)` with `D = diag(d)`. The similarity is exact in floating point (powers of two) and
/// equalizes row and column norms, which reduces the eigenvalue errors of matrices whose states have
/// very different units (metres next to radians, here).
#[must_use]
pub fn balance(a: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let n = a.nrows();
    let mut m = a.clone();
    let mut d = vec![1.0_f64; n];
    for _ in 0..MAX_BALANCE_SWEEPS {
        let mut converged = true;
        for i in 0..n {
            let mut col = 0.0;
            let mut row = 0.0;
            for j in 0..n {
                if j != i {
                    col += m[(j, i)].abs();
                    row += m[(i, j)].abs();
                }
            }
            if col == 0.0 || row == 0.0 {
                continue;
            }
            let total = col + row;
            let mut f = 1.0;
            let (mut c, mut r) = (col, row);
            while c < r / 2.0 {
                c *= 2.0;
                r /= 2.0;
                f *= 2.0;
            }
            while c >= r * 2.0 {
                c /= 2.0;
                r *= 2.0;
                f /= 2.0;
            }
            if c + r < 0.95 * total {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    m[(j, i)] *= f;
                    m[(i, j)] /= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    (m, d)
}

/// Eigenvalues of a real square matrix, after balancing, from nalgebra's real Schur form
/// (`complex_eigenvalues`), sorted by imaginary part then real part for a stable order.
///
/// # Errors
/// [`AnalysisError::Numerical`] if the matrix is not square, has non-finite entries, or the QR
/// iteration does not converge.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, AnalysisError> {
    if !a.is_square() {
        return Err(AnalysisError::Numerical(
            "eigenvalues of a non-square matrix",
        ));
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(AnalysisError::Numerical(
            "eigenvalues of a matrix with non-finite entries",
        ));
    }
    let (balanced, _) = balance(a);
    let schur = nalgebra::linalg::Schur::try_new(balanced, f64::EPSILON, MAX_SCHUR_ITERATIONS)
        .ok_or(AnalysisError::Numerical(
            "Schur QR iteration did not converge",
        ))?;
    let mut out: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    out.sort_by(|x, y| x.im.total_cmp(&y.im).then(x.re.total_cmp(&y.re)));
    Ok(out)
}

/// Inverse-iteration steps used by [`eigenvalue_backward_error`].
const INVERSE_ITERATIONS: usize = 4;

/// Relative backward error of an eigenvalue estimate `s`: `sigma_min(A - s I) / ||A||_F`, the
/// smallest perturbation of `A`, relative to `A`, that makes `s` an exact eigenvalue; about machine
/// epsilon for an eigenvalue computed by a backward-stable method. `sigma_min` is estimated by
/// inverse iteration on `(A - sI)^H (A - sI)` (four steps from a fixed start), which also handles
/// the defective rigid cluster where an eigenvector residual would not be small.
#[must_use]
pub fn eigenvalue_backward_error(a: &DMatrix<f64>, s: Complex<f64>) -> f64 {
    let n = a.nrows();
    let norm = a.norm().max(f64::MIN_POSITIVE);
    let shifted = |shift: Complex<f64>| {
        DMatrix::from_fn(n, n, |i, j| {
            Complex::new(a[(i, j)], 0.0)
                - if i == j {
                    shift
                } else {
                    Complex::new(0.0, 0.0)
                }
        })
    };
    let m = shifted(s);
    // An exactly singular shifted matrix has no LU solve: nudge the shift by a rounding-sized amount.
    let nudge = Complex::new(f64::EPSILON * norm, f64::EPSILON * norm);
    let m_solve = if m.clone().lu().is_invertible() {
        m.clone()
    } else {
        shifted(s + nudge)
    };
    let lu = m_solve.clone().lu();
    let lu_h = m_solve.adjoint().lu();
    let mut x = DVector::from_fn(n, |i, _| Complex::new(1.0, 0.1 * i as f64));
    x.unscale_mut(x.norm());
    for _ in 0..INVERSE_ITERATIONS {
        let Some(z) = lu_h.solve(&x).and_then(|y| lu.solve(&y)) else {
            return f64::INFINITY;
        };
        let nz = z.norm();
        if !(nz.is_finite() && nz > 0.0) {
            break;
        }
        x = z.unscale(nz);
    }
    (&m * &x).norm() / norm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn companion_matrix_roots() {
        // (s + 1)(s^2 + 0.36) = s^3 + s^2 + 0.36 s + 0.36
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -0.36, -0.36, -1.0]);
        let ev = eigenvalues(&a).unwrap_or_default();
        assert_eq!(ev.len(), 3);
        let expect = [
            Complex::new(0.0, -0.6),
            Complex::new(-1.0, 0.0),
            Complex::new(0.0, 0.6),
        ];
        for (e, x) in ev.iter().zip(expect.iter()) {
            assert!((e - x).norm() < 1e-12, "{e} vs {x}");
            assert!(eigenvalue_backward_error(&a, *e) < 1e-13);
        }
    }

    #[test]
    fn balancing_is_a_similarity() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 1e6, 1e-6, 2.0]);
        let (b, d) = balance(&a);
        let db = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(d.clone()));
        let dinv = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(
            d.iter().map(|x| 1.0 / x).collect(),
        ));
        let back = &db * &b * &dinv;
        assert!((back - &a).norm() < 1e-9);
        assert!(b[(0, 1)].abs() < 10.0);
    }
}
