//! Processor in the loop (DESIGN §14): the flight core built for the Cortex-M4F (`firmware/`)
//! run by QEMU's `mps2-an386` as the bench's flight program, over the byte stream of
//! [`super::stream_link`]. QEMU counts instructions (`-icount shift=0`), the firmware meters
//! each cycle with them, and its closing report (the console) goes into `summary.json`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde::Serialize;

use super::fsw_process::FswProcess;
use super::stream_link::StreamPaths;

/// The firmware image built by `firmware/` (`cargo build --release` there).
pub const FIRMWARE_RELATIVE: &str = "firmware/target/thumbv7em-none-eabihf/release/fsw-firmware";

/// The emulator.
pub const QEMU: &str = "qemu-system-arm";

/// Where the firmware image is: `explicit`, else `firmware/target/...` of the workspace the
/// running `plant` was built in (`target/release/plant` two levels below it).
pub fn locate_firmware(explicit: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(p) = explicit {
        return if p.is_file() {
            Ok(p.to_path_buf())
        } else {
            Err(format!("--firmware {}: no such file", p.display()))
        };
    }
    let me = std::env::current_exe().map_err(|e| format!("cannot locate the plant binary: {e}"))?;
    let root = me
        .parent()
        .and_then(Path::parent)
        .and_then(Path::parent)
        .ok_or_else(|| format!("{}: not in a workspace's target/", me.display()))?;
    let candidate = root.join(FIRMWARE_RELATIVE);
    if candidate.is_file() {
        Ok(candidate)
    } else {
        Err(format!(
            "firmware image not found at {} (build it: `cd firmware && cargo build --release`, \
             or pass --firmware PATH)",
            candidate.display()
        ))
    }
}

/// A path QEMU's semihosting command line can carry (words are split at spaces).
fn semihosting_word(p: &Path) -> Result<String, String> {
    let s = p
        .to_str()
        .ok_or_else(|| format!("{}: not UTF-8", p.display()))?;
    if s.contains([' ', ',', '\t', '\n']) {
        return Err(format!(
            "{s}: a path with a space or a comma cannot go on QEMU's semihosting command line"
        ));
    }
    Ok(s.to_string())
}

/// Starts QEMU on `firmware` in the loop over `paths`; its console goes to `console`.
pub fn spawn_qemu(
    firmware: &Path,
    paths: &StreamPaths,
    console: &Path,
) -> Result<FswProcess, String> {
    use std::os::unix::process::CommandExt;
    let semi = format!(
        "enable=on,target=native,arg=fw,arg={},arg={},arg=pil",
        semihosting_word(&paths.uplink)?,
        semihosting_word(&paths.downlink)?
    );
    let log = interfaces::host::files::create_output(console)
        .map_err(|e| format!("cannot create {}: {e}", console.display()))?;
    let log2 = log
        .try_clone()
        .map_err(|e| format!("{}: {e}", console.display()))?;
    let child = Command::new(QEMU)
        .args(["-M", "mps2-an386", "-nographic", "-icount", "shift=0"])
        .arg("-semihosting-config")
        .arg(semi)
        .arg("-kernel")
        .arg(firmware)
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(log2)
        .process_group(0)
        .spawn()
        .map_err(|e| {
            format!(
                "cannot start {QEMU} ({e}): install it (Debian: apt-get install qemu-system-arm)"
            )
        })?;
    Ok(FswProcess::Child(child))
}

/// What the target reported of its flight (`summary.json` `target`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct TargetReport {
    /// The machine.
    pub machine: String,
    /// Minor cycles the target ran.
    pub cycles: Option<u64>,
    /// Instructions of the costliest minor cycle (QEMU `-icount`, +-40).
    pub worst_minor_instructions: Option<u64>,
    /// Instructions of the costliest guidance cycle.
    pub worst_guidance_instructions: Option<u64>,
    /// Mean instructions per cycle.
    pub mean_instructions: Option<u64>,
    /// Stack high-water mark, bytes.
    pub stack_high_water_bytes: Option<u64>,
    /// QEMU's exit status (the firmware's `Status`: 0 ok).
    pub exit_status: Option<i32>,
}

/// The number after `key` in `line`.
fn number_after(line: &str, key: &str) -> Option<u64> {
    let rest = &line[line.find(key)? + key.len()..];
    let digits: String = rest
        .trim_start()
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    digits.parse().ok()
}

/// Reads the firmware's closing report from its console text.
pub fn parse_report(console: &str) -> TargetReport {
    let mut r = TargetReport {
        machine: "qemu-system-arm -M mps2-an386 (Cortex-M4F), -icount shift=0".into(),
        ..TargetReport::default()
    };
    for line in console.lines() {
        if line.starts_with("firmware: instructions per cycle:") {
            r.worst_minor_instructions = number_after(line, "worst minor");
            r.worst_guidance_instructions = number_after(line, "worst guidance");
            r.mean_instructions = number_after(line, "mean");
        } else if line.starts_with("firmware: stack high-water") {
            r.stack_high_water_bytes = number_after(line, "high-water");
        } else if line.starts_with("firmware: ") && line.contains(" frames in, ") {
            r.cycles = number_after(line, "frames in,");
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_firmwares_report_is_read_into_the_summary() {
        let console = "firmware: 110758 frames in, 55378 cycles (0 rejected, 866 guidance), \
                       166136 frames out (9436184 bytes), ended on shutdown\n\
                       firmware: instructions per cycle: worst minor 1506560 (cycle 54388), \
                       worst guidance 1600480 (cycle 54336), mean 212257; SysTick ticks per \
                       1000 instructions 25\n\
                       firmware: stack high-water 12664 of 16380 bytes; Replay state 4290 bytes\n";
        let r = parse_report(console);
        assert_eq!(r.cycles, Some(55378));
        assert_eq!(r.worst_minor_instructions, Some(1_506_560));
        assert_eq!(r.worst_guidance_instructions, Some(1_600_480));
        assert_eq!(r.mean_instructions, Some(212_257));
        assert_eq!(r.stack_high_water_bytes, Some(12664));
        assert_eq!(parse_report("garbage").worst_minor_instructions, None);
    }

    #[test]
    fn a_path_qemu_would_split_is_refused() {
        assert!(semihosting_word(Path::new("/tmp/a b")).is_err());
        assert!(semihosting_word(Path::new("/tmp/a,b")).is_err());
        assert_eq!(
            semihosting_word(Path::new("/tmp/ab")).as_deref(),
            Ok("/tmp/ab")
        );
    }
}
