//! `telemetry.csv`: one row per minor cycle, SI units in the column names, written as it goes so
//! that a run cut short by a fault keeps every cycle up to the fault.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use interfaces::{ActuatorFrame, FswTelemetry};

use crate::dynamics::World;
use crate::dynamics::state::{self, AVUM, DEBRIS};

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

    /// Appends the row of one cycle: the plant state at the cycle start, the fsw's telemetry and
    /// the commands it sent for that cycle, and the true debris attitude `alpha` per channel in
    /// the bench's boost reference (rad, 0 outside the boost).
    pub fn row(
        &mut self,
        world: &World,
        tm: &FswTelemetry,
        cmd: &ActuatorFrame,
        tension_n: f64,
        debris_alpha_rad: [f64; 2],
    ) -> std::io::Result<()> {
        use std::fmt::Write as _;
        let y = &world.y;
        let l = &mut self.line;
        l.clear();
        let _ = write!(
            l,
            "{},{},{},{},{}",
            world.t_s,
            tm.cycle,
            tm.mode.name(),
            tm.events,
            tm.health
        );
        let mut push = |v: f64| {
            let _ = write!(l, ",{v}");
        };
        for b in [AVUM, DEBRIS] {
            b.pos_eci_m(y).iter().for_each(|v| push(*v));
            b.vel_eci_mps(y).iter().for_each(|v| push(*v));
            let q = b.q_eci_from_body(y);
            [q.w, q.i, q.j, q.k].into_iter().for_each(&mut push);
            b.rate_body_rad_s(y).iter().for_each(|v| push(*v));
            if b == AVUM {
                push(y[state::MASS]);
                push(world.derived().thrust_n);
            }
        }
        push(tension_n);
        push(tether_angle_rad(world));
        cmd.tvc_cmd_rad.iter().for_each(|v| push(*v));
        push(y[state::TVC_POS]);
        push(y[state::TVC_POS + 1]);
        push(tm.delta_v_mps);
        tm.drift_m
            .iter()
            .chain(&tm.drift_rate_mps)
            .for_each(|v| push(*v));
        tm.attitude_angle_rad
            .iter()
            .chain(&tm.tether_angle_rad)
            .for_each(|v| push(*v));
        push(tm.roll_error_rad);
        let _ = write!(
            l,
            ",{},{},{},{}",
            u8::from(tm.iip_valid),
            tm.iip_lat_rad,
            tm.iip_lon_rad,
            tm.frames_rejected
        );
        let _ = write!(
            l,
            ",{},{},{},{},{},{},{},{}",
            debris_alpha_rad[0],
            debris_alpha_rad[1],
            u8::from(tm.iip_debris_valid),
            tm.iip_debris_lat_rad,
            tm.iip_entry_fpa_rad,
            tm.iip_impact_time_s,
            tm.nav_pos_sigma_m,
            tm.nav_nis
        );
        l.push('\n');
        self.out.write_all(l.as_bytes())
    }

    /// Hands every row written so far to the kernel (on a fault, and at the end).
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}
