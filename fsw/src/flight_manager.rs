//! Flight management: the mode machine (DESIGN §6, issue 2 scope; issue 5 extends it).
//!
//! ```text
//! Unarmed --params accepted--> StandOff --t >= ignition_time_s, nav ok--> Ignition
//! Ignition --thrust confirmed--> Boost --delta-v >= cutoff (or boost timeout)--> CutOff
//! CutOff --tether_cut_delay_s--> Coast (tether cut commanded)
//! any armed mode --inputs lost | ignition timeout | nav lost at ignition--> Safe
//! ```
//! One transition per minor cycle, each raising its event bit. Checks run every minor cycle
//! so the transition lands on the right cycle (DESIGN §2).
//!
//! Tensioning by the RACS (§5.3) is flown as engine tensioning: the RACS layout
//! ([`interfaces::RACS_LAYOUT`]) has no thruster along the body x axis, so it can only give
//! torques and a lateral force, never the axial pull that would bring the tether taut.
//! In `GuidanceMode::Paper` the cut-off is the same delta-v condition until the IIP of issue 5.

use interfaces::telemetry::event;
use interfaces::{FlightMode, ParamTable};

/// Thrust fraction above which the engine is taken as lit.
pub const IGNITION_THRUST_FRACTION: f64 = 0.5;
/// Sensed axial acceleration above which the engine is taken as lit, m/s^2: half the towed
/// acceleration of the nominal scenario (2400 N over 10 t, DESIGN §8), rounded down, and ten
/// times what the RACS can give. (The table carries no mass to derive it from.)
pub const IGNITION_ACCEL_MPS2: f64 = 0.1;
/// Consecutive cycles the thrust must be confirmed (rejects a single corrupt sample).
pub const IGNITION_CONFIRM_CYCLES: u32 = 2;

/// What the flight manager reads each minor cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FmInputs {
    /// Sim time, s.
    pub t_s: f64,
    /// Navigation usable.
    pub nav_ok: bool,
    /// Inputs held beyond `max_stale_cycles`.
    pub inputs_lost: bool,
    /// Engine chamber pressure fraction (equipment status).
    pub thrust_fraction: f64,
    /// Sensed acceleration along the body x axis, m/s^2.
    pub axial_accel_mps2: f64,
    /// Sensed increments along the body x axis summed since start, m/s.
    pub axial_dv_total_mps: f64,
}

/// What the flight manager decided this cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FmOutput {
    /// Event bits raised.
    pub events: u32,
    /// Boost entered this cycle: capture the reference.
    pub boost_started: bool,
    /// Boost left this cycle.
    pub boost_ended: bool,
}

/// The mode machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightManager {
    mode: FlightMode,
    /// Time the current mode was entered, s (`None` until the first cycle after arming).
    t_mode_s: Option<f64>,
    dv_at_ignition_mps: f64,
    ignition_commanded: bool,
    confirm_count: u32,
}

impl Default for FlightManager {
    fn default() -> Self {
        Self::new()
    }
}

impl FlightManager {
    /// Unarmed.
    pub const fn new() -> Self {
        Self {
            mode: FlightMode::Unarmed,
            t_mode_s: None,
            dv_at_ignition_mps: 0.0,
            ignition_commanded: false,
            confirm_count: 0,
        }
    }

    /// Current mode.
    pub fn mode(&self) -> FlightMode {
        self.mode
    }

    /// Arms: Unarmed to StandOff (the parameter table was accepted).
    pub fn arm(&mut self) {
        if self.mode == FlightMode::Unarmed {
            self.enter(FlightMode::StandOff, None);
        }
    }

    /// Engine valve command of the current mode.
    pub fn engine_on(&self) -> bool {
        matches!(self.mode, FlightMode::Ignition | FlightMode::Boost)
    }

    /// Tether cutter command of the current mode (latched by the bench).
    pub fn tether_cut(&self) -> bool {
        self.mode == FlightMode::Coast
    }

    /// Sensed delta-v since the ignition command, m/s (0 before it).
    pub fn delta_v_mps(&self, axial_dv_total_mps: f64) -> f64 {
        if self.ignition_commanded {
            axial_dv_total_mps - self.dv_at_ignition_mps
        } else {
            0.0
        }
    }

    fn enter(&mut self, mode: FlightMode, t_s: Option<f64>) {
        self.mode = mode;
        self.t_mode_s = t_s;
        self.confirm_count = 0;
    }

    /// Forces Safe (a fault found outside the machine, e.g. no reference at boost start).
    pub fn force_safe(&mut self, t_s: f64) -> FmOutput {
        let was_boost = self.mode == FlightMode::Boost;
        if matches!(self.mode, FlightMode::Unarmed | FlightMode::Safe) {
            return FmOutput::default();
        }
        self.enter(FlightMode::Safe, Some(t_s));
        FmOutput {
            events: event::SAFE,
            boost_started: false,
            boost_ended: was_boost,
        }
    }

    /// One minor cycle of event checks.
    pub fn step(&mut self, p: &ParamTable, i: &FmInputs) -> FmOutput {
        if self.mode == FlightMode::Unarmed {
            return FmOutput::default();
        }
        if i.inputs_lost {
            return self.force_safe(i.t_s);
        }
        let t_mode = match self.t_mode_s {
            Some(t) => t,
            None => {
                self.t_mode_s = Some(i.t_s);
                i.t_s
            }
        };
        let in_mode = i.t_s - t_mode;
        let mut out = FmOutput::default();
        match self.mode {
            FlightMode::StandOff | FlightMode::Tensioning => {
                if i.t_s >= p.ignition_time_s && i.nav_ok {
                    self.ignition_commanded = true;
                    self.dv_at_ignition_mps = i.axial_dv_total_mps;
                    self.enter(FlightMode::Ignition, Some(i.t_s));
                    out.events = event::IGNITION_COMMAND;
                } else if i.t_s >= p.ignition_time_s + p.ignition_timeout_s {
                    // Navigation never became usable for the ignition.
                    self.enter(FlightMode::Safe, Some(i.t_s));
                    out.events = event::SAFE | event::TIMEOUT;
                }
            }
            FlightMode::Ignition => {
                let lit = i.thrust_fraction > IGNITION_THRUST_FRACTION
                    || i.axial_accel_mps2 > IGNITION_ACCEL_MPS2;
                self.confirm_count = if lit {
                    self.confirm_count.saturating_add(1)
                } else {
                    0
                };
                if self.confirm_count >= IGNITION_CONFIRM_CYCLES {
                    self.enter(FlightMode::Boost, Some(i.t_s));
                    out.events = event::BOOST;
                    out.boost_started = true;
                } else if in_mode >= p.ignition_timeout_s {
                    self.enter(FlightMode::Safe, Some(i.t_s));
                    out.events = event::SAFE | event::TIMEOUT;
                }
            }
            FlightMode::Boost => {
                let dv = self.delta_v_mps(i.axial_dv_total_mps);
                if dv >= p.cutoff_delta_v_mps {
                    self.enter(FlightMode::CutOff, Some(i.t_s));
                    out.events = event::CUTOFF;
                    out.boost_ended = true;
                } else if in_mode >= p.boost_max_duration_s {
                    self.enter(FlightMode::CutOff, Some(i.t_s));
                    out.events = event::CUTOFF | event::TIMEOUT;
                    out.boost_ended = true;
                }
            }
            FlightMode::CutOff => {
                if in_mode >= p.tether_cut_delay_s {
                    self.enter(FlightMode::Coast, Some(i.t_s));
                    out.events = event::TETHER_CUT | event::COAST;
                }
            }
            FlightMode::Unarmed | FlightMode::Coast | FlightMode::Safe => {}
        }
        out
    }
}
