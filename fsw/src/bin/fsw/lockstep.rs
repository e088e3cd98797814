//! The serving loop: boot, parameter upload, then one core cycle per sensor frame of the bench
//! (lockstep), until shutdown; a real-time start hands over to [`crate::realtime`]. What both
//! loops share is [`crate::session`]'s.

use std::time::{Duration, Instant};

use fsw::FlightProgram;
use interfaces::ipc::Link;
use interfaces::{ControlMessage, ParamAck, ParamTable, SequenceGate};

use crate::Cli;
use crate::session::{
    BenchWatch, PEER_CHECK_AFTER, Received, ServeError, check_hung, check_signal, cycle_and_send,
    receive, say_goodbye, wait,
};

/// Period of the boot message until the bench answers.
const BOOT_REPEAT: Duration = Duration::from_millis(300);

/// Serves the bench until shutdown.
pub fn serve(mut link: Link, cli: &Cli, run_id: &str) -> Result<(), ServeError> {
    let mut program = FlightProgram::new();
    let mut gate = SequenceGate::default();
    let mut last_heard: Option<Instant> = None;
    let started = Instant::now();
    let mut last_boot: Option<Instant> = None;
    let pid = std::process::id();
    let mut minor_cycle_ns = 0u64;
    let mut watch = BenchWatch::default();
    loop {
        check_signal(&program)?;
        if last_heard.is_none() && last_boot.is_none_or(|t| t.elapsed() >= BOOT_REPEAT) {
            link.send(&ControlMessage::Booted { pid }, 0)
                .map_err(|e| e.to_string())?;
            last_boot = Some(Instant::now());
        }
        let mut got_any = false;
        while let Some(received) = receive(&mut link, &mut gate)? {
            if last_heard.is_none() {
                watch.learn(&link);
            }
            got_any = true;
            last_heard = Some(Instant::now());
            match received {
                Received::Params(table) => {
                    let refusal = program.load_params(&table).err();
                    if refusal.is_none() {
                        minor_cycle_ns = (table.minor_cycle_s * 1e9).round() as u64;
                    }
                    let ack = ParamAck {
                        expected_version: ParamTable::VERSION,
                        refusal,
                    };
                    link.send(&ack, 0).map_err(|e| e.to_string())?;
                }
                Received::Sensor(input, sim_ns) => {
                    cycle_and_send(&mut program, &mut link, input, sim_ns, |_| ())?
                }
                Received::Control(ControlMessage::Shutdown) => {
                    say_goodbye(&mut link, &program);
                    return Ok(());
                }
                Received::Control(ControlMessage::StartRealtime {
                    epoch_monotonic_ns,
                    fsw_offset_ns,
                    cycles,
                }) if minor_cycle_ns > 0 => {
                    return crate::realtime::run(
                        program,
                        link,
                        gate,
                        watch,
                        crate::realtime::Schedule {
                            epoch_ns: epoch_monotonic_ns,
                            period_ns: minor_cycle_ns,
                            offset_ns: fsw_offset_ns,
                            cycles,
                            fifo: !cli.sched_other,
                        },
                    );
                }
                Received::Control(_) | Received::Ignored => {}
            }
        }
        if got_any {
            continue;
        }
        match last_heard.map(|t| t.elapsed()) {
            Some(silent) if silent >= PEER_CHECK_AFTER => {
                watch.check(&link, &program)?;
                check_hung(silent, "frame", &program)?;
            }
            None if started.elapsed().as_secs_f64() > cli.wait_bench_s => {
                return Err(ServeError::Fault(format!(
                    "no bench answered within {} s on run {}",
                    cli.wait_bench_s, run_id
                )));
            }
            _ => {}
        }
        if cli.spin {
            std::hint::spin_loop();
        } else {
            wait(&link, &program, Duration::from_millis(50))?;
        }
    }
}
