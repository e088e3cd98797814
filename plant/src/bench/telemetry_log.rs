//! `telemetry.csv`: one row per minor cycle, SI units in the column names, written as it goes so
//! that a run cut short by a fault keeps every cycle up to the fault (the run ends through
//! [`TelemetryLog::flush`]); a bench killed outright loses the rows not yet written: its buffer's
//! 64 KiB and, with the background writer, up to 16 batches of 128 (`BATCHES_IN_FLIGHT`,
//! `BATCH_ROWS`).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use interfaces::host::files::create_output;
use interfaces::{ActuatorFrame, FswTelemetry};

use crate::sim::dynamics::state::{self, AVUM, DEBRIS};
use crate::sim::dynamics::{Derived, World};

/// The columns of `telemetry.csv` and the row writer, generated from one list so that the
/// header and every row name and fill the same cells in the same order.
///
/// `setup` binds what several cells read (each body's state is read once per row); then each
/// `"name" => kind(value)` is one cell: `lead_float` (the first cell, no separator before it),
/// `float`, `int` or `text`. It makes [`COLUMNS`], [`FLOAT_COLUMNS`], `Line::format` and
/// `RowValues::floats` (the f64 of each real cell, the very value `format` writes).
macro_rules! telemetry_columns {
    (
        setup($v:ident) { $($setup:tt)* }
        $( $name:literal => $kind:ident($value:expr) ),+ $(,)?
    ) => {
        /// Column names, in row order.
        pub const COLUMNS: &[&str] = &[$($name),+];
        /// Whether each column of [`COLUMNS`] holds a real (an f64 written as such), in row
        /// order: the columns a retention may keep.
        pub const FLOAT_COLUMNS: &[bool] = &[$(float_kind!($kind)),+];

        impl RowValues {
            /// The f64 of every real cell of the row of `self`, in [`COLUMNS`] order (NaN in
            /// the integer and text cells, see [`FLOAT_COLUMNS`]).
            fn floats(&self) -> [f64; COLUMNS.len()] {
                let $v = self;
                $($setup)*
                [$(float_value!($kind, $value)),+]
            }
        }

        impl Line {
            /// Lays out the row of `v`, in [`COLUMNS`] order, newline included.
            fn format(&mut self, $v: &RowValues) {
                $($setup)*
                self.len = 0;
                $( self.$kind($value); )+
                self.push(b"\n");
            }
        }
    };
}

/// Whether a cell kind of [`telemetry_columns`] is a real.
macro_rules! float_kind {
    (lead_float) => {
        true
    };
    (float) => {
        true
    };
    ($other:ident) => {
        false
    };
}

/// The f64 of a real cell of [`telemetry_columns`], NaN for the other kinds (not evaluated).
macro_rules! float_value {
    (lead_float, $value:expr) => {
        $value
    };
    (float, $value:expr) => {
        $value
    };
    ($other:ident, $value:expr) => {
        f64::NAN
    };
}

telemetry_columns! {
    setup(v) {
        let (y, tm) = (&v.y[..], &v.tm);
        let (avum_pos, avum_vel) = (AVUM.pos_eci_m(y), AVUM.vel_eci_mps(y));
        let (avum_q, avum_rate) = (AVUM.q_eci_from_body(y), AVUM.rate_body_rad_s(y));
        let (debris_pos, debris_vel) = (DEBRIS.pos_eci_m(y), DEBRIS.vel_eci_mps(y));
        let (debris_q, debris_rate) = (DEBRIS.q_eci_from_body(y), DEBRIS.rate_body_rad_s(y));
    }
    "t_s" => lead_float(v.t_s),
    "cycle" => int(tm.cycle),
    "mode" => text(tm.mode.name()),
    "events" => int(tm.events),
    "health" => int(tm.health),
    "avum_pos_eci_x_m" => float(avum_pos.x),
    "avum_pos_eci_y_m" => float(avum_pos.y),
    "avum_pos_eci_z_m" => float(avum_pos.z),
    "avum_vel_eci_x_mps" => float(avum_vel.x),
    "avum_vel_eci_y_mps" => float(avum_vel.y),
    "avum_vel_eci_z_mps" => float(avum_vel.z),
    "avum_q_w" => float(avum_q.w),
    "avum_q_x" => float(avum_q.i),
    "avum_q_y" => float(avum_q.j),
    "avum_q_z" => float(avum_q.k),
    "avum_rate_body_x_rad_s" => float(avum_rate.x),
    "avum_rate_body_y_rad_s" => float(avum_rate.y),
    "avum_rate_body_z_rad_s" => float(avum_rate.z),
    "avum_mass_kg" => float(y[state::MASS]),
    "thrust_n" => float(v.derived.thrust_n),
    "debris_pos_eci_x_m" => float(debris_pos.x),
    "debris_pos_eci_y_m" => float(debris_pos.y),
    "debris_pos_eci_z_m" => float(debris_pos.z),
    "debris_vel_eci_x_mps" => float(debris_vel.x),
    "debris_vel_eci_y_mps" => float(debris_vel.y),
    "debris_vel_eci_z_mps" => float(debris_vel.z),
    "debris_q_w" => float(debris_q.w),
    "debris_q_x" => float(debris_q.i),
    "debris_q_y" => float(debris_q.j),
    "debris_q_z" => float(debris_q.k),
    "debris_rate_body_x_rad_s" => float(debris_rate.x),
    "debris_rate_body_y_rad_s" => float(debris_rate.y),
    "debris_rate_body_z_rad_s" => float(debris_rate.z),
    "tether_tension_n" => float(v.derived.tension_n),
    "tether_angle_rad" => float(v.tether_angle_rad),
    "tvc_cmd_y_rad" => float(v.cmd.tvc_cmd_rad[0]),
    "tvc_cmd_z_rad" => float(v.cmd.tvc_cmd_rad[1]),
    "tvc_pos_y_rad" => float(y[state::TVC_POS]),
    "tvc_pos_z_rad" => float(y[state::TVC_POS + 1]),
    "nav_delta_v_mps" => float(tm.delta_v_mps),
    "drift_y_m" => float(tm.drift_m[0]),
    "drift_z_m" => float(tm.drift_m[1]),
    "drift_rate_y_mps" => float(tm.drift_rate_mps[0]),
    "drift_rate_z_mps" => float(tm.drift_rate_mps[1]),
    "psi_y_rad" => float(tm.attitude_angle_rad[0]),
    "psi_z_rad" => float(tm.attitude_angle_rad[1]),
    "theta_y_rad" => float(tm.tether_angle_rad[0]),
    "theta_z_rad" => float(tm.tether_angle_rad[1]),
    "roll_error_rad" => float(tm.roll_error_rad),
    "iip_valid" => int(u8::from(tm.iip_valid)),
    "iip_lat_rad" => float(tm.iip_lat_rad),
    "iip_lon_rad" => float(tm.iip_lon_rad),
    "frames_rejected" => int(tm.frames_rejected),
    "debris_alpha_y_rad" => float(v.debris_alpha_rad[0]),
    "debris_alpha_z_rad" => float(v.debris_alpha_rad[1]),
    "iip_debris_valid" => int(u8::from(tm.iip_debris_valid)),
    "iip_debris_lat_rad" => float(tm.iip_debris_lat_rad),
    "iip_debris_lon_rad" => float(tm.iip_debris_lon_rad),
    "iip_entry_fpa_rad" => float(tm.iip_entry_fpa_rad),
    "iip_impact_time_s" => float(tm.iip_impact_time_s),
    "nav_pos_sigma_m" => float(tm.nav_pos_sigma_m),
    "nav_nis" => float(tm.nav_nis),
}

/// Angle between the tether line and the AVUM's aft axis (-x body), rad.
pub fn tether_angle_rad(world: &World) -> f64 {
    let [(p1, _), (p2, _)] = world.attachments(&world.y);
    let u = (p2 - p1).normalize();
    let aft = AVUM.q_eci_from_body(&world.y) * nalgebra::Vector3::new(-1.0, 0.0, 0.0);
    u.dot(&aft).clamp(-1.0, 1.0).acos()
}

/// The longest row: every float at Ryu's longest (24 bytes), every integer at its longest, the
/// longest mode name, the separators.
const ROW_CAPACITY: usize = 4096;

/// The values of one row, copied out of its cycle so that it can be formatted later and
/// elsewhere (the background writer): the plant state at the cycle start and what is derived
/// from it, the fsw's telemetry and the commands it sent for that cycle.
#[derive(Debug, Clone, Copy)]
pub struct RowValues {
    t_s: f64,
    y: [f64; state::N_CORE],
    derived: Derived,
    tether_angle_rad: f64,
    tm: FswTelemetry,
    cmd: ActuatorFrame,
    debris_alpha_rad: [f64; 2],
}

impl RowValues {
    /// The row of one cycle: `world` at its start with what is derived from it (`derived`,
    /// [`tether_angle_rad`]: computed once by the caller, who judges with them too), the fsw's
    /// telemetry and commands for that cycle, and the true debris attitude `alpha` per channel
    /// in the bench's boost reference (rad, 0 outside the boost).
    pub fn of(
        world: &World,
        derived: &Derived,
        tether_angle_rad: f64,
        tm: &FswTelemetry,
        cmd: &ActuatorFrame,
        debris_alpha_rad: [f64; 2],
    ) -> Self {
        let mut y = [0.0; state::N_CORE];
        for (d, s) in y.iter_mut().zip(&world.y) {
            *d = *s;
        }
        Self {
            t_s: world.t_s,
            y,
            derived: *derived,
            tether_angle_rad,
            tm: *tm,
            cmd: *cmd,
            debris_alpha_rad,
        }
    }
}

/// One line being built in a fixed buffer: floats as shortest round-trip digits (Ryu),
/// integers with `itoa`, written in place (no intermediate string per number).
struct Line {
    bytes: Box<[u8; ROW_CAPACITY]>,
    len: usize,
}

impl Line {
    fn new() -> Self {
        Self {
            bytes: Box::new([0; ROW_CAPACITY]),
            len: 0,
        }
    }

    fn push(&mut self, text: &[u8]) {
        let end = (self.len + text.len()).min(ROW_CAPACITY);
        if let Some(dst) = self.bytes.get_mut(self.len..end) {
            dst.copy_from_slice(&text[..end - self.len]);
        }
        self.len = end;
    }

    fn float(&mut self, v: f64) {
        if self.len + 1 + 24 <= ROW_CAPACITY && v.is_finite() {
            self.bytes[self.len] = b',';
            // SAFETY: at least 24 writable bytes follow `len + 1` (checked above), the most
            // `format64` writes; it is given a finite value, as it requires.
            let n = unsafe { ryu::raw::format64(v, self.bytes.as_mut_ptr().add(self.len + 1)) };
            self.len += 1 + n;
        } else {
            self.push(b",");
            self.push(ryu::Buffer::new().format(v).as_bytes());
        }
    }

    /// The first cell of a line: a float with no separator before it.
    fn lead_float(&mut self, v: f64) {
        self.push(ryu::Buffer::new().format(v).as_bytes());
    }

    fn text(&mut self, v: &str) {
        self.push(b",");
        self.push(v.as_bytes());
    }

    fn int(&mut self, v: impl itoa::Integer) {
        self.push(b",");
        self.push(itoa::Buffer::new().format(v).as_bytes());
    }

    fn as_bytes(&self) -> &[u8] {
        self.bytes.get(..self.len).unwrap_or(&[])
    }
}

/// Formats rows into the file.
struct RowWriter {
    out: BufWriter<File>,
    line: Line,
}

impl RowWriter {
    fn create(path: &Path) -> std::io::Result<Self> {
        let mut out = BufWriter::with_capacity(1 << 16, create_output(path)?);
        writeln!(out, "{}", COLUMNS.join(","))?;
        Ok(Self {
            out,
            line: Line::new(),
        })
    }

    fn write(&mut self, v: &RowValues) -> std::io::Result<()> {
        self.line.format(v);
        self.out.write_all(self.line.as_bytes())
    }
}

/// Rows handed to the background writer at once: one wake-up of its thread per batch.
const BATCH_ROWS: usize = 128;
/// Batches in flight before [`TelemetryLog::row`] waits for the writer (bounds the memory).
///
/// That wait is the one place where logging holds the bench's cycle loop, and only at a batch
/// boundary (a cycle that is a multiple of [`BATCH_ROWS`]): when the writer thread is 16 batches
/// (2048 rows) behind, [`Background::hand_over`] blocks in the channel's `send` until it takes
/// one. On a loaded machine the writer falls behind either because it gets no CPU (it is kept
/// off the CPU the bench and the fsw share in lockstep, where other processes run at the same
/// priority) or because its `write` sleeps in the kernel's page-cache writeback throttling
/// (`balance_dirty_pages`: a process dirtying pages faster than the disk takes them waits,
/// for seconds when other builds and runs write too). The bench then sends no sensor frame
/// for as long. A held bench is slow, not dead: the fsw judges the bench dead by its process
/// and waits for a live one up to its `HUNG_PEER_TIMEOUT`, so the wait does not end the run.
const BATCHES_IN_FLIGHT: usize = 16;

/// The writer thread of a background log: its input, the emptied batches it hands back, and
/// its end (the writer, flushed, or the first write error).
struct Background {
    batch: Vec<RowValues>,
    full: Option<SyncSender<Vec<RowValues>>>,
    empty: Receiver<Vec<RowValues>>,
    thread: Option<JoinHandle<std::io::Result<()>>>,
}

impl Background {
    /// Hands the batch over; on a writer gone (a write failed), its error.
    fn hand_over(&mut self) -> std::io::Result<()> {
        let next = self
            .empty
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH_ROWS));
        let batch = std::mem::replace(&mut self.batch, next);
        let sent = self.full.as_ref().map(|tx| tx.send(batch));
        match sent {
            Some(Ok(())) => Ok(()),
            _ => Err(self
                .join()
                .err()
                .unwrap_or_else(|| std::io::Error::other("the telemetry writer thread is gone"))),
        }
    }

    /// Closes the input and waits for the writer to write and flush everything.
    fn join(&mut self) -> std::io::Result<()> {
        self.full = None;
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(std::io::Error::other(
                "the telemetry writer thread panicked",
            )),
            None => Ok(()),
        }
    }
}

/// Where the rows go.
enum Sink {
    /// Formatted and written in the caller's thread.
    Inline(RowWriter),
    /// Formatted and written by a thread of their own, in order.
    Background(Background),
    /// Neither formatted nor written: a run whose telemetry nobody keeps.
    Discard,
}

/// Channels of the telemetry kept in memory at a lower rate (a campaign's `[retain]`), whether
/// or not `telemetry.csv` is written: the f64 of the cells, never formatted.
#[derive(Debug, Clone, Default)]
pub struct Retention {
    /// Indexes in [`COLUMNS`] of the kept channels, each a real column ([`FLOAT_COLUMNS`]).
    pub columns: Vec<usize>,
    /// One row kept every this many rows (minor cycles), the first row included; at least 1.
    pub every_rows: u32,
    /// Sim time `[t0, t1]` (s, inclusive) outside which no row is kept; none: every time.
    pub window_s: Option<[f64; 2]>,
    /// The kept rows once the log is flushed, row after row: `t_s`, then each channel of
    /// `columns` in order.
    pub kept: Arc<Mutex<Vec<f64>>>,
}

/// A log's [`Retention`] and the rows kept so far.
struct Retainer {
    retention: Retention,
    rows_seen: u64,
    kept: Vec<f64>,
}

impl Retainer {
    fn row(&mut self, values: &RowValues) {
        let every = u64::from(self.retention.every_rows.max(1));
        let due = self.rows_seen.is_multiple_of(every);
        self.rows_seen += 1;
        let inside = self
            .retention
            .window_s
            .is_none_or(|[t0, t1]| (t0..=t1).contains(&values.t_s));
        if due && inside {
            let cells = values.floats();
            self.kept.push(values.t_s);
            let chosen = self.retention.columns.iter();
            self.kept
                .extend(chosen.map(|&c| cells.get(c).copied().unwrap_or(f64::NAN)));
        }
    }

    /// Hands the rows kept so far over to [`Retention::kept`].
    fn hand_over(&mut self) {
        if let Ok(mut out) = self.retention.kept.lock() {
            out.append(&mut self.kept);
        }
    }
}

/// The CSV writer.
pub struct TelemetryLog {
    sink: Sink,
    retainer: Option<Retainer>,
}

impl TelemetryLog {
    /// Creates `path` and writes the header; rows are formatted and written by the caller.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        Ok(Self {
            sink: Sink::Inline(RowWriter::create(path)?),
            retainer: None,
        })
    }

    /// Creates `path` and writes the header; rows are formatted and written, in order, by a
    /// thread of their own restricted to `cpus` (all allowed CPUs when empty or refused), so
    /// that a lockstep bench sharing its CPU with the fsw leaves the other to the writing.
    pub fn create_background(path: &Path, cpus: Vec<usize>) -> std::io::Result<Self> {
        let mut writer = RowWriter::create(path)?;
        let (full, input) = sync_channel::<Vec<RowValues>>(BATCHES_IN_FLIGHT);
        let (give_back, empty) = sync_channel::<Vec<RowValues>>(BATCHES_IN_FLIGHT + 2);
        let thread = std::thread::Builder::new()
            .name("telemetry".into())
            .spawn(move || {
                if !cpus.is_empty() {
                    let _ = interfaces::host::set_affinity(&cpus);
                }
                for mut batch in input {
                    for v in &batch {
                        writer.write(v)?;
                    }
                    batch.clear();
                    let _ = give_back.try_send(batch);
                }
                writer.out.flush()
            })?;
        Ok(Self {
            sink: Sink::Background(Background {
                batch: Vec::with_capacity(BATCH_ROWS),
                full: Some(full),
                empty,
                thread: Some(thread),
            }),
            retainer: None,
        })
    }

    /// A log that keeps nothing and creates no file (a campaign's run whose telemetry is not
    /// kept: writing 58 MB to delete it was most of such a run's cost).
    pub fn discard() -> Self {
        Self {
            sink: Sink::Discard,
            retainer: None,
        }
    }

    /// This log, also keeping the channels of `retention` in memory (none: nothing kept).
    pub fn retaining(mut self, retention: Option<Retention>) -> Self {
        self.retainer = retention.map(|retention| Retainer {
            retention,
            rows_seen: 0,
            kept: Vec::new(),
        });
        self
    }

    /// Appends the row of one cycle (see [`RowValues::of`]).
    pub fn row(&mut self, values: RowValues) -> std::io::Result<()> {
        if let Some(r) = &mut self.retainer {
            r.row(&values);
        }
        match &mut self.sink {
            Sink::Discard => Ok(()),
            Sink::Inline(w) => w.write(&values),
            Sink::Background(b) if b.full.is_none() => Err(std::io::Error::other(
                "a row after the end of the telemetry log",
            )),
            Sink::Background(b) => {
                b.batch.push(values);
                if b.batch.len() >= BATCH_ROWS {
                    b.hand_over()?;
                }
                Ok(())
            }
        }
    }

    /// Hands every row written so far to the kernel (at the end of a run, whatever ended it),
    /// and the rows retained so far to their [`Retention::kept`]; a background writer is
    /// stopped, and later rows are refused.
    pub fn flush(&mut self) -> std::io::Result<()> {
        if let Some(r) = &mut self.retainer {
            r.hand_over();
        }
        match &mut self.sink {
            Sink::Discard => Ok(()),
            Sink::Inline(w) => w.out.flush(),
            Sink::Background(b) => {
                if b.full.is_some() && !b.batch.is_empty() {
                    b.hand_over()?;
                }
                b.join()
            }
        }
    }
}

impl Drop for TelemetryLog {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::dynamics::HeldCommands;
    use crate::sim::initial::initial_world;

    /// Rows of a short flight: the state moves, the telemetry's cycle counts up.
    fn rows(n: u32) -> Vec<RowValues> {
        let mut world = initial_world(&crate::scenario::load_nominal());
        let held = HeldCommands {
            tvc_cmd_rad: [0.001, -0.002],
            engine_on: true,
            racs_on: [false; 6],
        };
        (0..n)
            .map(|k| {
                let tm = FswTelemetry {
                    cycle: k,
                    nav_nis: f64::from(k) * 0.1,
                    ..FswTelemetry::default()
                };
                let v = RowValues::of(
                    &world,
                    &world.derived(),
                    tether_angle_rad(&world),
                    &tm,
                    &ActuatorFrame::default(),
                    [1e-3, f64::from(k)],
                );
                world.advance(0.02, &held, &[0.0; 6]);
                v
            })
            .collect()
    }

    #[test]
    fn the_background_writer_writes_the_same_bytes_as_the_inline_one() {
        let dir = std::env::temp_dir().join(format!("tlog-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let (inline, background) = (dir.join("inline.csv"), dir.join("background.csv"));
        // Several batches and a partial one.
        let values = rows(3 * BATCH_ROWS as u32 + 17);
        let mut a = TelemetryLog::create(&inline).expect("inline log");
        let mut b = TelemetryLog::create_background(&background, Vec::new()).expect("background");
        for v in &values {
            a.row(*v).expect("inline row");
            b.row(*v).expect("background row");
        }
        a.flush().expect("inline flush");
        b.flush().expect("background flush");
        let (ta, tb) = (
            std::fs::read_to_string(&inline).expect("inline file"),
            std::fs::read_to_string(&background).expect("background file"),
        );
        assert_eq!(ta.lines().count(), values.len() + 1, "header and every row");
        assert_eq!(ta, tb);
        // Each row as many cells as the header, and the cycle column counting up.
        for (k, line) in ta.lines().skip(1).enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), COLUMNS.len(), "row {k}");
            assert_eq!(cells[1], k.to_string());
        }
        // A flushed background log refuses later rows rather than losing them silently.
        assert!(b.row(values[0]).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn each_column_holds_the_value_it_names() {
        let values = rows(3);
        let mut line = Line::new();
        line.format(&values[2]);
        let text = String::from_utf8(line.as_bytes().to_vec()).expect("ASCII");
        let cells: Vec<&str> = text.trim_end().split(',').collect();
        assert_eq!(cells.len(), COLUMNS.len());
        let cell = |name: &str| {
            let at = COLUMNS.iter().position(|c| *c == name);
            cells[at.unwrap_or_else(|| panic!("no column {name}"))]
        };
        let v = &values[2];
        assert_eq!(cell("t_s"), ryu::Buffer::new().format(v.t_s));
        assert_eq!(cell("cycle"), "2");
        assert_eq!(cell("mode"), v.tm.mode.name());
        assert_eq!(
            cell("avum_mass_kg"),
            ryu::Buffer::new().format(v.y[state::MASS])
        );
        assert_eq!(cell("debris_alpha_y_rad"), "0.001");
        assert_eq!(cell("debris_alpha_z_rad"), "2.0");
        assert_eq!(cell("nav_nis"), "0.2");
        let names: std::collections::HashSet<&str> = COLUMNS.iter().copied().collect();
        assert_eq!(names.len(), COLUMNS.len(), "column names are unique");
    }

    #[test]
    fn retained_values_are_the_f64_of_the_csv_rows_at_the_rate_and_in_the_window() {
        let dir = std::env::temp_dir().join(format!("tlog-retain-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch dir");
        let csv = dir.join("telemetry.csv");
        let names = [
            "tether_tension_n",
            "debris_alpha_z_rad",
            "avum_q_x",
            "nav_nis",
        ];
        let columns: Vec<usize> = names
            .iter()
            .map(|n| COLUMNS.iter().position(|c| c == n).expect("a column"))
            .collect();
        let retention = || Retention {
            columns: columns.clone(),
            every_rows: 7,
            window_s: Some([0.1, 4.0]),
            kept: Arc::default(),
        };
        let (kept, discarded) = (retention(), retention());
        let values = rows(300);
        let mut written = TelemetryLog::create(&csv)
            .expect("log")
            .retaining(Some(kept.clone()));
        let mut unwritten = TelemetryLog::discard().retaining(Some(discarded.clone()));
        for v in &values {
            written.row(*v).expect("row");
            unwritten.row(*v).expect("row");
        }
        written.flush().expect("flush");
        drop(unwritten);
        let text = std::fs::read_to_string(&csv).expect("csv");
        let mut expected: Vec<f64> = Vec::new();
        for (k, line) in text.lines().skip(1).enumerate() {
            let cells: Vec<f64> = line
                .split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect();
            if k % 7 == 0 && (0.1..=4.0).contains(&cells[0]) {
                expected.push(cells[0]);
                expected.extend(columns.iter().map(|&c| cells[c]));
            }
        }
        let kept = kept.kept.lock().expect("kept").clone();
        // 0.14 s to 3.92 s every 0.14 s: 28 rows of time and 4 channels.
        assert_eq!(expected.len(), 28 * 5);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&kept), bits(&expected), "the very f64 of the csv");
        let discarded = discarded.kept.lock().expect("kept").clone();
        assert_eq!(
            bits(&discarded),
            bits(&kept),
            "with no telemetry written too"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_write_error_of_the_background_writer_reaches_the_bench() {
        // /dev/full: every write fails with "no space left on device".
        let mut log =
            TelemetryLog::create_background(Path::new("/dev/full"), Vec::new()).expect("opens");
        let values = rows(2);
        let mut first_error = None;
        for _ in 0..(BATCHES_IN_FLIGHT + 4) * BATCH_ROWS {
            if let Err(e) = log.row(values[1]) {
                first_error = Some(e);
                break;
            }
        }
        let e = first_error
            .or_else(|| log.flush().err())
            .expect("the error comes back");
        assert_eq!(e.kind(), std::io::ErrorKind::StorageFull, "{e}");
    }

    #[test]
    fn floats_are_shortest_round_trip_and_non_finite_ones_are_spelled_out() {
        let mut line = Line::new();
        for v in [0.1, -2.5e-300, 1.0 / 3.0, f64::NAN, f64::INFINITY, 0.0] {
            line.float(v);
        }
        let text = String::from_utf8(line.as_bytes().to_vec()).expect("ASCII");
        assert_eq!(text, ",0.1,-2.5e-300,0.3333333333333333,NaN,inf,0.0");
        for cell in text.split(',').skip(1).take(3) {
            let back: f64 = cell.parse().expect("a number");
            assert!([0.1, -2.5e-300, 1.0 / 3.0].contains(&back));
        }
    }
}
