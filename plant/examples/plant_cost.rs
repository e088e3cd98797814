//! Plant cost per simulated second (DESIGN §5; the README's speed figures): flies the nominal towed boost open loop
//! (engine on, TVC swept as the flight program would) with the massless tether and with the
//! 20-bead lumped-mass tether, and prints the CPU time of this thread per simulated second.
//!
//! `cargo run --release -p plant --example plant_cost [-- SIM_SECONDS]`
//!
//! Thread CPU time, not wall time: the figure does not depend on what else the machine runs.

use std::path::Path;

use plant::scenario::{Scenario, TetherModelName};
use plant::sim::dynamics::HeldCommands;
use plant::sim::initial::initial_world;

fn thread_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid, exclusively borrowed `ts`.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn main() {
    let sim_s: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200.0);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/nominal.toml");
    let scenario = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let dt = scenario.fsw.minor_cycle_s;
    let cycles = (sim_s / dt).round() as u32;
    for (name, beads) in [("massless", 0usize), ("lumped, 20 beads", 20)] {
        let mut s = scenario.clone();
        if beads > 0 {
            s.tether.model = TetherModelName::Lumped;
            s.tether.beads = beads as u32;
        }
        let mut world = initial_world(&s);
        assert_eq!(world.params.tether.beads, beads);
        let start = thread_cpu_s();
        for k in 0..cycles {
            let t = f64::from(k) * dt;
            let cmd = HeldCommands {
                tvc_cmd_rad: [0.01 * t.sin(), 0.01 * t.cos()],
                engine_on: true,
                ..HeldCommands::default()
            };
            world.advance(dt, &cmd, &[0.0; 6]);
        }
        let cpu_s = thread_cpu_s() - start;
        println!(
            "{name:>18}: step {:.3} ms, {:.1} us CPU per simulated second ({:.2} us per {} ms \
             minor cycle, {:.0}x real time for the plant alone); tension now {:.0} N",
            world.step_s() * 1e3,
            cpu_s / sim_s * 1e6,
            cpu_s / f64::from(cycles) * 1e6,
            dt * 1e3,
            sim_s / cpu_s,
            world.derived().tension_n
        );
    }
}
