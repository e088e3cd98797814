//! `telemetry.csv`: one row per minor cycle, SI units in the column names, written as it goes so
//! that a run cut short by a fault keeps every cycle up to the fault.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use interfaces::{ActuatorFrame, FswTelemetry};

use crate::sim::dynamics::state::{self, AVUM, DEBRIS};
use crate::sim::dynamics::{Derived, World};

/// Column names, in row order.
pub const COLUMNS: &[&str] = &[
    "t_s",
    "cycle",
    "mode",
    "events",
    "health",
    "avum_pos_eci_x_m",
    "avum_pos_eci_y_m",
    "avum_pos_eci_z_m",
    "avum_vel_eci_x_mps",
    "avum_vel_eci_y_mps",
    "avum_vel_eci_z_mps",
    "avum_q_w",
    "avum_q_x",
    "avum_q_y",
    "avum_q_z",
    "avum_rate_body_x_rad_s",
    "avum_rate_body_y_rad_s",
    "avum_rate_body_z_rad_s",
    "avum_mass_kg",
    "thrust_n",
    "debris_pos_eci_x_m",
    "debris_pos_eci_y_m",
    "debris_pos_eci_z_m",
    "debris_vel_eci_x_mps",
    "debris_vel_eci_y_mps",
    "debris_vel_eci_z_mps",
    "debris_q_w",
    "debris_q_x",
    "debris_q_y",
    "debris_q_z",
    "debris_rate_body_x_rad_s",
    "debris_rate_body_y_rad_s",
    "debris_rate_body_z_rad_s",
    "tether_tension_n",
    "tether_angle_rad",
    "tvc_cmd_y_rad",
    "tvc_cmd_z_rad",
    "tvc_pos_y_rad",
    "tvc_pos_z_rad",
    "nav_delta_v_mps",
    "drift_y_m",
    "drift_z_m",
    "drift_rate_y_mps",
    "drift_rate_z_mps",
    "psi_y_rad",
    "psi_z_rad",
    "theta_y_rad",
    "theta_z_rad",
    "roll_error_rad",
    "iip_valid",
    "iip_lat_rad",
    "iip_lon_rad",
    "frames_rejected",
    "debris_alpha_y_rad",
    "debris_alpha_z_rad",
    "iip_debris_valid",
    "iip_debris_lat_rad",
    "iip_debris_lon_rad",
    "iip_entry_fpa_rad",
    "iip_impact_time_s",
    "nav_pos_sigma_m",
    "nav_nis",
];

/// Angle between the tether line and the AVUM's aft axis (-x body), rad.
pub fn tether_angle_rad(world: &World) -> f64 {
    let [(p1, _), (p2, _)] = world.attachments(&world.y);
    let u = (p2 - p1).normalize();
    let aft = AVUM.q_eci_from_body(&world.y) * nalgebra::Vector3::new(-1.0, 0.0, 0.0);
    u.dot(&aft).clamp(-1.0, 1.0).acos()
}

/// One row being written: floats as shortest round-trip digits (Ryu, a third of the cost of
/// `{}`), integers as integers (`itoa`, not `write!`).
struct Row<'a> {
    line: &'a mut String,
    digits: ryu::Buffer,
    ints: itoa::Buffer,
}

impl Row<'_> {
    fn floats(&mut self, values: impl IntoIterator<Item = f64>) {
        for v in values {
            self.line.push(',');
            self.line.push_str(self.digits.format(v));
        }
    }
    fn int(&mut self, v: impl itoa::Integer) {
        self.line.push(',');
        self.line.push_str(self.ints.format(v));
    }
}

/// The CSV writer.
pub struct TelemetryLog {
    out: BufWriter<File>,
    line: String,
}

impl TelemetryLog {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut out = BufWriter::with_capacity(1 << 16, File::create(path)?);
        writeln!(out, "{}", COLUMNS.join(","))?;
        Ok(Self {
            out,
            line: String::with_capacity(1024),
        })
    }

    /// Appends the row of one cycle: the plant state at the cycle start with what is derived from
    /// it (`derived`, [`tether_angle_rad`]: computed once by the caller, who judges with them
    /// too), the fsw's telemetry and the commands it sent for that cycle, and the true debris
    /// attitude `alpha` per channel in the bench's boost reference (rad, 0 outside the boost).
    pub fn row(
        &mut self,
        world: &World,
        derived: &Derived,
        tether_angle_rad: f64,
        tm: &FswTelemetry,
        cmd: &ActuatorFrame,
        debris_alpha_rad: [f64; 2],
    ) -> std::io::Result<()> {
        let y = &world.y;
        let mut row = Row {
            line: &mut self.line,
            digits: ryu::Buffer::new(),
            ints: itoa::Buffer::new(),
        };
        row.line.clear();
        row.line.push_str(row.digits.format(world.t_s));
        row.int(tm.cycle);
        row.line.push(',');
        row.line.push_str(tm.mode.name());
        row.int(tm.events);
        row.int(tm.health);
        for b in [AVUM, DEBRIS] {
            row.floats(b.pos_eci_m(y).iter().copied());
            row.floats(b.vel_eci_mps(y).iter().copied());
            let q = b.q_eci_from_body(y);
            row.floats([q.w, q.i, q.j, q.k]);
            row.floats(b.rate_body_rad_s(y).iter().copied());
            if b == AVUM {
                row.floats([y[state::MASS], derived.thrust_n]);
            }
        }
        row.floats([derived.tension_n, tether_angle_rad]);
        row.floats(cmd.tvc_cmd_rad);
        row.floats([y[state::TVC_POS], y[state::TVC_POS + 1], tm.delta_v_mps]);
        row.floats(tm.drift_m.into_iter().chain(tm.drift_rate_mps));
        row.floats(tm.attitude_angle_rad.into_iter().chain(tm.tether_angle_rad));
        row.floats([tm.roll_error_rad]);
        row.int(u8::from(tm.iip_valid));
        row.floats([tm.iip_lat_rad, tm.iip_lon_rad]);
        row.int(tm.frames_rejected);
        row.floats(debris_alpha_rad);
        row.int(u8::from(tm.iip_debris_valid));
        row.floats([
            tm.iip_debris_lat_rad,
            tm.iip_debris_lon_rad,
            tm.iip_entry_fpa_rad,
            tm.iip_impact_time_s,
            tm.nav_pos_sigma_m,
            tm.nav_nis,
        ]);
        let l = row.line;
        l.push('\n');
        self.out.write_all(l.as_bytes())
    }

    /// Hands every row written so far to the kernel (on a fault, and at the end).
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}
