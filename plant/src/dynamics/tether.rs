//! Massless tension-only spring-damper tether (§6.1, DESIGN §5): `T = max(0, k s + c s')` while
//! stretched, zero when slack.

use nalgebra::Vector3;

/// Tether properties.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetherModel {
    /// Unstretched length, m.
    pub length_m: f64,
    /// Axial stiffness k = EA / L, N/m.
    pub stiffness_n_per_m: f64,
    /// Axial damping coefficient, N s/m.
    pub damping_n_s_per_m: f64,
}

/// Tether force on the first attachment (toward the second), ECI, N, and the tension, N.
pub fn tether_force(
    model: &TetherModel,
    p1_eci_m: &Vector3<f64>,
    v1_eci_mps: &Vector3<f64>,
    p2_eci_m: &Vector3<f64>,
    v2_eci_mps: &Vector3<f64>,
) -> (Vector3<f64>, f64) {
    let d = p2_eci_m - p1_eci_m;
    let len = d.norm();
    let stretch = len - model.length_m;
    if stretch <= 0.0 || len <= 0.0 {
        return (Vector3::zeros(), 0.0);
    }
    let u = d / len;
    let stretch_rate = u.dot(&(v2_eci_mps - v1_eci_mps));
    let tension =
        (model.stiffness_n_per_m * stretch + model.damping_n_s_per_m * stretch_rate).max(0.0);
    (tension * u, tension)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: TetherModel = TetherModel {
        length_m: 1000.0,
        stiffness_n_per_m: 2800.0,
        damping_n_s_per_m: 200.0,
    };

    #[test]
    fn slack_tether_carries_no_tension() {
        let z = Vector3::zeros();
        let (f, t) = tether_force(
            &MODEL,
            &z,
            &z,
            &Vector3::new(999.0, 0.0, 0.0),
            &Vector3::new(5.0, 0.0, 0.0),
        );
        assert_eq!((f, t), (Vector3::zeros(), 0.0));
    }

    #[test]
    fn taut_tether_pulls_along_the_line() {
        let z = Vector3::zeros();
        let (f, t) = tether_force(&MODEL, &z, &z, &Vector3::new(0.0, 1001.0, 0.0), &z);
        assert!((t - 2800.0).abs() < 1e-9);
        assert!((f - Vector3::new(0.0, 2800.0, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn compressing_fast_cannot_push() {
        let z = Vector3::zeros();
        let (_, t) = tether_force(
            &MODEL,
            &z,
            &z,
            &Vector3::new(1000.1, 0.0, 0.0),
            &Vector3::new(-10.0, 0.0, 0.0),
        );
        assert_eq!(t, 0.0);
    }
}
