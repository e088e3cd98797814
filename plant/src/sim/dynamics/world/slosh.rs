//! The sloshing masses in the AVUM's and the debris' tanks: where they sit in the state vector,
//! their modes and what they do to the tank (DESIGN §5).

use nalgebra::{UnitQuaternion, Vector3};

use super::World;
use crate::sim::dynamics::state::{self, AVUM, BEADS, BodyBlock, DEBRIS, set_vec3, vec3};
use crate::sim::slosh::{
    AXIAL_DAMPING_RATIO, AXIAL_FREQ_RAD_S, SloshMode, SloshTank, spring_accel_body,
};

impl World {
    /// The tank of `body` (`AVUM` or `DEBRIS`) if it has a slosh model.
    pub(super) fn slosh_tank(&self, body: BodyBlock) -> Option<SloshTank> {
        if body == AVUM {
            self.params.avum_slosh
        } else {
            self.params.debris_slosh
        }
    }

    /// Offset in the state vector of `body`'s sloshing mass (position then velocity, ECI), after
    /// the beads, the AVUM's first; `None` without a slosh model.
    pub fn slosh_block(&self, body: BodyBlock) -> Option<usize> {
        self.slosh_tank(body)?;
        let first = BEADS + 6 * self.beads();
        Some(if body == DEBRIS && self.params.avum_slosh.is_some() {
            first + 6
        } else {
            first
        })
    }

    /// The AVUM's first slosh mode with the propellant left in `y`.
    pub fn avum_slosh_mode(&self, y: &[f64]) -> Option<SloshMode> {
        let liquid_kg = y[state::MASS] - self.params.avum_dry_mass_kg;
        self.params.avum_slosh?.first_mode(liquid_kg)
    }

    /// The debris' first slosh mode (its residual liquid is constant).
    pub fn debris_slosh_mode(&self) -> Option<SloshMode> {
        self.params
            .debris_slosh?
            .first_mode(self.params.debris_liquid_kg)
    }

    /// Sloshing mass of `body` (state at `at`): its derivative into `d`, and what it does to the
    /// tank: force (ECI, N), torque about the centre of mass (body axes, N m) and the mass it
    /// takes out of the rigid body (kg). The lateral spring is `m1 a / L1` with `a` the axial
    /// specific force of the body from its other forces (`specific_eci_mps2`), so the frequency
    /// follows the sensed acceleration and the fill level (`mode`); the mass sits on a stiff
    /// rail axially ([`AXIAL_FREQ_RAD_S`]). Without liquid the mass rides the rail rigidly and
    /// weighs nothing.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn slosh(
        &self,
        y: &[f64],
        d: &mut [f64],
        at: usize,
        body: BodyBlock,
        q: &UnitQuaternion<f64>,
        mode: Option<SloshMode>,
        specific_eci_mps2: Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>, f64) {
        let (arm_m, zeta) = self
            .slosh_tank(body)
            .map_or((0.0, 1.0), |t| (t.arm_m, t.damping_ratio));
        let (pos, vel) = (vec3(y, at), vec3(y, at + 3));
        let w = body.rate_body_rad_s(y);
        let rel_body = q.inverse() * (pos - body.pos_eci_m(y));
        let offset = rel_body - Vector3::new(arm_m, 0.0, 0.0);
        let rate = q.inverse() * (vel - body.vel_eci_mps(y)) - w.cross(&rel_body);
        let (mass_kg, lateral_rad_s, zeta) = match mode {
            Some(m) => {
                let axial = (q.inverse() * specific_eci_mps2).x;
                (m.mass_kg, m.frequency_rad_s(axial), zeta)
            }
            None => (0.0, AXIAL_FREQ_RAD_S, AXIAL_DAMPING_RATIO),
        };
        let acc_body = Vector3::from(spring_accel_body(
            offset.into(),
            rate.into(),
            lateral_rad_s,
            zeta,
        ));
        set_vec3(d, at, &vel);
        set_vec3(
            d,
            at + 3,
            &(self.params.gravity.accel_eci_mps2(&pos) + q * acc_body),
        );
        let on_tank_body = -mass_kg * acc_body;
        (q * on_tank_body, rel_body.cross(&on_tank_body), mass_kg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::dynamics::HeldCommands;
    use crate::sim::dynamics::state::{N_CORE, Rk4};
    use crate::sim::initial::initial_world;

    fn world() -> World {
        initial_world(&crate::scenario::load_nominal())
    }

    /// A free-flying AVUM (tether cut) under full thrust with no mass flow, its sloshing mass
    /// displaced 1 cm sideways: the lateral offset from the rest position (body axes, m) at each
    /// cycle over `duration_s`, and the axial specific force it flies at (m/s^2).
    fn free_slosh(tank: SloshTank, propellant_kg: f64, duration_s: f64) -> (Vec<f64>, f64) {
        let mut w = world();
        w.params.avum_slosh = Some(tank);
        w.params.avum_dry_mass_kg = w.params.avum_mass_kg - propellant_kg;
        w.params.isp_s = 1e12;
        let n = N_CORE + 6 * w.beads() + 6;
        w.y.resize(n, 0.0);
        w.rk = Rk4::new(n);
        w.tether_cut = true;
        w.y[state::ENGINE] = 1.0;
        w.place_slosh_at_rest();
        let at = w.slosh_block(AVUM).unwrap_or(0);
        let q = AVUM.q_eci_from_body(&w.y);
        let displaced = vec3(&w.y, at) + q * Vector3::new(0.0, 0.01, 0.0);
        set_vec3(&mut w.y, at, &displaced);
        let cmd = HeldCommands {
            engine_on: true,
            ..HeldCommands::default()
        };
        let accel = w.params.thrust_n / w.params.avum_mass_kg;
        let mut out = Vec::new();
        for _ in 0..(duration_s / 0.02) as usize {
            w.advance(0.02, &cmd, &[0.0; 6]);
            let q = AVUM.q_eci_from_body(&w.y);
            let rel = q.inverse() * (vec3(&w.y, at) - AVUM.pos_eci_m(&w.y));
            out.push(rel.y);
        }
        (out, accel)
    }

    /// Angular frequency of a sampled oscillation (every 0.02 s) from its first and last zero
    /// crossings, rad/s.
    fn zero_crossing_frequency(x: &[f64]) -> f64 {
        let mut crossings = Vec::new();
        for (i, pair) in x.windows(2).enumerate() {
            if (pair[0] > 0.0) != (pair[1] > 0.0) {
                crossings.push(0.02 * (i as f64 + pair[0] / (pair[0] - pair[1])));
            }
        }
        let (first, last) = (crossings[0], crossings[crossings.len() - 1]);
        std::f64::consts::PI * (crossings.len() - 1) as f64 / (last - first)
    }

    #[test]
    fn a_small_tank_sloshes_at_the_closed_form_frequency() {
        // 10 kg in a 0.3 m tank: an 8 kg sloshing mass on a 2 t AVUM, so the tank is as good
        // as held and the 6-DOF integration must give Dodge's closed form.
        let tank = SloshTank {
            radius_m: 0.3,
            liquid_density_kg_m3: 1150.0,
            arm_m: 0.0,
            damping_ratio: 0.0,
        };
        let (y, accel) = free_slosh(tank, 10.0, 30.0);
        let measured = zero_crossing_frequency(&y);
        let closed = crate::sim::slosh::closed_form_frequency_rad_s(
            tank.radius_m,
            tank.fill_height_m(10.0),
            accel,
        );
        assert!(
            (measured / closed - 1.0).abs() < 0.01,
            "{measured} vs {closed}"
        );
        assert!(
            y.iter().all(|v| v.abs() < 0.0102),
            "the undamped swing stays at its 1 cm"
        );
    }

    #[test]
    fn the_avums_slosh_matches_the_linear_model_of_the_analysis() {
        // The full AVUM tank of config/slosh.toml (205 kg sloshing, rest 0.2 m aft of the centre
        // of mass): the coupled frequency of the plant's spring-mass on its rail against the
        // pendulum of the ground analysis' linear model (the debris made negligible, as the cut
        // tether makes it here).
        use crate::ground::analysis::params::PlanarModelParams;
        use crate::ground::analysis::robust_model::{RobustModel, SloshPendulum};
        let tank = SloshTank {
            radius_m: 0.5,
            liquid_density_kg_m3: 1150.0,
            arm_m: -0.2,
            damping_ratio: 0.0,
        };
        let (y, _) = free_slosh(tank, 950.0, 30.0);
        let measured = zero_crossing_frequency(&y);
        let p = world().params;
        let Some(mode) = tank.first_mode(950.0) else {
            panic!("no mode");
        };
        let model = RobustModel {
            params: PlanarModelParams {
                thrust_n: p.thrust_n,
                launcher_mass_kg: p.avum_mass_kg,
                debris_mass_kg: 1e-3,
                tether_length_m: 1000.0,
                launcher_pivot_arm_m: p.pivot_arm_m,
                debris_attach_arm_m: 3.0,
                launcher_inertia_kg_m2: p.avum_inertia_kg_m2[2],
                debris_inertia_kg_m2: 1e-3,
            },
            avum_slosh: Some(SloshPendulum {
                mass_kg: mode.mass_kg,
                length_m: mode.pendulum_length_m,
                arm_m: tank.arm_m,
                damping_ratio: 0.0,
            }),
            debris_slosh: None,
            structural_damping_ratio: 0.0,
            actuator_natural_freq_rad_s: f64::INFINITY,
            actuator_damping: 1.0,
            delay_s: 0.0,
        };
        let lp = model.assemble(&[0.0; 8]).unwrap_or_else(|e| panic!("{e}"));
        let alone = mode.frequency_rad_s(model.tow_accel_mps2());
        let linear = crate::ground::analysis::eigen::eigenvalues(&lp.plant_a)
            .unwrap_or_else(|e| panic!("{e}"))
            .iter()
            .map(|s| s.im)
            .filter(|&w| w > 0.5 * alone && w < 2.0 * alone)
            .fold(f64::NAN, f64::max);
        assert!(
            (measured / linear - 1.0).abs() < 0.005,
            "plant {measured}, linear {linear}, tank held {alone}"
        );
    }
}
