//! Guidance, run once per guidance cycle (1.28 s, §4.3) by the [`crate::schedule`].
//!
//! The boost attitude is the VEGA open-loop law: the predefined linear pitch law of
//! [`crate::reference`], sampled here each guidance cycle and extrapolated by the control at
//! the minor rate (the law is linear in time, so the extrapolation is exact).
//!
//! Each guidance cycle also computes the IIP (§5.4, [`crate::iip`]) of the AVUM (navigated
//! state, its ballistic coefficient) and, on the next minor cycle ([`crate::schedule`]: one
//! ballistic arc per minor cycle), of the debris (probe track, its own ballistic
//! coefficient), then predicts the cut-off instant of the paper's guidance: the first instant
//! at which every IIP lies inside the admissible latitude window (shrunk by its margin) on the
//! chosen pass and, with `iip_cutoff = aim` (the nominal), the midpoint of both IIPs has
//! reached the aim latitude designed on the ground (`plant aim-point`: the window's centre),
//! so the footprint is centred where the window leaves it most room; `window_entry` cuts off
//! at the edge the IIPs enter by. The instant is interpolated between guidance cycles (each
//! latitude extrapolated linearly from the last two cycles) and handed to the flight manager,
//! which executes it at the nearest minor cycle (DESIGN §2). The debris lands further
//! downrange than the AVUM (higher ballistic coefficient), so requiring both inside is what
//! puts both bodies in the window (DESIGN §8). Without a probe track the AVUM's IIP alone
//! decides (aimed at the aim plus its designed offset from the midpoint). The baseline's
//! delta-v cut-off stays in the flight manager (its delta-v designed for the same aim).
//!
//! With the IIP ignition (§5.4: "a condition for AVUM ignition ... based on IIP"), guidance
//! also computes, while the flight manager waits in StandOff, the IIP of the planned boost
//! applied now as an impulse (`cutoff_delta_v_mps` along the boost's initial thrust axis,
//! retrograde) and predicts the instant its latitude reaches `ignition_iip_lat_rad`, the value
//! it has at the nominal ignition point (computed on the ground): an orbit early or late
//! along the track moves the ignition by as much, and with it the whole footprint.
//!
//! The AVUM's IIP is that of the state after the cut-off: the navigated velocity plus the
//! velocity the engine's tail-off still gives it ([`crate::iip::tail_off_dv_mps`]), which the
//! executive supplies along the thrust axis while the engine thrusts. The debris' IIP needs no
//! such term: the tether is cut at the cut-off (§5.4), so the tail-off acts on the AVUM alone.
//!
//! Rate: the guidance cycle (1.28 s = 64 minor cycles, [`crate::schedule`]), in two stages on
//! consecutive minor cycles ([`Guidance::step`]: boost law sample and AVUM IIP;
//! [`Guidance::step_debris`]: debris IIP and cut-off prediction), plus the refreshes at the
//! cut-off cycle. Inputs ([`GuidanceInputs`]): navigated AVUM and debris position and
//! velocity (ECI, m and m/s), the tail-off increment and the planned ignition impulse (ECI,
//! m/s), the parameter table. Outputs ([`GuidanceOutput`]): the boost reference frame (ECI
//! unit vectors, rate rad/s), the IIPs (geodetic latitude and longitude rad, impact sim time
//! s, entry flight-path angle rad), the predicted cut-off and ignition instants (sim time,
//! s).

use interfaces::{IipCutoffRule, IipPass, ParamTable};

use crate::iip::{Iip, IipConfig, perigee_altitude_m, predict};
use crate::math::Vec3;
use crate::reference::{BoostReference, RefFrame};

/// The admissible window of the IIP (§5.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IipWindow {
    /// Southern edge, geodetic latitude, rad.
    pub lat_min_rad: f64,
    /// Northern edge, rad.
    pub lat_max_rad: f64,
    /// Pass of the ground track.
    pub pass: IipPass,
}

impl IipWindow {
    /// From the parameter table.
    pub fn from_params(p: &ParamTable) -> Self {
        Self {
            lat_min_rad: p.iip_lat_min_rad,
            lat_max_rad: p.iip_lat_max_rad,
            pass: p.iip_pass,
        }
    }

    /// The window shrunk by `margin_rad` at each edge (the cut-off's target).
    pub fn shrunk(&self, margin_rad: f64) -> Self {
        Self {
            lat_min_rad: self.lat_min_rad + margin_rad,
            lat_max_rad: self.lat_max_rad - margin_rad,
            pass: self.pass,
        }
    }

    /// A ground-track direction (southward: `descending`) is the window's pass.
    pub fn on_pass(&self, descending: bool) -> bool {
        match self.pass {
            IipPass::Descending => descending,
            IipPass::Ascending => !descending,
            IipPass::Either => true,
        }
    }

    /// The IIP lies inside the window.
    pub fn contains(&self, iip: &Iip) -> bool {
        self.contains_sample(&IipSample::of(0.0, iip))
    }

    fn contains_sample(&self, s: &IipSample) -> bool {
        self.on_pass(s.descending) && s.lat_rad >= self.lat_min_rad && s.lat_rad <= self.lat_max_rad
    }
}

/// What the extrapolation of an IIP needs of one guidance cycle's sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IipSample {
    /// Sample time, s.
    pub t_s: f64,
    /// Geodetic latitude, rad.
    pub lat_rad: f64,
    /// Moving southward on its ground track.
    pub descending: bool,
}

impl IipSample {
    /// The sample of `iip` computed at `t_s`.
    pub fn of(t_s: f64, iip: &Iip) -> Self {
        Self {
            t_s,
            lat_rad: iip.lat_rad,
            descending: iip.descending,
        }
    }
}

/// One body's IIP at the last two guidance cycles.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IipTrack {
    /// Latest sample.
    pub now: Option<IipSample>,
    /// The one before.
    pub prev: Option<IipSample>,
}

impl IipTrack {
    /// Records a new sample (or its absence). An IIP outside the domain of its correction
    /// ([`crate::iip::in_domain`]) is recorded as none: an arc that grazes the entry interface
    /// (the correction extrapolated far beyond its design box) is "not yet", never "in the
    /// window", and its latitude never seeds an extrapolation.
    pub fn push(&mut self, t_s: f64, iip: Option<Iip>) {
        self.push_marker(t_s, iip.filter(|i| i.in_domain));
    }

    /// Records a new sample whatever its domain: for the IIP ignition's marker, the IIP of the
    /// planned boost as an impulse applied now. That is no impact prediction but a point of
    /// reference 1100 s of arc uprange of the boost's end (its entry's latitude variables
    /// outside the box by construction), compared with the target `plant ignition-target`
    /// computes on the ground with this same function: the extrapolation is the same on
    /// both sides and cancels.
    pub fn push_marker(&mut self, t_s: f64, iip: Option<Iip>) {
        self.prev = self.now;
        self.now = iip.map(|i| IipSample::of(t_s, &i));
    }

    /// Records a sample computed by the caller (the aim point's, [`Guidance::step_debris`]).
    pub fn push_sample(&mut self, sample: Option<IipSample>) {
        self.prev = self.now;
        self.now = sample;
    }

    /// Predicted time at which this track's latitude reaches `lat_rad` moving uprange, the way
    /// a boost moves an IIP (back along the ground track as the delta-v grows: northward on a
    /// descending pass, southward on an ascending one, the way the latitude moves on `either`):
    /// now if it is there or past it, the extrapolated crossing otherwise; `None` without two
    /// samples on the pass of `w`, or moving the other way (navigation noise, a swing).
    pub fn crossing_time_s(&self, lat_rad: f64, w: &IipWindow) -> Option<f64> {
        let s1 = self.now?;
        let rate = self.rate_rad_s(w)?;
        let northward = match w.pass {
            IipPass::Descending => true,
            IipPass::Ascending => false,
            IipPass::Either => rate > 0.0,
        };
        let (to_go_rad, speed) = if northward {
            (lat_rad - s1.lat_rad, rate)
        } else {
            (s1.lat_rad - lat_rad, -rate)
        };
        if to_go_rad <= 0.0 {
            return Some(s1.t_s);
        }
        if speed.is_nan() || speed <= 0.0 {
            return None;
        }
        let t = s1.t_s + to_go_rad / speed;
        t.is_finite().then_some(t)
    }

    /// Latitude rate between the two samples, rad/s, if both are on the pass of `w`.
    fn rate_rad_s(&self, w: &IipWindow) -> Option<f64> {
        let (s0, s1) = (self.prev?, self.now?);
        let ok = w.on_pass(s0.descending) && w.on_pass(s1.descending) && s1.t_s > s0.t_s;
        ok.then(|| (s1.lat_rad - s0.lat_rad) / (s1.t_s - s0.t_s))
    }

    /// Predicted time at which this body's IIP is inside `w`: now if it is, the extrapolated
    /// crossing of the edge it approaches otherwise; `None` if it is not approaching.
    pub fn entry_time_s(&self, w: &IipWindow) -> Option<f64> {
        let s1 = self.now?;
        if w.contains_sample(&s1) {
            return Some(s1.t_s);
        }
        let rate = self.rate_rad_s(w)?;
        let edge = if rate > 0.0 && s1.lat_rad < w.lat_min_rad {
            w.lat_min_rad
        } else if rate < 0.0 && s1.lat_rad > w.lat_max_rad {
            w.lat_max_rad
        } else {
            return None;
        };
        let t = s1.t_s + (edge - s1.lat_rad) / rate;
        t.is_finite().then_some(t)
    }

    /// Predicted time at which this IIP's latitude reaches `lat_rad` moving along the ground
    /// track of `pass` (southward on a descending pass): now if it is there or past it, the
    /// extrapolated crossing otherwise; `None` if it is off the pass or not approaching.
    pub fn latitude_time_s(&self, lat_rad: f64, pass: IipPass) -> Option<f64> {
        let w = IipWindow {
            lat_min_rad: -core::f64::consts::FRAC_PI_2,
            lat_max_rad: core::f64::consts::FRAC_PI_2,
            pass,
        };
        let s1 = self.now?;
        if !w.on_pass(s1.descending) {
            return None;
        }
        let rate = self.rate_rad_s(&w);
        let southward = match pass {
            IipPass::Descending => true,
            IipPass::Ascending => false,
            IipPass::Either => rate? < 0.0,
        };
        let to_go_rad = if southward {
            s1.lat_rad - lat_rad
        } else {
            lat_rad - s1.lat_rad
        };
        if to_go_rad <= 0.0 {
            return Some(s1.t_s);
        }
        let speed = if southward { -rate? } else { rate? };
        if speed.is_nan() || speed <= 0.0 {
            return None;
        }
        let t = s1.t_s + to_go_rad / speed;
        t.is_finite().then_some(t)
    }
}

/// Cut-off instant: when every tracked IIP is inside the window and, with an aim (`aim`: the
/// aim point's track and its latitude), the aim point has reached its latitude; if that falls
/// within `horizon_s` of `t_s` (beyond it the next guidance cycle predicts again, closer).
pub fn predict_cutoff_s(
    avum: &IipTrack,
    debris: Option<&IipTrack>,
    aim: Option<(&IipTrack, f64)>,
    w: &IipWindow,
    t_s: f64,
    horizon_s: f64,
) -> Option<f64> {
    let mut t = avum.entry_time_s(w)?;
    if let Some(d) = debris {
        t = t.max(d.entry_time_s(w)?);
    }
    if let Some((track, lat_rad)) = aim {
        t = t.max(track.crossing_time_s(lat_rad, w)?);
    }
    (t <= t_s + horizon_s).then_some(t)
}

/// The aim point's sample at `t_s` (`iip_cutoff = aim`): the midpoint of the AVUM's IIP
/// (sampled a minor cycle earlier, carried to `t_s` at its latitude rate) and the debris'; the
/// AVUM's alone, less its designed offset from the midpoint, without the debris' IIP (no probe
/// track). `None` while an IIP it needs is not in its domain or the two are on different
/// passes.
fn aim_sample(
    avum: &IipTrack,
    debris: Option<&IipTrack>,
    w: &IipWindow,
    avum_offset_rad: f64,
    t_s: f64,
) -> Option<IipSample> {
    let a = avum.now?;
    let a_lat_rad = a.lat_rad + avum.rate_rad_s(w).unwrap_or(0.0) * (t_s - a.t_s);
    let (lat_rad, descending) = match debris {
        Some(track) => {
            let d = track.now?;
            if d.descending != a.descending {
                return None;
            }
            (0.5 * (a_lat_rad + d.lat_rad), d.descending)
        }
        None => (a_lat_rad - avum_offset_rad, a.descending),
    };
    lat_rad.is_finite().then_some(IipSample {
        t_s,
        lat_rad,
        descending,
    })
}

/// Navigated states guidance works from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceInputs<'a> {
    /// Parameter table.
    pub params: &'a ParamTable,
    /// AVUM position and velocity, ECI, if navigation is usable.
    pub avum: Option<(Vec3, Vec3)>,
    /// Velocity the engine's tail-off will still add to the AVUM after a cut-off now, ECI, m/s
    /// (zero when the engine is not thrusting): the AVUM IIP is computed with it (§5.4).
    pub avum_tail_off_dv_eci_mps: Vec3,
    /// Debris position and velocity, ECI, if the probe track is usable.
    pub debris: Option<(Vec3, Vec3)>,
    /// The planned boost as an impulse, ECI, m/s, while the IIP ignition waits for its
    /// condition (StandOff, `ignition = iip`); `None` otherwise.
    pub ignition_dv_eci_mps: Option<Vec3>,
}

/// What guidance hands to the flight manager and the control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceOutput {
    /// Time of the sample, s.
    pub t_s: f64,
    /// Minor cycle of the sample.
    pub cycle: u32,
    /// Reference frame at `t_s`, during the boost.
    pub reference: Option<RefFrame>,
    /// AVUM IIP at `t_s`.
    pub iip_avum: Option<Iip>,
    /// Debris IIP at `t_s`.
    pub iip_debris: Option<Iip>,
    /// Predicted cut-off instant of the IIP guidance, s.
    pub cutoff_time_s: Option<f64>,
    /// Predicted ignition instant of the IIP ignition, s.
    pub ignition_time_s: Option<f64>,
    /// Osculating perigee of the AVUM's state after a cut-off now (with the tail-off
    /// increment), m above the WGS-84 ellipsoid, at `t_s` ([`crate::iip::perigee_altitude_m`]).
    pub avum_perigee_alt_m: Option<f64>,
}

/// The guidance function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guidance {
    law: Option<BoostReference>,
    output: GuidanceOutput,
    runs: u32,
    avum_track: IipTrack,
    debris_track: IipTrack,
    ignition_track: IipTrack,
    /// The aim point's track (`iip_cutoff = aim`, [`aim_sample`]).
    aim_track: IipTrack,
}

impl Default for Guidance {
    fn default() -> Self {
        Self::new()
    }
}

impl Guidance {
    /// No law loaded.
    pub const fn new() -> Self {
        Self {
            law: None,
            output: GuidanceOutput {
                t_s: 0.0,
                cycle: 0,
                reference: None,
                iip_avum: None,
                iip_debris: None,
                cutoff_time_s: None,
                ignition_time_s: None,
                avum_perigee_alt_m: None,
            },
            runs: 0,
            avum_track: IipTrack {
                now: None,
                prev: None,
            },
            debris_track: IipTrack {
                now: None,
                prev: None,
            },
            ignition_track: IipTrack {
                now: None,
                prev: None,
            },
            aim_track: IipTrack {
                now: None,
                prev: None,
            },
        }
    }

    /// Loads the boost law captured at boost start and samples it at once (the initial
    /// condition of the law, not a guidance cycle).
    pub fn start_boost(&mut self, law: BoostReference, t_s: f64, cycle: u32) {
        self.law = Some(law);
        self.output.t_s = t_s;
        self.output.cycle = cycle;
        self.output.reference = Some(law.frame_at(t_s));
    }

    /// Ends the boost law.
    pub fn end_boost(&mut self) {
        self.law = None;
        self.output.reference = None;
    }

    /// First stage of a guidance cycle at `t_s`: the boost law sample, the AVUM's IIP and,
    /// armed, the IIP ignition's prediction.
    pub fn step(&mut self, t_s: f64, cycle: u32, g: &GuidanceInputs<'_>) {
        self.runs = self.runs.wrapping_add(1);
        let iip_avum = Self::avum_iip(t_s, g);
        self.avum_track.push(t_s, iip_avum);
        let p = g.params;
        let iip_ignition = g.ignition_dv_eci_mps.and_then(|dv| {
            let (r, v) = g.avum?;
            let cfg = Self::config(p, p.ballistic_coeff_avum_kg_m2);
            predict(&r, &(v + dv), t_s, &cfg).ok()
        });
        self.ignition_track.push_marker(t_s, iip_ignition);
        let horizon_s = p.minor_cycle_s * f64::from(p.guidance_divider);
        self.output.ignition_time_s = self
            .ignition_track
            .latitude_time_s(p.ignition_iip_lat_rad, p.iip_pass)
            .filter(|t| *t <= t_s + horizon_s);

        self.output.t_s = t_s;
        self.output.cycle = cycle;
        self.output.reference = self.law.map(|l| l.frame_at(t_s));
        self.output.iip_avum = iip_avum;
        self.output.avum_perigee_alt_m = g
            .avum
            .and_then(|(r, v)| perigee_altitude_m(&r, &(v + g.avum_tail_off_dv_eci_mps)));
    }

    /// Second stage, the minor cycle after the first: the debris' IIP at `t_s` and the
    /// cut-off prediction from both tracks.
    pub fn step_debris(&mut self, t_s: f64, g: &GuidanceInputs<'_>) {
        let iip_debris = Self::debris_iip(t_s, g);
        self.debris_track.push(t_s, iip_debris);
        let p = g.params;
        let horizon_s = p.minor_cycle_s * f64::from(p.guidance_divider);
        let window = IipWindow::from_params(p).shrunk(p.iip_window_margin_rad);
        let debris = iip_debris.is_some().then_some(&self.debris_track);
        let aim = match p.iip_cutoff_rule {
            IipCutoffRule::WindowEntry => None,
            IipCutoffRule::Aim => {
                self.aim_track.push_sample(aim_sample(
                    &self.avum_track,
                    debris,
                    &window,
                    p.iip_aim_avum_offset_rad,
                    t_s,
                ));
                Some((&self.aim_track, p.iip_aim_lat_rad))
            }
        };
        self.output.cutoff_time_s =
            predict_cutoff_s(&self.avum_track, debris, aim, &window, t_s, horizon_s);
        self.output.iip_debris = iip_debris;
    }

    fn config(p: &ParamTable, ballistic_coeff_kg_m2: f64) -> IipConfig<'_> {
        IipConfig {
            table: &p.iip_table,
            entry_alt_m: p.iip_entry_altitude_m,
            era_t0_rad: p.earth_rotation_angle_t0_rad,
            ballistic_coeff_kg_m2,
        }
    }

    /// The AVUM's IIP at `t_s`: its state after the tail-off increment (no state change).
    pub fn avum_iip(t_s: f64, g: &GuidanceInputs<'_>) -> Option<Iip> {
        let p = g.params;
        let (r, v) = g.avum?;
        let cfg = Self::config(p, p.ballistic_coeff_avum_kg_m2);
        predict(&r, &(v + g.avum_tail_off_dv_eci_mps), t_s, &cfg).ok()
    }

    /// The debris' IIP at `t_s` (no state change).
    pub fn debris_iip(t_s: f64, g: &GuidanceInputs<'_>) -> Option<Iip> {
        let p = g.params;
        let (r, v) = g.debris?;
        predict(
            &r,
            &v,
            t_s,
            &Self::config(p, p.ballistic_coeff_debris_kg_m2),
        )
        .ok()
    }

    /// The cut-off cycle: replaces the AVUM's IIP reported with the one at `t_s` (the IIP at
    /// the cut-off instant, not the guidance cycle's), leaving the prediction tracks alone.
    /// When it runs is the schedule's ([`crate::schedule::Schedule::boost_ended`]).
    pub fn refresh_avum(&mut self, t_s: f64, g: &GuidanceInputs<'_>) {
        self.output.iip_avum = Self::avum_iip(t_s, g);
    }

    /// The minor cycle after the cut-off: replaces the debris' IIP reported with the one at
    /// `t_s`, leaving the prediction tracks alone. The tether is cut at the cut-off (§5.4): from
    /// then on the debris' arc is ballistic, so one minor cycle later it is the same arc. When
    /// it runs is the schedule's ([`crate::schedule::CycleTasks::debris_refresh`]).
    pub fn refresh_debris(&mut self, t_s: f64, g: &GuidanceInputs<'_>) {
        self.output.iip_debris = Self::debris_iip(t_s, g);
    }

    /// The latest output.
    pub fn output(&self) -> &GuidanceOutput {
        &self.output
    }

    /// Guidance cycles run so far.
    pub fn runs(&self) -> u32 {
        self.runs
    }

    /// The reference frame extrapolated from the last sample to `t_s`.
    pub fn reference_at(&self, t_s: f64) -> Option<RefFrame> {
        self.output
            .reference
            .map(|f| f.advanced(t_s - self.output.t_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    #[test]
    fn extrapolated_sample_matches_the_law() {
        let law = BoostReference::capture(
            &Vec3::new(7.0e6, 1.0e5, 2.0e5),
            &Vec3::new(10.0, 7.5e3, 300.0),
            5.0,
        )
        .unwrap();
        let mut g = Guidance::new();
        g.start_boost(law, 5.0, 250);
        let p = crate::test_support::nominal_params();
        g.step(
            6.25,
            312,
            &GuidanceInputs {
                params: &p,
                avum: None,
                avum_tail_off_dv_eci_mps: Vec3::zeros(),
                debris: None,
                ignition_dv_eci_mps: None,
            },
        );
        let f = g.reference_at(7.0).unwrap();
        assert!((f.e1 - law.frame_at(7.0).e1).norm() < 1e-14);
        assert_eq!(g.runs(), 1);
        g.end_boost();
        assert!(g.reference_at(7.0).is_none());
    }

    fn iip_at(lat_deg: f64, descending: bool) -> Iip {
        Iip {
            lat_rad: lat_deg.to_radians(),
            lon_rad: 0.0,
            t_impact_s: 3000.0,
            entry_fpa_rad: -0.05,
            descending,
            in_domain: true,
        }
    }

    const WINDOW: IipWindow = IipWindow {
        lat_min_rad: -55.0 * core::f64::consts::PI / 180.0,
        lat_max_rad: -40.0 * core::f64::consts::PI / 180.0,
        pass: IipPass::Descending,
    };

    #[test]
    fn cutoff_instant_is_interpolated_to_the_window_edge() {
        // Moving north at 1 deg per 1.28 s guidance cycle, 0.5 deg short of -55 deg.
        let mut a = IipTrack::default();
        a.push(100.0, Some(iip_at(-56.5, true)));
        a.push(101.28, Some(iip_at(-55.5, true)));
        let t = predict_cutoff_s(&a, None, None, &WINDOW, 101.28, 1.28).unwrap();
        assert!((t - (101.28 + 0.64)).abs() < 1e-9, "{t}");
        // Too far to decide this cycle.
        let mut far = IipTrack::default();
        far.push(100.0, Some(iip_at(-60.0, true)));
        far.push(101.28, Some(iip_at(-59.0, true)));
        assert_eq!(
            predict_cutoff_s(&far, None, None, &WINDOW, 101.28, 1.28),
            None
        );
        // Moving away: never.
        let mut away = IipTrack::default();
        away.push(100.0, Some(iip_at(-56.0, true)));
        away.push(101.28, Some(iip_at(-56.5, true)));
        assert_eq!(
            predict_cutoff_s(&away, None, None, &WINDOW, 101.28, 1.28),
            None
        );
        // Wrong pass: never.
        let mut asc = IipTrack::default();
        asc.push(100.0, Some(iip_at(-56.5, false)));
        asc.push(101.28, Some(iip_at(-47.0, false)));
        assert_eq!(
            predict_cutoff_s(&asc, None, None, &WINDOW, 101.28, 1.28),
            None
        );
        // Inside already: now.
        let mut inside = IipTrack::default();
        inside.push(101.28, Some(iip_at(-47.0, true)));
        assert_eq!(
            predict_cutoff_s(&inside, None, None, &WINDOW, 101.28, 1.28),
            Some(101.28)
        );
    }

    #[test]
    fn an_iip_outside_its_domain_is_never_in_the_window() {
        // A grazing arc's IIP lands in the window (the correction extrapolated): not yet.
        let out = |lat: f64| Iip {
            in_domain: false,
            ..iip_at(lat, true)
        };
        let mut a = IipTrack::default();
        a.push(100.0, Some(out(-47.0)));
        assert_eq!(a.now, None);
        assert_eq!(predict_cutoff_s(&a, None, None, &WINDOW, 100.0, 1.28), None);
        // Nor does it seed the extrapolation: the first valid sample alone predicts nothing
        // short of the window.
        a.push(101.28, Some(iip_at(-56.0, true)));
        assert_eq!(
            predict_cutoff_s(&a, None, None, &WINDOW, 101.28, 1.28),
            None
        );
        a.push(102.56, Some(iip_at(-55.5, true)));
        assert!(predict_cutoff_s(&a, None, None, &WINDOW, 102.56, 1.28).is_some());
        // The debris' out of its domain holds the cut-off back too.
        let mut d = IipTrack::default();
        d.push(102.56, Some(out(-47.0)));
        let mut inside = IipTrack::default();
        inside.push(102.56, Some(iip_at(-47.0, true)));
        assert_eq!(
            predict_cutoff_s(&inside, Some(&d), None, &WINDOW, 102.56, 1.28),
            None
        );
        // The ignition's marker keeps every sample (`push_marker`).
        let mut m = IipTrack::default();
        m.push_marker(100.0, Some(out(-16.0)));
        assert!(m.now.is_some());
    }

    #[test]
    fn ignition_instant_is_interpolated_to_the_target_latitude() {
        // The IIP of the planned boost moving south at 1 deg per guidance cycle.
        let mut a = IipTrack::default();
        a.push(100.0, Some(iip_at(-40.0, true)));
        a.push(101.28, Some(iip_at(-41.0, true)));
        let t = a.latitude_time_s(f64::to_radians(-41.5), IipPass::Descending);
        assert!((t.unwrap() - (101.28 + 0.64)).abs() < 1e-9, "{t:?}");
        // Reached or passed: now, even from a single sample.
        assert_eq!(
            a.latitude_time_s(f64::to_radians(-40.5), IipPass::Descending),
            Some(101.28)
        );
        let mut one = IipTrack::default();
        one.push(5.0, Some(iip_at(-45.0, true)));
        assert_eq!(
            one.latitude_time_s(f64::to_radians(-44.0), IipPass::Descending),
            Some(5.0)
        );
        assert_eq!(
            one.latitude_time_s(f64::to_radians(-46.0), IipPass::Descending),
            None,
            "one sample short of it: no rate yet"
        );
        // Off the pass, or moving away: never.
        assert_eq!(
            a.latitude_time_s(f64::to_radians(-41.5), IipPass::Ascending),
            None
        );
        let mut north = IipTrack::default();
        north.push(100.0, Some(iip_at(-41.0, true)));
        north.push(101.28, Some(iip_at(-40.0, true)));
        assert_eq!(
            north.latitude_time_s(f64::to_radians(-41.5), IipPass::Descending),
            None
        );
        // Either pass: the direction from the samples.
        let t = north.latitude_time_s(f64::to_radians(-39.5), IipPass::Either);
        assert!((t.unwrap() - (101.28 + 0.64)).abs() < 1e-9, "{t:?}");
    }

    #[test]
    fn ignition_iip_is_that_of_the_planned_boost_as_an_impulse() {
        use crate::gravity::{MU_M3_S2, RE_M};
        use crate::math::rotate_about;
        // On the 800 km circular orbit: no IIP of its own, one after the planned 270 m/s.
        let r0 = RE_M + 800.0e3;
        let n = rotate_about(&Vec3::z(), &Vec3::x(), -98.6_f64.to_radians());
        let r = rotate_about(&Vec3::new(r0, 0.0, 0.0), &n, 0.5);
        let v = n.cross(&r).normalize() * libm::sqrt(MU_M3_S2 / r0);
        let mut p = crate::test_support::nominal_params();
        p.cutoff_delta_v_mps = 270.0;
        let dv = -v.normalize() * p.cutoff_delta_v_mps;
        let inputs = GuidanceInputs {
            params: &p,
            avum: Some((r, v)),
            avum_tail_off_dv_eci_mps: Vec3::zeros(),
            debris: None,
            ignition_dv_eci_mps: Some(dv),
        };
        let mut g = Guidance::new();
        g.step(0.0, 0, &inputs);
        assert_eq!(g.output().iip_avum, None, "circular: no IIP");
        let cfg = Guidance::config(&p, p.ballistic_coeff_avum_kg_m2);
        let expected = predict(&r, &(v + dv), 0.0, &cfg).ok();
        assert!(expected.is_some());
        assert_eq!(
            g.ignition_track.now,
            expected.map(|i| IipSample::of(0.0, &i))
        );
        // Not armed: nothing.
        let mut g = Guidance::new();
        g.step(
            0.0,
            0,
            &GuidanceInputs {
                ignition_dv_eci_mps: None,
                ..inputs
            },
        );
        assert_eq!(g.ignition_track.now, None);
        assert_eq!(g.output().ignition_time_s, None);
    }

    #[test]
    fn cutoff_waits_for_the_debris_too() {
        let mut a = IipTrack::default();
        a.push(100.0, Some(iip_at(-50.0, true)));
        a.push(101.28, Some(iip_at(-49.0, true)));
        let mut d = IipTrack::default();
        d.push(100.0, Some(iip_at(-56.0, true)));
        d.push(101.28, Some(iip_at(-55.2, true)));
        let t = predict_cutoff_s(&a, Some(&d), None, &WINDOW, 101.28, 1.28).unwrap();
        assert!((t - (101.28 + 0.2 * 1.28 / 0.8)).abs() < 1e-9, "{t}");
        assert_eq!(
            predict_cutoff_s(&a, None, None, &WINDOW, 101.28, 1.28),
            Some(101.28)
        );
    }

    #[test]
    fn the_aim_cuts_off_when_the_midpoint_reaches_it_not_at_the_window_edge() {
        // Both moving north at 1 deg per guidance cycle, the AVUM 1 deg uprange (north) of the
        // debris; the midpoint at -48.5 (its latest AVUM sample carried to the debris' time).
        let mut a = IipTrack::default();
        a.push(100.0, Some(iip_at(-49.0, true)));
        a.push(101.28, Some(iip_at(-48.0, true)));
        let mut d = IipTrack::default();
        d.push(100.02, Some(iip_at(-50.0 + 0.02 / 1.28, true)));
        d.push(101.30, Some(iip_at(-49.0 + 0.02 / 1.28, true)));
        let first = |t: &IipTrack| IipTrack {
            now: t.prev,
            prev: None,
        };
        let mut mid = IipTrack::default();
        mid.push_sample(aim_sample(
            &first(&a),
            Some(&first(&d)),
            &WINDOW,
            0.0,
            100.02,
        ));
        mid.push_sample(aim_sample(&a, Some(&d), &WINDOW, 0.0, 101.30));
        let now = mid.now.unwrap();
        assert!((now.lat_rad.to_degrees() - (-48.5 + 0.02 / 1.28)).abs() < 1e-9);
        // Both are in the window now: the edge rule cuts off at once, the aim at -47.5 about
        // a guidance cycle later (about 1 deg to go at about 1 deg per 1.28 s).
        let aim = (-47.5_f64).to_radians();
        assert_eq!(
            predict_cutoff_s(&a, Some(&d), None, &WINDOW, 101.30, 1.28),
            Some(101.30)
        );
        assert_eq!(
            predict_cutoff_s(&a, Some(&d), Some((&mid, aim)), &WINDOW, 101.30, 1.0),
            None,
            "beyond this cycle's horizon"
        );
        let prev = mid.prev.unwrap();
        let rate = (now.lat_rad - prev.lat_rad) / (now.t_s - prev.t_s);
        let t = predict_cutoff_s(&a, Some(&d), Some((&mid, aim)), &WINDOW, 101.30, 1.28).unwrap();
        assert!(
            (t - (101.30 + (aim - now.lat_rad) / rate)).abs() < 1e-9,
            "{t}"
        );
        assert!(t > 102.4 && t < 102.6, "{t}");
        // Past the aim (a late first valid IIP): at once.
        let past = (-49.0_f64).to_radians();
        assert_eq!(
            predict_cutoff_s(&a, Some(&d), Some((&mid, past)), &WINDOW, 101.30, 1.28),
            Some(101.30)
        );
        // The aim never hurries a body that is not in the window yet.
        let mut late = IipTrack::default();
        late.push(100.02, Some(iip_at(-57.0, true)));
        late.push(101.30, Some(iip_at(-56.0, true)));
        assert_eq!(
            predict_cutoff_s(&a, Some(&late), Some((&mid, past)), &WINDOW, 101.30, 1.28),
            Some(101.30 + 1.28)
        );
    }

    #[test]
    fn the_aim_point_needs_every_iip_it_is_made_of() {
        let mut a = IipTrack::default();
        a.push(100.0, Some(iip_at(-49.0, true)));
        // No probe track: the AVUM alone, less its offset from the midpoint.
        let offset = 0.6_f64.to_radians();
        let alone = aim_sample(&a, None, &WINDOW, offset, 100.02).unwrap();
        assert!((alone.lat_rad.to_degrees() + 49.6).abs() < 1e-9);
        // The debris' IIP outside its domain (recorded as none): not yet.
        let mut d = IipTrack::default();
        let mut grazing = iip_at(-45.0, true);
        grazing.in_domain = false;
        d.push(100.02, Some(grazing));
        assert_eq!(aim_sample(&a, Some(&d), &WINDOW, offset, 100.02), None);
        // On different passes: none.
        d.push(100.02, Some(iip_at(-45.0, false)));
        assert_eq!(aim_sample(&a, Some(&d), &WINDOW, offset, 100.02), None);
        // Moving south for a cycle (navigation noise), south of the aim: not past it, not
        // approaching (campaign run 935 once cut off there, 560 km short of the aim).
        let mut back = IipTrack::default();
        back.push_sample(Some(IipSample {
            t_s: 100.0,
            lat_rad: (-51.9_f64).to_radians(),
            descending: true,
        }));
        back.push_sample(Some(IipSample {
            t_s: 101.28,
            lat_rad: (-52.0_f64).to_radians(),
            descending: true,
        }));
        assert_eq!(
            back.crossing_time_s((-47.5_f64).to_radians(), &WINDOW),
            None
        );
        // North of it, moving south: past it.
        assert_eq!(
            back.crossing_time_s((-53.0_f64).to_radians(), &WINDOW),
            Some(101.28)
        );
        // A standing latitude never crosses.
        let mut still = IipTrack::default();
        still.push_sample(Some(alone));
        still.push_sample(Some(IipSample {
            t_s: 101.3,
            ..alone
        }));
        assert_eq!(still.crossing_time_s(0.0, &WINDOW), None);
    }

    #[test]
    fn avum_iip_is_that_of_the_state_after_the_tail_off() {
        use crate::gravity::{MU_M3_S2, RE_M};
        use crate::iip::tail_off_dv_mps;
        use crate::math::rotate_about;
        // 800 km, 98.6 deg, after a retrograde 270 m/s: a state whose arc reaches 120 km.
        let r0 = RE_M + 800.0e3;
        let n = rotate_about(&Vec3::z(), &Vec3::x(), -98.6_f64.to_radians());
        let r = rotate_about(&Vec3::new(r0, 0.0, 0.0), &n, 0.5);
        let along = n.cross(&r).normalize();
        let v = along * (libm::sqrt(MU_M3_S2 / r0) - 270.0);
        let p = crate::test_support::nominal_params();
        // Thrust retrograde, towing 8000 kg with 1163 kg: 720 N s give 0.62 m/s.
        let a = p.thrust_nominal_n / (1163.0 + p.debris_mass_kg);
        let dv = tail_off_dv_mps(
            p.engine_tail_off_impulse_n_s,
            p.thrust_nominal_n,
            p.debris_mass_kg,
            a,
            0.0,
        );
        assert!((dv - 720.0 / 1163.0).abs() < 1e-9);
        let dv_eci = -along * dv;
        let inputs = |tail| GuidanceInputs {
            params: &p,
            avum: Some((r, v)),
            avum_tail_off_dv_eci_mps: tail,
            debris: Some((r, v)),
            ignition_dv_eci_mps: None,
        };
        let corrected = Guidance::avum_iip(100.0, &inputs(dv_eci));
        let debris = Guidance::debris_iip(100.0, &inputs(dv_eci));
        let plain = Guidance::avum_iip(100.0, &inputs(Vec3::zeros()));
        let cfg = |bc| IipConfig {
            table: &p.iip_table,
            entry_alt_m: p.iip_entry_altitude_m,
            era_t0_rad: p.earth_rotation_angle_t0_rad,
            ballistic_coeff_kg_m2: bc,
        };
        let expected = predict(&r, &(v + dv_eci), 100.0, &cfg(p.ballistic_coeff_avum_kg_m2));
        assert_eq!(corrected, expected.ok());
        // The debris' IIP is not corrected (the tether is cut at the cut-off).
        let d_expected = predict(&r, &v, 100.0, &cfg(p.ballistic_coeff_debris_kg_m2));
        assert_eq!(debris, d_expected.ok());
        // The increment matters: retrograde, the AVUM lands uprange, kilometres away.
        let (c, u) = (corrected.unwrap(), plain.unwrap());
        let on_sphere = |i: &Iip| {
            let cl = crate::trig::cos(i.lat_rad);
            Vec3::new(
                cl * crate::trig::cos(i.lon_rad),
                cl * crate::trig::sin(i.lon_rad),
                crate::trig::sin(i.lat_rad),
            )
        };
        let moved_km = (on_sphere(&c) - on_sphere(&u)).norm() * 6371.0;
        assert!(moved_km > 1.0, "{moved_km} km");
        assert!(c.t_impact_s < u.t_impact_s);
    }
}
