//! The ground tools (DESIGN §7): what is designed or checked before a flight. These may call
//! the flight program's pure functions (the IIP of `plant ignition-target`); the simulator and
//! the bench may not, which the test below checks in their sources. The one exception is the
//! bench's host of the flight program in its own process (`bench/in_process.rs`), which may
//! reach the flight program through its serving step only (`fsw::replay`).

pub mod aim;
pub mod analysis;
pub mod check;
pub mod deorbit;
pub mod design;
pub mod fonts;
pub mod ignition;
pub mod iip_check;
pub mod iip_table;
pub mod plot;
pub mod plot_out;
pub mod robust;

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("source dir") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                rust_files(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }

    /// The bench's host of the in-process flight program, and the one path it may use there.
    /// Hosting the program (every frame through its serving step, as the host fsw's lockstep
    /// loop and the firmware serve it) is flying it, not calling flight functions for the
    /// plant's physics or the judge's figures, which must stay the simulator's own.
    const FLIGHT_HOST: (&str, &str) = ("bench/in_process.rs", "fsw::replay::");

    #[test]
    fn the_simulator_and_the_bench_never_call_flight_code() {
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut files = Vec::new();
        for part in ["sim", "bench", "scenario"] {
            rust_files(&src.join(part), &mut files);
        }
        assert!(files.len() > 10, "{files:?}");
        let host = src.join(FLIGHT_HOST.0);
        assert!(files.contains(&host), "{} is checked", host.display());
        let mut hosted = 0;
        for f in files {
            let text = std::fs::read_to_string(&f).expect("readable");
            for (i, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                let calls = code.matches("fsw::").count();
                let allowed = if f == host {
                    code.matches(FLIGHT_HOST.1).count()
                } else {
                    0
                };
                hosted += allowed;
                assert!(
                    calls == allowed,
                    "{}:{}: flight code called outside the ground tools: {line}",
                    f.display(),
                    i + 1
                );
            }
        }
        assert!(hosted > 0, "{} hosts the flight program", host.display());
    }

    /// The judge's perigee (the simulator's own code) and the flight program's, which the
    /// rule of last resort reads, agree: the same definition written twice, independently,
    /// so each checks the other. Within 1 m: the two geodetic conversions differ (measured:
    /// 0.15 m at 800 km), three orders of magnitude below the safe perigee's 250 km.
    #[test]
    fn the_judges_perigee_is_the_flight_programs() {
        use nalgebra::Vector3;
        let mu = crate::sim::dynamics::gravity::MU_M3_S2;
        for (r_m, speed_frac, gamma_rad, lat_rad) in [
            (7.178e6_f64, 1.0_f64, 0.0_f64, 0.3_f64),
            (7.178e6, 0.96, -0.02, -0.9),
            (6.9e6, 0.97, 0.05, 1.2),
            (7.0e6, 1.02, 0.01, -0.1),
        ] {
            let r = Vector3::new(lat_rad.cos(), 0.0, lat_rad.sin()) * r_m;
            let east = Vector3::new(0.0, 1.0, 0.0);
            let up = r / r_m;
            let v =
                (east * gamma_rad.cos() + up * gamma_rad.sin()) * speed_frac * (mu / r_m).sqrt();
            let judge = crate::sim::reentry::perigee_altitude_m(&r, &v).expect("closed orbit");
            let flight = fsw::iip::perigee_altitude_m(&r, &v).expect("closed orbit");
            assert!(
                (judge - flight).abs() < 1.0,
                "perigee {judge} m (judge) against {flight} m (flight program)"
            );
        }
        let escape = Vector3::new(0.0, 12.0e3, 0.0);
        let r = Vector3::new(7.0e6, 0.0, 0.0);
        assert_eq!(crate::sim::reentry::perigee_altitude_m(&r, &escape), None);
        assert_eq!(fsw::iip::perigee_altitude_m(&r, &escape), None);
    }
}
