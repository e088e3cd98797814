//! The planar model of §6.2 extended with what the robustness analysis varies: the
//! propellant slosh pendulums of both bodies, a structural damping of the pendulum hinges, the TVC
//! actuator (second order) and a pure delay on the command (the bus delay and the zero-order hold),
//! around a fixed flight gain.
//!
//! Coordinates `q = [x, psi, theta, alpha, phi_1.., ]`: the §6.2 ones, then one absolute angle per
//! slosh pendulum (AVUM's first, then the debris'). State `z = [q, q', delta, delta', p1, p2]`:
//! the deflection `delta` (rad) and its rate, then the two states of the second-order Padé
//! approximant of the delay (absent when the delay is zero). The flight gain acts on the eight
//! §6.2 states only (the slosh is not measured), `u = -K z_6.2`, `u` the commanded deflection.
//!
//! Slosh pendulum (mass `m`, length `L`, rest position `xi` forward of the body's centre of mass,
//! hinge at `xi + L`; [`crate::sim::slosh`]), derived from the Lagrangian in the frame accelerating
//! at `a0 = F / (m1 + m2)` as §6.2's own terms are (the `F eps l` stiffnesses are `m2 a0 l`): its
//! lateral position is `x - (xi + L) psi + L phi` on the AVUM and `y_d - (xi + L) alpha + L phi`
//! on the debris (`y_d = x + l1 psi + L_t theta + l2 alpha` the debris' centre of mass), its
//! potential `m a0 (L phi^2 - (xi + L) body_angle^2) / 2`, so `phi` alone swings at
//! `sqrt(a0 / L)`; the rigid body keeps its inertia and its mass less `m`. The same model as the
//! plant's spring-mass on a rail (equal for small motion; a test compares the two).

use nalgebra::{Complex, DMatrix, DVector};

use super::AnalysisError;
use super::eigen::eigenvalues;
use super::linear_model::hinge_damping_matrix;
use super::params::{COORD_DIM, GainVector, PlanarModelParams, STATE_DIM};

/// Structural damping ratio of the pendulum hinges in the robustness model: the usual 0.5 % of a
/// structure, so that the debris pendulum, which neither law controls (its closed-loop real part
/// is 1e-6 1/s on the undamped model), does not sit on the imaginary axis.
pub const STRUCTURAL_DAMPING_RATIO: f64 = 0.005;

/// A slosh pendulum of the linear model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SloshPendulum {
    /// Sloshing mass, kg (part of its body's mass).
    pub mass_kg: f64,
    /// Pendulum length, m.
    pub length_m: f64,
    /// Rest position of the mass forward of the body's centre of mass (towards the tether for the
    /// debris), m.
    pub arm_m: f64,
    /// Damping ratio of the mode.
    pub damping_ratio: f64,
}

/// Everything the robustness model depends on.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RobustModel {
    /// The §6.2 parameters (masses include the liquids).
    pub params: PlanarModelParams,
    /// The AVUM's slosh pendulum.
    pub avum_slosh: Option<SloshPendulum>,
    /// The debris' slosh pendulum.
    pub debris_slosh: Option<SloshPendulum>,
    /// Damping ratio of the launcher and debris pendulum hinges
    /// ([`hinge_damping_matrix`]), dimensionless.
    pub structural_damping_ratio: f64,
    /// TVC actuator natural frequency, rad/s (`f64::INFINITY`: no actuator dynamics).
    pub actuator_natural_freq_rad_s: f64,
    /// TVC actuator damping ratio.
    pub actuator_damping: f64,
    /// Pure delay on the command, s.
    pub delay_s: f64,
}

/// The assembled model: `z' = A z + B u` and the gain row `K_full` on `z` with `u = -K_full z`.
#[derive(Debug, Clone, PartialEq)]
pub struct AssembledLoop {
    /// Open-loop state matrix (plant, actuator, delay), loop broken at the command `u`.
    pub a: DMatrix<f64>,
    /// Input matrix of `u`.
    pub b: DMatrix<f64>,
    /// Gain row on the whole state (zeros off the §6.2 states), `u = -K_full z`.
    pub k: DMatrix<f64>,
    /// The plant alone: state matrix on `[q, q']`.
    pub plant_a: DMatrix<f64>,
    /// The plant alone: input matrix of the deflection `delta`.
    pub plant_b: DMatrix<f64>,
    /// Number of coordinates `q`.
    pub coords: usize,
}

/// `M q'' + C q' + K q = B_q delta` of the robustness model.
struct SecondOrder {
    /// Mass matrix (kg, kg m, kg m^2 entries).
    m: DMatrix<f64>,
    /// Damping matrix.
    c: DMatrix<f64>,
    /// Stiffness matrix.
    k: DMatrix<f64>,
    /// Input vector of the deflection.
    bq: DVector<f64>,
}

impl RobustModel {
    /// The slosh pendulums present, with the body each hangs in (0 AVUM, 1 debris).
    fn pendulums(&self) -> Vec<(usize, SloshPendulum)> {
        [(0, self.avum_slosh), (1, self.debris_slosh)]
            .into_iter()
            .filter_map(|(b, s)| s.map(|s| (b, s)))
            .collect()
    }

    /// Pseudo-gravity of the tow, `F / (m1 + m2)`, m/s^2.
    #[must_use]
    pub fn tow_accel_mps2(&self) -> f64 {
        self.params.thrust_n / (self.params.launcher_mass_kg + self.params.debris_mass_kg)
    }

    /// Checks the model's own fields (the §6.2 parameters are checked by [`Self::assemble`]).
    fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |field: &'static str, value: f64, reason: &'static str| {
            Err(AnalysisError::InvalidParameter {
                field,
                value,
                reason,
            })
        };
        if !(self.structural_damping_ratio >= 0.0 && self.structural_damping_ratio.is_finite()) {
            return bad(
                "structural_damping_ratio",
                self.structural_damping_ratio,
                "must be finite and >= 0",
            );
        }
        if self.actuator_natural_freq_rad_s.is_nan() || self.actuator_natural_freq_rad_s <= 0.0 {
            return bad(
                "actuator_natural_freq_rad_s",
                self.actuator_natural_freq_rad_s,
                "must be > 0 (infinite: no actuator dynamics)",
            );
        }
        if !(self.actuator_damping > 0.0 && self.actuator_damping.is_finite()) {
            return bad(
                "actuator_damping",
                self.actuator_damping,
                "must be finite and > 0",
            );
        }
        if !(self.delay_s >= 0.0 && self.delay_s.is_finite()) {
            return bad("delay_s", self.delay_s, "must be finite and >= 0");
        }
        for (b, s) in self.pendulums() {
            let body_mass = if b == 0 {
                self.params.launcher_mass_kg
            } else {
                self.params.debris_mass_kg
            };
            if !(s.mass_kg > 0.0 && s.mass_kg < body_mass) {
                return bad(
                    "slosh mass_kg",
                    s.mass_kg,
                    "must be > 0 and below its body's mass",
                );
            }
            if !(s.length_m > 0.0 && s.length_m.is_finite()) {
                return bad("slosh length_m", s.length_m, "must be finite and > 0");
            }
            if !(s.damping_ratio >= 0.0 && s.arm_m.is_finite()) {
                return bad("slosh damping_ratio", s.damping_ratio, "must be >= 0");
            }
        }
        Ok(())
    }

    /// Mass, damping and stiffness matrices on `q` and the input vector of `delta`.
    fn second_order(&self) -> Result<SecondOrder, AnalysisError> {
        let p = &self.params;
        p.validate()?;
        self.validate()?;
        let pend = self.pendulums();
        let n = COORD_DIM + pend.len();
        let a0 = self.tow_accel_mps2();
        let (m1_slosh, m2_slosh) = pend.iter().fold((0.0, 0.0), |(s1, s2), (b, s)| {
            if *b == 0 {
                (s1 + s.mass_kg, s2)
            } else {
                (s1, s2 + s.mass_kg)
            }
        });
        let m1r = p.launcher_mass_kg - m1_slosh;
        let m2r = p.debris_mass_kg - m2_slosh;
        let mut m = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        let mut c = DMatrix::zeros(n, n);
        // §6.2: rigid bodies; the debris' centre of mass at v . q laterally.
        let v = [
            1.0,
            p.launcher_pivot_arm_m,
            p.tether_length_m,
            p.debris_attach_arm_m,
        ];
        let own = [m1r, p.launcher_inertia_kg_m2, 0.0, p.debris_inertia_kg_m2];
        for i in 0..COORD_DIM {
            m[(i, i)] += own[i];
            for j in 0..COORD_DIM {
                m[(i, j)] += m2r * v[i] * v[j];
            }
        }
        let f = p.thrust_n;
        let eps = p.eps();
        k[(0, 1)] = f;
        k[(1, 1)] = f * eps * p.launcher_pivot_arm_m;
        k[(2, 2)] = f * eps * p.tether_length_m;
        k[(3, 3)] = f * eps * p.debris_attach_arm_m;
        let hinge = hinge_damping_matrix(p, self.structural_damping_ratio);
        for i in 0..COORD_DIM {
            for j in 0..COORD_DIM {
                c[(i, j)] = hinge[(i, j)];
            }
        }
        for (idx, (body, s)) in pend.iter().enumerate() {
            let phi = COORD_DIM + idx;
            let hinge_arm = s.arm_m + s.length_m;
            let mut w = DVector::zeros(n);
            let angle = if *body == 0 {
                w[0] = 1.0;
                w[1] = -hinge_arm;
                1
            } else {
                for (i, vi) in v.iter().enumerate() {
                    w[i] = *vi;
                }
                w[3] -= hinge_arm;
                3
            };
            w[phi] = s.length_m;
            m += s.mass_kg * &w * w.transpose();
            k[(angle, angle)] -= s.mass_kg * a0 * hinge_arm;
            k[(phi, phi)] += s.mass_kg * a0 * s.length_m;
            // The mode's damping on the swing relative to the tank, `s = L (phi - angle)`.
            let omega = (a0 / s.length_m).sqrt();
            let cs = 2.0 * s.damping_ratio * omega * s.mass_kg * s.length_m * s.length_m;
            c[(phi, phi)] += cs;
            c[(angle, angle)] += cs;
            c[(phi, angle)] -= cs;
            c[(angle, phi)] -= cs;
        }
        let mut bq = DVector::zeros(n);
        bq[0] = -f;
        bq[1] = -f * p.launcher_pivot_arm_m;
        Ok(SecondOrder { m, c, k, bq })
    }

    /// Assembles the loop around `gain` (on the eight §6.2 states, `delta = -K z`).
    ///
    /// # Errors
    /// [`AnalysisError::InvalidParameter`] naming a bad field, [`AnalysisError::Numerical`] if
    /// the mass matrix is singular.
    pub fn assemble(&self, gain: &GainVector) -> Result<AssembledLoop, AnalysisError> {
        let SecondOrder { m, c, k, bq } = self.second_order()?;
        let n = m.nrows();
        let lu = m.lu();
        let singular = AnalysisError::Numerical("mass matrix of the robustness model is singular");
        let minv_k = lu.solve(&k).ok_or(singular.clone())?;
        let minv_c = lu.solve(&c).ok_or(singular.clone())?;
        let minv_b = lu.solve(&bq).ok_or(singular)?;
        let np = 2 * n;
        let mut plant_a = DMatrix::zeros(np, np);
        let mut plant_b = DMatrix::zeros(np, 1);
        for i in 0..n {
            plant_a[(i, n + i)] = 1.0;
            for j in 0..n {
                plant_a[(n + i, j)] = -minv_k[(i, j)];
                plant_a[(n + i, n + j)] = -minv_c[(i, j)];
            }
            plant_b[(n + i, 0)] = minv_b[i];
        }
        let has_act = self.actuator_natural_freq_rad_s.is_finite();
        let has_delay = self.delay_s > 0.0;
        let na = if has_act { 2 } else { 0 };
        let nd = if has_delay { 2 } else { 0 };
        let total = np + na + nd;
        let mut a = DMatrix::zeros(total, total);
        let mut b = DMatrix::zeros(total, 1);
        a.view_mut((0, 0), (np, np)).copy_from(&plant_a);
        // What drives the actuator: the (delayed) command, as a row on the state plus a
        // feedthrough of u.
        let mut drive_row = DMatrix::zeros(1, total);
        let mut drive_u = 1.0;
        if has_delay {
            // Padé (2,2): e^{-s tau} = 1 + (-12/tau) s / (s^2 + 6/tau s + 12/tau^2).
            let t = self.delay_s;
            let (p1, p2) = (np + na, np + na + 1);
            a[(p1, p2)] = 1.0;
            a[(p2, p1)] = -12.0 / (t * t);
            a[(p2, p2)] = -6.0 / t;
            b[(p2, 0)] = 1.0;
            drive_row[(0, p2)] = -12.0 / t;
            drive_u = 1.0;
        }
        if has_act {
            let (d, dd) = (np, np + 1);
            let wn = self.actuator_natural_freq_rad_s;
            a[(d, dd)] = 1.0;
            a[(dd, d)] = -wn * wn;
            a[(dd, dd)] = -2.0 * self.actuator_damping * wn;
            for j in 0..total {
                a[(dd, j)] += wn * wn * drive_row[(0, j)];
            }
            b[(dd, 0)] += wn * wn * drive_u;
            for i in 0..np {
                a[(i, d)] += plant_b[(i, 0)];
            }
        } else {
            // No actuator dynamics: the deflection is the (delayed) command.
            for i in 0..np {
                for j in 0..total {
                    a[(i, j)] += plant_b[(i, 0)] * drive_row[(0, j)];
                }
                b[(i, 0)] += plant_b[(i, 0)] * drive_u;
            }
        }
        let mut krow = DMatrix::zeros(1, total);
        for (i, &g) in gain.iter().enumerate() {
            let at = if i < COORD_DIM {
                i
            } else {
                n + (i - COORD_DIM)
            };
            krow[(0, at)] = g;
        }
        debug_assert_eq!(gain.len(), STATE_DIM);
        Ok(AssembledLoop {
            a,
            b,
            k: krow,
            plant_a,
            plant_b,
            coords: n,
        })
    }
}

impl AssembledLoop {
    /// Closed-loop matrix with the loop gain scaled by `g`: `A - g B K`.
    #[must_use]
    pub fn closed_loop(&self, g: f64) -> DMatrix<f64> {
        &self.a - (&self.b * &self.k) * g
    }

    /// Closed-loop poles at loop-gain factor `g`.
    ///
    /// # Errors
    /// [`AnalysisError::Numerical`] if the eigenvalue iteration fails.
    pub fn poles(&self, g: f64) -> Result<Vec<Complex<f64>>, AnalysisError> {
        eigenvalues(&self.closed_loop(g))
    }
}

/// The loop transfer broken at the actuator with the **exact** delay, `L(jw) = K (jw I -
/// A_p)^-1 B_p G_act(jw) e^{-jw tau}`, or `None` at a pole of the plant.
#[must_use]
pub fn loop_transfer_exact(
    model: &RobustModel,
    lp: &AssembledLoop,
    gain: &GainVector,
    w_rad_s: f64,
) -> Option<Complex<f64>> {
    let np = lp.plant_a.nrows();
    let n = lp.coords;
    let s = Complex::new(0.0, w_rad_s);
    let m = DMatrix::from_fn(np, np, |i, j| {
        let d = if i == j { s } else { Complex::new(0.0, 0.0) };
        d - Complex::new(lp.plant_a[(i, j)], 0.0)
    });
    let rhs = DVector::from_fn(np, |i, _| Complex::new(lp.plant_b[(i, 0)], 0.0));
    let x = m.lu().solve(&rhs)?;
    let mut l = Complex::new(0.0, 0.0);
    for (i, &g) in gain.iter().enumerate() {
        let at = if i < COORD_DIM {
            i
        } else {
            n + (i - COORD_DIM)
        };
        l += x[at] * g;
    }
    let wn = model.actuator_natural_freq_rad_s;
    if wn.is_finite() {
        let zeta = model.actuator_damping;
        l *= Complex::new(wn * wn, 0.0) / (s * s + s * (2.0 * zeta * wn) + wn * wn);
    }
    l *= Complex::new(0.0, -w_rad_s * model.delay_s).exp();
    l.is_finite().then_some(l)
}
