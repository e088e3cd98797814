//! The executive: [`FlightProgram`], one minor cycle per [`FlightProgram::run_cycle`]
//! (DESIGN §2, §6). It owns every piece of state (no statics) and wires the pure functions:
//! input acceptance, navigation, guidance (on the [`Schedule`]), flight management, control,
//! commands and telemetry. Time comes only from the sensor frames and the parameter table.

use interfaces::telemetry::{event, health};
use interfaces::{
    ActuatorFrame, FlightMode, FswTelemetry, GuidanceMode, ParamError, ParamTable,
};

use crate::control::pwm::{PwmConfig, modulate};
use crate::control::racs::{rate_damping, retrograde_target, roll_pd, three_axis};
use crate::control::tvc::{TvcConfig, TvcLaw};
use crate::flight_manager::{FlightManager, FmInputs};
use crate::guidance::Guidance;
use crate::inputs::{CycleInput, DEFAULT_MINOR_CYCLE_S, InputMonitor, UNARMED_MAX_STALE_CYCLES};
use crate::math::{Vec3, v3};
use crate::navigation::drift::Drift;
use crate::navigation::{NavHealth, NavInput, Navigation};
use crate::params::{IN_FLIGHT_REFUSAL, validate};
use crate::ports::Ports;
use crate::reference::{BoostReference, Measurement, PlanarState};
use crate::schedule::Schedule;

/// The flight program.
#[derive(Debug, Clone, Copy)]
pub struct FlightProgram {
    params: Option<ParamTable>,
    schedule: Schedule,
    inputs: InputMonitor,
    nav: Navigation,
    guidance: Guidance,
    fm: FlightManager,
    drift: Drift,
    tvc: TvcLaw,
    cycle: u32,
    /// Events raised between cycles (parameter upload), reported by the next cycle.
    pending_events: u32,
}

impl Default for FlightProgram {
    fn default() -> Self {
        Self::new()
    }
}

/// What the control of one cycle produced, for the commands and the telemetry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct ControlOut {
    tvc_cmd_rad: [f64; 2],
    racs_on_time_s: [f64; 6],
    tvc_saturated: bool,
    planar: PlanarState,
}

impl FlightProgram {
    /// Unarmed, no parameter table.
    pub const fn new() -> Self {
        Self {
            params: None,
            schedule: Schedule::new(crate::schedule::DEFAULT_GUIDANCE_DIVIDER),
            inputs: InputMonitor::new(),
            nav: Navigation::new(),
            guidance: Guidance::new(),
            fm: FlightManager::new(),
            drift: Drift::new(),
            tvc: TvcLaw::new(),
            cycle: 0,
            pending_events: 0,
        }
    }

    /// Checks the table ([`ParamTable::check`] and [`crate::params::validate`]) and, if it
    /// passes, applies it from the next cycle and arms (Unarmed to StandOff). A table is
    /// accepted only in Unarmed or StandOff (re-arming keeps StandOff); later it is refused
    /// with [`IN_FLIGHT_REFUSAL`]. A refused table changes nothing: the flight program stays in
    /// its mode on its previous table (Unarmed if none) and the next telemetry reports
    /// `PARAMS_REFUSED`.
    pub fn load_params(&mut self, table: &ParamTable) -> Result<(), ParamError> {
        let result = match self.fm.mode() {
            FlightMode::Unarmed | FlightMode::StandOff => validate(table),
            _ => Err(IN_FLIGHT_REFUSAL),
        };
        match result {
            Ok(()) => {
                self.params = Some(*table);
                self.schedule = Schedule::new(table.guidance_divider);
                self.fm.arm();
                self.pending_events |= event::ARMED;
            }
            Err(_) => self.pending_events |= event::PARAMS_REFUSED,
        }
        result
    }

    /// Current flight mode.
    pub fn mode(&self) -> FlightMode {
        self.fm.mode()
    }

    /// Index of the last minor cycle run (the sensor frame's, or the held one's).
    pub fn cycle(&self) -> u32 {
        self.cycle
    }

    /// Guidance cycles run so far.
    pub fn guidance_runs(&self) -> u32 {
        self.guidance.runs()
    }

    /// Exactly one minor cycle: read, navigate, guidance (on its divider), flight management,
    /// control, command, telemetry.
    pub fn run_cycle<P: Ports>(&mut self, ports: &mut P) {
        let raw = ports.read_sensors();
        let mut events = core::mem::take(&mut self.pending_events);
        let Some(p) = self.params else {
            // Unarmed: nothing to fly; everything off, inputs still counted.
            let input = self.inputs.accept(&raw, DEFAULT_MINOR_CYCLE_S, UNARMED_MAX_STALE_CYCLES);
            self.cycle = input.cycle;
            if input.stale {
                events |= event::INPUT_STALE;
            }
            let cmd = ActuatorFrame { cycle: input.cycle, ..ActuatorFrame::default() };
            ports.command(&cmd);
            let tm = self.telemetry(&input, events, 0, &ControlOut::default(), &NavHealth::default());
            ports.telemetry(&tm);
            return;
        };
        let input = self.inputs.accept(&raw, p.minor_cycle_s, p.max_stale_cycles);
        self.cycle = input.cycle;
        if input.stale {
            events |= event::INPUT_STALE;
        }

        // Navigation, every cycle.
        let nav_health = self.nav.step(&NavInput {
            t_s: input.t_s,
            dt_s: input.dt_s,
            irs: input.irs.map(|i| (i.q_eci_from_body, i.dv_body_mps)),
            gnss: input.gnss.as_ref(),
            probe: input.probe.as_ref(),
        });
        if self.fm.mode() == FlightMode::Boost {
            if let Some(f) = self.guidance.reference_at(input.t_s) {
                self.drift.step(&self.nav.last_dv_eci_mps(), &f.lateral(), input.dt_s);
            }
        }

        // Guidance, on its divider.
        let tasks = self.schedule.tasks(input.cycle);
        if tasks.guidance {
            self.guidance.step(input.t_s, input.cycle);
        }

        // Flight management, every cycle.
        if tasks.flight_management {
            let axial_accel = match input.irs {
                Some(i) if input.irs_fresh && input.dt_s > 0.0 => i.dv_body_mps.x / input.dt_s,
                _ => 0.0,
            };
            let out = self.fm.step(
                &p,
                &FmInputs {
                    t_s: input.t_s,
                    nav_ok: nav_health.nav_ok,
                    inputs_lost: input.lost,
                    thrust_fraction: input.equipment.engine_thrust_fraction,
                    axial_accel_mps2: axial_accel,
                    axial_dv_total_mps: self.nav.axial_dv_total_mps(),
                },
            );
            events |= out.events;
            if out.boost_ended {
                self.guidance.end_boost();
            }
            if out.boost_started {
                events |= self.start_boost(input.t_s, input.cycle);
            }
        }

        let ctl = if tasks.control {
            self.control(&p, &input, &nav_health)
        } else {
            ControlOut::default()
        };
        let cmd = ActuatorFrame {
            cycle: input.cycle,
            tvc_cmd_rad: ctl.tvc_cmd_rad,
            racs_on_time_s: ctl.racs_on_time_s,
            engine_on: self.fm.engine_on(),
            tether_cut: self.fm.tether_cut(),
        };
        ports.command(&cmd);
        let h = Self::health_bits(&input, &nav_health, ctl.tvc_saturated);
        let tm = self.telemetry(&input, events, h, &ctl, &nav_health);
        ports.telemetry(&tm);
    }

    /// Captures the boost reference; Safe if navigation cannot give one.
    fn start_boost(&mut self, t_s: f64, cycle: u32) -> u32 {
        let a = self.nav.avum();
        let law = if self.nav.health().nav_ok {
            BoostReference::capture(&v3(&a.pos_eci_m), &v3(&a.vel_eci_mps), t_s).ok()
        } else {
            None
        };
        match law {
            Some(law) => {
                self.guidance.start_boost(law, t_s, cycle);
                self.drift = Drift::new();
                self.tvc.reset();
                0
            }
            None => self.fm.force_safe(t_s).events,
        }
    }

    /// The control laws of the current mode.
    fn control(&mut self, p: &ParamTable, input: &CycleInput, nav: &NavHealth) -> ControlOut {
        let mut out = ControlOut::default();
        let Some(irs) = input.irs else {
            // No attitude or rates: nothing sensible to fire.
            return out;
        };
        let pwm = PwmConfig::from_params(p);
        let q = &irs.q_eci_from_body;
        let w = &irs.rate_body_rad_s;
        let avum = self.nav.avum();
        let three_axis_torque = |out: &mut ControlOut| -> Vec3 {
            match retrograde_target(&v3(&avum.pos_eci_m), &v3(&avum.vel_eci_mps)) {
                Some(t) if nav.nav_ok => {
                    let r = three_axis(q, w, &t, p.racs_att_kp_nm_per_rad, p.racs_att_kd_nm_s_per_rad);
                    out.planar.roll_error_rad = r.roll_error_rad;
                    r.torque_body_nm
                }
                _ => rate_damping(w, p.racs_att_kd_nm_s_per_rad),
            }
        };
        let torque = match self.fm.mode() {
            FlightMode::Unarmed => Vec3::zeros(),
            FlightMode::StandOff
            | FlightMode::Tensioning
            | FlightMode::Ignition
            | FlightMode::CutOff
            | FlightMode::Coast => three_axis_torque(&mut out),
            FlightMode::Safe => rate_damping(w, p.racs_att_kd_nm_s_per_rad),
            FlightMode::Boost => match self.guidance.reference_at(input.t_s) {
                Some(frame) => {
                    let debris = self.nav.debris();
                    let tether = (nav.probe_ok && nav.nav_ok).then(|| {
                        (
                            v3(&debris.pos_eci_m) - v3(&avum.pos_eci_m),
                            v3(&debris.vel_eci_mps) - v3(&avum.vel_eci_mps),
                        )
                    });
                    out.planar = frame.measure(&Measurement {
                        q_eci_from_body: q,
                        rate_body_rad_s: w,
                        drift: &self.drift,
                        tether,
                    });
                    // Probe lost: drop the debris-angle feedback, fly the baseline (DESIGN §6).
                    let gains = if p.guidance_mode == GuidanceMode::Paper && nav.probe_ok {
                        &p.tvc_gain_paper
                    } else {
                        &p.tvc_gain_baseline
                    };
                    let tvc = self.tvc.step(
                        &out.planar.z,
                        &TvcConfig {
                            gains,
                            ki_per_s: p.tvc_integral_gain_per_s,
                            limit_rad: p.tvc_limit_rad,
                            dt_s: p.minor_cycle_s,
                        },
                    );
                    out.tvc_cmd_rad = tvc.delta_rad;
                    out.tvc_saturated = tvc.saturated;
                    roll_pd(
                        out.planar.roll_error_rad,
                        w,
                        p.racs_roll_kp_nm_per_rad,
                        p.racs_roll_kd_nm_s_per_rad,
                    )
                }
                None => rate_damping(w, p.racs_roll_kd_nm_s_per_rad),
            },
        };
        out.racs_on_time_s = modulate(&torque, &pwm);
        out
    }

    fn health_bits(input: &CycleInput, nav: &NavHealth, tvc_saturated: bool) -> u32 {
        let mut h = 0;
        for (on, bit) in [
            (input.irs_fresh, health::IRS_OK),
            (nav.gnss_ok, health::GNSS_OK),
            (nav.probe_ok, health::PROBE_OK),
            (nav.nav_ok, health::NAV_OK),
            (tvc_saturated, health::TVC_SATURATED),
            (input.held, health::INPUTS_HELD),
        ] {
            if on {
                h |= bit;
            }
        }
        h
    }

    fn telemetry(
        &self,
        input: &CycleInput,
        events: u32,
        health: u32,
        ctl: &ControlOut,
        nav: &NavHealth,
    ) -> FswTelemetry {
        let a = self.nav.avum();
        let (pos, vel) = if nav.nav_ok {
            (a.pos_eci_m, a.vel_eci_mps)
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let z = &ctl.planar.z;
        use crate::reference::state::{PSI, THETA, THETA_DOT};
        let boost_like = matches!(self.fm.mode(), FlightMode::Boost);
        let pick = |i: usize| if boost_like { [z[0][i], z[1][i]] } else { [0.0; 2] };
        FswTelemetry {
            cycle: input.cycle,
            mode: self.fm.mode(),
            events,
            health,
            pos_eci_m: pos,
            vel_eci_mps: vel,
            delta_v_mps: self.fm.delta_v_mps(self.nav.axial_dv_total_mps()),
            drift_m: self.drift.drift_m,
            drift_rate_mps: self.drift.drift_rate_mps,
            attitude_angle_rad: pick(PSI),
            roll_error_rad: ctl.planar.roll_error_rad,
            tether_angle_rad: pick(THETA),
            tether_angle_rate_rad_s: pick(THETA_DOT),
            tvc_cmd_rad: ctl.tvc_cmd_rad,
            iip_lat_rad: 0.0,
            iip_lon_rad: 0.0,
            iip_valid: false,
            frames_rejected: self.inputs.frames_rejected(),
            compute_time_ns: 0,
            wake_lateness_ns: 0,
            frame_age_ns: 0,
            overruns: 0,
        }
    }
}
