//! The uploaded parameter table, declared field by field (DESIGN §10, STYLE 12): each entry
//! gives the table field, its type, the [`ParamField`] that names it in a refusal, and its
//! [`ParamSpec`] (scenario key, unit, scale to SI, range in the key's unit, default). From this
//! one list come the [`ParamTable`] struct, [`ParamField`], the range check both the bench and
//! the flight program run ([`ParamTable::check`]), the finiteness check and the blank table.

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use super::spec::{Bounds, DEG, ParamDefault, ParamKind, ParamSpec, Source};
use super::{
    CheckRange, GuidanceMode, IgnitionMode, IipCorrectionTable, IipCutoffRule, IipPass,
    TVC_GAIN_LEN,
};

/// A `ParamSpec`'s key: the scenario key, or the field's own name for a derived field.
const fn key_of(source: Source, field: &'static str) -> &'static str {
    match source {
        Source::Key(k) => k,
        Source::Derived(_) => field,
    }
}

/// Declares the table: see the module doc. `@parts` lists refusal names of the parts of a
/// compound field (the IIP correction table), which have a spec but no field of their own.
macro_rules! declare_table {
    (
        $(
            $(#[doc = $doc:literal])*
            $field:ident : $ty:ty => $variant:ident {
                $source:expr, $kind:expr, $unit:literal, $scale:expr, [$min:expr, $max:expr], $default:expr $(,)?
            }
        )*
        @parts
        $(
            $(#[doc = $pdoc:literal])*
            $pvariant:ident => $pname:literal {
                $psource:expr, $pkind:expr, $punit:literal, [$pmin:expr, $pmax:expr] $(,)?
            }
        )*
    ) => {
        /// The mission parameter table (version [`ParamTable::VERSION`]), uploaded by the bench
        /// at boot and checked by the flight program before it arms (DESIGN §1).
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
        pub struct ParamTable {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }

        /// A field of the parameter table (or a part of one), named in a refusal.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, MaxSize)]
        pub enum ParamField {
            $( #[doc = concat!("[`ParamTable::", stringify!($field), "`]")] $variant, )*
            $( $(#[doc = $pdoc])* $pvariant, )*
        }

        impl ParamField {
            /// Every field and part, in table order.
            pub const ALL: &'static [ParamField] = &[$(Self::$variant,)* $(Self::$pvariant,)*];

            /// The declared range and scale alone (what [`ParamTable::check`] needs, without
            /// the names and docs of [`ParamField::spec`], which a flight build leaves out).
            pub const fn bounds(self) -> Bounds {
                match self {
                    $( Self::$variant => Bounds { min: $min, max: $max, scale: $scale }, )*
                    $( Self::$pvariant => Bounds { min: $pmin, max: $pmax, scale: 1.0 }, )*
                }
            }

            /// The declaration of the field.
            pub const fn spec(self) -> &'static ParamSpec {
                match self {
                    $(
                        Self::$variant => {
                            const SPEC: ParamSpec = ParamSpec {
                                key: key_of($source, stringify!($field)),
                                source: $source,
                                kind: $kind,
                                unit: $unit,
                                scale: $scale,
                                min: $min,
                                max: $max,
                                default: $default,
                                fsw: true,
                                doc: concat!($($doc),*),
                            };
                            &SPEC
                        }
                    )*
                    $(
                        Self::$pvariant => {
                            const SPEC: ParamSpec = ParamSpec {
                                key: $pname,
                                source: $psource,
                                kind: $pkind,
                                unit: $punit,
                                scale: 1.0,
                                min: $pmin,
                                max: $pmax,
                                default: ParamDefault::Required,
                                fsw: true,
                                doc: concat!($($pdoc),*),
                            };
                            &SPEC
                        }
                    )*
                }
            }
        }

        impl ParamTable {
            /// A table of zeros (not a valid one: [`ParamTable::check`] refuses it), the slot a
            /// received table is decoded into in place ([`crate::frame::decode_into`]).
            pub const fn blank() -> Self {
                Self { $( $field: <$ty as super::Blank>::BLANK, )* }
            }

            /// Every field against its declared range (the first violation found).
            pub(super) fn check_ranges(&self) -> Result<(), super::ParamError> {
                $( CheckRange::check_range(&self.$field, ParamField::$variant)?; )*
                Ok(())
            }
        }

        impl crate::finite::AllFinite for ParamTable {
            fn all_finite(&self) -> bool {
                true $(&& crate::finite::AllFinite::all_finite(&self.$field))*
            }
        }
    };
}

const GUIDANCE: ParamKind = ParamKind::Choice(&["baseline", "paper"]);
const IGNITION: ParamKind = ParamKind::Choice(&["time", "iip"]);
const PASS: ParamKind = ParamKind::Choice(&["descending", "ascending", "either"]);
const CUTOFF_RULE: ParamKind = ParamKind::Choice(&["window_entry", "aim"]);
const GAINS: ParamKind = ParamKind::Reals(TVC_GAIN_LEN);
const IIP_FILE: Source = Source::Derived("the file reentry.iip_table_file (`plant iip-table`)");

declare_table! {
    /// Minor (control) cycle period, s.
    minor_cycle_s: f64 => MinorCycle {
        Source::Key("fsw.minor_cycle_s"), ParamKind::Real, "s", 1.0, [0.001, 0.1], ParamDefault::Required,
    }
    /// Minor cycles per guidance cycle (64 gives 1.28 s at 20 ms, §4.3).
    guidance_divider: u32 => GuidanceDivider {
        Source::Key("fsw.guidance_divider"), ParamKind::Count, "cycles", 1.0, [1.0, 1000.0], ParamDefault::Required,
    }
    /// GNC flown: `baseline` (§4) or `paper` (§5).
    guidance_mode: GuidanceMode => Guidance {
        Source::Key("fsw.guidance"), GUIDANCE, "", 1.0, [0.0, 0.0], ParamDefault::Required,
    }
    /// Sim time of the ignition command (timed ignition) or the centre of the IIP ignition
    /// window, s.
    ignition_time_s: f64 => IgnitionTime {
        Source::Key("fsw.ignition_time_s"), ParamKind::Real, "s", 1.0, [0.0, 86_400.0], ParamDefault::Required,
    }
    /// Time allowed from ignition command to the engine reporting thrust, s.
    ignition_timeout_s: f64 => IgnitionTimeout {
        Source::Key("fsw.ignition_timeout_s"), ParamKind::Real, "s", 1.0, [0.1, 60.0], ParamDefault::Required,
    }
    /// What commands the ignition: `time` (at `ignition_time_s`) or `iip` (§5.4).
    ignition_mode: IgnitionMode => Ignition {
        Source::Key("fsw.ignition"), IGNITION, "", 1.0, [0.0, 0.0], ParamDefault::Choice("time"),
    }
    /// IIP ignition: geodetic latitude the IIP of the planned boost (`cutoff_delta_v_mps` as an
    /// impulse along the boost thrust axis) reaches at the nominal ignition, rad (designed on
    /// the ground: `plant ignition-target`); 0 when the scenario leaves it out.
    ignition_iip_lat_rad: f64 => IgnitionIipLat {
        Source::Key("fsw.ignition_iip_lat_deg"), ParamKind::Real, "deg", DEG, [-90.0, 90.0], ParamDefault::Absent,
    }
    /// IIP ignition: the condition is armed from `ignition_time_s - ignition_window_s`; at
    /// `ignition_time_s + ignition_window_s` the engine is lit without it, s.
    ignition_window_s: f64 => IgnitionWindow {
        Source::Key("fsw.ignition_window_s"), ParamKind::Real, "s", 1.0, [0.0, 3600.0], ParamDefault::Real(0.0),
    }
    /// Baseline cut-off: sensed delta-v since ignition, m/s (§4.3); also the planned boost of
    /// the IIP ignition.
    cutoff_delta_v_mps: f64 => CutoffDeltaV {
        Source::Key("fsw.cutoff_delta_v_mps"), ParamKind::Real, "m/s", 1.0, [1.0, 2000.0], ParamDefault::Required,
    }
    /// Longest boost before a forced cut-off, s.
    boost_max_duration_s: f64 => BoostMaxDuration {
        Source::Key("fsw.boost_max_duration_s"), ParamKind::Real, "s", 1.0, [1.0, 10_000.0], ParamDefault::Required,
    }
    /// Delay from cut-off to the tether cut (§5.4), s.
    tether_cut_delay_s: f64 => TetherCutDelay {
        Source::Key("fsw.tether_cut_delay_s"), ParamKind::Real, "s", 1.0, [0.0, 60.0], ParamDefault::Required,
    }
    /// Nominal engine thrust, N (for the acceleration checks and the towed-mass estimate).
    thrust_nominal_n: f64 => ThrustNominal {
        Source::Key("avum.thrust_n"), ParamKind::Real, "N", 1.0, [10.0, 1.0e5], ParamDefault::Required,
    }
    /// Impulse the engine still delivers after the cut-off command takes effect (tail-off), N s:
    /// a first-order tail-off of time constant `tau` from `thrust_nominal_n` gives
    /// `thrust_nominal_n * tau`. Added to the AVUM's IIP at cut-off (§5.4). At most 10 s of
    /// full thrust (a tail-off, not a burn: [`ParamTable::check`]).
    engine_tail_off_impulse_n_s: f64 => EngineTailOffImpulse {
        Source::Derived("avum.thrust_n * avum.engine_tail_off_s"), ParamKind::Real, "N s", 1.0,
        [0.0, 1.0e6], ParamDefault::Required,
    }
    /// Debris mass, kg (§6.2: "the mass characteristics of the debris are assumed to be known"):
    /// subtracted from the towed mass `thrust_nominal_n / a` to estimate the AVUM's own mass.
    debris_mass_kg: f64 => DebrisMass {
        Source::Key("debris.mass_kg"), ParamKind::Real, "kg", 1.0, [1.0, 1.0e5], ParamDefault::Required,
    }
    /// Baseline TVC gains (§4.4), `delta = -K z`.
    tvc_gain_baseline: [f64; TVC_GAIN_LEN] => TvcGainBaseline {
        Source::Derived("fsw.baseline_gains [Kp, Kd, Kz, Kzd] as [Kz, -Kp, 0, 0, Kzd, -Kd, 0, 0]"),
        GAINS, "", 1.0, [-100.0, 100.0], ParamDefault::Required,
    }
    /// Paper's TVC gains (LQR, §6.3), `delta = -K z`, as designed by `plant analyze
    /// --write-gains` (the debris-attitude entries zero: not measured).
    tvc_gain_paper: [f64; TVC_GAIN_LEN] => TvcGainPaper {
        Source::Key("fsw.tvc_gain_paper"), GAINS, "", 1.0, [-100.0, 100.0], ParamDefault::Required,
    }
    /// Integral gain on attitude error, rad per (rad s) (§4.4).
    tvc_integral_gain_per_s: f64 => TvcIntegralGain {
        Source::Key("fsw.tvc_integral_gain_per_s"), ParamKind::Real, "1/s", 1.0, [0.0, 10.0], ParamDefault::Required,
    }
    /// TVC deflection limit per channel, rad.
    tvc_limit_rad: f64 => TvcLimit {
        Source::Key("tvc.limit_rad"), ParamKind::Real, "rad", 1.0, [0.001, 0.3], ParamDefault::Required,
    }
    /// RACS roll proportional gain, N m per rad.
    racs_roll_kp_nm_per_rad: f64 => RacsRollKp {
        Source::Key("fsw.racs_roll_kp_nm_per_rad"), ParamKind::Real, "N m/rad", 1.0, [0.0, 1.0e5],
        ParamDefault::Required,
    }
    /// RACS roll derivative gain, N m per rad/s.
    racs_roll_kd_nm_s_per_rad: f64 => RacsRollKd {
        Source::Key("fsw.racs_roll_kd_nm_s_per_rad"), ParamKind::Real, "N m s/rad", 1.0, [0.0, 1.0e5],
        ParamDefault::Required,
    }
    /// RACS three-axis proportional gain (ballistic phase), N m per rad.
    racs_att_kp_nm_per_rad: f64 => RacsAttKp {
        Source::Key("fsw.racs_attitude_kp_nm_per_rad"), ParamKind::Real, "N m/rad", 1.0, [0.0, 1.0e5],
        ParamDefault::Required,
    }
    /// RACS three-axis derivative gain (ballistic phase), N m per rad/s.
    racs_att_kd_nm_s_per_rad: f64 => RacsAttKd {
        Source::Key("fsw.racs_attitude_kd_nm_s_per_rad"), ParamKind::Real, "N m s/rad", 1.0,
        [0.0, 1.0e5], ParamDefault::Required,
    }
    /// Thrust of one RACS thruster, N.
    racs_thrust_n: f64 => RacsThrust {
        Source::Key("racs.thrust_n"), ParamKind::Real, "N", 1.0, [0.1, 2000.0], ParamDefault::Required,
    }
    /// Moment arm of a RACS thruster about the roll axis, m.
    racs_roll_arm_m: f64 => RacsRollArm {
        Source::Key("racs.roll_arm_m"), ParamKind::Real, "m", 1.0, [0.01, 10.0], ParamDefault::Required,
    }
    /// Moment arm of a RACS thruster about the pitch and yaw axes (aft of the centre of
    /// mass), m.
    racs_pitch_arm_m: f64 => RacsPitchArm {
        Source::Key("racs.pitch_arm_m"), ParamKind::Real, "m", 1.0, [0.01, 10.0], ParamDefault::Required,
    }
    /// Minimum on-time of a RACS pulse (the minimum impulse bit), s; at most one minor cycle.
    racs_min_on_time_s: f64 => RacsMinOnTime {
        Source::Key("racs.min_on_time_s"), ParamKind::Real, "s", 1.0, [0.001, 0.1], ParamDefault::Required,
    }
    /// Southern edge of the admissible IIP latitude window, rad (§5.4).
    iip_lat_min_rad: f64 => IipLatMin {
        Source::Key("fsw.iip_lat_min_deg"), ParamKind::Real, "deg", DEG, [-90.0, 90.0], ParamDefault::Required,
    }
    /// Northern edge of the admissible IIP latitude window, rad (§5.4); not south of the
    /// southern edge.
    iip_lat_max_rad: f64 => IipLatMax {
        Source::Key("fsw.iip_lat_max_deg"), ParamKind::Real, "deg", DEG, [-90.0, 90.0], ParamDefault::Required,
    }
    /// Cycles an input may be missing or rejected before the source is declared lost; at most
    /// [`super::MAX_HOLD_S`] of cycles.
    max_stale_cycles: u32 => MaxStaleCycles {
        Source::Key("fsw.max_stale_cycles"), ParamKind::Count, "cycles", 1.0, [1.0, 10_000.0],
        ParamDefault::Required,
    }
    /// Pass of the ground track the IIP window lies on: `descending`, `ascending` or `either`.
    iip_pass: IipPass => Pass {
        Source::Key("reentry.iip_pass"), PASS, "", 1.0, [0.0, 0.0], ParamDefault::Choice("descending"),
    }
    /// Margin inside each edge of the window the IIP must reach before the cut-off, rad: the
    /// IIP's own error budget, so that a body whose IIP enters at the edge still lands in; at
    /// most a quarter of the window.
    iip_window_margin_rad: f64 => IipWindowMargin {
        Source::Key("fsw.iip_window_margin_deg"), ParamKind::Real, "deg", DEG, [0.0, 45.0], ParamDefault::Real(0.0),
    }
    /// Where the IIP cut-off aims: `window_entry` (the first instant every IIP is inside the
    /// shrunk window) or `aim` (the midpoint of both IIPs at `iip_aim_lat_rad`).
    iip_cutoff_rule: IipCutoffRule => IipCutoff {
        Source::Key("fsw.iip_cutoff"), CUTOFF_RULE, "", 1.0, [0.0, 0.0], ParamDefault::Choice("window_entry"),
    }
    /// `aim`: geodetic latitude the midpoint of the AVUM's and the debris' IIPs reaches at the
    /// cut-off, rad, inside the shrunk window (designed on the ground: `plant aim-point`); 0
    /// when the scenario leaves it out.
    iip_aim_lat_rad: f64 => IipAimLat {
        Source::Key("fsw.iip_aim_lat_deg"), ParamKind::Real, "deg", DEG, [-90.0, 90.0], ParamDefault::Absent,
    }
    /// `aim` without the debris' IIP (no probe track): the AVUM's IIP aims at `iip_aim_lat_rad`
    /// plus this, rad: its offset from the midpoint at the designed cut-off (`plant
    /// aim-point`; the AVUM lands uprange of the debris, its ballistic coefficient lower).
    iip_aim_avum_offset_rad: f64 => IipAimAvumOffset {
        Source::Key("fsw.iip_aim_avum_offset_deg"), ParamKind::Real, "deg", DEG, [-10.0, 10.0],
        ParamDefault::Real(0.0),
    }
    /// Rule of last resort: the lowest predicted perigee, m above the WGS-84 ellipsoid, at which
    /// stopping the boost keeps the stack in orbit (DESIGN §12): an orbit whose osculating
    /// perigee is at least this high stays up beyond the judge's 30-day horizon (default 250
    /// km: `plant/src/sim/reentry.rs` measures the lifetimes), a lower one decays and comes
    /// down uncontrolled, so the boost burns on to the window instead of stopping.
    safe_perigee_alt_m: f64 => SafePerigeeAltitude {
        Source::Key("fsw.safe_perigee_altitude_m"), ParamKind::Real, "m", 1.0, [120.0e3, 2000.0e3],
        ParamDefault::Real(250.0e3),
    }
    /// Altitude of the entry interface above the WGS-84 ellipsoid, m (§5.4: about 120 km).
    iip_entry_altitude_m: f64 => IipEntryAltitude {
        Source::Key("reentry.entry_altitude_m"), ParamKind::Real, "m", 1.0, [60.0e3, 200.0e3],
        ParamDefault::Real(120.0e3),
    }
    /// Earth rotation angle (ECEF x from ECI x about z) at sim time 0, rad: the scenario's
    /// epoch.
    earth_rotation_angle_t0_rad: f64 => EarthRotationAngle {
        Source::Key("reentry.earth_rotation_angle_t0_deg"), ParamKind::Real, "deg", DEG, [-360.0, 360.0],
        ParamDefault::Real(0.0),
    }
    /// AVUM ballistic coefficient after cut-off `m / (Cd A)`, kg/m^2 (the IIP it flies to;
    /// default: about 1100 kg, Cd 2.2 on 4 m^2).
    ballistic_coeff_avum_kg_m2: f64 => BallisticCoeffAvum {
        Source::Key("reentry.avum_ballistic_coeff_kg_m2"), ParamKind::Real, "kg/m^2", 1.0, [1.0, 1.0e4],
        ParamDefault::Real(125.0),
    }
    /// Debris ballistic coefficient, kg/m^2 (default: 8 t, Cd 2.2 on 4 m x 3 m).
    ballistic_coeff_debris_kg_m2: f64 => BallisticCoeffDebris {
        Source::Key("reentry.debris_ballistic_coeff_kg_m2"), ParamKind::Real, "kg/m^2", 1.0,
        [1.0, 1.0e4], ParamDefault::Real(300.0),
    }
    /// Atmospheric range correction of the IIP (§5.4); its parts are ranged one by one.
    iip_table: IipCorrectionTable => IipTable {
        IIP_FILE, ParamKind::File, "", 1.0, [0.0, 0.0], ParamDefault::Required,
    }
    /// Navigation: 1-sigma GNSS position noise per axis, m.
    nav_gnss_pos_sigma_m: f64 => NavGnssPosSigma {
        Source::Key("fsw.nav_gnss_pos_sigma_m"), ParamKind::Real, "m", 1.0, [0.01, 1000.0], ParamDefault::Real(5.0),
    }
    /// Navigation: 1-sigma GNSS velocity noise per axis, m/s.
    nav_gnss_vel_sigma_mps: f64 => NavGnssVelSigma {
        Source::Key("fsw.nav_gnss_vel_sigma_mps"), ParamKind::Real, "m/s", 1.0, [1.0e-4, 10.0],
        ParamDefault::Real(0.05),
    }
    /// Navigation: 1-sigma white error of one minor cycle's sensed velocity increment per axis,
    /// m/s: the IRS velocity random walk and quantization (and any unmodelled acceleration),
    /// the increment process noise of the Kalman filter (default: 1e-3 m/s^2 of unmodelled
    /// acceleration over a 20 ms cycle). The accelerometer bias is a state of its own
    /// ([`ParamTable::nav_accel_bias_sigma_mps2`]), not part of this.
    nav_dv_sigma_mps: f64 => NavDvSigma {
        Source::Key("fsw.nav_dv_sigma_mps"), ParamKind::Real, "m/s", 1.0, [1.0e-7, 1.0], ParamDefault::Real(2.0e-5),
    }
    /// Navigation: chi-square gate on the 6-degree-of-freedom GNSS innovation: above the
    /// median (5.35), at most a far tail (default 30: P(chi2 > 30) = 4e-5).
    nav_gate_chi2: f64 => NavGateChi2 {
        Source::Key("fsw.nav_gate_chi2"), ParamKind::Real, "", 1.0, [6.0, 1000.0], ParamDefault::Real(30.0),
    }
    /// Navigation: prior of the accelerometer bias the Kalman filter estimates, 1 sigma per
    /// body axis, m/s^2 (the IRS's specified bias: default 5e-4, 50 micro-g; up to 10 milli-g,
    /// a poor MEMS unit); 0 with a zero random walk leaves the bias out (6 states).
    nav_accel_bias_sigma_mps2: f64 => NavAccelBiasSigma {
        Source::Key("fsw.nav_accel_bias_sigma_mps2"), ParamKind::Real, "m/s^2", 1.0, [0.0, 0.1],
        ParamDefault::Real(5.0e-4),
    }
    /// Navigation: random walk of the estimated accelerometer bias, 1 sigma per body axis,
    /// m/s^2 per square root of a second: the bias instability, and the slow apparent bias the
    /// estimate also carries (default 2e-6: a 0.05 deg/h gyro drift at 0.25 m/s^2 of thrust
    /// gives 6e-5 m/s^2 after 1000 s; at most 1e-3, the largest prior in 1e4 s).
    nav_accel_bias_walk_mps2_per_sqrt_s: f64 => NavAccelBiasWalk {
        Source::Key("fsw.nav_accel_bias_walk_mps2_per_sqrt_s"), ParamKind::Real, "m/s^2/sqrt(s)", 1.0,
        [0.0, 1.0e-3], ParamDefault::Real(2.0e-6),
    }
    /// FDIR: largest plausible sensed acceleration, m/s^2: an IRS increment above
    /// `fdir_irs_accel_max_mps2 * dt` is rejected. Default 30: the engine (2400 N, 20 %
    /// margin), all six RACS thrusters (1440 N) and a tether snap (3 x the nominal 5.2 kN peak)
    /// on the 1050 kg dry AVUM give 18 m/s^2.
    fdir_irs_accel_max_mps2: f64 => FdirIrsAccelMax {
        Source::Key("fsw.fdir_irs_accel_max_mps2"), ParamKind::Real, "m/s^2", 1.0, [1.0, 1000.0],
        ParamDefault::Real(30.0),
    }
    /// FDIR: largest plausible AVUM body rate per axis, rad/s (default 0.5: fifty times the
    /// nominal peak of 0.01 rad/s).
    fdir_irs_rate_max_rad_s: f64 => FdirIrsRateMax {
        Source::Key("fsw.fdir_irs_rate_max_rad_s"), ParamKind::Real, "rad/s", 1.0, [0.01, 10.0],
        ParamDefault::Real(0.5),
    }
    /// FDIR: largest plausible angular acceleration per axis, rad/s^2: a rate step above
    /// it times the time since the last good sample is rejected (default 2: two RACS
    /// thrusters, 2 x 240 N at 1.5 m, on the 1500 kg m^2 roll inertia give 0.5; a TVC
    /// hard-over 0.25).
    fdir_irs_angular_accel_max_rad_s2: f64 => FdirIrsAngularAccelMax {
        Source::Key("fsw.fdir_irs_angular_accel_max_rad_s2"), ParamKind::Real, "rad/s^2", 1.0,
        [0.01, 100.0], ParamDefault::Real(2.0),
    }
    /// FDIR: largest plausible AVUM-to-probe range, m: a probe fix farther is rejected, and
    /// fixes beyond it on a few consecutive epochs declare a tether rupture (default 1500: the 1 km tether, its stretch and arms, with
    /// margin).
    fdir_probe_range_max_m: f64 => FdirProbeRangeMax {
        Source::Key("fsw.fdir_probe_range_max_m"), ParamKind::Real, "m", 1.0, [10.0, 1.0e6],
        ParamDefault::Real(1500.0),
    }
    /// FDIR: largest tolerated TVC position error against the command, rad, per channel
    /// (default 0.025: the nominal peak is 0.02 rad for 0.1 s at ignition).
    fdir_tvc_error_max_rad: f64 => FdirTvcErrorMax {
        Source::Key("fsw.fdir_tvc_error_max_rad"), ParamKind::Real, "rad", 1.0, [1.0e-3, 0.5],
        ParamDefault::Real(0.025),
    }
    /// FDIR: sensed axial acceleration in the boost above which the AVUM is taken as flying
    /// alone (tether rupture), m/s^2 (default 0.6: the towed stack gives 0.24 to 0.3 and the
    /// AVUM alone 1.2 to 2.3 at 2400 N).
    fdir_rupture_accel_mps2: f64 => FdirRuptureAccel {
        Source::Key("fsw.fdir_rupture_accel_mps2"), ParamKind::Real, "m/s^2", 1.0, [0.01, 100.0],
        ParamDefault::Real(0.6),
    }
    @parts
    /// [`IipCorrectionTable::centre`]: the design box's centre (`-1/fpa` 1/rad, speed squared
    /// m^2/s^2, `ln(bc)`, `z/r`, north component).
    IipTableCentre => "iip_table.centre" { IIP_FILE, ParamKind::Reals(super::IIP_POLY_VARS), "",
        [-1.0e9, 1.0e9] }
    /// [`IipCorrectionTable::inv_half_width`]: one over the design box's half-widths, positive.
    IipTableInvHalfWidth => "iip_table.inv_half_width" { IIP_FILE,
        ParamKind::Reals(super::IIP_POLY_VARS), "", [1.0e-12, 1.0e6] }
    /// [`IipCorrectionTable::downrange_rad`]: coefficients, none beyond a full revolution.
    IipTableDownrange => "iip_table.downrange_rad" { IIP_FILE, ParamKind::Reals(super::IIP_POLY_TERMS),
        "rad", [-core::f64::consts::TAU, core::f64::consts::TAU] }
    /// [`IipCorrectionTable::crossrange_rad`]: coefficients, a few hundred km sideways at most.
    IipTableCrossrange => "iip_table.crossrange_rad" { IIP_FILE,
        ParamKind::Reals(super::IIP_POLY_TERMS), "rad", [-0.1, 0.1] }
    /// Not a field: a table uploaded after stand-off, refused whatever it holds.
    UploadInFlight => "upload_in_flight" { Source::Derived("the flight mode at upload"), ParamKind::Flag,
        "", [0.0, 0.0] }
    /// [`IipCorrectionTable::flight_time_s`]: coefficients, at most a day.
    IipTableFlightTime => "iip_table.flight_time_s" { IIP_FILE,
        ParamKind::Reals(super::IIP_POLY_TERMS), "s", [-86_400.0, 86_400.0] }
    /// [`IipCorrectionTable::domain_margin`]: non-negative (`f64::MAX`: the zero table's rule).
    IipTableDomainMargin => "iip_table.domain_margin" { IIP_FILE, ParamKind::Real, "", [0.0, f64::MAX] }
}
