//! The declarations are consistent: one declaration per key, defaults within range, the
//! refusal named by the key in its unit.

use super::*;

#[test]
fn every_key_is_declared_once_and_its_default_is_allowed() {
    let specs: std::vec::Vec<_> = scenario_specs().collect();
    for (i, s) in specs.iter().enumerate() {
        assert!(
            specs.iter().skip(i + 1).all(|o| o.key != s.key),
            "{} declared twice",
            s.key
        );
        match s.default {
            ParamDefault::Real(v) => assert!(v >= s.min && v <= s.max, "{}", s.key),
            ParamDefault::Choice(c) => {
                assert!(
                    matches!(s.kind, ParamKind::Choice(n) if n.contains(&c)),
                    "{}",
                    s.key
                )
            }
            _ => {}
        }
        if matches!(
            s.kind,
            ParamKind::Real | ParamKind::Count | ParamKind::Reals(_)
        ) {
            assert!(s.min <= s.max, "{}", s.key);
        }
        assert!(!s.doc.trim().is_empty(), "{} has no doc", s.key);
    }
    // The `_deg` keys flown in radians carry the degree scale, and only they.
    for f in ParamField::ALL {
        let s = f.spec();
        assert_eq!(s.key.ends_with("_deg"), s.scale == DEG, "{}", s.key);
    }
}

#[test]
fn a_refusal_names_the_scenario_key_in_its_unit() {
    let e = ParamError {
        field: ParamField::IipLatMax,
        value: 95.0,
        min: -90.0,
        max: 90.0,
    };
    assert_eq!(
        std::format!("{e}"),
        "fsw.iip_lat_max_deg = 95: out of range, allowed [-90, 90] deg"
    );
    let e = ParamError {
        field: ParamField::EngineTailOffImpulse,
        value: 3.0e4,
        min: 0.0,
        max: 24_000.0,
    };
    assert_eq!(
        std::format!("{e}"),
        "engine_tail_off_impulse_n_s (from avum.thrust_n * avum.engine_tail_off_s) = 30000: \
         out of range, allowed [0, 24000] N s"
    );
}

#[test]
fn the_blank_table_is_refused() {
    assert!(ParamTable::blank().check().is_err());
}

#[test]
fn the_flight_bounds_are_the_declared_ones() {
    for f in ParamField::ALL {
        let (s, b) = (f.spec(), f.bounds());
        assert_eq!(
            (s.min, s.max, s.scale),
            (b.min, b.max, b.scale),
            "{}",
            s.key
        );
    }
}
