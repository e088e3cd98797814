//! Ground analysis (DESIGN §7, issue 4)

pub mod eigen;
pub mod linear_model;
pub mod lyapunov;
pub mod params;
pub mod riccati;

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
}

impl core::fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::InvalidParameter { field, value, reason } => {
                write!(f, "invalid parameter `{field}` = {value}: {reason}")
            }
            Self::Numerical(what) => write!(f, "numerical failure: {what}"),
        }
    }
}

impl std::error::Error for AnalysisError {}

#[cfg(test)]
mod explore {
    use super::*;
    use nalgebra::DMatrix;
    #[test]
    fn explore() {
        let p = params::PlanarModelParams::nominal();
        let ss = linear_model::state_space(&p, 0.0).unwrap();
        println!("A={:.4e}B={:.4e}", ss.a, ss.b);
        for s in eigen::eigenvalues(&ss.a).unwrap() { println!("OL {s:.6e}  be={:.2e}", eigen::eigenvalue_backward_error(&ss.a, s)); }
        let kb = DMatrix::from_row_slice(1, 8, &params::paper_baseline_gain());
        let acl = &ss.a - &ss.b * &kb;
        for s in eigen::eigenvalues(&acl).unwrap() { println!("BL {s:.6e}  be={:.2e}", eigen::eigenvalue_backward_error(&acl, s)); }
        let w = params::LqrWeights::paper();
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&w.q_diag));
        let r = DMatrix::from_element(1, 1, w.r);
        let sol = riccati::solve_care(&ss.a, &ss.b, &q, &r).unwrap();
        println!("K={:.6e} res={:.3e} it={} beta={}", sol.k, sol.relative_residual, sol.iterations, sol.initial_shift);
        let acl = &ss.a - &ss.b * &sol.k;
        for s in eigen::eigenvalues(&acl).unwrap() { println!("LQR {s:.6e}  be={:.2e}", eigen::eigenvalue_backward_error(&acl, s)); }
    }
}
