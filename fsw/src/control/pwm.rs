//! Pulse-width modulation of the RACS on/off thrusters (§4.5) over one minor cycle, with the
//! pairs of [`interfaces::RACS_LAYOUT`]: roll+ `{0, 3}`, roll- `{1, 4}`, pitch+ `{0, 4}`,
//! pitch- `{1, 3}`, yaw+ `2`, yaw- `5`.
//!
//! Per axis the on-time is `|torque| dt / torque_of_the_pair` (a pair gives `2 F arm`, a
//! single yaw thruster `F pitch_arm`), clipped to the cycle and zeroed below the minimum
//! on-time, so every pulse respects the minimum impulse bit. Roll and pitch share one thruster
//! whenever both fire (superposition holds: the on-times of a shared thruster add). When the
//! sum exceeds the cycle both are scaled down to fit, keeping the torque direction; if that
//! would push one below the minimum on-time, the larger demand gets the cycle and the smaller
//! waits for the next one.
//!
//! Rate: every minor cycle (20 ms); the modulation period is the minor cycle. Input: torque
//! demand, body axes, N m. Output: on-time per thruster, s from the cycle start.

use interfaces::{ParamTable, RACS_THRUSTERS};

use crate::math::Vec3;

/// Thruster indices of each pure torque (`RACS_LAYOUT` contract).
const ROLL_POS: [usize; 2] = [0, 3];
const ROLL_NEG: [usize; 2] = [1, 4];
const PITCH_POS: [usize; 2] = [0, 4];
const PITCH_NEG: [usize; 2] = [1, 3];
const YAW_POS: usize = 2;
const YAW_NEG: usize = 5;

/// Thruster data of the modulation, from the parameter table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmConfig {
    /// Thrust of one thruster, N.
    pub thrust_n: f64,
    /// Roll moment arm, m.
    pub roll_arm_m: f64,
    /// Pitch and yaw moment arm, m.
    pub pitch_arm_m: f64,
    /// Minimum on-time, s.
    pub min_on_time_s: f64,
    /// Modulation period (the minor cycle), s.
    pub cycle_s: f64,
}

impl PwmConfig {
    /// From the parameter table.
    pub fn from_params(p: &ParamTable) -> Self {
        Self {
            thrust_n: p.racs_thrust_n,
            roll_arm_m: p.racs_roll_arm_m,
            pitch_arm_m: p.racs_pitch_arm_m,
            min_on_time_s: p.racs_min_on_time_s,
            cycle_s: p.minor_cycle_s,
        }
    }

    /// On-time for `|torque_nm|` from a thruster set of torque `set_torque_nm`.
    fn axis_time(&self, torque_nm: f64, set_torque_nm: f64) -> f64 {
        let t = torque_nm.abs() * self.cycle_s / set_torque_nm;
        if !t.is_finite() || t < self.min_on_time_s {
            0.0
        } else if t > self.cycle_s {
            self.cycle_s
        } else {
            t
        }
    }
}

/// On-times of the six thrusters for the body torque `torque_body_nm`, s from cycle start.
pub fn modulate(torque_body_nm: &Vec3, c: &PwmConfig) -> [f64; RACS_THRUSTERS] {
    let mut on = [0.0; RACS_THRUSTERS];
    let pair_roll = 2.0 * c.thrust_n * c.roll_arm_m;
    let pair_pitch = 2.0 * c.thrust_n * c.pitch_arm_m;
    let single_yaw = c.thrust_n * c.pitch_arm_m;
    let mut t_roll = c.axis_time(torque_body_nm.x, pair_roll);
    let mut t_pitch = c.axis_time(torque_body_nm.y, pair_pitch);
    let t_yaw = c.axis_time(torque_body_nm.z, single_yaw);
    if t_roll + t_pitch > c.cycle_s {
        let s = c.cycle_s / (t_roll + t_pitch);
        let (r, p) = (t_roll * s, t_pitch * s);
        if r < c.min_on_time_s || p < c.min_on_time_s {
            if t_roll >= t_pitch {
                t_pitch = 0.0;
            } else {
                t_roll = 0.0;
            }
        } else {
            (t_roll, t_pitch) = (r, p);
        }
    }
    let roll = if torque_body_nm.x >= 0.0 {
        ROLL_POS
    } else {
        ROLL_NEG
    };
    let pitch = if torque_body_nm.y >= 0.0 {
        PITCH_POS
    } else {
        PITCH_NEG
    };
    for i in roll {
        if let Some(o) = on.get_mut(i) {
            *o += t_roll;
        }
    }
    for i in pitch {
        if let Some(o) = on.get_mut(i) {
            *o += t_pitch;
        }
    }
    let yaw = if torque_body_nm.z >= 0.0 {
        YAW_POS
    } else {
        YAW_NEG
    };
    if let Some(o) = on.get_mut(yaw) {
        *o += t_yaw;
    }
    on
}

#[cfg(test)]
mod tests {
    use super::*;
    use interfaces::RACS_LAYOUT;

    fn cfg(min_on: f64) -> PwmConfig {
        PwmConfig {
            thrust_n: 10.0,
            roll_arm_m: 1.0,
            pitch_arm_m: 2.0,
            min_on_time_s: min_on,
            cycle_s: 0.02,
        }
    }

    /// Mean torque over the cycle from the layout (independent check of the pairs).
    fn mean_torque(on: &[f64; 6], c: &PwmConfig) -> Vec3 {
        let mut t = Vec3::zeros();
        for ((ys, f), o) in RACS_LAYOUT.iter().zip(on.iter()) {
            let r = Vec3::new(-c.pitch_arm_m, ys * c.roll_arm_m, 0.0);
            t += r.cross(&(Vec3::new(f[0], f[1], f[2]) * c.thrust_n)) * (o / c.cycle_s);
        }
        t
    }

    #[test]
    fn each_axis_gives_its_torque() {
        let c = cfg(0.001);
        for tq in [
            Vec3::new(5.0, 0.0, 0.0),
            Vec3::new(-5.0, 0.0, 0.0),
            Vec3::new(0.0, 12.0, 0.0),
            Vec3::new(0.0, -12.0, 0.0),
            Vec3::new(0.0, 0.0, 7.0),
            Vec3::new(0.0, 0.0, -7.0),
            Vec3::new(4.0, -8.0, 3.0),
        ] {
            let on = modulate(&tq, &c);
            assert!(
                (mean_torque(&on, &c) - tq).norm() < 1e-9,
                "{tq:?} -> {on:?}"
            );
            assert!(on.iter().all(|&o| (0.0..=c.cycle_s).contains(&o)));
        }
    }

    #[test]
    fn minimum_impulse_bit_is_respected() {
        let c = cfg(0.005);
        // 20 N m pair, 0.02 s cycle: 2 N m needs 2 ms, below the 5 ms minimum.
        assert_eq!(modulate(&Vec3::new(2.0, 0.0, 0.0), &c), [0.0; 6]);
        let on = modulate(&Vec3::new(6.0, 0.0, 0.0), &c);
        assert!((on[0] - 0.006).abs() < 1e-15 && (on[3] - 0.006).abs() < 1e-15);
        // Any combination: every pulse is zero or at least the minimum.
        for k in 0..200 {
            let f = f64::from(k);
            let tq = Vec3::new(
                crate::trig::sin(f) * 30.0,
                crate::trig::cos(1.3 * f) * 50.0,
                crate::trig::sin(0.7 * f) * 25.0,
            );
            let on = modulate(&tq, &c);
            assert!(
                on.iter()
                    .all(|&o| o == 0.0 || (o >= c.min_on_time_s && o <= c.cycle_s + 1e-15)),
                "{on:?}"
            );
        }
    }

    #[test]
    fn saturated_demands_fit_the_cycle() {
        let c = cfg(0.001);
        let on = modulate(&Vec3::new(1.0e3, 1.0e3, 1.0e3), &c);
        assert!(on.iter().all(|&o| o <= c.cycle_s + 1e-15));
        assert!((on[0] - c.cycle_s).abs() < 1e-15);
        let on = modulate(&Vec3::new(f64::NAN, f64::INFINITY, 0.0), &c);
        assert_eq!(on, [0.0; 6]);
    }
}
