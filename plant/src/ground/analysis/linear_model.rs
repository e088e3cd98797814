//! The linearized planar model of §6.2 (Eq. 1-7), corrected as in `paper-parameters.md`:
//! `M q'' + K q = B_q delta` with `q = [x, psi, theta, alpha]`, and its state-space form
//! `z' = A z + B delta` on `z = [q, q']`.

use nalgebra::{DMatrix, DVector};

use super::AnalysisError;
use super::params::{COORD_DIM, PlanarModelParams, STATE_DIM};

/// Mass matrix `M` of §6.2 Eq. 1 (kg, kg m, kg m^2 entries), with `nu1 = J1 + m2 l1^2` (Eq. 3) and
/// `nu2 = J2 + m2 l2^2` (Eq. 4). Equivalently `M = diag(m1, J1, 0, J2) + m2 v v^T`, `v = [1, l1, L, l2]`:
/// the debris centre of mass sits at `x + l1 psi + L theta + l2 alpha` laterally.
#[must_use]
pub fn mass_matrix(p: &PlanarModelParams) -> DMatrix<f64> {
    let m2 = p.debris_mass_kg;
    let v = [
        1.0,
        p.launcher_pivot_arm_m,
        p.tether_length_m,
        p.debris_attach_arm_m,
    ];
    let own = [
        p.launcher_mass_kg,
        p.launcher_inertia_kg_m2,
        0.0,
        p.debris_inertia_kg_m2,
    ];
    DMatrix::from_fn(COORD_DIM, COORD_DIM, |i, j| {
        m2 * v[i] * v[j] + if i == j { own[i] } else { 0.0 }
    })
}

/// Stiffness matrix `K` of §6.2 Eq. 2 with the thrust `F` restored on its diagonal (the printed
/// equation lost it): `K = [[0, F, 0, 0], [0, F eps l1, 0, 0], [0, 0, F eps L, 0], [0, 0, 0, F eps l2]]`,
/// `eps = m2 / (m1 + m2)` (Eq. 5). Non-symmetric: the thrust is a follower force. Units N, N m.
#[must_use]
pub fn stiffness_matrix(p: &PlanarModelParams) -> DMatrix<f64> {
    let f = p.thrust_n;
    let eps = p.eps();
    let mut k = DMatrix::zeros(COORD_DIM, COORD_DIM);
    k[(0, 1)] = f;
    k[(1, 1)] = f * eps * p.launcher_pivot_arm_m;
    k[(2, 2)] = f * eps * p.tether_length_m;
    k[(3, 3)] = f * eps * p.debris_attach_arm_m;
    k
}

/// TVC input vector `B_q = -F [1, l1, 0, 0]^T` (N/rad, N m/rad): the thrust deflected by `delta`
/// acts at the pivot, `l1` aft of the launcher's centre of mass (§6.1).
#[must_use]
pub fn input_vector(p: &PlanarModelParams) -> DVector<f64> {
    let f = p.thrust_n;
    DVector::from_vec(vec![-f, -f * p.launcher_pivot_arm_m, 0.0, 0.0])
}

/// Hinge damping matrix (N m s/rad) used **only for readability of the Nichols plot** (the paper's
/// Fig. 2 note: "a damping has been added"): rotational dampers on the launcher-tether angle
/// `psi - theta` and the debris-tether angle `alpha - theta`, sized `c_i = 2 zeta w_i J_i` with the
/// Eq. 6-7 frequencies, so each pendulum mode gets a damping ratio close to `zeta`. The dampers act on
/// relative angles, so they leave the rigid modes alone.
#[must_use]
pub fn hinge_damping_matrix(p: &PlanarModelParams, damping_ratio: f64) -> DMatrix<f64> {
    let c1 = 2.0 * damping_ratio * p.launcher_frequency_rad_s() * p.launcher_inertia_kg_m2;
    let c2 = 2.0 * damping_ratio * p.debris_frequency_rad_s() * p.debris_inertia_kg_m2;
    let mut c = DMatrix::zeros(COORD_DIM, COORD_DIM);
    // (psi - theta): indices 1, 2; (alpha - theta): indices 3, 2.
    for (idx, ci) in [(1_usize, c1), (3_usize, c2)] {
        c[(idx, idx)] += ci;
        c[(2, 2)] += ci;
        c[(idx, 2)] -= ci;
        c[(2, idx)] -= ci;
    }
    c
}

/// State-space form of the planar model on `z = [x, psi, theta, alpha, x', psi', theta', alpha']`:
/// `z' = A z + B delta`, `delta` (rad) the TVC deflection.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix `A` (8x8), `[[0, I], [-M^-1 K, -M^-1 C]]`.
    pub a: DMatrix<f64>,
    /// Input matrix `B` (8x1), `[0; M^-1 B_q]`.
    pub b: DMatrix<f64>,
}

/// Builds `A`, `B` from §6.2 Eq. 1-7 (corrected). `damping_ratio` adds the plot-only hinge damping
/// of [`hinge_damping_matrix`]; pass `0.0` for the paper's undamped model (used for poles and LQR).
///
/// # Errors
/// [`AnalysisError::InvalidParameter`] on bad parameters, [`AnalysisError::Numerical`] if `M` is
/// singular.
pub fn state_space(p: &PlanarModelParams, damping_ratio: f64) -> Result<StateSpace, AnalysisError> {
    p.validate()?;
    if !damping_ratio.is_finite() || damping_ratio < 0.0 {
        return Err(AnalysisError::InvalidParameter {
            field: "damping_ratio",
            value: damping_ratio,
            reason: "plot damping ratio must be finite and >= 0",
        });
    }
    let m = mass_matrix(p);
    let lu = m.lu();
    let minv_k = lu
        .solve(&stiffness_matrix(p))
        .ok_or(AnalysisError::Numerical(
            "mass matrix M (Eq. 1) is singular",
        ))?;
    let minv_c =
        lu.solve(&hinge_damping_matrix(p, damping_ratio))
            .ok_or(AnalysisError::Numerical(
                "mass matrix M (Eq. 1) is singular",
            ))?;
    let minv_b = lu.solve(&input_vector(p)).ok_or(AnalysisError::Numerical(
        "mass matrix M (Eq. 1) is singular",
    ))?;
    let n = COORD_DIM;
    let mut a = DMatrix::zeros(STATE_DIM, STATE_DIM);
    let mut b = DMatrix::zeros(STATE_DIM, 1);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -minv_k[(i, j)];
            a[(n + i, n + j)] = -minv_c[(i, j)];
        }
        b[(n + i, 0)] = minv_b[i];
    }
    Ok(StateSpace { a, b })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_matrix_matches_eq1() {
        let p = PlanarModelParams::nominal();
        let m = mass_matrix(&p);
        let m2 = p.debris_mass_kg;
        assert_eq!(m[(0, 0)], p.launcher_mass_kg + m2);
        assert_eq!(m[(1, 1)], p.launcher_inertia_kg_m2 + m2 * 1.0);
        assert_eq!(m[(2, 3)], m2 * 1000.0 * 3.0);
        assert_eq!(m[(3, 3)], p.debris_inertia_kg_m2 + m2 * 9.0);
        assert_eq!(m, m.transpose());
    }

    #[test]
    fn damping_leaves_undamped_model_when_zero() {
        let p = PlanarModelParams::nominal();
        let c = hinge_damping_matrix(&p, 0.0);
        assert!(c.iter().all(|&v| v == 0.0));
        // Rigid-body invariance: the hinge dampers do not resist a uniform rotation rate.
        let c = hinge_damping_matrix(&p, 0.01);
        let uniform = DVector::from_vec(vec![0.0, 1.0, 1.0, 1.0]);
        assert!((c * uniform).norm() < 1e-9);
    }

    #[test]
    fn negative_mass_is_rejected_by_name() {
        let p = PlanarModelParams {
            debris_mass_kg: -1.0,
            ..PlanarModelParams::nominal()
        };
        let err = state_space(&p, 0.0)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains("debris_mass_kg"), "{err}");
    }
}
