//! Sensors seen by the flight program (DESIGN §5). For now ideal: the true state sampled at the
//! frame rates of the scenario, the IRS velocity increment exact.

use interfaces::{EquipmentStatus, GnssFix, IrsSample, SensorFrame};

use crate::dynamics::World;
use crate::dynamics::state::{self, AVUM, DEBRIS};

/// Produces the sensor frame of each minor cycle.
#[derive(Debug, Clone)]
pub struct Sensors {
    gnss_every_cycles: u32,
    probe_every_cycles: u32,
}

/// What the bench's equipment reports back besides the dynamics state.
#[derive(Debug, Clone, Copy, Default)]
pub struct EquipmentEcho {
    /// Engine valve open (as applied).
    pub engine_on: bool,
}

impl Sensors {
    /// Sensors with fix periods given in seconds, for a minor cycle `minor_cycle_s`.
    pub fn new(gnss_period_s: f64, probe_period_s: f64, minor_cycle_s: f64) -> Self {
        let every = |p: f64| ((p / minor_cycle_s).round() as u32).max(1);
        Self {
            gnss_every_cycles: every(gnss_period_s),
            probe_every_cycles: every(probe_period_s),
        }
    }

    /// The frame opening minor cycle `cycle` at the world's current time; consumes the
    /// velocity increment accumulated over the cycle just integrated.
    pub fn sample(&mut self, cycle: u32, world: &mut World, echo: EquipmentEcho) -> SensorFrame {
        let dv_eci = world.take_sensed_dv_eci();
        let y = &world.y;
        let q = AVUM.q_eci_from_body(y);
        let dv_body = q.inverse() * dv_eci;
        let qq = q.quaternion();
        let fix = |b: state::BodyBlock| GnssFix {
            t_fix_s: world.t_s,
            pos_eci_m: b.pos_eci_m(y).into(),
            vel_eci_mps: b.vel_eci_mps(y).into(),
        };
        SensorFrame {
            cycle,
            t_s: world.t_s,
            irs: IrsSample {
                q_eci_from_body: [qq.w, qq.i, qq.j, qq.k],
                rate_body_rad_s: AVUM.rate_body_rad_s(y).into(),
                dv_body_mps: dv_body.into(),
                valid: true,
            },
            gnss: cycle
                .is_multiple_of(self.gnss_every_cycles)
                .then(|| fix(AVUM)),
            probe: cycle
                .is_multiple_of(self.probe_every_cycles)
                .then(|| fix(DEBRIS)),
            equipment: EquipmentStatus {
                engine_on: echo.engine_on,
                engine_thrust_fraction: y[state::ENGINE],
                tvc_meas_rad: [y[state::TVC_POS], y[state::TVC_POS + 1]],
                tether_cut: world.tether_cut,
            },
        }
    }
}
