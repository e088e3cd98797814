//! Scenario loading: the declarations' ranges and defaults, overlays, and errors that name
//! the file, the line and the key as written.

use std::path::{Path, PathBuf};

use interfaces::params::{ParamKind, Source};
use interfaces::{ParamField, ParamTable};

use super::*;
use crate::sim::dynamics::state::AVUM;
use crate::sim::sensors::SensorModel;

const NOMINAL: &str = include_str!("../../../config/nominal.toml");

/// A path beside `config/nominal.toml`, so that its IIP table file resolves.
fn in_config(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../config")).join(name)
}

fn parse_with(from: &str, to: &str) -> Result<Scenario, ScenarioError> {
    assert!(NOMINAL.contains(from), "{from}");
    Scenario::parse(&NOMINAL.replacen(from, to, 1), &in_config("x.toml"))
}

/// Line (1-based) of the first line of the nominal that starts with `start`.
fn nominal_line(start: &str) -> usize {
    NOMINAL
        .lines()
        .position(|l| l.starts_with(start))
        .map(|i| i + 1)
        .expect(start)
}

#[test]
fn nominal_table_passes_the_flight_check_and_damping_is_five_percent() {
    let s = load_nominal();
    assert_eq!(s.param_table().check(), Ok(()));
    // Axial damping of 5 % on the reduced mass: c = 2 zeta sqrt(k m_red) = 211.7 N s/m.
    let c = s.plant_params().tether.damping_n_s_per_m;
    assert!((c - 0.1 * (2800.0f64 * 1600.0).sqrt()).abs() < 1e-9);
    assert_eq!(s.plant_params().tether.beads, 0);
    assert_eq!(s.sensor_model(), SensorModel::Ideal);
}

#[test]
fn missing_key_is_named_with_its_range() {
    let e = parse_with("isp_s = 315.0\n", "").expect_err("refused");
    assert!(
        e.to_string()
            .contains("missing key `avum.isp_s`: Specific impulse. (allowed [50, 500] s)"),
        "{e}"
    );
}

#[test]
fn a_range_error_names_the_file_line_key_and_range_in_the_users_unit() {
    let e = parse_with("iip_lat_max_deg = -40.0", "iip_lat_max_deg = 95.0").unwrap_err();
    let line = nominal_line("iip_lat_max_deg");
    assert_eq!(
        e.to_string(),
        format!(
            "{}:{line}: fsw.iip_lat_max_deg = 95: out of range, allowed [-90, 90] deg",
            in_config("x.toml").display()
        )
    );
    // A rule between keys names the key, its line and the rule.
    let e = parse_with(
        "integrator_max_step_s = 0.01",
        "integrator_max_step_s = 0.05",
    )
    .unwrap_err();
    assert_eq!(e.line, Some(nominal_line("integrator_max_step_s")));
    assert!(
        e.message.starts_with(
            "run.integrator_max_step_s = 0.05: out of range, allowed [0.0001, 0.02] s (not \
             above the minor cycle"
        ),
        "{e}"
    );
    // A zero-length tether is refused on its own key, not through the slack that depends on it.
    let e = parse_with("length_m = 1000.0", "length_m = 0.0").unwrap_err();
    assert_eq!(
        e.message,
        "tether.length_m = 0: out of range, allowed [10, 100000] m"
    );
    // A NaN is out of every range.
    let e = parse_with("thrust_n = 2400.0", "thrust_n = nan").unwrap_err();
    assert!(
        e.message.starts_with("avum.thrust_n = NaN: out of range"),
        "{e}"
    );
}

#[test]
fn unknown_and_removed_keys_are_refused_with_their_line() {
    // RACS tensioning was never flown: its keys are refused, not silently ignored.
    let e = parse_with(
        "ignition_timeout_s = 2.0\n",
        "ignition_timeout_s = 2.0\ntensioning = \"racs\"\n",
    )
    .unwrap_err();
    assert_eq!(e.line, Some(nominal_line("ignition_timeout_s") + 1));
    assert!(
        e.message
            .starts_with("unknown key `fsw.tensioning`: not a parameter of this bench"),
        "{e}"
    );
    let e = parse_with("[tvc]", "[tvcc]").unwrap_err();
    assert!(e.message.starts_with("unknown key `tvcc."), "{e}");
}

#[test]
fn kinds_are_checked_by_key() {
    let e = parse_with("beads = 20", "beads = 2.5").unwrap_err();
    assert!(
        e.message
            .contains("tether.beads = 2.5: a real number given; expected an integer"),
        "{e}"
    );
    // Counts are checked as integers: the largest seed TOML writes is allowed and echoed
    // exactly, not through f64.
    let e = parse_with("seed = 1", "seed = -1").unwrap_err();
    assert!(
        e.message
            .contains("run.seed = -1: out of range, allowed [0, 9223372036854775807]"),
        "{e}"
    );
    let s = parse_with("seed = 1", "seed = 9223372036854775807").unwrap();
    assert_eq!(s.run.seed, 9_223_372_036_854_775_807);
    let e = parse_with("model = \"massless\"", "model = \"rigid\"").unwrap_err();
    assert!(
        e.message
            .contains("tether.model = \"rigid\": expected one of \"massless\", \"lumped\""),
        "{e}"
    );
    let e = parse_with(
        "baseline_gains = [1.76, 1.425, 0.004, 0.064]",
        "baseline_gains = [1.76, 1.425, 0.004]",
    )
    .unwrap_err();
    assert!(
        e.message
            .contains("fsw.baseline_gains = [1.76, 1.425, 0.004]: expected an array of 4"),
        "{e}"
    );
    let e = parse_with("lqr_r = 1.0e2", "lqr_r = \"big\"").unwrap_err();
    assert!(
        e.message
            .contains("analysis.lqr_r = \"big\": expected a number"),
        "{e}"
    );
}

#[test]
fn rules_between_keys_are_named() {
    let lumped = NOMINAL
        .replacen("model = \"massless\"", "model = \"lumped\"", 1)
        .replacen("beads = 20", "beads = 0", 1);
    let e = Scenario::parse(&lumped, &in_config("x.toml")).unwrap_err();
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
fn an_engine_build_up_the_thrust_loss_monitor_would_call_a_fault_is_refused() {
    // 1.4 s reaches 90 % after 3.2 s, past the monitor's 2 s + 1 s at 20 ms cycles.
    let e = parse_with("engine_rise_time_s = 0.3", "engine_rise_time_s = 1.4").unwrap_err();
    assert_eq!(e.line, Some(nominal_line("engine_rise_time_s")), "{e}");
    assert!(
        e.message
            .starts_with("avum.engine_rise_time_s = 1.4: out of range")
            && e.message.contains("fsw.minor_cycle_s")
            && e.message.contains("thrust-loss monitor"),
        "{e}"
    );
    // 1.3 s reaches it in 2.99 s and flies.
    parse_with("engine_rise_time_s = 0.3", "engine_rise_time_s = 1.3").unwrap();
    // The monitor counts cycles: a longer minor cycle leaves a slower build-up time.
    let slow = NOMINAL
        .replacen("engine_rise_time_s = 0.3", "engine_rise_time_s = 1.4", 1)
        .replacen("minor_cycle_s = 0.02", "minor_cycle_s = 0.04", 1);
    assert!(NOMINAL.contains("minor_cycle_s = 0.02"));
    if let Err(e) = Scenario::parse(&slow, &in_config("x.toml")) {
        assert!(!e.message.contains("avum.engine_rise_time_s"), "{e}");
    }
}

#[test]
fn iip_ignition_needs_its_trigger_and_a_window() {
    let iip = NOMINAL.replacen("ignition = \"time\"", "ignition = \"iip\"", 1);
    let s = Scenario::parse(&iip, &in_config("x.toml")).expect("nominal with iip ignition");
    assert_eq!(s.param_table().ignition_mode, IgnitionMode::Iip);
    assert_eq!(s.param_table().check(), Ok(()));
    let no_lat: String = iip
        .lines()
        .filter(|l| !l.starts_with("ignition_iip_lat_deg"))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = Scenario::parse(&no_lat, &in_config("x.toml")).unwrap_err();
    assert!(e.message.contains("needs fsw.ignition_iip_lat_deg"), "{e}");
    let short = iip.replacen("ignition_window_s = 60.0", "ignition_window_s = 1.0", 1);
    let e = Scenario::parse(&short, &in_config("x.toml")).unwrap_err();
    assert!(
        e.message
            .starts_with("fsw.ignition_window_s = 1: out of range, allowed [1.28, 3600] s"),
        "{e}"
    );
    let written = NOMINAL
        .lines()
        .find(|l| l.starts_with("ignition_iip_lat_deg = "))
        .expect("written");
    let e = parse_with(written, "ignition_iip_lat_deg = -96").unwrap_err();
    assert!(
        e.message.starts_with("fsw.ignition_iip_lat_deg = -96"),
        "{e}"
    );
    // Timed, the window may be 0.
    parse_with("ignition_window_s = 60.0", "ignition_window_s = 0.0").expect("timed");
}

#[test]
fn the_aim_needs_its_latitude_inside_the_shrunk_window() {
    let aim_line = NOMINAL
        .lines()
        .find(|l| l.starts_with("iip_aim_lat_deg = "))
        .expect("the nominal aims");
    let s = parse_with(aim_line, "iip_aim_lat_deg = -47.5").expect("the window's centre");
    assert_eq!(s.param_table().iip_cutoff_rule, IipCutoffRule::Aim);
    // On the shrunk window's edge (-55 + 0.5): accepted; past it: refused, naming the range.
    parse_with(aim_line, "iip_aim_lat_deg = -54.5").expect("on the edge");
    let e = parse_with(aim_line, "iip_aim_lat_deg = -54.6").unwrap_err();
    assert!(
        e.message
            .starts_with("fsw.iip_aim_lat_deg = -54.6: out of range, allowed [-54.5, -40.5] deg"),
        "{e}"
    );
    let none: String = NOMINAL
        .lines()
        .filter(|l| !l.starts_with("iip_aim_lat_deg"))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = Scenario::parse(&none, &in_config("x.toml")).unwrap_err();
    assert!(e.message.contains("needs fsw.iip_aim_lat_deg"), "{e}");
    // The edge rule needs no aim.
    let edge = none.replacen("iip_cutoff = \"aim\"", "iip_cutoff = \"window_entry\"", 1);
    let s = Scenario::parse(&edge, &in_config("x.toml")).expect("window_entry");
    assert_eq!(s.param_table().iip_cutoff_rule, IipCutoffRule::WindowEntry);
}

#[test]
fn a_scenario_the_bench_loads_is_never_refused_at_arming() {
    // guidance_divider = 2 gives a 40 ms guidance cycle: refused by the bench as by the fsw.
    let e = parse_with("guidance_divider = 64", "guidance_divider = 2").unwrap_err();
    assert!(
        e.message
            .starts_with("fsw.guidance_divider = 2: out of range, allowed [5, 500] cycles"),
        "{e}"
    );
    assert_eq!(e.line, Some(nominal_line("guidance_divider")));
}

/// The value written for `key` in the nominal, in the key's unit, if it is written.
fn nominal_number(key: &str) -> Option<f64> {
    let (section, name) = key.split_once('.').unwrap();
    let doc: toml::Table = NOMINAL.parse().unwrap();
    match doc[section].get(name)? {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        other => panic!("{key} = {other}"),
    }
}

/// Sets table field `field` to `value` (in the key's unit, times the declared scale).
fn set_field(p: &mut ParamTable, field: ParamField, value_si: f64) {
    use ParamField as F;
    let u = value_si as u32;
    match field {
        F::MinorCycle => p.minor_cycle_s = value_si,
        F::GuidanceDivider => p.guidance_divider = u,
        F::IgnitionTime => p.ignition_time_s = value_si,
        F::IgnitionTimeout => p.ignition_timeout_s = value_si,
        F::IgnitionIipLat => p.ignition_iip_lat_rad = value_si,
        F::IgnitionWindow => p.ignition_window_s = value_si,
        F::CutoffDeltaV => p.cutoff_delta_v_mps = value_si,
        F::BoostMaxDuration => p.boost_max_duration_s = value_si,
        F::TetherCutDelay => p.tether_cut_delay_s = value_si,
        F::ThrustNominal => p.thrust_nominal_n = value_si,
        F::DebrisMass => p.debris_mass_kg = value_si,
        F::TvcIntegralGain => p.tvc_integral_gain_per_s = value_si,
        F::TvcLimit => p.tvc_limit_rad = value_si,
        F::RacsRollKp => p.racs_roll_kp_nm_per_rad = value_si,
        F::RacsRollKd => p.racs_roll_kd_nm_s_per_rad = value_si,
        F::RacsAttKp => p.racs_att_kp_nm_per_rad = value_si,
        F::RacsAttKd => p.racs_att_kd_nm_s_per_rad = value_si,
        F::RacsThrust => p.racs_thrust_n = value_si,
        F::RacsRollArm => p.racs_roll_arm_m = value_si,
        F::RacsPitchArm => p.racs_pitch_arm_m = value_si,
        F::RacsMinOnTime => p.racs_min_on_time_s = value_si,
        F::IipLatMin => p.iip_lat_min_rad = value_si,
        F::IipLatMax => p.iip_lat_max_rad = value_si,
        F::MaxStaleCycles => p.max_stale_cycles = u,
        F::IipWindowMargin => p.iip_window_margin_rad = value_si,
        F::IipAimLat => p.iip_aim_lat_rad = value_si,
        F::IipAimAvumOffset => p.iip_aim_avum_offset_rad = value_si,
        F::SafePerigeeAltitude => p.safe_perigee_alt_m = value_si,
        F::IipEntryAltitude => p.iip_entry_altitude_m = value_si,
        F::EarthRotationAngle => p.earth_rotation_angle_t0_rad = value_si,
        F::BallisticCoeffAvum => p.ballistic_coeff_avum_kg_m2 = value_si,
        F::BallisticCoeffDebris => p.ballistic_coeff_debris_kg_m2 = value_si,
        F::NavGnssPosSigma => p.nav_gnss_pos_sigma_m = value_si,
        F::NavGnssVelSigma => p.nav_gnss_vel_sigma_mps = value_si,
        F::NavDvSigma => p.nav_dv_sigma_mps = value_si,
        F::NavGateChi2 => p.nav_gate_chi2 = value_si,
        F::NavAccelBiasSigma => p.nav_accel_bias_sigma_mps2 = value_si,
        F::NavAccelBiasWalk => p.nav_accel_bias_walk_mps2_per_sqrt_s = value_si,
        F::FdirIrsAccelMax => p.fdir_irs_accel_max_mps2 = value_si,
        F::FdirIrsRateMax => p.fdir_irs_rate_max_rad_s = value_si,
        F::FdirIrsAngularAccelMax => p.fdir_irs_angular_accel_max_rad_s2 = value_si,
        F::FdirProbeRangeMax => p.fdir_probe_range_max_m = value_si,
        F::FdirTvcErrorMax => p.fdir_tvc_error_max_rad = value_si,
        F::FdirRuptureAccel => p.fdir_rupture_accel_mps2 = value_si,
        other => panic!("{other:?} is not a scalar keyed field"),
    }
}

#[test]
fn the_bench_refuses_exactly_what_the_flight_program_refuses_field_by_field() {
    // For every scalar table field written under a scenario key: at each edge of its declared
    // range, just inside and just outside, the bench's verdict on the scenario and the flight
    // program's verdict on the table (the nominal's, with that field set directly) agree, and
    // a refusal names the same field under its scenario key. This also proves the key feeds
    // that field with the declared scale.
    let mut tried = 0;
    for field in ParamField::ALL.iter().copied() {
        let spec = field.spec();
        let Source::Key(key) = spec.source else {
            continue;
        };
        if !matches!(spec.kind, ParamKind::Real | ParamKind::Count) {
            continue;
        }
        let written = nominal_number(key);
        let (section, name) = key.split_once('.').unwrap();
        let step = |x: f64| {
            if spec.kind == ParamKind::Count {
                1.0
            } else {
                1e-6 * x.abs().max(1.0)
            }
        };
        for value in [
            spec.min,
            spec.max,
            spec.min - step(spec.min),
            spec.max + step(spec.max),
        ] {
            let text = if spec.kind == ParamKind::Count {
                format!("{}", value as i64)
            } else {
                format!("{value:e}")
            };
            let mut doc: toml::Table = NOMINAL.parse().unwrap();
            let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {text}"))
                .unwrap()
                .remove("v")
                .unwrap();
            doc[section]
                .as_table_mut()
                .unwrap()
                .insert(name.to_string(), parsed);
            let bench = Scenario::parse(&toml::to_string(&doc).unwrap(), &in_config("x.toml"));
            let mut table = load_nominal().param_table();
            set_field(&mut table, field, value * spec.scale);
            if field == ParamField::ThrustNominal {
                // The one derived field built from a keyed one.
                table.engine_tail_off_impulse_n_s =
                    table.thrust_nominal_n * load_nominal().avum.engine_tail_off_s;
            }
            let fsw = table.check();
            match (&bench, &fsw) {
                (Ok(s), Ok(())) => {
                    // The key reaches the field: the bench's table is the one checked.
                    assert_eq!(s.param_table(), table, "{key} = {value}");
                }
                (Err(b), Err(f)) => {
                    // The fsw names its field by the scenario key; the bench names the same
                    // (or, on an earlier rule of its own, the key changed).
                    let named = f.field.spec().key;
                    assert!(
                        b.message.starts_with(&format!("{named} = ")) || b.message.contains(key),
                        "{key} = {value}: bench `{b}`, fsw `{f}`"
                    );
                }
                (Ok(_), Err(f)) => panic!("{key} = {value}: bench accepts, fsw refuses: {f}"),
                (Err(b), Ok(())) => {
                    // Only the bench's own rules between keys (a step against the fastest
                    // mode, a slack against the length) may refuse a table the fsw accepts;
                    // they name a scenario key and say why.
                    let named = b.message.split(" = ").next().unwrap_or("");
                    assert!(
                        interfaces::params::scenario_spec(named).is_some()
                            && b.message.contains('('),
                        "{key} = {value}: refused by the bench without a rule: {b}"
                    );
                }
            }
            tried += 1;
        }
        // The nominal's own value is within the declared range.
        if let Some(written) = written {
            assert!(written >= spec.min && written <= spec.max, "{key}");
        }
    }
    assert!(tried >= 4 * 30, "{tried} cases");
}

#[test]
fn realistic_sensors_is_an_overlay_that_inherits_the_designed_values() {
    let s = Scenario::load(&in_config("nominal-sensors.toml")).unwrap();
    assert!(matches!(s.sensor_model(), SensorModel::Realistic { .. }));
    let n = load_nominal();
    assert_eq!(s.fsw.tvc_gain_paper, n.fsw.tvc_gain_paper);
    assert_eq!(s.fsw.ignition_iip_lat_deg, n.fsw.ignition_iip_lat_deg);
    assert_eq!(s.iip_table, n.iip_table);
    assert_eq!(s.fsw.nav_dv_sigma_mps, 3.8e-5);
    // Inherited keys are reported where they are set: in the base.
    let o = s.origins.get("fsw.tvc_gain_paper").unwrap();
    assert!(o.path.ends_with("nominal.toml"), "{o:?}");
    assert_eq!(o.line, nominal_line("tvc_gain_paper"));
    assert!(
        s.origins
            .sets("fsw.nav_dv_sigma_mps", &in_config("nominal-sensors.toml"))
    );
}

#[test]
fn overlays_refuse_loops_and_missing_bases() {
    let dir = std::env::temp_dir().join(format!("overlay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("a.toml"), "base = \"b.toml\"\n").unwrap();
    std::fs::write(dir.join("b.toml"), "base = \"a.toml\"\n").unwrap();
    let e = Scenario::load(&dir.join("a.toml")).unwrap_err();
    assert!(e.message.contains("comes back to this file"), "{e}");
    std::fs::write(dir.join("c.toml"), "base = \"none.toml\"\n").unwrap();
    let e = Scenario::load(&dir.join("c.toml")).unwrap_err();
    assert_eq!(e.line, Some(1));
    assert!(e.message.contains("cannot read"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_key_line_is_rewritten_where_it_is_set_and_only_if_the_result_is_valid() {
    let dir = std::env::temp_dir().join(format!("rewrite-line-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["nominal.toml", "nominal-iip.toml", "nominal-sensors.toml"] {
        std::fs::copy(in_config(f), dir.join(f)).unwrap();
    }
    let overlay = dir.join("nominal-sensors.toml");
    // Written through the overlay, into the base that sets it.
    let written = rewrite_line(
        &overlay,
        "fsw.ignition_iip_lat_deg",
        "ignition_iip_lat_deg = -20.5",
    )
    .unwrap();
    assert_eq!(written, dir.join("nominal.toml"));
    let s = Scenario::load(&overlay).unwrap();
    assert_eq!(s.fsw.ignition_iip_lat_deg, Some(-20.5));
    let before = std::fs::read_to_string(&written).unwrap();
    let e = rewrite_line(
        &overlay,
        "fsw.ignition_iip_lat_deg",
        "ignition_iip_lat_deg = -95.0",
    );
    assert!(e.unwrap_err().contains("fsw.ignition_iip_lat_deg = -95"));
    let e = rewrite_line(&overlay, "fsw.no_such_key", "no_such_key = 1");
    assert!(e.unwrap_err().contains("is set by no file"));
    assert_eq!(
        std::fs::read_to_string(&written).unwrap(),
        before,
        "restored"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn accel_bias_keys_reach_the_table_and_default_when_left_out() {
    let p = load_nominal().param_table();
    assert_eq!(p.nav_accel_bias_sigma_mps2, 5.0e-4);
    assert_eq!(p.nav_accel_bias_walk_mps2_per_sqrt_s, 2.0e-6);
    let s = parse_with("nav_accel_bias_sigma_mps2 = 5.0e-4\n", "").unwrap();
    assert_eq!(s.param_table().nav_accel_bias_sigma_mps2, 5.0e-4);
    let e = parse_with(
        "nav_accel_bias_walk_mps2_per_sqrt_s = 2.0e-6",
        "nav_accel_bias_walk_mps2_per_sqrt_s = 0.1",
    )
    .unwrap_err();
    assert!(
        e.message
            .starts_with("fsw.nav_accel_bias_walk_mps2_per_sqrt_s = 0.1: out of range"),
        "{e}"
    );
}

#[test]
fn truth_errors_reach_the_plant_and_never_the_flight_programs_knowledge() {
    let nominal = load_nominal();
    let text = NOMINAL
        .replacen(
            "isp_s = 315.0",
            "isp_s = 315.0\nthrust_error_fraction = 0.02\nthrust_misalignment_y_rad = 0.003\n\
             thrust_misalignment_z_rad = -0.002",
            1,
        )
        .replacen(
            "damping = 0.7",
            "damping = 0.7\nnull_offset_y_rad = 0.004\nnull_offset_z_rad = -0.001",
            1,
        )
        .replacen(
            "tumble_rate_deg_s = 0.5",
            "tumble_rate_deg_s = 0.5\nmass_error_fraction = -0.1",
            1,
        )
        .replacen(
            "[reentry]",
            "[reentry]\navum_ballistic_coeff_error_fraction = 0.2\n\
             debris_ballistic_coeff_error_fraction = -0.25",
            1,
        );
    let dispersed = Scenario::parse(&text, &in_config("x.toml")).unwrap();
    let (p, q) = (nominal.plant_params(), dispersed.plant_params());
    assert_eq!(q.thrust_n, 2400.0 * 1.02);
    assert_eq!(q.thrust_misalignment_rad, [0.003, -0.002]);
    assert_eq!(q.tvc_null_offset_rad, [0.004, -0.001]);
    assert_eq!(q.debris_mass_kg, 8000.0 * 0.9);
    assert_eq!(p.thrust_misalignment_rad, [0.0; 2], "defaults: none");
    assert_eq!(p.tvc_null_offset_rad, [0.0; 2]);
    assert_eq!(dispersed.true_ballistic_coeff_kg_m2(AVUM), 125.0 * 1.2);
    assert_eq!(
        dispersed.true_ballistic_coeff_kg_m2(crate::sim::dynamics::state::DEBRIS),
        300.0 * 0.75
    );
    // What the flight program is told is the nominal's table, field for field.
    assert_eq!(nominal.param_table(), dispersed.param_table());
    // An offset that eats more than half the stroke is refused, naming the key and the rule.
    let e = parse_with("damping = 0.7", "damping = 0.7\nnull_offset_z_rad = 0.03").unwrap_err();
    assert!(
        e.message
            .starts_with("tvc.null_offset_z_rad = 0.03: out of range"),
        "{e}"
    );
    let narrow = NOMINAL
        .replacen("limit_rad = 0.10", "limit_rad = 0.02", 1)
        .replacen(
            "damping = 0.7",
            "damping = 0.7\nnull_offset_z_rad = 0.015",
            1,
        );
    let e = Scenario::parse(&narrow, &in_config("x.toml")).unwrap_err();
    assert!(e.message.contains("half of tvc.limit_rad"), "{e}");
}

/// The nominal with `faults` (TOML text of `[[faults]]` tables) appended, as `x.toml`.
fn with_faults(faults: &str) -> Result<Scenario, ScenarioError> {
    Scenario::parse(&format!("{NOMINAL}\n{faults}"), &in_config("x.toml"))
}

#[test]
fn faults_are_read_with_their_kind_and_each_bad_entry_is_refused_at_its_line() {
    let n = NOMINAL.lines().count();
    let ok = with_faults(
        "[[faults]]\nkind = \"irs_dv_spike\"\nat_s = 20.0\nvalue = 300.0\n\n\
         [[faults]]\nkind = \"tether_rupture\"\nat_s = 500.0\nduration_s = 0.0\n",
    )
    .unwrap();
    let f = ok.faults();
    assert_eq!(f.len(), 2);
    assert_eq!(f[0].kind, crate::sim::faults::FaultKind::IrsDvSpike);
    assert_eq!((f[0].at_s, f[0].duration_s, f[0].value), (20.0, 0.0, 300.0));
    // f64::MAX is a value like any other (a hostile input).
    assert!(
        with_faults(
            "[[faults]]\nkind = \"irs_dv_spike\"\nat_s = 20.0\nvalue = 1.7976931348623157e308\n"
        )
        .is_ok()
    );
    let cases: [(&str, usize, &str); 8] = [
        (
            "kind = \"irs_spike\"\nat_s = 1.0\n",
            2,
            "faults[0].kind = \"irs_spike\": unknown fault kind",
        ),
        (
            "kind = \"irs_loss\"\nat_s = -1.0\n",
            3,
            "faults[0].at_s = -1: out of range, allowed [0, 86400] s",
        ),
        (
            "kind = \"irs_loss\"\nat_s = 1.0\nvalue = 2.0\n",
            4,
            "faults[0].value = 2.0: a `irs_loss` fault takes no value",
        ),
        (
            "kind = \"probe_corrupt\"\nat_s = 1.0\nvalue = 1.5\n",
            4,
            "faults[0].value = 1.5: out of range, allowed [0, 1]",
        ),
        (
            "kind = \"probe_corrupt\"\nat_s = 1.0\n",
            1,
            "faults[0] (probe_corrupt): missing `value`",
        ),
        (
            "kind = \"racs_stuck_on\"\nat_s = 1.0\nvalue = 1.5\n",
            4,
            "faults[0].value = 1.5: a real number given; a `racs_stuck_on` fault takes an integer",
        ),
        (
            "kind = \"racs_stuck_on\"\nat_s = 1.0\nvalue = 5.0\n",
            4,
            "faults[0].value = 5.0: a real number given; a `racs_stuck_on` fault takes an integer \
             (thruster, in [0, 5]), written without a decimal point (e.g. 5)",
        ),
        (
            "kind = \"tvc_stuck\"\nat_s = 1.0\nstart_s = 2.0\n",
            4,
            "unknown field `faults[0].start_s`",
        ),
    ];
    for (body, line, text) in cases {
        let e = with_faults(&format!("[[faults]]\n{body}")).unwrap_err();
        assert!(e.message.contains(text), "{body}: {e}");
        assert_eq!(e.line, Some(n + 1 + line), "{body}: {e}");
        assert!(e.path.ends_with("x.toml"), "{e}");
    }
    // Outages are faults (`[[faults]]`), not sensor keys.
    let e = parse_with("probe_dropout_probability = 0.02", "gnss_outages_s = []").unwrap_err();
    assert!(
        e.message.contains("unknown key `sensors.gnss_outages_s`"),
        "{e}"
    );
}
