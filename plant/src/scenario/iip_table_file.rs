//! The IIP correction table file a scenario names (`reentry.iip_table_file`, §5.4), written by
//! `plant iip-table` ([`crate::ground::iip_table`]): its format, reading and writing.

use std::path::Path;

use interfaces::{IIP_TABLE_BC_LEN, IIP_TABLE_FPA_LEN, IIP_TABLE_LEN, IipCorrectionTable};
use serde::{Deserialize, Serialize};

/// The correction table file (`[reentry] iip_table_file`), angles in radians.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IipTableFile {
    /// Inertial flight-path angles at the entry interface, rad.
    pub fpa_rad: [f64; IIP_TABLE_FPA_LEN],
    /// Ballistic coefficients, kg/m^2.
    pub ballistic_coeff_kg_m2: [f64; IIP_TABLE_BC_LEN],
    /// Downrange central angle, rad, one row per flight-path angle.
    pub downrange_rad: [[f64; IIP_TABLE_BC_LEN]; IIP_TABLE_FPA_LEN],
    /// Crossrange central angle, rad.
    pub crossrange_rad: [[f64; IIP_TABLE_BC_LEN]; IIP_TABLE_FPA_LEN],
    /// Flight time from the entry interface to the impact, s.
    pub flight_time_s: [[f64; IIP_TABLE_BC_LEN]; IIP_TABLE_FPA_LEN],
}

impl IipTableFile {
    /// Reads `path`.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The parameter-table form.
    pub fn to_table(&self) -> IipCorrectionTable {
        let flat = |q: &[[f64; IIP_TABLE_BC_LEN]; IIP_TABLE_FPA_LEN]| {
            let mut out = [0.0; IIP_TABLE_LEN];
            for (i, row) in q.iter().enumerate() {
                out[i * IIP_TABLE_BC_LEN..(i + 1) * IIP_TABLE_BC_LEN].copy_from_slice(row);
            }
            out
        };
        IipCorrectionTable {
            fpa_rad: self.fpa_rad,
            ballistic_coeff_kg_m2: self.ballistic_coeff_kg_m2,
            downrange_rad: flat(&self.downrange_rad),
            crossrange_rad: flat(&self.crossrange_rad),
            flight_time_s: flat(&self.flight_time_s),
        }
    }
}

/// The table file's text, with a header saying where it came from.
pub fn table_file_text(t: &IipTableFile, source: &str) -> String {
    let row = |r: &[f64]| {
        format!(
            "[{}]",
            r.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let rows = |q: &[[f64; IIP_TABLE_BC_LEN]; IIP_TABLE_FPA_LEN]| {
        let lines: Vec<String> = q.iter().map(|r| format!("    {},", row(r))).collect();
        format!("[\n{}\n]", lines.join("\n"))
    };
    format!(
        "# Atmospheric range correction of the IIP (paper §5.4), written by `plant iip-table {source}`.\n\
         # From the entry interface (120 km above WGS-84) to the impact: central angles in the\n\
         # inertial orbit plane (downrange) and out of it (crossrange, along the orbit normal), and\n\
         # the flight time; rows: flight-path angle, columns: ballistic coefficient.\n\
         fpa_rad = {}\nballistic_coeff_kg_m2 = {}\ndownrange_rad = {}\ncrossrange_rad = {}\nflight_time_s = {}\n",
        row(&t.fpa_rad),
        row(&t.ballistic_coeff_kg_m2),
        rows(&t.downrange_rad),
        rows(&t.crossrange_rad),
        rows(&t.flight_time_s),
    )
}
