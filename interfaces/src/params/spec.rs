//! What is declared of every parameter (DESIGN §10, STYLE 12): its scenario key as written, how
//! it is written, its unit and range in that unit, its default, the scale to SI and whether the
//! flight program uses it. The declarations themselves are in [`super::table`] (the fields of
//! the uploaded table) and [`super::bench_keys`] (the keys only the bench reads).

/// Degrees to radians: the scale of every `_deg` key whose table field is in `_rad`.
pub const DEG: f64 = core::f64::consts::PI / 180.0;

/// How a value is written in a scenario file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamKind {
    /// A real number (an integer is accepted too).
    Real,
    /// A non-negative integer.
    Count,
    /// `true` or `false`.
    Flag,
    /// One of these names.
    Choice(&'static [&'static str]),
    /// An array of exactly this many reals, each within the range.
    Reals(usize),
    /// A list of `[start, end]` pairs, each within the range, each end not before its start.
    Intervals,
    /// A file path, relative to the scenario file that sets it.
    File,
}

/// What a scenario that leaves the key out gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamDefault {
    /// Nothing: the key must be written.
    Required,
    /// The key is optional and has no value when left out.
    Absent,
    /// This real number, in the key's unit.
    Real(f64),
    /// This integer.
    Count(u64),
    /// This flag.
    Flag(bool),
    /// This name (of a [`ParamKind::Choice`]).
    Choice(&'static str),
    /// An empty list (of a [`ParamKind::Intervals`]).
    Empty,
}

/// Where a field of the uploaded table comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// This scenario key, times the field's scale.
    Key(&'static str),
    /// Computed by the bench from these keys (or files), as described.
    Derived(&'static str),
}

/// The numbers of a declaration: range in the key's unit and scale to SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Smallest allowed value, in the key's unit.
    pub min: f64,
    /// Largest allowed value, in the key's unit.
    pub max: f64,
    /// SI value per unit of the key.
    pub scale: f64,
}

/// One declared parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Scenario key as written, `section.name` (`fsw.iip_lat_max_deg`), or for a derived table
    /// field the table field's name.
    pub key: &'static str,
    /// Where the value comes from ([`Source::Key`] for every scenario key).
    pub source: Source,
    /// How it is written.
    pub kind: ParamKind,
    /// Unit of the key (of each element of an array), as shown to the user; `""` for none.
    pub unit: &'static str,
    /// SI value per unit of the key (`DEG` for a `_deg` key flown in radians, else 1).
    pub scale: f64,
    /// Smallest allowed value, in the key's unit (unused for flags, choices and files).
    pub min: f64,
    /// Largest allowed value, in the key's unit.
    pub max: f64,
    /// Value of a key left out.
    pub default: ParamDefault,
    /// Whether the flight program uses it (a field of the uploaded table).
    pub fsw: bool,
    /// What it is.
    pub doc: &'static str,
}

impl ParamSpec {
    /// The scenario key this parameter is written under, if it is one.
    pub fn scenario_key(&self) -> Option<&'static str> {
        match self.source {
            Source::Key(k) => Some(k),
            Source::Derived(_) => None,
        }
    }
}
