//! Mission parameter table, uploaded by the bench at boot and range-checked by fsw before arming
//! (DESIGN §1, STYLE 12). The ranges are defined once here, so the bench can refuse a scenario
//! with the same rule the flight program applies.

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

use crate::all_finite_fields;
use crate::frame::{Frame, FrameKind};

/// Length of a TVC gain vector: state `z = [x, psi, theta, alpha, x', psi', theta', alpha']`
/// of the planar model (§6.2), law `delta = -K z` per channel.
pub const TVC_GAIN_LEN: usize = 8;

/// Which GNC the flight program flies (§4 baseline, §5 the paper's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, MaxSize)]
pub enum GuidanceMode {
    /// VEGA baseline: PD attitude + PD drift, cut-off on a delta-v condition (§4.3, §4.4).
    #[default]
    Baseline,
    /// The paper's: debris-angle feedback (LQR gains), cut-off on the IIP (§5.2, §5.4).
    Paper,
}

/// How the tether is brought to tension before the boost (§5.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, MaxSize)]
pub enum TensioningMode {
    /// By the main engine at ignition (acceleration steps 1 to 0.2 m/s^2).
    #[default]
    Engine,
    /// By the RACS thrusters as a preliminary manoeuvre.
    Racs,
}

/// What commands the ignition (§4.3, §5.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, MaxSize)]
pub enum IgnitionMode {
    /// At `ignition_time_s` (the baseline's range condition, computed on the ground).
    #[default]
    Time,
    /// When the IIP of the planned boost, applied as an impulse now, reaches
    /// `ignition_iip_lat_rad` (§5.4: "a condition for AVUM ignition ... based on IIP"), within
    /// `ignition_window_s` of `ignition_time_s`.
    Iip,
}

/// Flight-path angles tabulated in the atmospheric range correction (§5.4).
pub const IIP_TABLE_FPA_LEN: usize = 8;
/// Ballistic coefficients tabulated in the atmospheric range correction (§5.4).
pub const IIP_TABLE_BC_LEN: usize = 3;
/// Entries of each quantity of the correction table (`fpa` major, `bc` minor).
pub const IIP_TABLE_LEN: usize = IIP_TABLE_FPA_LEN * IIP_TABLE_BC_LEN;

/// Which pass of the ground track the admissible IIP window lies on (§5.4: the window is an
/// interval of latitudes on the ground track; a track crosses each latitude twice per orbit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, MaxSize)]
pub enum IipPass {
    /// The impact point moves southward on the ground track.
    #[default]
    Descending,
    /// The impact point moves northward on the ground track.
    Ascending,
    /// Either pass.
    Either,
}

/// The atmospheric range correction of the IIP (§5.4, DESIGN §8), computed on the ground by the
/// bench's re-entry propagation (`plant iip-table`): from the entry interface (the Keplerian
/// arc's crossing of `iip_entry_altitude_m` above the WGS-84 ellipsoid) to the impact, as a
/// function of the inertial flight-path angle at the entry interface and the ballistic
/// coefficient. Entry `[i * IIP_TABLE_BC_LEN + j]` is for `fpa_rad[i]`, `ballistic_coeff[j]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct IipCorrectionTable {
    /// Inertial flight-path angles at the entry interface, rad, strictly increasing (negative:
    /// descending), e.g. -6 deg to -1 deg.
    pub fpa_rad: [f64; IIP_TABLE_FPA_LEN],
    /// Ballistic coefficients `m / (Cd A)`, kg/m^2, strictly increasing.
    pub ballistic_coeff_kg_m2: [f64; IIP_TABLE_BC_LEN],
    /// Central angle from the entry-interface position to the impact, measured in the inertial
    /// orbit plane in the direction of motion, rad.
    pub downrange_rad: [f64; IIP_TABLE_LEN],
    /// Central angle of the impact out of the orbit plane, positive along the orbit normal, rad.
    pub crossrange_rad: [f64; IIP_TABLE_LEN],
    /// Flight time from the entry interface to the impact, s.
    pub flight_time_s: [f64; IIP_TABLE_LEN],
}

all_finite_fields!(IipCorrectionTable {
    fpa_rad,
    ballistic_coeff_kg_m2,
    downrange_rad,
    crossrange_rad,
    flight_time_s,
});

impl IipCorrectionTable {
    /// No correction (Keplerian IIP at the entry interface), for tests and analysis.
    pub const fn zero() -> Self {
        Self {
            fpa_rad: [-0.10, -0.08, -0.06, -0.05, -0.04, -0.03, -0.02, -0.01],
            ballistic_coeff_kg_m2: [50.0, 150.0, 450.0],
            downrange_rad: [0.0; IIP_TABLE_LEN],
            crossrange_rad: [0.0; IIP_TABLE_LEN],
            flight_time_s: [0.0; IIP_TABLE_LEN],
        }
    }
}

/// The mission parameter table (version [`ParamTable::VERSION`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct ParamTable {
    /// Minor (control) cycle period, s.
    pub minor_cycle_s: f64,
    /// Minor cycles per guidance cycle (64 gives 1.28 s at 20 ms, §4.3).
    pub guidance_divider: u32,
    /// GNC flown.
    pub guidance_mode: GuidanceMode,
    /// Tether tensioning method.
    pub tensioning: TensioningMode,
    /// Sim time of the ignition command, s.
    pub ignition_time_s: f64,
    /// RACS tensioning: how long the aft-pulling RACS fire before ignition, s.
    pub racs_tension_duration_s: f64,
    /// Time allowed from ignition command to the engine reporting thrust, s.
    pub ignition_timeout_s: f64,
    /// What commands the ignition.
    pub ignition_mode: IgnitionMode,
    /// IIP ignition: geodetic latitude the IIP of the planned boost (`cutoff_delta_v_mps` as an
    /// impulse along the boost thrust axis) reaches at the nominal ignition, rad (computed on
    /// the ground: `plant ignition-target`).
    pub ignition_iip_lat_rad: f64,
    /// IIP ignition: the condition is armed from `ignition_time_s - ignition_window_s`; at
    /// `ignition_time_s + ignition_window_s` the engine is lit without it, s.
    pub ignition_window_s: f64,
    /// Baseline cut-off: sensed delta-v since ignition, m/s (§4.3).
    pub cutoff_delta_v_mps: f64,
    /// Longest boost before a forced cut-off, s.
    pub boost_max_duration_s: f64,
    /// Delay from cut-off to the tether cut (§5.4), s.
    pub tether_cut_delay_s: f64,
    /// Nominal engine thrust, N (for the acceleration checks and the towed-mass estimate).
    pub thrust_nominal_n: f64,
    /// Impulse the engine still delivers after the cut-off command takes effect (tail-off), N s:
    /// engine data (a first-order tail-off of time constant `tau` from `thrust_nominal_n` gives
    /// `thrust_nominal_n * tau`). Added to the AVUM's IIP at cut-off (§5.4).
    pub engine_tail_off_impulse_n_s: f64,
    /// Debris mass, kg (§6.2: "the mass characteristics of the debris are assumed to be known"):
    /// subtracted from the towed mass `thrust_nominal_n / a` to estimate the AVUM's own mass.
    pub debris_mass_kg: f64,
    /// Baseline TVC gains (§4.4), `delta = -K z`.
    pub tvc_gain_baseline: [f64; TVC_GAIN_LEN],
    /// Paper's TVC gains (LQR, §6.3), `delta = -K z`.
    pub tvc_gain_paper: [f64; TVC_GAIN_LEN],
    /// Integral gain on attitude error, rad per (rad s) (§4.4).
    pub tvc_integral_gain_per_s: f64,
    /// TVC deflection limit per channel, rad.
    pub tvc_limit_rad: f64,
    /// RACS roll proportional gain, N m per rad.
    pub racs_roll_kp_nm_per_rad: f64,
    /// RACS roll derivative gain, N m per rad/s.
    pub racs_roll_kd_nm_s_per_rad: f64,
    /// RACS three-axis proportional gain (ballistic phase), N m per rad.
    pub racs_att_kp_nm_per_rad: f64,
    /// RACS three-axis derivative gain (ballistic phase), N m per rad/s.
    pub racs_att_kd_nm_s_per_rad: f64,
    /// Thrust of one RACS thruster, N.
    pub racs_thrust_n: f64,
    /// Moment arm of a RACS thruster about the roll axis, m.
    pub racs_roll_arm_m: f64,
    /// Moment arm of a RACS thruster about the pitch and yaw axes, m.
    pub racs_pitch_arm_m: f64,
    /// Minimum on-time of a RACS pulse, s.
    pub racs_min_on_time_s: f64,
    /// Southern edge of the admissible IIP latitude window, rad (§5.4).
    pub iip_lat_min_rad: f64,
    /// Northern edge of the admissible IIP latitude window, rad (§5.4).
    pub iip_lat_max_rad: f64,
    /// Cycles an input may be missing or rejected before the source is declared lost.
    pub max_stale_cycles: u32,
    /// Pass of the ground track the IIP window lies on.
    pub iip_pass: IipPass,
    /// Margin inside each edge of the window the IIP must reach before the cut-off, rad:
    /// the IIP's own error budget, so that a body whose IIP enters at the edge still lands in.
    pub iip_window_margin_rad: f64,
    /// Altitude of the entry interface above the WGS-84 ellipsoid, m (§5.4: about 120 km).
    pub iip_entry_altitude_m: f64,
    /// Earth rotation angle (ECEF x from ECI x about z) at sim time 0, rad.
    pub earth_rotation_angle_t0_rad: f64,
    /// AVUM ballistic coefficient after cut-off, kg/m^2 (the IIP it flies to).
    pub ballistic_coeff_avum_kg_m2: f64,
    /// Debris ballistic coefficient, kg/m^2.
    pub ballistic_coeff_debris_kg_m2: f64,
    /// Atmospheric range correction of the IIP (§5.4).
    pub iip_table: IipCorrectionTable,
    /// Navigation: 1-sigma GNSS position noise per axis, m.
    pub nav_gnss_pos_sigma_m: f64,
    /// Navigation: 1-sigma GNSS velocity noise per axis, m/s.
    pub nav_gnss_vel_sigma_mps: f64,
    /// Navigation: 1-sigma white error of one minor cycle's sensed velocity increment per axis,
    /// m/s: the IRS velocity random walk and quantization (and any unmodelled acceleration),
    /// the increment process noise of the Kalman filter. The accelerometer bias is a state of
    /// its own ([`ParamTable::nav_accel_bias_sigma_mps2`]), not part of this.
    pub nav_dv_sigma_mps: f64,
    /// Navigation: chi-square gate on the 6-degree-of-freedom GNSS innovation.
    pub nav_gate_chi2: f64,
    /// Navigation: prior of the accelerometer bias the Kalman filter estimates, 1 sigma per
    /// body axis, m/s^2 (the IRS's specified bias, e.g. 5e-4 for 50 micro-g); 0 with a zero
    /// [`ParamTable::nav_accel_bias_walk_mps2_per_sqrt_s`] leaves the bias out (6 states).
    pub nav_accel_bias_sigma_mps2: f64,
    /// Navigation: random walk of the estimated accelerometer bias, 1 sigma per body axis,
    /// m/s^2 per square root of a second: the bias instability, and the slow apparent bias
    /// the estimate also carries (scale factor times the thrust acceleration, gyro-drift
    /// misalignment times the thrust acceleration).
    pub nav_accel_bias_walk_mps2_per_sqrt_s: f64,
}

all_finite_fields!(ParamTable {
    minor_cycle_s,
    ignition_time_s,
    racs_tension_duration_s,
    ignition_timeout_s,
    cutoff_delta_v_mps,
    boost_max_duration_s,
    tether_cut_delay_s,
    thrust_nominal_n,
    engine_tail_off_impulse_n_s,
    debris_mass_kg,
    tvc_gain_baseline,
    tvc_gain_paper,
    tvc_integral_gain_per_s,
    tvc_limit_rad,
    racs_roll_kp_nm_per_rad,
    racs_roll_kd_nm_s_per_rad,
    racs_att_kp_nm_per_rad,
    racs_att_kd_nm_s_per_rad,
    racs_thrust_n,
    racs_roll_arm_m,
    racs_pitch_arm_m,
    racs_min_on_time_s,
    iip_lat_min_rad,
    iip_lat_max_rad,
    iip_window_margin_rad,
    iip_entry_altitude_m,
    earth_rotation_angle_t0_rad,
    ballistic_coeff_avum_kg_m2,
    ballistic_coeff_debris_kg_m2,
    iip_table,
    nav_gnss_pos_sigma_m,
    nav_gnss_vel_sigma_mps,
    nav_dv_sigma_mps,
    nav_gate_chi2,
    nav_accel_bias_sigma_mps2,
    nav_accel_bias_walk_mps2_per_sqrt_s,
});

impl Frame for ParamTable {
    const KIND: FrameKind = FrameKind::ParamUpload;
    const VERSION: u8 = 4;
}

/// A field of the parameter table, named in a refusal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, MaxSize)]
pub enum ParamField {
    /// [`ParamTable::minor_cycle_s`]
    MinorCycle,
    /// [`ParamTable::guidance_divider`]
    GuidanceDivider,
    /// [`ParamTable::ignition_time_s`]
    IgnitionTime,
    /// [`ParamTable::racs_tension_duration_s`]
    RacsTensionDuration,
    /// [`ParamTable::ignition_timeout_s`]
    IgnitionTimeout,
    /// [`ParamTable::ignition_iip_lat_rad`]
    IgnitionIipLat,
    /// [`ParamTable::ignition_window_s`]
    IgnitionWindow,
    /// [`ParamTable::cutoff_delta_v_mps`]
    CutoffDeltaV,
    /// [`ParamTable::boost_max_duration_s`]
    BoostMaxDuration,
    /// [`ParamTable::tether_cut_delay_s`]
    TetherCutDelay,
    /// [`ParamTable::thrust_nominal_n`]
    ThrustNominal,
    /// [`ParamTable::engine_tail_off_impulse_n_s`]
    EngineTailOffImpulse,
    /// [`ParamTable::debris_mass_kg`]
    DebrisMass,
    /// [`ParamTable::tvc_gain_baseline`]
    TvcGainBaseline,
    /// [`ParamTable::tvc_gain_paper`]
    TvcGainPaper,
    /// [`ParamTable::tvc_integral_gain_per_s`]
    TvcIntegralGain,
    /// [`ParamTable::tvc_limit_rad`]
    TvcLimit,
    /// [`ParamTable::racs_roll_kp_nm_per_rad`]
    RacsRollKp,
    /// [`ParamTable::racs_roll_kd_nm_s_per_rad`]
    RacsRollKd,
    /// [`ParamTable::racs_att_kp_nm_per_rad`]
    RacsAttKp,
    /// [`ParamTable::racs_att_kd_nm_s_per_rad`]
    RacsAttKd,
    /// [`ParamTable::racs_thrust_n`]
    RacsThrust,
    /// [`ParamTable::racs_roll_arm_m`]
    RacsRollArm,
    /// [`ParamTable::racs_pitch_arm_m`]
    RacsPitchArm,
    /// [`ParamTable::racs_min_on_time_s`]
    RacsMinOnTime,
    /// [`ParamTable::iip_lat_min_rad`]
    IipLatMin,
    /// [`ParamTable::iip_lat_max_rad`]
    IipLatMax,
    /// [`ParamTable::max_stale_cycles`]
    MaxStaleCycles,
    /// [`ParamTable::iip_window_margin_rad`]
    IipWindowMargin,
    /// [`ParamTable::iip_entry_altitude_m`]
    IipEntryAltitude,
    /// [`ParamTable::earth_rotation_angle_t0_rad`]
    EarthRotationAngle,
    /// [`ParamTable::ballistic_coeff_avum_kg_m2`]
    BallisticCoeffAvum,
    /// [`ParamTable::ballistic_coeff_debris_kg_m2`]
    BallisticCoeffDebris,
    /// [`IipCorrectionTable::fpa_rad`] (each node, strictly increasing)
    IipTableFpa,
    /// [`IipCorrectionTable::ballistic_coeff_kg_m2`] (each node, strictly increasing)
    IipTableBallisticCoeff,
    /// [`IipCorrectionTable::downrange_rad`]
    IipTableDownrange,
    /// [`IipCorrectionTable::crossrange_rad`]
    IipTableCrossrange,
    /// [`IipCorrectionTable::flight_time_s`]
    IipTableFlightTime,
    /// [`ParamTable::nav_gnss_pos_sigma_m`]
    NavGnssPosSigma,
    /// [`ParamTable::nav_gnss_vel_sigma_mps`]
    NavGnssVelSigma,
    /// [`ParamTable::nav_dv_sigma_mps`]
    NavDvSigma,
    /// [`ParamTable::nav_gate_chi2`]
    NavGateChi2,
    /// [`ParamTable::nav_accel_bias_sigma_mps2`]
    NavAccelBiasSigma,
    /// [`ParamTable::nav_accel_bias_walk_mps2_per_sqrt_s`]
    NavAccelBiasWalk,
}

/// Why a parameter table was refused: the field and its allowed range, in the field's unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
pub struct ParamError {
    /// Offending field.
    pub field: ParamField,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
}

impl ParamField {
    /// Name of the field in [`ParamTable`] (and in the scenario's `[fsw]` section).
    pub fn name(self) -> &'static str {
        match self {
            Self::MinorCycle => "minor_cycle_s",
            Self::GuidanceDivider => "guidance_divider",
            Self::IgnitionTime => "ignition_time_s",
            Self::RacsTensionDuration => "racs_tension_duration_s",
            Self::IgnitionTimeout => "ignition_timeout_s",
            Self::IgnitionIipLat => "ignition_iip_lat_rad",
            Self::IgnitionWindow => "ignition_window_s",
            Self::CutoffDeltaV => "cutoff_delta_v_mps",
            Self::BoostMaxDuration => "boost_max_duration_s",
            Self::TetherCutDelay => "tether_cut_delay_s",
            Self::ThrustNominal => "thrust_nominal_n",
            Self::EngineTailOffImpulse => "engine_tail_off_impulse_n_s",
            Self::DebrisMass => "debris_mass_kg",
            Self::TvcGainBaseline => "tvc_gain_baseline",
            Self::TvcGainPaper => "tvc_gain_paper",
            Self::TvcIntegralGain => "tvc_integral_gain_per_s",
            Self::TvcLimit => "tvc_limit_rad",
            Self::RacsRollKp => "racs_roll_kp_nm_per_rad",
            Self::RacsRollKd => "racs_roll_kd_nm_s_per_rad",
            Self::RacsAttKp => "racs_att_kp_nm_per_rad",
            Self::RacsAttKd => "racs_att_kd_nm_s_per_rad",
            Self::RacsThrust => "racs_thrust_n",
            Self::RacsRollArm => "racs_roll_arm_m",
            Self::RacsPitchArm => "racs_pitch_arm_m",
            Self::RacsMinOnTime => "racs_min_on_time_s",
            Self::IipLatMin => "iip_lat_min_rad",
            Self::IipLatMax => "iip_lat_max_rad",
            Self::MaxStaleCycles => "max_stale_cycles",
            Self::IipWindowMargin => "iip_window_margin_rad",
            Self::IipEntryAltitude => "iip_entry_altitude_m",
            Self::EarthRotationAngle => "earth_rotation_angle_t0_rad",
            Self::BallisticCoeffAvum => "ballistic_coeff_avum_kg_m2",
            Self::BallisticCoeffDebris => "ballistic_coeff_debris_kg_m2",
            Self::IipTableFpa => "iip_table.fpa_rad",
            Self::IipTableBallisticCoeff => "iip_table.ballistic_coeff_kg_m2",
            Self::IipTableDownrange => "iip_table.downrange_rad",
            Self::IipTableCrossrange => "iip_table.crossrange_rad",
            Self::IipTableFlightTime => "iip_table.flight_time_s",
            Self::NavGnssPosSigma => "nav_gnss_pos_sigma_m",
            Self::NavGnssVelSigma => "nav_gnss_vel_sigma_mps",
            Self::NavDvSigma => "nav_dv_sigma_mps",
            Self::NavGateChi2 => "nav_gate_chi2",
            Self::NavAccelBiasSigma => "nav_accel_bias_sigma_mps2",
            Self::NavAccelBiasWalk => "nav_accel_bias_walk_mps2_per_sqrt_s",
        }
    }
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} must be within [{}, {}]",
            self.field.name(),
            self.min,
            self.max
        )
    }
}

fn in_range(field: ParamField, value: f64, min: f64, max: f64) -> Result<(), ParamError> {
    // Written so that NaN fails.
    if value >= min && value <= max {
        Ok(())
    } else {
        Err(ParamError { field, min, max })
    }
}

/// Every node in `[min, max]` and strictly above the previous one.
fn increasing_in_range(
    field: ParamField,
    nodes: &[f64],
    min: f64,
    max: f64,
) -> Result<(), ParamError> {
    let mut lower = min;
    for (i, &x) in nodes.iter().enumerate() {
        in_range(field, x, lower, max)?;
        if i > 0 && x <= lower {
            return Err(ParamError {
                field,
                min: lower,
                max,
            });
        }
        lower = x;
    }
    Ok(())
}

fn all_in_range(field: ParamField, values: &[f64], min: f64, max: f64) -> Result<(), ParamError> {
    values
        .iter()
        .try_for_each(|&v| in_range(field, v, min, max))
}

fn gains_in_range(field: ParamField, gains: &[f64; TVC_GAIN_LEN]) -> Result<(), ParamError> {
    const GAIN_BOUND: f64 = 100.0;
    gains
        .iter()
        .try_for_each(|&g| in_range(field, g, -GAIN_BOUND, GAIN_BOUND))
}

impl ParamTable {
    /// A table of zeros (not a valid one: [`ParamTable::check`] refuses it), the slot a
    /// received table is decoded into in place ([`crate::frame::decode_into`]).
    pub const fn blank() -> Self {
        Self {
            minor_cycle_s: 0.0,
            guidance_divider: 0,
            guidance_mode: GuidanceMode::Baseline,
            tensioning: TensioningMode::Engine,
            ignition_time_s: 0.0,
            racs_tension_duration_s: 0.0,
            ignition_timeout_s: 0.0,
            ignition_mode: IgnitionMode::Time,
            ignition_iip_lat_rad: 0.0,
            ignition_window_s: 0.0,
            cutoff_delta_v_mps: 0.0,
            boost_max_duration_s: 0.0,
            tether_cut_delay_s: 0.0,
            thrust_nominal_n: 0.0,
            engine_tail_off_impulse_n_s: 0.0,
            debris_mass_kg: 0.0,
            tvc_gain_baseline: [0.0; TVC_GAIN_LEN],
            tvc_gain_paper: [0.0; TVC_GAIN_LEN],
            tvc_integral_gain_per_s: 0.0,
            tvc_limit_rad: 0.0,
            racs_roll_kp_nm_per_rad: 0.0,
            racs_roll_kd_nm_s_per_rad: 0.0,
            racs_att_kp_nm_per_rad: 0.0,
            racs_att_kd_nm_s_per_rad: 0.0,
            racs_thrust_n: 0.0,
            racs_roll_arm_m: 0.0,
            racs_pitch_arm_m: 0.0,
            racs_min_on_time_s: 0.0,
            iip_lat_min_rad: 0.0,
            iip_lat_max_rad: 0.0,
            max_stale_cycles: 0,
            iip_pass: IipPass::Descending,
            iip_window_margin_rad: 0.0,
            iip_entry_altitude_m: 0.0,
            earth_rotation_angle_t0_rad: 0.0,
            ballistic_coeff_avum_kg_m2: 0.0,
            ballistic_coeff_debris_kg_m2: 0.0,
            iip_table: IipCorrectionTable::zero(),
            nav_gnss_pos_sigma_m: 0.0,
            nav_gnss_vel_sigma_mps: 0.0,
            nav_dv_sigma_mps: 0.0,
            nav_gate_chi2: 0.0,
            nav_accel_bias_sigma_mps2: 0.0,
            nav_accel_bias_walk_mps2_per_sqrt_s: 0.0,
        }
    }

    /// Format version of the table (the frame version of [`FrameKind::ParamUpload`]).
    pub const VERSION: u8 = <Self as Frame>::VERSION;

    /// Checks every field against its range and the fields against each other.
    /// The first violation found is returned.
    pub fn check(&self) -> Result<(), ParamError> {
        use ParamField as P;
        in_range(P::MinorCycle, self.minor_cycle_s, 0.001, 0.1)?;
        in_range(
            P::GuidanceDivider,
            f64::from(self.guidance_divider),
            1.0,
            1000.0,
        )?;
        in_range(P::IgnitionTime, self.ignition_time_s, 0.0, 86_400.0)?;
        in_range(
            P::RacsTensionDuration,
            self.racs_tension_duration_s,
            0.0,
            600.0,
        )?;
        in_range(P::IgnitionTimeout, self.ignition_timeout_s, 0.1, 60.0)?;
        let half_pi = core::f64::consts::FRAC_PI_2;
        in_range(
            P::IgnitionIipLat,
            self.ignition_iip_lat_rad,
            -half_pi,
            half_pi,
        )?;
        // An IIP ignition needs a window of at least one guidance cycle to see the crossing.
        let min_window_s = match self.ignition_mode {
            IgnitionMode::Time => 0.0,
            IgnitionMode::Iip => self.minor_cycle_s * f64::from(self.guidance_divider),
        };
        in_range(
            P::IgnitionWindow,
            self.ignition_window_s,
            min_window_s,
            3600.0,
        )?;
        in_range(P::CutoffDeltaV, self.cutoff_delta_v_mps, 1.0, 2000.0)?;
        in_range(
            P::BoostMaxDuration,
            self.boost_max_duration_s,
            1.0,
            10_000.0,
        )?;
        in_range(P::TetherCutDelay, self.tether_cut_delay_s, 0.0, 60.0)?;
        in_range(P::ThrustNominal, self.thrust_nominal_n, 10.0, 1.0e5)?;
        // At most 10 s of full thrust: a tail-off, not a burn.
        in_range(
            P::EngineTailOffImpulse,
            self.engine_tail_off_impulse_n_s,
            0.0,
            10.0 * self.thrust_nominal_n,
        )?;
        in_range(P::DebrisMass, self.debris_mass_kg, 1.0, 1.0e5)?;
        gains_in_range(P::TvcGainBaseline, &self.tvc_gain_baseline)?;
        gains_in_range(P::TvcGainPaper, &self.tvc_gain_paper)?;
        in_range(P::TvcIntegralGain, self.tvc_integral_gain_per_s, 0.0, 10.0)?;
        in_range(P::TvcLimit, self.tvc_limit_rad, 0.001, 0.3)?;
        in_range(P::RacsRollKp, self.racs_roll_kp_nm_per_rad, 0.0, 1.0e5)?;
        in_range(P::RacsRollKd, self.racs_roll_kd_nm_s_per_rad, 0.0, 1.0e5)?;
        in_range(P::RacsAttKp, self.racs_att_kp_nm_per_rad, 0.0, 1.0e5)?;
        in_range(P::RacsAttKd, self.racs_att_kd_nm_s_per_rad, 0.0, 1.0e5)?;
        in_range(P::RacsThrust, self.racs_thrust_n, 0.1, 2000.0)?;
        in_range(P::RacsRollArm, self.racs_roll_arm_m, 0.01, 10.0)?;
        in_range(P::RacsPitchArm, self.racs_pitch_arm_m, 0.01, 10.0)?;
        in_range(
            P::RacsMinOnTime,
            self.racs_min_on_time_s,
            0.001,
            self.minor_cycle_s,
        )?;
        in_range(P::IipLatMin, self.iip_lat_min_rad, -half_pi, half_pi)?;
        in_range(
            P::IipLatMax,
            self.iip_lat_max_rad,
            self.iip_lat_min_rad,
            half_pi,
        )?;
        in_range(
            P::MaxStaleCycles,
            f64::from(self.max_stale_cycles),
            1.0,
            10_000.0,
        )?;
        // At most a quarter of the window on each side.
        in_range(
            P::IipWindowMargin,
            self.iip_window_margin_rad,
            0.0,
            0.25 * (self.iip_lat_max_rad - self.iip_lat_min_rad),
        )?;
        in_range(
            P::IipEntryAltitude,
            self.iip_entry_altitude_m,
            60.0e3,
            200.0e3,
        )?;
        let two_pi = core::f64::consts::TAU;
        in_range(
            P::EarthRotationAngle,
            self.earth_rotation_angle_t0_rad,
            -two_pi,
            two_pi,
        )?;
        in_range(
            P::BallisticCoeffAvum,
            self.ballistic_coeff_avum_kg_m2,
            1.0,
            1.0e4,
        )?;
        in_range(
            P::BallisticCoeffDebris,
            self.ballistic_coeff_debris_kg_m2,
            1.0,
            1.0e4,
        )?;
        let t = &self.iip_table;
        // Descending entries only, from near-vertical to grazing.
        increasing_in_range(P::IipTableFpa, &t.fpa_rad, -half_pi, -1.0e-4)?;
        increasing_in_range(
            P::IipTableBallisticCoeff,
            &t.ballistic_coeff_kg_m2,
            1.0,
            1.0e4,
        )?;
        // At most a full revolution in the atmosphere, a few hundred km sideways, a day.
        all_in_range(P::IipTableDownrange, &t.downrange_rad, 0.0, two_pi)?;
        all_in_range(P::IipTableCrossrange, &t.crossrange_rad, -0.1, 0.1)?;
        all_in_range(P::IipTableFlightTime, &t.flight_time_s, 0.0, 86_400.0)?;
        in_range(P::NavGnssPosSigma, self.nav_gnss_pos_sigma_m, 0.01, 1000.0)?;
        in_range(
            P::NavGnssVelSigma,
            self.nav_gnss_vel_sigma_mps,
            1.0e-4,
            10.0,
        )?;
        in_range(P::NavDvSigma, self.nav_dv_sigma_mps, 1.0e-7, 1.0)?;
        // Above the 6-dof chi-square median (5.35), at most a far tail.
        in_range(P::NavGateChi2, self.nav_gate_chi2, 6.0, 1000.0)?;
        // Up to 10 milli-g (a poor MEMS unit); 0: no bias state.
        in_range(
            P::NavAccelBiasSigma,
            self.nav_accel_bias_sigma_mps2,
            0.0,
            0.1,
        )?;
        // Up to 0.1 milli-g per sqrt(s): the largest prior in 10^4 s; 0: a constant bias.
        in_range(
            P::NavAccelBiasWalk,
            self.nav_accel_bias_walk_mps2_per_sqrt_s,
            0.0,
            1.0e-3,
        )?;
        Ok(())
    }
}

// The worst case of every field (postcard's maximum varint and option sizes) fits one wire buffer.
const _: () = assert!(crate::frame::max_frame_len::<ParamTable>() <= crate::frame::WIRE_CAPACITY);
