//! The bench's verdict on a run (DESIGN §5): what happened, and how well, from the true state.

use interfaces::host::Percentiles;
use interfaces::telemetry::event;
use interfaces::{FlightMode, FswTelemetry};
use nalgebra::Vector3;
use serde::Serialize;

use crate::sim::dynamics::World;
use crate::sim::dynamics::state::{self, AVUM};

/// Percentiles in microseconds, as written to `summary.json`.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct PercentilesUs {
    /// Median, µs.
    pub p50: f64,
    /// 99th percentile, µs.
    pub p99: f64,
    /// 99.9th percentile, µs.
    pub p99_9: f64,
    /// Maximum, µs.
    pub max: f64,
    /// Samples.
    pub samples: usize,
}

impl PercentilesUs {
    /// From samples in ns.
    pub fn from_ns(samples_ns: &mut [f64]) -> Self {
        let p = Percentiles::of(samples_ns);
        Self {
            p50: p.p50 / 1e3,
            p99: p.p99 / 1e3,
            p99_9: p.p999 / 1e3,
            max: p.max / 1e3,
            samples: p.count,
        }
    }
}

/// Cycle timing of the fsw.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Timing {
    /// Compute time of the fsw core per minor cycle.
    pub fsw_cycle_compute_us: PercentilesUs,
    /// Wake-up lateness (real time only).
    pub wake_lateness_us: Option<PercentilesUs>,
    /// Age of the sensor frame at wake-up (real time only).
    pub frame_age_us: Option<PercentilesUs>,
    /// Overrun cycles (real time only).
    pub overruns: Option<u32>,
    /// Sensor frames the fsw found missing in real time (frame not yet there at wake-up).
    pub stale_frames: Option<u32>,
}

/// Accumulates the statistics of a run cycle by cycle.
#[derive(Debug, Default)]
pub struct Judge {
    minor_cycle_s: f64,
    /// Minor cycles run.
    pub cycles: u32,
    ignition_time_s: Option<f64>,
    boost_start_mass_kg: Option<f64>,
    /// Cut-off time, s.
    pub cutoff_time_s: Option<f64>,
    /// Tether cut time, s.
    pub tether_cut_time_s: Option<f64>,
    cutoff_mass_kg: Option<f64>,
    /// Delta-v sensed from ignition to cut-off (true), m/s.
    pub delta_v_mps: f64,
    /// Largest tension, N.
    pub max_tether_tension_n: f64,
    /// Time with a slack tether after it first took the load, before the cut, s.
    pub tether_slack_time_s: f64,
    tether_loaded: bool,
    /// Largest tether angle to the aft axis during the boost, deg.
    pub max_tether_angle_deg: f64,
    /// Largest angle of the thrust axis from the boost reference during the boost, deg.
    pub max_attitude_error_deg: f64,
    /// Last flight mode.
    pub last_mode: FlightMode,
    /// Safe mode was entered.
    pub safe: bool,
    compute_ns: Vec<f64>,
    lateness_ns: Vec<f64>,
    frame_age_ns: Vec<f64>,
    /// Overruns reported by the fsw.
    pub overruns: u32,
    /// Frames the fsw reported missing or rejected.
    pub fsw_frames_rejected: u32,
    reference: Option<BoostReference>,
    /// The flight program's IIP at the cut-off cycle, (lat, lon) deg.
    pub iip_at_cutoff_deg: Option<(f64, f64)>,
    /// The flight program's debris IIP at the cut-off, (lat, lon) deg: refreshed by the
    /// flight program on the minor cycle after the cut-off cycle (`fsw::guidance`), so taken
    /// from that cycle's telemetry.
    pub iip_debris_at_cutoff_deg: Option<(f64, f64)>,
    debris_iip_due: bool,
    /// Largest |drift| per channel during the boost (navigation), m.
    pub max_drift_m: [f64; 2],
    /// RMS of the TVC deflection command during the boost, per channel, rad.
    pub tvc_rms_rad: [f64; 2],
    tvc_sq_sum: [f64; 2],
    boost_cycles: u32,
    late_window: std::collections::VecDeque<[f64; 2]>,
}

/// The boost reference of the bench, built from the true state at boost start the same way the
/// flight program builds its own (linear pitch law at the orbital rate, §4.3).
#[derive(Debug, Clone, Copy)]
struct BoostReference {
    t0_s: f64,
    e1_0: Vector3<f64>,
    normal: Vector3<f64>,
    rate_rad_s: f64,
}

impl BoostReference {
    /// Debris attitude `alpha` per channel `[in-plane e2, out-of-plane e3]`, rad: the angle
    /// of the debris body's `-x` axis (attachment to centre of mass, DESIGN §4) from `-e1`
    /// toward the lateral axis, as `psi` is measured for the AVUM (§6.2).
    fn debris_alpha_rad(&self, world: &World) -> [f64; 2] {
        let e1 = self.thrust_axis(world.t_s);
        let e3 = self.normal;
        let e2 = e3.cross(&e1);
        let a = -(crate::sim::dynamics::state::DEBRIS.q_eci_from_body(&world.y) * Vector3::x());
        [e2, e3].map(|e| a.dot(&e).atan2(-a.dot(&e1)))
    }

    fn from_world(world: &World) -> Self {
        let r = AVUM.pos_eci_m(&world.y);
        let v = AVUM.vel_eci_mps(&world.y);
        let h = r.cross(&v);
        Self {
            t0_s: world.t_s,
            e1_0: -v.normalize(),
            normal: h.normalize(),
            rate_rad_s: h.norm() / r.norm_squared(),
        }
    }
    fn thrust_axis(&self, t_s: f64) -> Vector3<f64> {
        let angle = self.rate_rad_s * (t_s - self.t0_s);
        nalgebra::UnitQuaternion::from_axis_angle(
            &nalgebra::Unit::new_unchecked(self.normal),
            angle,
        ) * self.e1_0
    }
}

impl Judge {
    /// A judge for cycles of `minor_cycle_s`.
    pub fn new(minor_cycle_s: f64) -> Self {
        Self {
            minor_cycle_s,
            ..Self::default()
        }
    }

    /// Takes one cycle: the world at its start, the fsw's telemetry, the tension and tether angle.
    pub fn cycle(
        &mut self,
        world: &World,
        tm: &FswTelemetry,
        tension_n: f64,
        tether_angle_rad: f64,
    ) {
        self.cycles += 1;
        let t = world.t_s;
        let mass = world.y[state::MASS];
        if tm.events & event::IGNITION_COMMAND != 0 && self.ignition_time_s.is_none() {
            self.ignition_time_s = Some(t);
            self.boost_start_mass_kg = Some(mass);
        }
        if tm.events & event::BOOST != 0 && self.reference.is_none() {
            self.reference = Some(BoostReference::from_world(world));
        }
        if tm.events & event::CUTOFF != 0 && self.cutoff_time_s.is_none() {
            self.cutoff_time_s = Some(t);
            self.cutoff_mass_kg = Some(mass);
            if tm.iip_valid {
                self.iip_at_cutoff_deg =
                    Some((tm.iip_lat_rad.to_degrees(), tm.iip_lon_rad.to_degrees()));
            }
            self.debris_iip_due = true;
        } else if core::mem::take(&mut self.debris_iip_due) && tm.iip_debris_valid {
            self.iip_debris_at_cutoff_deg = Some((
                tm.iip_debris_lat_rad.to_degrees(),
                tm.iip_debris_lon_rad.to_degrees(),
            ));
        }
        if tm.events & event::TETHER_CUT != 0 && self.tether_cut_time_s.is_none() {
            self.tether_cut_time_s = Some(t);
        }
        self.safe |= tm.mode == FlightMode::Safe;
        self.last_mode = tm.mode;
        self.max_tether_tension_n = self.max_tether_tension_n.max(tension_n);
        let dt = self.minor_cycle_s;
        if !world.tether_cut {
            if tension_n > 0.0 {
                self.tether_loaded = true;
            } else if self.tether_loaded {
                self.tether_slack_time_s += dt;
            }
        }
        if tm.mode == FlightMode::Boost {
            self.boost_cycles += 1;
            for ch in 0..2 {
                self.max_drift_m[ch] = self.max_drift_m[ch].max(tm.drift_m[ch].abs());
                self.tvc_sq_sum[ch] += tm.tvc_cmd_rad[ch] * tm.tvc_cmd_rad[ch];
                self.tvc_rms_rad[ch] = (self.tvc_sq_sum[ch] / f64::from(self.boost_cycles)).sqrt();
            }
            let rel = [0, 1].map(|ch| {
                (tm.tether_angle_rad[ch] - tm.attitude_angle_rad[ch])
                    .abs()
                    .to_degrees()
            });
            self.late_window.push_back(rel);
            let late_cycles = (100.0 / self.minor_cycle_s.max(1e-3)) as usize;
            while self.late_window.len() > late_cycles {
                self.late_window.pop_front();
            }
            self.max_tether_angle_deg =
                self.max_tether_angle_deg.max(tether_angle_rad.to_degrees());
            if let Some(reference) = &self.reference {
                let x_b = AVUM.q_eci_from_body(&world.y) * Vector3::x();
                let err = x_b.dot(&reference.thrust_axis(t)).clamp(-1.0, 1.0).acos();
                self.max_attitude_error_deg = self.max_attitude_error_deg.max(err.to_degrees());
            }
        }
        self.compute_ns.push(f64::from(tm.compute_time_ns));
        self.lateness_ns.push(f64::from(tm.wake_lateness_ns));
        self.frame_age_ns.push(f64::from(tm.frame_age_ns));
        self.overruns = tm.overruns;
        self.fsw_frames_rejected = tm.frames_rejected;
    }

    /// The true debris attitude in the boost reference during the boost, rad (0 outside).
    pub fn debris_alpha_rad(&self, world: &World, mode: FlightMode) -> [f64; 2] {
        match &self.reference {
            Some(r) if mode == FlightMode::Boost => r.debris_alpha_rad(world),
            _ => [0.0; 2],
        }
    }

    /// Adds the sensed delta-v of one cycle (true, |dv| of the IRS increment).
    pub fn add_sensed_dv(&mut self, dv_mps: f64, mode: FlightMode) {
        if self.ignition_time_s.is_some()
            && self.cutoff_time_s.is_none()
            && mode != FlightMode::Unarmed
        {
            self.delta_v_mps += dv_mps;
        }
    }

    /// Largest |theta - psi| per channel over the last 100 s of the boost, deg.
    pub fn late_theta_minus_psi_deg(&self) -> [f64; 2] {
        self.late_window
            .iter()
            .fold([0.0_f64; 2], |m, r| [m[0].max(r[0]), m[1].max(r[1])])
    }

    /// Ignition command time, s.
    pub fn ignition_time_s(&self) -> Option<f64> {
        self.ignition_time_s
    }

    /// Propellant used from ignition to cut-off (or to now), kg.
    pub fn propellant_used_kg(&self, world: &World) -> f64 {
        match self.boost_start_mass_kg {
            Some(m0) => m0 - self.cutoff_mass_kg.unwrap_or(world.y[state::MASS]),
            None => 0.0,
        }
    }

    /// Timing statistics; the real-time ones only when `realtime`.
    pub fn timing(&mut self, realtime: bool, stale_frames: u32) -> Timing {
        Timing {
            fsw_cycle_compute_us: PercentilesUs::from_ns(&mut self.compute_ns),
            wake_lateness_us: realtime.then(|| PercentilesUs::from_ns(&mut self.lateness_ns)),
            frame_age_us: realtime.then(|| PercentilesUs::from_ns(&mut self.frame_age_ns)),
            overruns: realtime.then_some(self.overruns),
            stale_frames: realtime.then_some(stale_frames),
        }
    }
}
