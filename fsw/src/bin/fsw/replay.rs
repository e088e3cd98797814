//! `--replay FILE --replay-out FILE`: a recording of the bench's frames run through the core
//! by [`fsw::replay::Replay`], the same driver the firmware uses, without the bench or any
//! transport; the frames the core emits are written as records (firmware/README.md).

use std::fmt;
use std::io::Write;
use std::path::Path;

use fsw::replay::{Fed, Replay, ReplayError, ReplayStats};
use interfaces::record::records;

/// What a finished replay did.
pub struct Summary {
    stats: ReplayStats,
    shutdown: bool,
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.stats;
        write!(
            f,
            "replay: {} frames in, {} cycles ({} rejected, {} guidance), {} params, {} ignored, {} frames out, {}",
            s.frames_in,
            s.cycles,
            s.rejected,
            s.guidance_cycles,
            s.params_offered,
            s.ignored,
            s.frames_out,
            if self.shutdown {
                "ended on shutdown"
            } else {
                "ended before any shutdown (end of recording or cycle limit)"
            }
        )
    }
}

/// Replays `input` into `output`, at most `max_cycles` minor cycles.
pub fn run(input: &Path, output: &Path, max_cycles: u32) -> Result<Summary, String> {
    let bytes = std::fs::read(input)
        .map_err(|e| format!("cannot read the recording {}: {e}", input.display()))?;
    let file = std::fs::File::create(output)
        .map_err(|e| format!("cannot create {}: {e}", output.display()))?;
    let mut out = std::io::BufWriter::new(file);
    let mut replay = Box::new(Replay::new());
    let mut sink = |record: &[u8]| out.write_all(record);
    let mut shutdown = false;
    for record in records(&bytes) {
        if replay.stats().cycles >= max_cycles {
            break;
        }
        let frame = record.map_err(|e| format!("{}: {e}", input.display()))?;
        match replay.feed(frame, &mut (), &mut sink) {
            Ok(Fed::Shutdown) => {
                shutdown = true;
                break;
            }
            Ok(_) => {}
            Err(ReplayError::Encode(e)) => {
                return Err(format!(
                    "cycle {}: the core's output does not encode: {e:?}",
                    replay.program().cycle()
                ));
            }
            Err(ReplayError::Sink(e)) => {
                return Err(format!("writing {}: {e}", output.display()));
            }
        }
    }
    out.flush()
        .map_err(|e| format!("writing {}: {e}", output.display()))?;
    Ok(Summary {
        stats: replay.stats(),
        shutdown,
    })
}
