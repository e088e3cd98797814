//! Tension-only spring-damper tether (§6.1, DESIGN §5): `T = max(0, k s + c s')` while
//! stretched, zero when slack.
//!
//! Two models share these segments: the paper's massless tether (one segment between the
//! attachment points, [`TetherModel::beads`] = 0) and a lumped-mass tether of `N` beads joined by
//! `N + 1` equal segments, which carries the lateral "taut string" modes the paper left out
//! (§6.1, §8.2). Each bead carries the mass of one segment, `rho L / (N + 1)`; the two half
//! segments that a consistent lumping would add to the end bodies (`rho L / (N + 1)` in all,
//! 1.3 kg for `N = 20`) are left out, 0.01 % of the system mass. Segments in series keep the
//! massless model's end-to-end stiffness and damping: each has `k (N + 1)` and `c (N + 1)`.
//! Plume impingement and aerodynamic drag on the tether are not modelled.

use nalgebra::Vector3;

/// Tether properties.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetherModel {
    /// Unstretched length, m.
    pub length_m: f64,
    /// End-to-end axial stiffness k = EA / L, N/m.
    pub stiffness_n_per_m: f64,
    /// End-to-end axial damping coefficient, N s/m (Kelvin-Voigt material damping).
    pub damping_n_s_per_m: f64,
    /// Line density of the unstretched tether, kg/m (used by the lumped-mass model only).
    pub line_density_kg_per_m: f64,
    /// Beads of the lumped-mass model; 0 selects the massless model.
    pub beads: usize,
}

impl TetherModel {
    /// One of the `beads + 1` equal segments, as a tether model of its own.
    pub fn segment(&self) -> TetherModel {
        let n = (self.beads + 1) as f64;
        TetherModel {
            length_m: self.length_m / n,
            stiffness_n_per_m: self.stiffness_n_per_m * n,
            damping_n_s_per_m: self.damping_n_s_per_m * n,
            line_density_kg_per_m: self.line_density_kg_per_m,
            beads: 0,
        }
    }

    /// Mass of one bead, kg (one segment's worth of line).
    pub fn bead_mass_kg(&self) -> f64 {
        self.line_density_kg_per_m * self.length_m / (self.beads + 1) as f64
    }

    /// Largest RK4 step that keeps the bead chain stable, s (infinite for the massless model).
    ///
    /// The chain's highest axial mode has `omega = 2 sqrt(k_s / m)` and, with Kelvin-Voigt
    /// damping, an overdamped root near `-4 c_s / m` (`k_s`, `c_s` of one segment, `m` a bead).
    /// RK4 is stable for `|lambda h|` up to about 2.8 on both axes; the bound below keeps
    /// `(4 c_s / m + omega) h <= 2`, a margin of 1.4 on the sum of both (a Gershgorin bound on the
    /// spectral radius). Those modes are far above anything of interest (400 rad/s and more):
    /// the step is set by stability, not accuracy.
    pub fn stable_step_s(&self) -> f64 {
        if self.beads == 0 {
            return f64::INFINITY;
        }
        let s = self.segment();
        let m = self.bead_mass_kg();
        let radius = 4.0 * s.damping_n_s_per_m / m + 2.0 * (s.stiffness_n_per_m / m).sqrt();
        2.0 / radius
    }

    /// Elastic energy stored in a segment of this model stretched to `len_m`, J.
    pub fn elastic_energy_j(&self, len_m: f64) -> f64 {
        let s = (len_m - self.length_m).max(0.0);
        0.5 * self.stiffness_n_per_m * s * s
    }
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
        line_density_kg_per_m: 0.027,
        beads: 0,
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

    #[test]
    fn segments_in_series_keep_the_end_to_end_stiffness_and_mass() {
        let lumped = TetherModel { beads: 9, ..MODEL };
        let s = lumped.segment();
        // Ten segments each stretched by 0.1 m pull like the whole line stretched by 1 m.
        let z = Vector3::zeros();
        let (_, t) = tether_force(&s, &z, &z, &Vector3::new(s.length_m + 0.1, 0.0, 0.0), &z);
        assert!((t - 2800.0).abs() < 1e-9, "{t}");
        // Nine beads of one segment each: 0.9 of the line mass.
        assert!((9.0 * lumped.bead_mass_kg() - 0.9 * 27.0).abs() < 1e-12);
    }
}
