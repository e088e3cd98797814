//! Inputs of the ground analysis: the planar model's parameters (§6.1-§6.2), the LQR weights
//! (§6.3, Eq. 8-9) and the TVC gain vector convention (§4.4).

use serde::{Deserialize, Serialize};

use super::AnalysisError;

/// Number of states of the linearized planar model: `z = [x, psi, theta, alpha, x', psi', theta', alpha']`.
pub const STATE_DIM: usize = 8;

/// Number of generalized coordinates `q = [x, psi, theta, alpha]` (§6.2).
pub const COORD_DIM: usize = 4;

/// A TVC state-feedback gain on `z = [x, psi, theta, alpha, x', psi', theta', alpha']`, with the
/// convention `delta = -K z` (`delta` in rad). Units per entry: rad/m, rad/rad, rad/rad, rad/rad,
/// rad/(m/s), rad/(rad/s) = s, s, s.
pub type GainVector = [f64; STATE_DIM];

/// Physical parameters of the linearized planar model of §6.2 (Eq. 1-7), in SI units.
///
/// `J1`, `J2` are inertias about each body's **own** centre of mass (the `nu_G1`, `nu_G2` of
/// Eq. 6-7); see `shared/reference/paper-parameters.md` for the nominal set and its sources.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanarModelParams {
    /// Thrust magnitude `F` (N).
    pub thrust_n: f64,
    /// Launcher (AVUM) mass `m1` (kg).
    pub launcher_mass_kg: f64,
    /// Debris mass `m2` (kg).
    pub debris_mass_kg: f64,
    /// Tether length `L` (m).
    pub tether_length_m: f64,
    /// Distance `l1` from the launcher centre of mass to the thrust pivot / tether attachment (m).
    pub launcher_pivot_arm_m: f64,
    /// Distance `l2` from the debris centre of mass to the tether attachment (m).
    pub debris_attach_arm_m: f64,
    /// Launcher pitch inertia `J1` about its own centre of mass (kg m^2).
    pub launcher_inertia_kg_m2: f64,
    /// Debris pitch inertia `J2` about its own centre of mass (kg m^2).
    pub debris_inertia_kg_m2: f64,
}

impl PlanarModelParams {
    /// The nominal scenario of `paper-parameters.md`: F = 2400 N, m1 = 2000 kg, m2 = 8000 kg,
    /// L = 1000 m, l1 = 1 m, l2 = 3 m, J1 = 1920 kg m^2 (w1 = 1.0 rad/s), J2 = 16000 kg m^2
    /// (w2 = 0.6 rad/s).
    #[must_use]
    pub const fn nominal() -> Self {
        Self {
            thrust_n: 2400.0,
            launcher_mass_kg: 2000.0,
            debris_mass_kg: 8000.0,
            tether_length_m: 1000.0,
            launcher_pivot_arm_m: 1.0,
            debris_attach_arm_m: 3.0,
            launcher_inertia_kg_m2: 1920.0,
            debris_inertia_kg_m2: 16000.0,
        }
    }

    /// Checks that every parameter is finite and strictly positive.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidParameter`] naming the first offending field.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let fields = [
            ("thrust_n", self.thrust_n),
            ("launcher_mass_kg", self.launcher_mass_kg),
            ("debris_mass_kg", self.debris_mass_kg),
            ("tether_length_m", self.tether_length_m),
            ("launcher_pivot_arm_m", self.launcher_pivot_arm_m),
            ("debris_attach_arm_m", self.debris_attach_arm_m),
            ("launcher_inertia_kg_m2", self.launcher_inertia_kg_m2),
            ("debris_inertia_kg_m2", self.debris_inertia_kg_m2),
        ];
        for (field, value) in fields {
            if !value.is_finite() || value <= 0.0 {
                return Err(AnalysisError::InvalidParameter {
                    field,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        Ok(())
    }

    /// Mass ratio `eps = m2 / (m1 + m2)` (§6.2 Eq. 5), dimensionless.
    #[must_use]
    pub fn eps(&self) -> f64 {
        self.debris_mass_kg / (self.launcher_mass_kg + self.debris_mass_kg)
    }

    /// Approximate launcher pendulum frequency `w1 = sqrt(F eps l1 / J1)` (§6.2 Eq. 6), rad/s.
    #[must_use]
    pub fn launcher_frequency_rad_s(&self) -> f64 {
        (self.thrust_n * self.eps() * self.launcher_pivot_arm_m / self.launcher_inertia_kg_m2)
            .sqrt()
    }

    /// Approximate debris pendulum frequency `w2 = sqrt(F eps l2 / J2)` (§6.2 Eq. 7), rad/s.
    #[must_use]
    pub fn debris_frequency_rad_s(&self) -> f64 {
        (self.thrust_n * self.eps() * self.debris_attach_arm_m / self.debris_inertia_kg_m2).sqrt()
    }

    /// The same vehicle at another launcher mass `m1` (kg), as the AVUM burns propellant during the
    /// boost. The launcher inertia is scaled in proportion to mass, `J1(m) = J1_0 * m / m1_0`
    /// (a uniform-density approximation: the AVUM's geometry, hence its radius of gyration, is
    /// assumed unchanged); `l1` is kept.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidParameter`] if `launcher_mass_kg` is not finite and > 0, or if `self`
    /// is invalid.
    pub fn at_launcher_mass(&self, launcher_mass_kg: f64) -> Result<Self, AnalysisError> {
        self.validate()?;
        if !launcher_mass_kg.is_finite() || launcher_mass_kg <= 0.0 {
            return Err(AnalysisError::InvalidParameter {
                field: "launcher_mass_kg",
                value: launcher_mass_kg,
                reason: "scheduled launcher mass must be finite and > 0",
            });
        }
        let scale = launcher_mass_kg / self.launcher_mass_kg;
        Ok(Self {
            launcher_mass_kg,
            launcher_inertia_kg_m2: self.launcher_inertia_kg_m2 * scale,
            ..*self
        })
    }
}

/// LQR weights (§6.3): `Q = diag(q_diag)` on `z`, scalar `R` on the TVC deflection (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LqrWeights {
    /// Diagonal of the state weight `Q`, in the order of `z` (units: 1 / unit of each state squared).
    pub q_diag: [f64; STATE_DIM],
    /// Input weight `R` (1/rad^2).
    pub r: f64,
}

impl LqrWeights {
    /// Bryson's rule on §6.3's "0.1 rad for attitude, rate and TVC deflection; 1 km for drift;
    /// 10 m/s for drift velocity": `Q = diag(1e-6, 1e2, 0, 0, 1e-2, 1e2, 0, 0)`, `R = 1e2`.
    /// (The printed Eq. 8-9 are garbled; see `paper-parameters.md`.)
    #[must_use]
    pub const fn paper() -> Self {
        Self {
            q_diag: [1e-6, 1e2, 0.0, 0.0, 1e-2, 1e2, 0.0, 0.0],
            r: 1e2,
        }
    }

    /// Checks that `q_diag` is finite and >= 0 and that `r` is finite and > 0.
    ///
    /// # Errors
    /// [`AnalysisError::InvalidParameter`] naming the offending weight.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        const NAMES: [&str; STATE_DIM] = [
            "q_diag[0] (x)",
            "q_diag[1] (psi)",
            "q_diag[2] (theta)",
            "q_diag[3] (alpha)",
            "q_diag[4] (x')",
            "q_diag[5] (psi')",
            "q_diag[6] (theta')",
            "q_diag[7] (alpha')",
        ];
        for (field, &value) in NAMES.iter().zip(self.q_diag.iter()) {
            if !value.is_finite() || value < 0.0 {
                return Err(AnalysisError::InvalidParameter {
                    field,
                    value,
                    reason: "state weight must be finite and >= 0",
                });
            }
        }
        if !self.r.is_finite() || self.r <= 0.0 {
            return Err(AnalysisError::InvalidParameter {
                field: "r",
                value: self.r,
                reason: "input weight must be finite and > 0",
            });
        }
        Ok(())
    }
}

/// The baseline TVC law of §4.4, `delta = Kp*psi + Kd*psi' - Kz*x - Kzd*x'`, as a gain on `z` with
/// `delta = -K z`: `K = [Kz, -Kp, 0, 0, Kzd, -Kd, 0, 0]`.
///
/// Units: `kp` rad/rad, `kd_s` s, `kz_rad_m` rad/m, `kzd_rad_m_s` rad/(m/s). The paper's tuning is
/// `Kp = 1.76`, `Kd = 1.425 s`, `Kz = 0.004 rad/m`, `Kzd = 0.064 rad/(m/s)` ([`paper_baseline_gain`]).
#[must_use]
pub fn baseline_gain(kp: f64, kd_s: f64, kz_rad_m: f64, kzd_rad_m_s: f64) -> GainVector {
    [kz_rad_m, -kp, 0.0, 0.0, kzd_rad_m_s, -kd_s, 0.0, 0.0]
}

/// The paper's baseline tuning for the de-orbiting phase (§4.4), drift gains in SI.
#[must_use]
pub fn paper_baseline_gain() -> GainVector {
    baseline_gain(1.76, 1.425, 0.004, 0.064)
}

/// Checks that every gain is finite.
///
/// # Errors
/// [`AnalysisError::InvalidParameter`] naming the first non-finite gain.
pub fn validate_gain(gain: &GainVector) -> Result<(), AnalysisError> {
    for &value in gain {
        if !value.is_finite() {
            return Err(AnalysisError::InvalidParameter {
                field: "baseline gain",
                value,
                reason: "every gain must be finite",
            });
        }
    }
    Ok(())
}
