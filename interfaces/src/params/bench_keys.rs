//! The scenario keys only the bench reads (the simulator, the sensors, the re-entry, the ground
//! analysis), declared like the table's fields ([`super::table`]): key, kind, unit, range in
//! that unit, default. Rules between keys (a step not above the minor cycle, a dry inertia not
//! above the wet one) are the bench's, written once in its scenario loader.

use super::spec::{ParamDefault as D, ParamKind as K, ParamSpec, Source};

const fn key(
    key: &'static str,
    kind: K,
    unit: &'static str,
    range: [f64; 2],
    default: D,
    doc: &'static str,
) -> ParamSpec {
    let [min, max] = range;
    ParamSpec {
        key,
        source: Source::Key(key),
        kind,
        unit,
        scale: 1.0,
        min,
        max,
        default,
        fsw: false,
        doc,
    }
}

const R: K = K::Real;
const REQ: D = D::Required;
const NO_RANGE: [f64; 2] = [0.0, 0.0];
/// The largest seed TOML can write (a signed 64-bit integer).
const SEED_MAX: f64 = 9.223_372_036_854_775e18;

/// Every bench key, section by section, as in `config/nominal.toml`.
pub const BENCH_KEYS: &[ParamSpec] = &[
    key("base", K::File, "", NO_RANGE, D::Absent,
        "Scenario this one starts from (relative to this file); its keys are overridden by this file's."),
    // [run]
    key("run.max_duration_s", R, "s", [1.0, 86_400.0], REQ, "Longest simulated time."),
    key("run.coast_duration_s", R, "s", [0.0, 3600.0], REQ, "Simulated time kept after the tether cut."),
    key("run.integrator_max_step_s", R, "s", [1.0e-4, 0.1], REQ,
        "Largest integration step (not above the minor cycle; chosen by a convergence test)."),
    key("run.command_delay_cycles", K::Count, "cycles", [0.0, 10.0], REQ,
        "Minor cycles between an actuator frame and its application (bus transport delay)."),
    key("run.seed", K::Count, "", [0.0, SEED_MAX], REQ, "Default random seed (sensors), overridden by `--seed`."),
    // [orbit]
    key("orbit.altitude_m", R, "m", [150.0e3, 2000.0e3], REQ, "Circular orbit altitude above the equatorial radius."),
    key("orbit.inclination_deg", R, "deg", [0.0, 180.0], REQ, "Inclination."),
    key("orbit.raan_deg", R, "deg", [-360.0, 360.0], REQ, "Right ascension of the ascending node."),
    key("orbit.arg_latitude_deg", R, "deg", [-360.0, 360.0], REQ, "AVUM argument of latitude at t = 0."),
    key("orbit.tether_slack_m", R, "m", [0.0, 5.0e4], REQ,
        "Slack of the tether at t = 0 (attachment gap = length - slack; at most half the length)."),
    // [avum]
    key("avum.mass_kg", R, "kg", [100.0, 1.0e5], REQ, "Mass at tether tension, propellant included."),
    key("avum.propellant_kg", R, "kg", [0.0, 1.0e5], REQ, "Usable propellant (at most 95 % of the mass)."),
    key("avum.isp_s", R, "s", [50.0, 500.0], REQ, "Specific impulse."),
    key("avum.engine_rise_time_s", R, "s", [1.0e-3, 10.0], REQ, "Thrust build-up time constant."),
    key("avum.engine_tail_off_s", R, "s", [1.0e-3, 10.0], REQ, "Thrust tail-off time constant."),
    key("avum.pivot_arm_m", R, "m", [0.05, 10.0], REQ, "Centre of mass to nozzle pivot and tether attachment (l1)."),
    key("avum.inertia_roll_kg_m2", R, "kg m^2", [1.0, 1.0e7], REQ, "Roll inertia about the centre of mass."),
    key("avum.inertia_pitch_kg_m2", R, "kg m^2", [1.0, 1.0e7], REQ, "Pitch and yaw inertia about the centre of mass (J1)."),
    key("avum.pivot_arm_dry_m", R, "m", [0.05, 10.0], REQ, "l1 at depletion (interpolated in propellant in between)."),
    key("avum.inertia_roll_dry_kg_m2", R, "kg m^2", [1.0, 1.0e7], REQ, "Roll inertia at depletion (not above the full value)."),
    key("avum.inertia_pitch_dry_kg_m2", R, "kg m^2", [1.0, 1.0e7], REQ, "Pitch and yaw inertia at depletion (not above the full value)."),
    // [tvc]
    key("tvc.rate_limit_rad_s", R, "rad/s", [0.01, 10.0], REQ, "Actuator rate limit."),
    key("tvc.natural_freq_rad_s", R, "rad/s", [1.0, 200.0], REQ, "Actuator natural frequency."),
    key("tvc.damping", R, "", [0.1, 2.0], REQ, "Actuator damping ratio."),
    // [debris]
    key("debris.attach_arm_m", R, "m", [0.0, 50.0], REQ, "Attachment to centre of mass (l2)."),
    key("debris.inertia_roll_kg_m2", R, "kg m^2", [1.0, 1.0e9], REQ, "Roll inertia."),
    key("debris.inertia_pitch_kg_m2", R, "kg m^2", [1.0, 1.0e9], REQ, "Pitch and yaw inertia (J2)."),
    key("debris.tumble_rate_deg_s", R, "deg/s", [0.0, 10.0], REQ, "Residual tumble rate at t = 0."),
    // [tether]
    key("tether.length_m", R, "m", [10.0, 1.0e5], REQ, "Unstretched length."),
    key("tether.axial_stiffness_n", R, "N", [1.0e3, 1.0e9], REQ, "Axial stiffness EA."),
    key("tether.axial_damping_ratio", R, "", [0.0, 1.0], REQ,
        "Damping ratio of the axial mode (on the reduced mass of the two bodies)."),
    key("tether.line_density_kg_per_m", R, "kg/m", [1.0e-6, 10.0], REQ, "Line density."),
    key("tether.model", K::Choice(&["massless", "lumped"]), "", NO_RANGE, REQ,
        "`massless` (the paper's spring-damper) or `lumped` (beads, taut-string modes)."),
    key("tether.beads", K::Count, "beads", [0.0, 200.0], REQ,
        "Beads of the lumped-mass model (at least 1 there; ignored by the massless one)."),
    // [sensors]
    key("sensors.model", K::Choice(&["ideal", "realistic"]), "", NO_RANGE, REQ,
        "`ideal` (truth) or `realistic` (the seeded errors below)."),
    key("sensors.gnss_period_s", R, "s", [1.0e-3, 60.0], REQ, "AVUM GNSS fix period (not below the minor cycle)."),
    key("sensors.probe_period_s", R, "s", [1.0e-3, 60.0], REQ, "Probe GNSS fix period (not below the minor cycle)."),
    key("sensors.gnss_pos_noise_m", R, "m", [0.0, 1.0e3], REQ, "AVUM GNSS position noise per axis, 1 sigma."),
    key("sensors.gnss_vel_noise_mps", R, "m/s", [0.0, 10.0], REQ, "AVUM GNSS velocity noise per axis, 1 sigma."),
    key("sensors.gnss_latency_s", R, "s", [0.0, 10.0], REQ, "AVUM GNSS measurement-to-delivery latency."),
    key("sensors.gnss_outages_s", K::Intervals, "s", [0.0, 86_400.0], D::Empty,
        "AVUM GNSS outages, `[[start_s, end_s], ...]` in sim time."),
    key("sensors.probe_pos_noise_m", R, "m", [0.0, 1.0e3], REQ, "Probe GNSS position noise per axis, 1 sigma."),
    key("sensors.probe_vel_noise_mps", R, "m/s", [0.0, 10.0], REQ, "Probe GNSS velocity noise per axis, 1 sigma."),
    key("sensors.probe_latency_s", R, "s", [0.0, 10.0], REQ, "Probe fix to delivery over the link."),
    key("sensors.probe_dropout_probability", R, "", [0.0, 1.0], REQ, "Probability that a probe fix is lost on the link."),
    key("sensors.probe_outages_s", K::Intervals, "s", [0.0, 86_400.0], D::Empty,
        "Probe link outages, `[[start_s, end_s], ...]` in sim time."),
    key("sensors.irs_gyro_bias_rad_s", R, "rad/s", [0.0, 1.0e-2], REQ, "IRS gyro bias per axis, 1 sigma over axes."),
    key("sensors.irs_gyro_scale_factor", R, "", [0.0, 0.1], REQ, "IRS gyro scale-factor error per axis, 1 sigma."),
    key("sensors.irs_gyro_noise_rad_s", R, "rad/s", [0.0, 0.1], REQ, "IRS gyro white noise per rate sample, 1 sigma."),
    key("sensors.irs_angle_quantum_rad", R, "rad", [0.0, 1.0e-2], REQ, "IRS angle increment quantum."),
    key("sensors.irs_accel_bias_mps2", R, "m/s^2", [0.0, 1.0], REQ, "IRS accelerometer bias per axis, 1 sigma over axes."),
    key("sensors.irs_accel_scale_factor", R, "", [0.0, 0.1], REQ, "IRS accelerometer scale-factor error per axis, 1 sigma."),
    key("sensors.irs_dv_noise_mps", R, "m/s", [0.0, 1.0], REQ, "IRS white noise per velocity increment, 1 sigma."),
    key("sensors.irs_dv_quantum_mps", R, "m/s", [0.0, 1.0], REQ, "IRS velocity increment quantum."),
    // [fsw]: the keys the bench turns into table fields of another form
    key("fsw.baseline_gains", K::Reals(4), "", [0.0, 100.0], REQ,
        "Baseline TVC gains [Kp, Kd, Kz, Kzd] (§4.4) in rad/rad, s, rad/m, rad/(m/s)."),
    // [analysis]
    key("analysis.lqr_q_diag", K::Reals(8), "", [0.0, 1.0e12], REQ,
        "LQR state weights on [x, psi, theta, alpha, x', psi', theta', alpha'] (§6.3)."),
    key("analysis.lqr_r", R, "", [1.0e-12, 1.0e12], REQ, "LQR input weight (§6.3)."),
    // [reentry]
    key("reentry.step_s", R, "s", [0.01, 10.0], D::Real(1.0), "RK4 step of the re-entry propagation."),
    key("reentry.propagate", K::Flag, "", NO_RANGE, D::Flag(true), "Propagate both bodies to the ground after the run."),
    key("reentry.iip_table_file", K::File, "", NO_RANGE, D::Absent,
        "IIP correction table written by `plant iip-table`, relative to the file that sets it."),
];
