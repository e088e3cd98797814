//! Scenario files (`config/*.toml`): loading, validation with errors that name the file, the key
//! and the allowed range, and the translation into plant parameters and the fsw parameter table.

use std::fmt;
use std::path::{Path, PathBuf};

use interfaces::{
    GuidanceMode, IgnitionMode, IipCorrectionTable, IipPass, ParamTable, TVC_GAIN_LEN,
    TensioningMode,
};
use serde::Deserialize;

use crate::dynamics::PlantParams;
use crate::dynamics::gravity::GravityModel;
use crate::dynamics::tether::TetherModel;
use crate::sensors::{GnssErrors, IrsErrors, SensorModel};

/// A scenario as written in its TOML file (SI units unless the key says `_deg`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Run control.
    pub run: RunSection,
    /// Initial orbit and stand-off geometry.
    pub orbit: OrbitSection,
    /// AVUM upper stage.
    pub avum: AvumSection,
    /// Thrust vector control actuator.
    pub tvc: TvcSection,
    /// Roll and attitude control thrusters.
    pub racs: RacsSection,
    /// The debris.
    pub debris: DebrisSection,
    /// The tether.
    pub tether: TetherSection,
    /// Sensors.
    pub sensors: SensorsSection,
    /// Flight program parameters (the uploaded table).
    pub fsw: FswSection,
    /// Ground analysis (LQR weights).
    pub analysis: AnalysisSection,
    /// Earth, re-entry and IIP (optional: defaults of the nominal scenario).
    #[serde(default)]
    pub reentry: ReentrySection,
    /// The IIP correction table read from `reentry.iip_table_file` (not a TOML key).
    #[serde(skip)]
    pub iip_table: Option<IipCorrectionTable>,
}

/// `[reentry]`: the Earth's orientation, the bodies' ballistic coefficients, the re-entry
/// propagation and the IIP correction table (§5.4, DESIGN §5, §8).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReentrySection {
    /// Earth rotation angle (ECEF x from ECI x) at t = 0, deg: the scenario's epoch.
    pub earth_rotation_angle_t0_deg: f64,
    /// AVUM ballistic coefficient after cut-off `m / (Cd A)`, kg/m^2.
    pub avum_ballistic_coeff_kg_m2: f64,
    /// Debris ballistic coefficient, kg/m^2.
    pub debris_ballistic_coeff_kg_m2: f64,
    /// RK4 step of the re-entry propagation, s (validation 7(g)).
    pub step_s: f64,
    /// Propagate both bodies to the ground after the run.
    pub propagate: bool,
    /// IIP correction table written by `plant iip-table`, relative to the scenario file.
    pub iip_table_file: Option<String>,
    /// `"descending"`, `"ascending"` or `"either"`: the pass of the IIP window.
    pub iip_pass: PassName,
    /// Entry interface above the ellipsoid, m (§5.4).
    pub entry_altitude_m: f64,
}

impl Default for ReentrySection {
    fn default() -> Self {
        Self {
            earth_rotation_angle_t0_deg: 0.0,
            // AVUM at cut-off about 1100 kg, Cd 2.2 on 4 m^2; debris 8 t, Cd 2.2 on 4 m x 3 m.
            avum_ballistic_coeff_kg_m2: 125.0,
            debris_ballistic_coeff_kg_m2: 300.0,
            step_s: 1.0,
            propagate: true,
            iip_table_file: None,
            iip_pass: PassName::Descending,
            entry_altitude_m: 120.0e3,
        }
    }
}

/// `iip_pass = ...`
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PassName {
    /// Southward.
    Descending,
    /// Northward.
    Ascending,
    /// Either.
    Either,
}

impl PassName {
    /// The parameter-table value.
    pub fn pass(self) -> IipPass {
        match self {
            Self::Descending => IipPass::Descending,
            Self::Ascending => IipPass::Ascending,
            Self::Either => IipPass::Either,
        }
    }
}

fn default_gnss_pos_sigma_m() -> f64 {
    5.0
}
fn default_gnss_vel_sigma_mps() -> f64 {
    0.05
}
fn default_dv_sigma_mps() -> f64 {
    // 1e-3 m/s^2 of unmodelled acceleration (tether surges seen by the IRS, thrust noise) over
    // a 20 ms cycle.
    2.0e-5
}
fn default_gate_chi2() -> f64 {
    // 6 dof: P(chi2 > 30) = 4e-5.
    30.0
}
fn default_accel_bias_sigma_mps2() -> f64 {
    // A navigation-grade accelerometer: 50 micro-g.
    5.0e-4
}
fn default_accel_bias_walk_mps2_per_sqrt_s() -> f64 {
    // 6e-5 m/s^2 over a 1000 s boost: the apparent bias a 0.05 deg/h gyro drift gives at
    // 0.25 m/s^2 of thrust (misalignment 2.4e-4 rad after 1000 s).
    2.0e-6
}

/// `[run]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Longest simulated time, s.
    pub max_duration_s: f64,
    /// Simulated time kept after the tether cut, s.
    pub coast_duration_s: f64,
    /// Largest integration step, s (chosen by a convergence test).
    pub integrator_max_step_s: f64,
    /// Minor cycles between an actuator frame and its application (bus transport delay).
    pub command_delay_cycles: u32,
    /// Default random seed (sensors), overridden by `--seed`.
    pub seed: u64,
}

/// `[orbit]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitSection {
    /// Circular orbit altitude above the equatorial radius, m.
    pub altitude_m: f64,
    /// Inclination, deg.
    pub inclination_deg: f64,
    /// Right ascension of the ascending node, deg.
    pub raan_deg: f64,
    /// AVUM argument of latitude at t = 0, deg.
    pub arg_latitude_deg: f64,
    /// Slack of the tether at t = 0 (attachment gap = length - slack), m.
    pub tether_slack_m: f64,
}

/// `[avum]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AvumSection {
    /// Mass at tether tension, propellant included, kg.
    pub mass_kg: f64,
    /// Usable propellant, kg.
    pub propellant_kg: f64,
    /// Vacuum thrust, N.
    pub thrust_n: f64,
    /// Specific impulse, s.
    pub isp_s: f64,
    /// Thrust build-up time constant, s.
    pub engine_rise_time_s: f64,
    /// Thrust tail-off time constant, s.
    pub engine_tail_off_s: f64,
    /// Centre of mass to nozzle pivot and tether attachment (l1), m.
    pub pivot_arm_m: f64,
    /// Roll inertia about the centre of mass, kg m^2.
    pub inertia_roll_kg_m2: f64,
    /// Pitch and yaw inertia about the centre of mass (J1), kg m^2.
    pub inertia_pitch_kg_m2: f64,
    /// Centre of mass to pivot (l1) at depletion, m (interpolated in propellant in between).
    pub pivot_arm_dry_m: f64,
    /// Roll inertia at depletion, kg m^2.
    pub inertia_roll_dry_kg_m2: f64,
    /// Pitch and yaw inertia at depletion, kg m^2.
    pub inertia_pitch_dry_kg_m2: f64,
}

/// `[tvc]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TvcSection {
    /// Deflection limit, rad.
    pub limit_rad: f64,
    /// Rate limit, rad/s.
    pub rate_limit_rad_s: f64,
    /// Actuator natural frequency, rad/s.
    pub natural_freq_rad_s: f64,
    /// Actuator damping ratio.
    pub damping: f64,
}

/// `[racs]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RacsSection {
    /// Thrust of one thruster, N.
    pub thrust_n: f64,
    /// Roll arm, m.
    pub roll_arm_m: f64,
    /// Pitch arm (aft of the centre of mass), m.
    pub pitch_arm_m: f64,
    /// Minimum impulse bit expressed as the shortest pulse, s.
    pub min_on_time_s: f64,
}

/// `[debris]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DebrisSection {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Attachment to centre of mass (l2), m.
    pub attach_arm_m: f64,
    /// Roll inertia, kg m^2.
    pub inertia_roll_kg_m2: f64,
    /// Pitch and yaw inertia (J2), kg m^2.
    pub inertia_pitch_kg_m2: f64,
    /// Residual tumble rate at t = 0, deg/s.
    pub tumble_rate_deg_s: f64,
}

/// `[tether]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TetherSection {
    /// Unstretched length, m.
    pub length_m: f64,
    /// Axial stiffness EA, N.
    pub axial_stiffness_n: f64,
    /// Damping ratio of the axial mode (on the reduced mass of the two bodies).
    pub axial_damping_ratio: f64,
    /// Line density, kg/m.
    pub line_density_kg_per_m: f64,
    /// `"massless"` (the paper's spring-damper) or `"lumped"` (beads).
    pub model: TetherModelName,
    /// Beads of the lumped-mass model (ignored by the massless one).
    pub beads: u32,
}

/// `tether.model = ...`
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TetherModelName {
    /// One massless segment.
    Massless,
    /// `beads` point masses joined by `beads + 1` segments.
    Lumped,
}

/// `sensors.model = ...`
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorModelName {
    /// Truth at the frame rates, no latency.
    Ideal,
    /// Seeded errors as given in `[sensors]`.
    Realistic,
}

/// `[sensors]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsSection {
    /// `"ideal"` or `"realistic"`; the error keys below are used by `realistic` only.
    pub model: SensorModelName,
    /// AVUM GNSS fix period, s.
    pub gnss_period_s: f64,
    /// Probe GNSS fix period, s.
    pub probe_period_s: f64,
    /// AVUM GNSS position noise per axis, 1 sigma, m.
    pub gnss_pos_noise_m: f64,
    /// AVUM GNSS velocity noise per axis, 1 sigma, m/s.
    pub gnss_vel_noise_mps: f64,
    /// AVUM GNSS measurement-to-delivery latency, s.
    pub gnss_latency_s: f64,
    /// AVUM GNSS outages, `[[start_s, end_s], ...]` in sim time.
    pub gnss_outages_s: Vec<[f64; 2]>,
    /// Probe GNSS position noise per axis, 1 sigma, m.
    pub probe_pos_noise_m: f64,
    /// Probe GNSS velocity noise per axis, 1 sigma, m/s.
    pub probe_vel_noise_mps: f64,
    /// Probe fix to delivery over the link, s.
    pub probe_latency_s: f64,
    /// Probability that a probe fix is lost on the link, 0..1.
    pub probe_dropout_probability: f64,
    /// Probe link outages, `[[start_s, end_s], ...]` in sim time.
    pub probe_outages_s: Vec<[f64; 2]>,
    /// IRS gyro bias per axis, 1 sigma over axes, rad/s.
    pub irs_gyro_bias_rad_s: f64,
    /// IRS gyro scale-factor error per axis, 1 sigma (dimensionless).
    pub irs_gyro_scale_factor: f64,
    /// IRS gyro white noise per rate sample, 1 sigma, rad/s.
    pub irs_gyro_noise_rad_s: f64,
    /// IRS angle increment quantum, rad.
    pub irs_angle_quantum_rad: f64,
    /// IRS accelerometer bias per axis, 1 sigma over axes, m/s^2.
    pub irs_accel_bias_mps2: f64,
    /// IRS accelerometer scale-factor error per axis, 1 sigma (dimensionless).
    pub irs_accel_scale_factor: f64,
    /// IRS white noise per velocity increment, 1 sigma, m/s.
    pub irs_dv_noise_mps: f64,
    /// IRS velocity increment quantum, m/s.
    pub irs_dv_quantum_mps: f64,
}

/// `[fsw]`: the parameter table's mission fields (hardware fields come from the other sections).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FswSection {
    /// Minor cycle, s.
    pub minor_cycle_s: f64,
    /// Minor cycles per guidance cycle.
    pub guidance_divider: u32,
    /// `"baseline"` or `"paper"`.
    pub guidance: GuidanceName,
    /// `"engine"` or `"racs"`.
    pub tensioning: TensioningName,
    /// Ignition command time, s.
    pub ignition_time_s: f64,
    /// RACS tensioning duration, s.
    pub racs_tension_duration_s: f64,
    /// Ignition confirmation timeout, s.
    pub ignition_timeout_s: f64,
    /// `"time"` (at `ignition_time_s`) or `"iip"` (§5.4: on the IIP of the planned boost).
    #[serde(default)]
    pub ignition: IgnitionName,
    /// IIP ignition: latitude the IIP of the planned boost reaches at the nominal ignition,
    /// deg (written by `plant ignition-target`).
    #[serde(default)]
    pub ignition_iip_lat_deg: Option<f64>,
    /// IIP ignition: the condition is armed this long before `ignition_time_s`, and the
    /// engine lit without it this long after, s.
    #[serde(default)]
    pub ignition_window_s: f64,
    /// Baseline cut-off delta-v, m/s.
    pub cutoff_delta_v_mps: f64,
    /// Forced cut-off after this boost duration, s.
    pub boost_max_duration_s: f64,
    /// Cut-off to tether cut, s.
    pub tether_cut_delay_s: f64,
    /// Baseline TVC gains [Kp, Kd, Kz, Kzd] (§4.4) in rad/rad, s, rad/m, rad/(m/s).
    pub baseline_gains: [f64; 4],
    /// Paper's LQR gain vector (`delta = -K z`), as designed by `plant analyze`.
    pub tvc_gain_paper: [f64; TVC_GAIN_LEN],
    /// Integral gain on attitude, 1/s.
    pub tvc_integral_gain_per_s: f64,
    /// RACS roll gains [Kp N m/rad, Kd N m s/rad].
    pub racs_roll_gains: [f64; 2],
    /// RACS three-axis gains [Kp N m/rad, Kd N m s/rad].
    pub racs_attitude_gains: [f64; 2],
    /// IIP window southern edge, deg.
    pub iip_lat_min_deg: f64,
    /// IIP window northern edge, deg.
    pub iip_lat_max_deg: f64,
    /// Cycles an input may be missing before its source is declared lost.
    pub max_stale_cycles: u32,
    /// Margin inside the IIP window edges for the cut-off, deg.
    #[serde(default)]
    pub iip_window_margin_deg: f64,
    /// Navigation filter: GNSS position noise, 1 sigma per axis, m.
    #[serde(default = "default_gnss_pos_sigma_m")]
    pub nav_gnss_pos_sigma_m: f64,
    /// Navigation filter: GNSS velocity noise, 1 sigma per axis, m/s.
    #[serde(default = "default_gnss_vel_sigma_mps")]
    pub nav_gnss_vel_sigma_mps: f64,
    /// Navigation filter: error of one cycle's sensed increment, 1 sigma per axis, m/s.
    #[serde(default = "default_dv_sigma_mps")]
    pub nav_dv_sigma_mps: f64,
    /// Navigation filter: chi-square innovation gate (6 dof).
    #[serde(default = "default_gate_chi2")]
    pub nav_gate_chi2: f64,
    /// Navigation filter: prior of the accelerometer bias, 1 sigma per body axis, m/s^2.
    #[serde(default = "default_accel_bias_sigma_mps2")]
    pub nav_accel_bias_sigma_mps2: f64,
    /// Navigation filter: random walk of the accelerometer bias, m/s^2 per sqrt(s).
    #[serde(default = "default_accel_bias_walk_mps2_per_sqrt_s")]
    pub nav_accel_bias_walk_mps2_per_sqrt_s: f64,
}

/// `guidance = ...`
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GuidanceName {
    /// VEGA baseline.
    Baseline,
    /// The paper's.
    Paper,
}

/// `ignition = ...`
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IgnitionName {
    /// At `ignition_time_s`.
    #[default]
    Time,
    /// On the IIP of the planned boost.
    Iip,
}

/// `tensioning = ...`
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TensioningName {
    /// Main engine.
    Engine,
    /// RACS.
    Racs,
}

/// `[analysis]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSection {
    /// LQR state weights on `[x, psi, theta, alpha, x', psi', theta', alpha']`.
    pub lqr_q_diag: [f64; TVC_GAIN_LEN],
    /// LQR input weight.
    pub lqr_r: f64,
}

/// A scenario that could not be used, with the file and the reason.
#[derive(Debug)]
pub struct ScenarioError {
    /// File read.
    pub path: PathBuf,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for ScenarioError {}

/// Replaces the one line of the scenario file at `path` that sets `key` with `new_line`,
/// keeping every other line (and its comments) as it was; written only if the result still
/// parses and validates.
pub fn rewrite_line(path: &Path, key: &str, new_line: &str) -> Result<(), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let sets_key = |l: &str| {
        l.trim_start()
            .strip_prefix(key)
            .is_some_and(|rest| rest.trim_start().starts_with('='))
    };
    let found = text.lines().filter(|l| sets_key(l)).count();
    if found != 1 {
        return Err(format!(
            "{}: expected one `{key}` line, found {found}",
            path.display()
        ));
    }
    let mut out = text
        .lines()
        .map(|l| if sets_key(l) { new_line } else { l })
        .collect::<Vec<_>>()
        .join("\n");
    out.push('\n');
    Scenario::parse(&out, path).map_err(|e| e.to_string())?;
    std::fs::write(path, out).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// The repository's `config/nominal.toml`, loaded and validated (unit tests).
#[cfg(test)]
pub(crate) fn load_nominal() -> Scenario {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/nominal.toml"
    ));
    Scenario::load(path).expect("nominal scenario loads")
}

/// Accumulates the range check of each key.
struct Checker<'a> {
    path: &'a Path,
}

impl Checker<'_> {
    fn range(
        &self,
        key: &str,
        value: f64,
        min: f64,
        max: f64,
        unit: &str,
    ) -> Result<(), ScenarioError> {
        if value >= min && value <= max {
            return Ok(());
        }
        Err(ScenarioError {
            path: self.path.to_path_buf(),
            message: format!("{key} = {value}: out of range, allowed [{min}, {max}] {unit}"),
        })
    }
}

impl Scenario {
    /// Reads and validates `path`, and the IIP table file it references.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            path: path.to_path_buf(),
            message: format!("cannot read: {e}"),
        })?;
        let mut s: Scenario = toml::from_str(&text).map_err(|e| ScenarioError {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().replace('\n', "\n    "),
        })?;
        if let Some(file) = &s.reentry.iip_table_file {
            let table_path = path.parent().unwrap_or(Path::new(".")).join(file);
            let t = crate::reentry::IipTableFile::load(&table_path).map_err(|m| ScenarioError {
                path: path.to_path_buf(),
                message: format!("reentry.iip_table_file: {m}"),
            })?;
            s.iip_table = Some(t.to_table());
        }
        s.validate(path)?;
        Ok(s)
    }

    /// The same scenario flying guidance `g` and ignition `i` where given, checked again (the
    /// paper's guidance needs its table, the IIP ignition its trigger).
    pub fn with_overrides(
        mut self,
        g: Option<GuidanceName>,
        i: Option<IgnitionName>,
        path: &Path,
    ) -> Result<Self, ScenarioError> {
        if let Some(g) = g {
            self.fsw.guidance = g;
        }
        if let Some(i) = i {
            self.fsw.ignition = i;
        }
        self.validate(path)?;
        Ok(self)
    }

    /// The IIP table file named by the scenario at `path`, if any.
    pub fn iip_table_path(&self, path: &Path) -> Option<PathBuf> {
        self.reentry
            .iip_table_file
            .as_ref()
            .map(|f| path.parent().unwrap_or(Path::new(".")).join(f))
    }

    /// Parses and validates scenario text; `path` is named in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().replace('\n', "\n    "),
        })?;
        scenario.validate(path)?;
        Ok(scenario)
    }

    fn validate(&self, path: &Path) -> Result<(), ScenarioError> {
        let c = Checker { path };
        let r = &self.run;
        c.range("run.max_duration_s", r.max_duration_s, 1.0, 86_400.0, "s")?;
        c.range("run.coast_duration_s", r.coast_duration_s, 0.0, 3600.0, "s")?;
        c.range(
            "run.integrator_max_step_s",
            r.integrator_max_step_s,
            1e-4,
            self.fsw.minor_cycle_s,
            "s",
        )?;
        c.range(
            "run.command_delay_cycles",
            f64::from(r.command_delay_cycles),
            0.0,
            10.0,
            "cycles",
        )?;
        let o = &self.orbit;
        c.range("orbit.altitude_m", o.altitude_m, 150e3, 2000e3, "m")?;
        c.range(
            "orbit.inclination_deg",
            o.inclination_deg,
            0.0,
            180.0,
            "deg",
        )?;
        c.range("orbit.raan_deg", o.raan_deg, -360.0, 360.0, "deg")?;
        c.range(
            "orbit.arg_latitude_deg",
            o.arg_latitude_deg,
            -360.0,
            360.0,
            "deg",
        )?;
        c.range(
            "orbit.tether_slack_m",
            o.tether_slack_m,
            0.0,
            0.5 * self.tether.length_m,
            "m",
        )?;
        let a = &self.avum;
        c.range("avum.mass_kg", a.mass_kg, 100.0, 1e5, "kg")?;
        c.range(
            "avum.propellant_kg",
            a.propellant_kg,
            0.0,
            0.95 * a.mass_kg,
            "kg",
        )?;
        c.range("avum.thrust_n", a.thrust_n, 10.0, 1e5, "N")?;
        c.range("avum.isp_s", a.isp_s, 50.0, 500.0, "s")?;
        c.range(
            "avum.engine_rise_time_s",
            a.engine_rise_time_s,
            1e-3,
            10.0,
            "s",
        )?;
        c.range(
            "avum.engine_tail_off_s",
            a.engine_tail_off_s,
            1e-3,
            10.0,
            "s",
        )?;
        c.range("avum.pivot_arm_m", a.pivot_arm_m, 0.05, 10.0, "m")?;
        c.range(
            "avum.inertia_roll_kg_m2",
            a.inertia_roll_kg_m2,
            1.0,
            1e7,
            "kg m^2",
        )?;
        c.range(
            "avum.inertia_pitch_kg_m2",
            a.inertia_pitch_kg_m2,
            1.0,
            1e7,
            "kg m^2",
        )?;
        c.range("avum.pivot_arm_dry_m", a.pivot_arm_dry_m, 0.05, 10.0, "m")?;
        c.range(
            "avum.inertia_roll_dry_kg_m2",
            a.inertia_roll_dry_kg_m2,
            1.0,
            a.inertia_roll_kg_m2,
            "kg m^2 (not above the full value)",
        )?;
        c.range(
            "avum.inertia_pitch_dry_kg_m2",
            a.inertia_pitch_dry_kg_m2,
            1.0,
            a.inertia_pitch_kg_m2,
            "kg m^2 (not above the full value)",
        )?;
        let t = &self.tvc;
        c.range("tvc.limit_rad", t.limit_rad, 0.001, 0.3, "rad")?;
        c.range(
            "tvc.rate_limit_rad_s",
            t.rate_limit_rad_s,
            0.01,
            10.0,
            "rad/s",
        )?;
        c.range(
            "tvc.natural_freq_rad_s",
            t.natural_freq_rad_s,
            1.0,
            200.0,
            "rad/s",
        )?;
        c.range("tvc.damping", t.damping, 0.1, 2.0, "")?;
        let rc = &self.racs;
        c.range("racs.thrust_n", rc.thrust_n, 0.1, 2000.0, "N")?;
        c.range("racs.roll_arm_m", rc.roll_arm_m, 0.01, 10.0, "m")?;
        c.range("racs.pitch_arm_m", rc.pitch_arm_m, 0.01, 10.0, "m")?;
        c.range(
            "racs.min_on_time_s",
            rc.min_on_time_s,
            0.001,
            self.fsw.minor_cycle_s,
            "s",
        )?;
        let d = &self.debris;
        c.range("debris.mass_kg", d.mass_kg, 1.0, 1e6, "kg")?;
        c.range("debris.attach_arm_m", d.attach_arm_m, 0.0, 50.0, "m")?;
        c.range(
            "debris.inertia_roll_kg_m2",
            d.inertia_roll_kg_m2,
            1.0,
            1e9,
            "kg m^2",
        )?;
        c.range(
            "debris.inertia_pitch_kg_m2",
            d.inertia_pitch_kg_m2,
            1.0,
            1e9,
            "kg m^2",
        )?;
        c.range(
            "debris.tumble_rate_deg_s",
            d.tumble_rate_deg_s,
            0.0,
            10.0,
            "deg/s",
        )?;
        let te = &self.tether;
        c.range("tether.length_m", te.length_m, 10.0, 1e5, "m")?;
        c.range(
            "tether.axial_stiffness_n",
            te.axial_stiffness_n,
            1e3,
            1e9,
            "N",
        )?;
        c.range(
            "tether.axial_damping_ratio",
            te.axial_damping_ratio,
            0.0,
            1.0,
            "",
        )?;
        c.range(
            "tether.line_density_kg_per_m",
            te.line_density_kg_per_m,
            1e-6,
            10.0,
            "kg/m",
        )?;
        if te.model == TetherModelName::Lumped {
            c.range("tether.beads", f64::from(te.beads), 1.0, 200.0, "beads")?;
        }
        let s = &self.sensors;
        c.range(
            "sensors.gnss_period_s",
            s.gnss_period_s,
            self.fsw.minor_cycle_s,
            60.0,
            "s",
        )?;
        c.range(
            "sensors.probe_period_s",
            s.probe_period_s,
            self.fsw.minor_cycle_s,
            60.0,
            "s",
        )?;
        for (key, v, max, unit) in [
            ("sensors.gnss_pos_noise_m", s.gnss_pos_noise_m, 1e3, "m"),
            (
                "sensors.gnss_vel_noise_mps",
                s.gnss_vel_noise_mps,
                10.0,
                "m/s",
            ),
            ("sensors.gnss_latency_s", s.gnss_latency_s, 10.0, "s"),
            ("sensors.probe_pos_noise_m", s.probe_pos_noise_m, 1e3, "m"),
            (
                "sensors.probe_vel_noise_mps",
                s.probe_vel_noise_mps,
                10.0,
                "m/s",
            ),
            ("sensors.probe_latency_s", s.probe_latency_s, 10.0, "s"),
            (
                "sensors.probe_dropout_probability",
                s.probe_dropout_probability,
                1.0,
                "",
            ),
            (
                "sensors.irs_gyro_bias_rad_s",
                s.irs_gyro_bias_rad_s,
                1e-2,
                "rad/s",
            ),
            (
                "sensors.irs_gyro_scale_factor",
                s.irs_gyro_scale_factor,
                0.1,
                "",
            ),
            (
                "sensors.irs_gyro_noise_rad_s",
                s.irs_gyro_noise_rad_s,
                1e-1,
                "rad/s",
            ),
            (
                "sensors.irs_angle_quantum_rad",
                s.irs_angle_quantum_rad,
                1e-2,
                "rad",
            ),
            (
                "sensors.irs_accel_bias_mps2",
                s.irs_accel_bias_mps2,
                1.0,
                "m/s^2",
            ),
            (
                "sensors.irs_accel_scale_factor",
                s.irs_accel_scale_factor,
                0.1,
                "",
            ),
            ("sensors.irs_dv_noise_mps", s.irs_dv_noise_mps, 1.0, "m/s"),
            (
                "sensors.irs_dv_quantum_mps",
                s.irs_dv_quantum_mps,
                1.0,
                "m/s",
            ),
        ] {
            c.range(key, v, 0.0, max, unit)?;
        }
        for (key, list) in [
            ("sensors.gnss_outages_s", &s.gnss_outages_s),
            ("sensors.probe_outages_s", &s.probe_outages_s),
        ] {
            for (i, [a, b]) in list.iter().enumerate() {
                c.range(&format!("{key}[{i}][0]"), *a, 0.0, 86_400.0, "s")?;
                c.range(
                    &format!("{key}[{i}][1]"),
                    *b,
                    *a,
                    86_400.0,
                    "s (not before the start of the outage)",
                )?;
            }
        }
        let f = &self.fsw;
        c.range("fsw.minor_cycle_s", f.minor_cycle_s, 0.001, 0.1, "s")?;
        for (i, g) in f.baseline_gains.iter().enumerate() {
            c.range(&format!("fsw.baseline_gains[{i}]"), *g, 0.0, 100.0, "")?;
        }
        for (i, g) in self.analysis.lqr_q_diag.iter().enumerate() {
            c.range(&format!("analysis.lqr_q_diag[{i}]"), *g, 0.0, 1e12, "")?;
        }
        c.range("analysis.lqr_r", self.analysis.lqr_r, 1e-12, 1e12, "")?;
        if let Some(lat) = f.ignition_iip_lat_deg {
            c.range("fsw.ignition_iip_lat_deg", lat, -90.0, 90.0, "deg")?;
        }
        if f.ignition == IgnitionName::Iip {
            if f.ignition_iip_lat_deg.is_none() {
                return Err(ScenarioError {
                    path: path.to_path_buf(),
                    message: "fsw.ignition = \"iip\" needs fsw.ignition_iip_lat_deg, the IIP \
                              latitude of the planned boost at the nominal ignition (printed by \
                              `plant ignition-target`)"
                        .into(),
                });
            }
            let guidance_cycle_s = f.minor_cycle_s * f64::from(f.guidance_divider);
            c.range(
                "fsw.ignition_window_s",
                f.ignition_window_s,
                guidance_cycle_s,
                3600.0,
                "s (at least one guidance cycle)",
            )?;
        } else {
            c.range(
                "fsw.ignition_window_s",
                f.ignition_window_s,
                0.0,
                3600.0,
                "s",
            )?;
        }
        let re = &self.reentry;
        c.range("reentry.step_s", re.step_s, 0.01, 10.0, "s")?;
        if self.fsw.guidance == GuidanceName::Paper && self.iip_table.is_none() {
            return Err(ScenarioError {
                path: path.to_path_buf(),
                message: "guidance = \"paper\" cuts off on the IIP and needs its atmospheric \
                          correction: set reentry.iip_table_file (written by `plant iip-table`)"
                    .into(),
            });
        }
        // The flight program's own rule on the table, named by its scenario key.
        self.param_table().check().map_err(|e| ScenarioError {
            path: path.to_path_buf(),
            message: format!(
                "the parameter table built from it is refused by the flight program's check: {e}"
            ),
        })?;
        Ok(())
    }

    /// Baseline gain vector (`delta = -K z`) from `[Kp, Kd, Kz, Kzd]` (§4.4, paper-parameters.md).
    pub fn baseline_gain_vector(&self) -> [f64; TVC_GAIN_LEN] {
        let [kp, kd, kz, kzd] = self.fsw.baseline_gains;
        [kz, -kp, 0.0, 0.0, kzd, -kd, 0.0, 0.0]
    }

    /// The parameter table uploaded to the flight program.
    pub fn param_table(&self) -> ParamTable {
        let f = &self.fsw;
        ParamTable {
            minor_cycle_s: f.minor_cycle_s,
            guidance_divider: f.guidance_divider,
            guidance_mode: match f.guidance {
                GuidanceName::Baseline => GuidanceMode::Baseline,
                GuidanceName::Paper => GuidanceMode::Paper,
            },
            tensioning: match f.tensioning {
                TensioningName::Engine => TensioningMode::Engine,
                TensioningName::Racs => TensioningMode::Racs,
            },
            ignition_time_s: f.ignition_time_s,
            racs_tension_duration_s: f.racs_tension_duration_s,
            ignition_timeout_s: f.ignition_timeout_s,
            ignition_mode: match f.ignition {
                IgnitionName::Time => IgnitionMode::Time,
                IgnitionName::Iip => IgnitionMode::Iip,
            },
            ignition_iip_lat_rad: f.ignition_iip_lat_deg.unwrap_or(0.0).to_radians(),
            ignition_window_s: f.ignition_window_s,
            cutoff_delta_v_mps: f.cutoff_delta_v_mps,
            boost_max_duration_s: f.boost_max_duration_s,
            tether_cut_delay_s: f.tether_cut_delay_s,
            thrust_nominal_n: self.avum.thrust_n,
            // The plant's first-order tail-off from full thrust (dynamics::world).
            engine_tail_off_impulse_n_s: self.avum.thrust_n * self.avum.engine_tail_off_s,
            debris_mass_kg: self.debris.mass_kg,
            tvc_gain_baseline: self.baseline_gain_vector(),
            tvc_gain_paper: f.tvc_gain_paper,
            tvc_integral_gain_per_s: f.tvc_integral_gain_per_s,
            tvc_limit_rad: self.tvc.limit_rad,
            racs_roll_kp_nm_per_rad: f.racs_roll_gains[0],
            racs_roll_kd_nm_s_per_rad: f.racs_roll_gains[1],
            racs_att_kp_nm_per_rad: f.racs_attitude_gains[0],
            racs_att_kd_nm_s_per_rad: f.racs_attitude_gains[1],
            racs_thrust_n: self.racs.thrust_n,
            racs_roll_arm_m: self.racs.roll_arm_m,
            racs_pitch_arm_m: self.racs.pitch_arm_m,
            racs_min_on_time_s: self.racs.min_on_time_s,
            iip_lat_min_rad: f.iip_lat_min_deg.to_radians(),
            iip_lat_max_rad: f.iip_lat_max_deg.to_radians(),
            max_stale_cycles: f.max_stale_cycles,
            iip_pass: self.reentry.iip_pass.pass(),
            iip_window_margin_rad: f.iip_window_margin_deg.to_radians(),
            iip_entry_altitude_m: self.reentry.entry_altitude_m,
            earth_rotation_angle_t0_rad: self.reentry.earth_rotation_angle_t0_deg.to_radians(),
            ballistic_coeff_avum_kg_m2: self.reentry.avum_ballistic_coeff_kg_m2,
            ballistic_coeff_debris_kg_m2: self.reentry.debris_ballistic_coeff_kg_m2,
            iip_table: self.iip_table.unwrap_or(IipCorrectionTable::zero()),
            nav_gnss_pos_sigma_m: f.nav_gnss_pos_sigma_m,
            nav_gnss_vel_sigma_mps: f.nav_gnss_vel_sigma_mps,
            nav_dv_sigma_mps: f.nav_dv_sigma_mps,
            nav_gate_chi2: f.nav_gate_chi2,
            nav_accel_bias_sigma_mps2: f.nav_accel_bias_sigma_mps2,
            nav_accel_bias_walk_mps2_per_sqrt_s: f.nav_accel_bias_walk_mps2_per_sqrt_s,
        }
    }

    /// Physical parameters of the plant.
    pub fn plant_params(&self) -> PlantParams {
        let a = &self.avum;
        let d = &self.debris;
        let te = &self.tether;
        let k = te.axial_stiffness_n / te.length_m;
        let reduced_mass = a.mass_kg * d.mass_kg / (a.mass_kg + d.mass_kg);
        PlantParams {
            gravity: GravityModel { j2: true },
            avum_mass_kg: a.mass_kg,
            avum_dry_mass_kg: a.mass_kg - a.propellant_kg,
            avum_inertia_kg_m2: [
                a.inertia_roll_kg_m2,
                a.inertia_pitch_kg_m2,
                a.inertia_pitch_kg_m2,
            ],
            avum_dry_inertia_kg_m2: [
                a.inertia_roll_dry_kg_m2,
                a.inertia_pitch_dry_kg_m2,
                a.inertia_pitch_dry_kg_m2,
            ],
            pivot_arm_m: a.pivot_arm_m,
            pivot_arm_dry_m: a.pivot_arm_dry_m,
            thrust_n: a.thrust_n,
            isp_s: a.isp_s,
            engine_rise_time_s: a.engine_rise_time_s,
            engine_tail_off_s: a.engine_tail_off_s,
            tvc_limit_rad: self.tvc.limit_rad,
            tvc_rate_limit_rad_s: self.tvc.rate_limit_rad_s,
            tvc_natural_freq_rad_s: self.tvc.natural_freq_rad_s,
            tvc_damping: self.tvc.damping,
            racs_thrust_n: self.racs.thrust_n,
            racs_roll_arm_m: self.racs.roll_arm_m,
            racs_pitch_arm_m: self.racs.pitch_arm_m,
            racs_min_on_time_s: self.racs.min_on_time_s,
            debris_mass_kg: d.mass_kg,
            debris_inertia_kg_m2: [
                d.inertia_roll_kg_m2,
                d.inertia_pitch_kg_m2,
                d.inertia_pitch_kg_m2,
            ],
            debris_attach_arm_m: d.attach_arm_m,
            tether: TetherModel {
                length_m: te.length_m,
                stiffness_n_per_m: k,
                damping_n_s_per_m: 2.0 * te.axial_damping_ratio * (k * reduced_mass).sqrt(),
                line_density_kg_per_m: te.line_density_kg_per_m,
                beads: match te.model {
                    TetherModelName::Massless => 0,
                    TetherModelName::Lumped => te.beads as usize,
                },
            },
        }
    }

    /// The sensor error model of the run.
    pub fn sensor_model(&self) -> SensorModel {
        let s = &self.sensors;
        match s.model {
            SensorModelName::Ideal => SensorModel::Ideal,
            SensorModelName::Realistic => SensorModel::Realistic {
                irs: IrsErrors {
                    gyro_bias_rad_s: s.irs_gyro_bias_rad_s,
                    gyro_scale_factor: s.irs_gyro_scale_factor,
                    gyro_noise_rad_s: s.irs_gyro_noise_rad_s,
                    angle_quantum_rad: s.irs_angle_quantum_rad,
                    accel_bias_mps2: s.irs_accel_bias_mps2,
                    accel_scale_factor: s.irs_accel_scale_factor,
                    dv_noise_mps: s.irs_dv_noise_mps,
                    dv_quantum_mps: s.irs_dv_quantum_mps,
                },
                gnss: GnssErrors {
                    pos_noise_m: s.gnss_pos_noise_m,
                    vel_noise_mps: s.gnss_vel_noise_mps,
                    latency_s: s.gnss_latency_s,
                    dropout_probability: 0.0,
                    outages_s: s.gnss_outages_s.clone(),
                },
                probe: GnssErrors {
                    pos_noise_m: s.probe_pos_noise_m,
                    vel_noise_mps: s.probe_vel_noise_mps,
                    latency_s: s.probe_latency_s,
                    dropout_probability: s.probe_dropout_probability,
                    outages_s: s.probe_outages_s.clone(),
                },
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOMINAL: &str = include_str!("../../config/nominal.toml");

    fn parse_with(from: &str, to: &str) -> Result<Scenario, ScenarioError> {
        assert!(NOMINAL.contains(from), "{from}");
        Scenario::parse(&NOMINAL.replacen(from, to, 1), Path::new("x.toml"))
    }

    #[test]
    fn nominal_table_passes_the_flight_check_and_damping_is_five_percent() {
        let s = Scenario::parse(NOMINAL, Path::new("nominal.toml")).expect("valid");
        assert_eq!(s.param_table().check(), Ok(()));
        // Axial damping of 5 % on the reduced mass: c = 2 zeta sqrt(k m_red) = 211.7 N s/m.
        let c = s.plant_params().tether.damping_n_s_per_m;
        assert!((c - 0.1 * (2800.0f64 * 1600.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn missing_key_is_named() {
        let e = parse_with("isp_s = 315.0\n", "").expect_err("refused");
        assert!(e.to_string().contains("missing field `isp_s`"), "{e}");
    }

    #[test]
    fn cross_section_rule_names_the_key_and_range() {
        let e = parse_with(
            "integrator_max_step_s = 0.01",
            "integrator_max_step_s = 0.05",
        )
        .expect_err("refused");
        assert!(
            e.to_string()
                .contains("run.integrator_max_step_s = 0.05: out of range, allowed [0.0001, 0.02]"),
            "{e}"
        );
    }

    #[test]
    fn nominal_parses() {
        let s = Scenario::parse(NOMINAL, Path::new("nominal.toml")).unwrap();
        assert_eq!(s.plant_params().tether.beads, 0);
        assert_eq!(s.sensor_model(), SensorModel::Ideal);
    }

    #[test]
    fn new_keys_are_range_checked_by_name() {
        let lumped = NOMINAL
            .replacen("model = \"massless\"", "model = \"lumped\"", 1)
            .replacen("beads = 20", "beads = 0", 1);
        let e = Scenario::parse(&lumped, Path::new("x.toml")).unwrap_err();
        assert!(
            e.message.starts_with("tether.beads = 0: out of range"),
            "{e}"
        );
        let massless = parse_with("beads = 20", "beads = 0").unwrap();
        assert_eq!(
            massless.plant_params().tether.beads,
            0,
            "massless ignores beads"
        );
        let e = parse_with("gnss_outages_s = []", "gnss_outages_s = [[100.0, 90.0]]").unwrap_err();
        assert!(e.message.contains("sensors.gnss_outages_s[0][1]"), "{e}");
        let e = parse_with(
            "probe_dropout_probability = 0.02",
            "probe_dropout_probability = 2.0",
        )
        .unwrap_err();
        assert!(
            e.message.contains("sensors.probe_dropout_probability"),
            "{e}"
        );
        let e = parse_with(
            "inertia_pitch_dry_kg_m2 = 1008.0",
            "inertia_pitch_dry_kg_m2 = 3000.0",
        )
        .unwrap_err();
        assert!(e.message.contains("avum.inertia_pitch_dry_kg_m2"), "{e}");
    }

    #[test]
    fn iip_ignition_needs_its_trigger_and_a_window() {
        let iip = NOMINAL.replacen("ignition = \"time\"", "ignition = \"iip\"", 1);
        let s = Scenario::parse(&iip, Path::new("x.toml")).expect("nominal with iip ignition");
        assert_eq!(s.param_table().ignition_mode, IgnitionMode::Iip);
        assert_eq!(s.param_table().check(), Ok(()));
        let no_lat: String = iip
            .lines()
            .filter(|l| !l.starts_with("ignition_iip_lat_deg"))
            .map(|l| format!("{l}\n"))
            .collect();
        let e = Scenario::parse(&no_lat, Path::new("x.toml")).unwrap_err();
        assert!(e.message.contains("needs fsw.ignition_iip_lat_deg"), "{e}");
        let short = iip.replacen("ignition_window_s = 60.0", "ignition_window_s = 1.0", 1);
        let e = Scenario::parse(&short, Path::new("x.toml")).unwrap_err();
        assert!(
            e.message
                .starts_with("fsw.ignition_window_s = 1: out of range, allowed [1.28, 3600]"),
            "{e}"
        );
        let e = parse_with("ignition_iip_lat_deg = -16", "ignition_iip_lat_deg = -96").unwrap_err();
        assert!(
            e.message.starts_with("fsw.ignition_iip_lat_deg = -96"),
            "{e}"
        );
        // Timed, the window may be 0.
        parse_with("ignition_window_s = 60.0", "ignition_window_s = 0.0").expect("timed");
    }

    #[test]
    fn a_key_line_is_rewritten_only_if_it_is_unique_and_the_result_valid() {
        let dir = std::env::temp_dir().join(format!("rewrite-line-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("s.toml");
        // The table file is not needed: parse() does not read it.
        std::fs::write(&path, NOMINAL).unwrap();
        rewrite_line(
            &path,
            "ignition_iip_lat_deg",
            "ignition_iip_lat_deg = -20.5",
        )
        .unwrap();
        let s = Scenario::parse(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
        assert_eq!(s.fsw.ignition_iip_lat_deg, Some(-20.5));
        let before = std::fs::read_to_string(&path).unwrap();
        let e = rewrite_line(
            &path,
            "ignition_iip_lat_deg",
            "ignition_iip_lat_deg = -95.0",
        );
        assert!(e.unwrap_err().contains("fsw.ignition_iip_lat_deg = -95"));
        let e = rewrite_line(&path, "no_such_key", "no_such_key = 1");
        assert!(
            e.unwrap_err()
                .contains("expected one `no_such_key` line, found 0")
        );
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            before,
            "nothing written"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn accel_bias_keys_reach_the_table_and_are_range_checked_by_name() {
        let s = Scenario::parse(NOMINAL, Path::new("nominal.toml")).unwrap();
        let p = s.param_table();
        assert_eq!(p.nav_accel_bias_sigma_mps2, 5.0e-4);
        assert_eq!(p.nav_accel_bias_walk_mps2_per_sqrt_s, 2.0e-6);
        for (from, to, key) in [
            (
                "nav_accel_bias_sigma_mps2 = 5.0e-4",
                "nav_accel_bias_sigma_mps2 = -1.0e-4",
                "nav_accel_bias_sigma_mps2",
            ),
            (
                "nav_accel_bias_walk_mps2_per_sqrt_s = 2.0e-6",
                "nav_accel_bias_walk_mps2_per_sqrt_s = 0.1",
                "nav_accel_bias_walk_mps2_per_sqrt_s",
            ),
        ] {
            let e = parse_with(from, to).unwrap_err();
            assert!(e.message.contains(&format!("{key} must be within")), "{e}");
        }
        // Left out, they take the navigation-grade default.
        let s = parse_with("nav_accel_bias_sigma_mps2 = 5.0e-4\n", "").unwrap();
        assert_eq!(s.param_table().nav_accel_bias_sigma_mps2, 5.0e-4);
    }

    #[test]
    fn realistic_sensors_file_parses() {
        let text = include_str!("../../config/nominal-sensors.toml");
        let s = Scenario::parse(text, Path::new("nominal-sensors.toml")).unwrap();
        assert!(matches!(s.sensor_model(), SensorModel::Realistic { .. }));
    }
}
