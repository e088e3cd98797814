//! Continuous Lyapunov equation `A^T X + X A + W = 0` by the Kronecker (vectorized) form, solved
//! with a fully pivoted LU and one step of iterative refinement.
//!
//! For the 8-state planar model the system is 64x64: a dense solve is cheap, and unlike iterative
//! or sign-function methods its accuracy does not degrade when `A` has eigenvalues very close to
//! the imaginary axis (the LQR debris mode at about -1.4e-6 ± 0.6i, `paper-parameters.md`): the
//! error is only amplified by the condition number of the operator, about `||A|| / (2 |Re s|)`,
//! here about 1e6, which leaves some ten significant digits.

use nalgebra::{DMatrix, DVector};

use super::AnalysisError;

/// Largest matrix order accepted (the Kronecker system is `n^2 x n^2`).
pub const MAX_LYAPUNOV_ORDER: usize = 16;

/// Solves `A^T X + X A + W = 0` for `X` (symmetrized if `W` is symmetric).
///
/// # Errors
/// [`AnalysisError::Numerical`] if the dimensions disagree, the order exceeds
/// [`MAX_LYAPUNOV_ORDER`], or the operator is singular (`A` has eigenvalues `s_i + s_j = 0`).
pub fn solve_lyapunov(a: &DMatrix<f64>, w: &DMatrix<f64>) -> Result<DMatrix<f64>, AnalysisError> {
    let n = a.nrows();
    if !a.is_square() || w.shape() != (n, n) {
        return Err(AnalysisError::Numerical("Lyapunov: dimension mismatch"));
    }
    if n > MAX_LYAPUNOV_ORDER {
        return Err(AnalysisError::Numerical(
            "Lyapunov: matrix order too large for the dense solver",
        ));
    }
    let nn = n * n;
    // vec(A^T X) = (I ⊗ A^T) vec X ; vec(X A) = (A^T ⊗ I) vec X ; vec is column-major.
    let mut op = DMatrix::<f64>::zeros(nn, nn);
    for j in 0..n {
        for i in 0..n {
            let row = i + j * n; // (i, j) entry of the equation
            for k in 0..n {
                // (A^T X)_ij = sum_k A_ki X_kj
                op[(row, k + j * n)] += a[(k, i)];
                // (X A)_ij = sum_k X_ik A_kj
                op[(row, i + k * n)] += a[(k, j)];
            }
        }
    }
    let rhs = DVector::from_iterator(nn, w.iter().map(|v| -v));
    let lu = op.clone().full_piv_lu();
    let mut x = lu
        .solve(&rhs)
        .ok_or(AnalysisError::Numerical("Lyapunov operator is singular"))?;
    // One step of iterative refinement.
    let r = &rhs - &op * &x;
    if let Some(dx) = lu.solve(&r) {
        x += dx;
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(AnalysisError::Numerical("Lyapunov solution is not finite"));
    }
    let mut out = DMatrix::from_column_slice(n, n, x.as_slice());
    if (w - w.transpose()).norm() <= 1e-14 * w.norm() {
        out = (&out + out.transpose()) * 0.5;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_and_residual() {
        // -2 x + ... : a = -1, w = 2 -> -x - x + 2 = 0 -> x = 1
        let a = DMatrix::from_element(1, 1, -1.0);
        let w = DMatrix::from_element(1, 1, 2.0);
        let x = solve_lyapunov(&a, &w).unwrap_or_else(|_| DMatrix::zeros(1, 1));
        assert!((x[(0, 0)] - 1.0).abs() < 1e-15);

        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -3.0, -0.1, 1.0, 0.5, 0.0, -2.0]);
        let w = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, 0.0, 0.3, 1.0, 0.1, 0.0, 0.1, 4.0]);
        let x = solve_lyapunov(&a, &w).unwrap_or_else(|_| DMatrix::zeros(3, 3));
        let res = a.transpose() * &x + &x * &a + &w;
        assert!(res.norm() < 1e-13, "{res}");
    }
}
