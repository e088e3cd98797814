//! The two bodies, the tether and the AVUM's equipment, advanced over one minor cycle with the
//! commands held (DESIGN §2, §5).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use super::gravity::{GravityModel, gravity_gradient_torque_body_nm};
use super::state::{self, AVUM, BodyBlock, DEBRIS, N, StateVector, rk4_step, set_vec3, vec3};
use super::tether::{TetherModel, tether_force};
use interfaces::{RACS_LAYOUT, RACS_THRUSTERS};

/// Standard gravity for Isp, m/s^2.
pub const G0_MPS2: f64 = 9.806_65;

/// Physical parameters of the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantParams {
    /// Gravity model.
    pub gravity: GravityModel,
    /// AVUM mass with the usable propellant, kg.
    pub avum_mass_kg: f64,
    /// AVUM dry mass (mass at depletion), kg.
    pub avum_dry_mass_kg: f64,
    /// AVUM inertia at `avum_mass_kg` [roll, pitch, yaw] about its centre of mass, kg m^2.
    pub avum_inertia_kg_m2: [f64; 3],
    /// Distance from the AVUM centre of mass aft to the nozzle pivot and tether attachment (l1), m.
    pub pivot_arm_m: f64,
    /// Engine vacuum thrust, N.
    pub thrust_n: f64,
    /// Engine specific impulse, s.
    pub isp_s: f64,
    /// Thrust build-up time constant, s.
    pub engine_rise_time_s: f64,
    /// Thrust tail-off time constant, s.
    pub engine_tail_off_s: f64,
    /// TVC deflection limit, rad.
    pub tvc_limit_rad: f64,
    /// TVC rate limit, rad/s.
    pub tvc_rate_limit_rad_s: f64,
    /// TVC actuator natural frequency, rad/s.
    pub tvc_natural_freq_rad_s: f64,
    /// TVC actuator damping ratio.
    pub tvc_damping: f64,
    /// Thrust of one RACS thruster, N.
    pub racs_thrust_n: f64,
    /// RACS roll arm y_a, m.
    pub racs_roll_arm_m: f64,
    /// RACS pitch arm x_r, m.
    pub racs_pitch_arm_m: f64,
    /// Debris mass, kg.
    pub debris_mass_kg: f64,
    /// Debris inertia [roll, pitch, yaw] about its centre of mass, kg m^2.
    pub debris_inertia_kg_m2: [f64; 3],
    /// Distance from the debris attachment to its centre of mass along debris body x (l2), m.
    pub debris_attach_arm_m: f64,
    /// Tether.
    pub tether: TetherModel,
}

/// Commands held over an integration sub-interval.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeldCommands {
    /// TVC deflection commands [y, z], rad.
    pub tvc_cmd_rad: [f64; 2],
    /// Engine valve open.
    pub engine_on: bool,
    /// RACS thrusters firing.
    pub racs_on: [bool; RACS_THRUSTERS],
}

/// Quantities derived from the state for logging and sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// Tether tension, N.
    pub tension_n: f64,
    /// Thrust magnitude, N.
    pub thrust_n: f64,
}

/// Plant state and parameters.
#[derive(Debug, Clone)]
pub struct World {
    /// Parameters.
    pub params: PlantParams,
    /// Sim time, s.
    pub t_s: f64,
    /// State vector.
    pub y: StateVector,
    /// Tether cut (latched).
    pub tether_cut: bool,
    /// Largest integration step, s.
    pub max_step_s: f64,
}

fn diag(v: [f64; 3]) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::from(v))
}

fn quat_derivative(y: &StateVector, b: BodyBlock, out: &mut StateVector) {
    let o = b.0 + 6;
    let q = Quaternion::new(y[o], y[o + 1], y[o + 2], y[o + 3]);
    let w = b.rate_body_rad_s(y);
    let qd = q * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5;
    out[o..o + 4].copy_from_slice(&[qd.w, qd.i, qd.j, qd.k]);
}

/// Euler's equation: body angular acceleration, rad/s^2.
fn euler(inertia: &Matrix3<f64>, w: &Vector3<f64>, torque: &Vector3<f64>) -> Vector3<f64> {
    let inv = Matrix3::from_diagonal(&inertia.diagonal().map(|j| 1.0 / j));
    inv * (torque - w.cross(&(inertia * w)))
}

impl World {
    /// AVUM inertia about its centre of mass at the current mass (scaled with mass), kg m^2.
    pub fn avum_inertia(&self, y: &StateVector) -> Matrix3<f64> {
        diag(self.params.avum_inertia_kg_m2) * (y[state::MASS] / self.params.avum_mass_kg)
    }

    /// Attachment points and their velocities (AVUM pivot, debris attachment), ECI.
    pub fn attachments(&self, y: &StateVector) -> [(Vector3<f64>, Vector3<f64>); 2] {
        let point = |b: BodyBlock, r_body: Vector3<f64>| {
            let q = b.q_eci_from_body(y);
            let w = b.rate_body_rad_s(y);
            (
                b.pos_eci_m(y) + q * r_body,
                b.vel_eci_mps(y) + q * w.cross(&r_body),
            )
        };
        [
            point(AVUM, Vector3::new(-self.params.pivot_arm_m, 0.0, 0.0)),
            point(
                DEBRIS,
                Vector3::new(self.params.debris_attach_arm_m, 0.0, 0.0),
            ),
        ]
    }

    /// Tether force on AVUM (ECI, N) and tension (N); zero once cut.
    pub fn tether(&self, y: &StateVector) -> (Vector3<f64>, f64) {
        if self.tether_cut {
            return (Vector3::zeros(), 0.0);
        }
        let [(p1, v1), (p2, v2)] = self.attachments(y);
        tether_force(&self.params.tether, &p1, &v1, &p2, &v2)
    }

    fn propellant_left(&self, y: &StateVector) -> bool {
        y[state::MASS] > self.params.avum_dry_mass_kg
    }

    /// Time derivative of the state under held commands.
    pub fn derivative(&self, y: &StateVector, cmd: &HeldCommands) -> StateVector {
        let p = &self.params;
        let mut d = [0.0; N];
        let q_a = AVUM.q_eci_from_body(y);
        let q_d = DEBRIS.q_eci_from_body(y);
        let w_a = AVUM.rate_body_rad_s(y);
        let w_d = DEBRIS.rate_body_rad_s(y);
        let m_a = y[state::MASS];
        let r_a = AVUM.pos_eci_m(y);
        let r_d = DEBRIS.pos_eci_m(y);

        // Engine: first-order build-up and tail-off; the valve closes at depletion.
        let burning = cmd.engine_on && self.propellant_left(y);
        let f = y[state::ENGINE];
        d[state::ENGINE] = if burning {
            (1.0 - f) / p.engine_rise_time_s
        } else {
            -f / p.engine_tail_off_s
        };
        let thrust = p.thrust_n * f.clamp(0.0, 1.0);
        d[state::MASS] = if self.propellant_left(y) {
            -thrust / (p.isp_s * G0_MPS2)
        } else {
            0.0
        };

        // TVC: second-order actuator on the (position-limited) command.
        for ch in 0..2 {
            let pos = y[state::TVC_POS + ch];
            let rate = y[state::TVC_RATE + ch];
            let target = cmd.tvc_cmd_rad[ch].clamp(-p.tvc_limit_rad, p.tvc_limit_rad);
            let wn = p.tvc_natural_freq_rad_s;
            d[state::TVC_POS + ch] = rate;
            d[state::TVC_RATE + ch] = wn * wn * (target - pos) - 2.0 * p.tvc_damping * wn * rate;
        }
        let (dy, dz) = (y[state::TVC_POS], y[state::TVC_POS + 1]);
        let thrust_dir_body = Vector3::new(dy.cos() * dz.cos(), -dy.sin(), -dy.cos() * dz.sin());
        let thrust_body = thrust * thrust_dir_body;
        let pivot_body = Vector3::new(-p.pivot_arm_m, 0.0, 0.0);
        let mut force_body = thrust_body;
        let mut torque_a = pivot_body.cross(&thrust_body);

        for (i, &(side, dir)) in RACS_LAYOUT.iter().enumerate() {
            if cmd.racs_on[i] {
                let f_body = p.racs_thrust_n * Vector3::from(dir);
                let at = Vector3::new(-p.racs_pitch_arm_m, side * p.racs_roll_arm_m, 0.0);
                force_body += f_body;
                torque_a += at.cross(&f_body);
            }
        }

        // Tether: force along the line between the attachments, applied at each.
        let (tether_on_avum, _) = self.tether(y);
        let tether_body_a = q_a.inverse() * tether_on_avum;
        torque_a += pivot_body.cross(&tether_body_a);
        let attach_d = Vector3::new(p.debris_attach_arm_m, 0.0, 0.0);
        let tether_body_d = q_d.inverse() * (-tether_on_avum);
        let mut torque_d = attach_d.cross(&tether_body_d);

        let inertia_a = self.avum_inertia(y);
        let inertia_d = diag(p.debris_inertia_kg_m2);
        torque_a += gravity_gradient_torque_body_nm(&(q_a.inverse() * r_a), &inertia_a);
        torque_d += gravity_gradient_torque_body_nm(&(q_d.inverse() * r_d), &inertia_d);

        let nongrav_a = (q_a * force_body + tether_on_avum) / m_a;
        let nongrav_d = -tether_on_avum / p.debris_mass_kg;

        set_vec3(&mut d, AVUM.0, &AVUM.vel_eci_mps(y));
        set_vec3(
            &mut d,
            AVUM.0 + 3,
            &(p.gravity.accel_eci_mps2(&r_a) + nongrav_a),
        );
        set_vec3(&mut d, AVUM.0 + 10, &euler(&inertia_a, &w_a, &torque_a));
        set_vec3(&mut d, DEBRIS.0, &DEBRIS.vel_eci_mps(y));
        set_vec3(
            &mut d,
            DEBRIS.0 + 3,
            &(p.gravity.accel_eci_mps2(&r_d) + nongrav_d),
        );
        set_vec3(&mut d, DEBRIS.0 + 10, &euler(&inertia_d, &w_d, &torque_d));
        quat_derivative(y, AVUM, &mut d);
        quat_derivative(y, DEBRIS, &mut d);
        set_vec3(&mut d, state::SENSED_DV, &nongrav_a);
        d
    }

    /// Advances by `dt_s` with `cmd` held, RACS thruster `i` firing for the first
    /// `racs_on_time_s[i]` of the interval; steps are split at every pulse edge.
    pub fn advance(
        &mut self,
        dt_s: f64,
        cmd: &HeldCommands,
        racs_on_time_s: &[f64; RACS_THRUSTERS],
    ) {
        let mut edges: [f64; RACS_THRUSTERS + 1] = [dt_s; RACS_THRUSTERS + 1];
        for (e, &on) in edges.iter_mut().zip(racs_on_time_s) {
            *e = on.clamp(0.0, dt_s);
        }
        edges.sort_by(f64::total_cmp);
        let mut t0 = 0.0;
        for &t1 in &edges {
            if t1 <= t0 {
                continue;
            }
            let mut held = *cmd;
            for (on, &time) in held.racs_on.iter_mut().zip(racs_on_time_s) {
                *on = time >= t1;
            }
            self.integrate(t1 - t0, &held);
            t0 = t1;
        }
    }

    fn integrate(&mut self, span_s: f64, cmd: &HeldCommands) {
        let steps = (span_s / self.max_step_s).ceil().max(1.0) as usize;
        let h = span_s / steps as f64;
        for _ in 0..steps {
            let f = |_t: f64, y: &StateVector| self.derivative(y, cmd);
            let mut next = rk4_step(&f, self.t_s, &self.y, h);
            AVUM.normalize_attitude(&mut next);
            DEBRIS.normalize_attitude(&mut next);
            let p = &self.params;
            for ch in 0..2 {
                let rate = &mut next[state::TVC_RATE + ch];
                *rate = rate.clamp(-p.tvc_rate_limit_rad_s, p.tvc_rate_limit_rad_s);
                let pos = &mut next[state::TVC_POS + ch];
                if pos.abs() >= p.tvc_limit_rad {
                    *pos = pos.clamp(-p.tvc_limit_rad, p.tvc_limit_rad);
                    next[state::TVC_RATE + ch] = 0.0;
                }
            }
            next[state::MASS] = next[state::MASS].max(self.params.avum_dry_mass_kg);
            next[state::ENGINE] = next[state::ENGINE].clamp(0.0, 1.0);
            self.y = next;
            self.t_s += h;
        }
    }

    /// Tension and thrust now.
    pub fn derived(&self) -> Derived {
        Derived {
            tension_n: self.tether(&self.y).1,
            thrust_n: self.params.thrust_n * self.y[state::ENGINE],
        }
    }

    /// AVUM sensed velocity increment accumulated since the last call, ECI, m/s (resets it).
    pub fn take_sensed_dv_eci(&mut self) -> Vector3<f64> {
        let dv = vec3(&self.y, state::SENSED_DV);
        set_vec3(&mut self.y, state::SENSED_DV, &Vector3::zeros());
        dv
    }
}

/// A body's full attitude-and-orbit state, for initialisation.
#[derive(Debug, Clone, Copy)]
pub struct BodyInit {
    /// Position, ECI, m.
    pub pos_eci_m: Vector3<f64>,
    /// Velocity, ECI, m/s.
    pub vel_eci_mps: Vector3<f64>,
    /// Attitude body to ECI.
    pub q_eci_from_body: UnitQuaternion<f64>,
    /// Rate, body, rad/s.
    pub rate_body_rad_s: Vector3<f64>,
}

impl World {
    /// A world at t = 0 with both bodies as given, engine off, TVC centred.
    pub fn new(params: PlantParams, avum: BodyInit, debris: BodyInit, max_step_s: f64) -> Self {
        let mut y = [0.0; N];
        AVUM.set(
            &mut y,
            &avum.pos_eci_m,
            &avum.vel_eci_mps,
            &avum.q_eci_from_body,
            &avum.rate_body_rad_s,
        );
        DEBRIS.set(
            &mut y,
            &debris.pos_eci_m,
            &debris.vel_eci_mps,
            &debris.q_eci_from_body,
            &debris.rate_body_rad_s,
        );
        y[state::MASS] = params.avum_mass_kg;
        Self {
            params,
            t_s: 0.0,
            y,
            tether_cut: false,
            max_step_s,
        }
    }
}
