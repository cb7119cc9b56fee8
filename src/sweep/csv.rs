//! A sweep's CSV: its columns, its rows, reading one back, and merging shards into the file one
//! process would have written.

use super::SweepRow;
use crate::design::DesignPoint;
use crate::physics::Configuration;
use crate::scene::Scenario;
use crate::units::rad_s_to_rpm;

/// The CSV header of a plain sweep, in the documented column order.
pub const CSV_HEADER: &str = "config,spring_preload_n,shoe_mass_kg,geo_scale,contact_speed_rad_s,contact_speed_rpm,engaged,full_engagement_rpm,lockup_time_s";
/// The design's columns: the first four of every sweep CSV. Swept scene keys follow them.
const DESIGN_COLUMNS: &str = "config,spring_preload_n,shoe_mass_kg,geo_scale";
/// The first column of the results.
const FIRST_RESULT: &str = "contact_speed_rad_s";
/// The columns a sweep over a drive cycle adds after [`CSV_HEADER`]'s.
pub const CYCLE_COLUMNS: &str =
    "upshifts,downshifts,slip_time_s,clutch_heat_j,speed_error_rms_km_h,lock_ups,time_missed_s";
/// The drive-cycle columns of files written before `lock_ups` and `time_missed_s` (still read).
const CYCLE_COLUMNS_V1: &str = "upshifts,downshifts,slip_time_s,clutch_heat_j,speed_error_rms_km_h";

/// The columns the clutch's thermal nodes add: the peak temperatures over the whole run
/// (drum, shoes, friction interface) and the wear volume of all linings; over a drive cycle
/// also `life_km`, the lining's life in km of the cycle.
pub const THERMAL_COLUMNS: &str = "drum_peak_c,shoe_peak_c,interface_peak_c,wear_mm3";

/// What a sweep CSV holds, column by column: the design, the swept scene keys, the fixed
/// results, the drive-cycle and thermal columns where the scene has them, and the requested
/// summary numbers last.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    /// A drive cycle: the [`CYCLE_COLUMNS`].
    pub cycle: bool,
    /// Thermal nodes: the [`THERMAL_COLUMNS`] (and `life_km` on a cycle).
    pub thermal: bool,
    /// Swept scene keys, after the design's columns.
    pub keys: Vec<String>,
    /// Summary paths, last.
    pub columns: Vec<String>,
}

impl Layout {
    /// The layout of a sweep of `scene` with `extras`: the scene decides the columns, so an
    /// empty shard has the same header as its siblings.
    pub fn of(scene: &Scenario, extras: &super::Extras) -> Self {
        Layout {
            cycle: matches!(scene.system.drive, crate::physics::Drive::Cycle(_)),
            thermal: scene.system.thermal.is_some(),
            keys: extras.keys.clone(),
            columns: extras.columns.clone(),
        }
    }

    /// The header line (no newline).
    pub fn header(&self) -> String {
        let mut h = vec![DESIGN_COLUMNS.to_string()];
        h.extend(self.keys.iter().cloned());
        h.push(CSV_HEADER[DESIGN_COLUMNS.len() + 1..].to_string());
        if self.cycle {
            h.push(CYCLE_COLUMNS.into());
        }
        if self.thermal {
            h.push(THERMAL_COLUMNS.into());
            if self.cycle {
                h.push("life_km".into());
            }
        }
        h.extend(self.columns.iter().cloned());
        h.join(",")
    }
}

/// Shortest round-trip text of a number that may be missing (an empty cell).
fn cell(x: Option<f64>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

impl SweepRow {
    /// The row as CSV (no newline), in [`Layout::header`] order; shortest round-trip numbers,
    /// an empty cell where a run has no such number.
    pub fn csv(&self) -> String {
        let p = &self.point;
        let (engaged, rpm, t) = match self.full_engagement {
            Some((t, w)) => ("true", rad_s_to_rpm(w).to_string(), t.to_string()),
            None => ("false", String::new(), String::new()),
        };
        let mut line = format!("{},{},{},{}", p.config, p.preload, p.mass, p.scale);
        for v in &self.values {
            line += &format!(",{v}");
        }
        line += &format!(
            ",{},{},{engaged},{rpm},{t}",
            self.contact_speed,
            rad_s_to_rpm(self.contact_speed)
        );
        if let Some(c) = &self.cycle {
            line += &format!(
                ",{},{},{},{},{},{},{}",
                c.upshifts,
                c.downshifts,
                c.slip_time_s,
                c.clutch_heat_j,
                c.speed_error_rms_km_h,
                c.lock_ups,
                c.time_missed_s
            );
        }
        if let Some(t) = &self.thermal {
            line += &format!(
                ",{},{},{},{}",
                t.drum_peak_c, t.shoe_peak_c, t.interface_peak_c, t.wear_mm3
            );
            if self.cycle.is_some() {
                line += &format!(",{}", cell(t.life_km));
            }
        }
        for c in &self.columns {
            line += &format!(",{}", cell(*c));
        }
        line
    }
}

/// The CSV text of a sweep laid out as `layout`.
pub fn to_csv(layout: &Layout, rows: &[SweepRow]) -> String {
    let mut s = String::with_capacity(64 * (rows.len() + 1));
    s += &layout.header();
    s.push('\n');
    for r in rows {
        s += &r.csv();
        s.push('\n');
    }
    s
}

/// A header's parts: the swept keys, where the results start, and how many columns a row has.
struct Header {
    keys: Vec<String>,
    first_result: usize,
    columns: usize,
}

/// Reads a sweep header: the design's columns, any swept keys, then the results of one of the
/// layouts this program writes or wrote (any columns after them are summary paths).
fn read_header(h: &str) -> Option<Header> {
    let cols: Vec<&str> = h.trim_end().split(',').collect();
    let design: Vec<&str> = DESIGN_COLUMNS.split(',').collect();
    if cols.len() < design.len() || cols[..design.len()] != design[..] {
        return None;
    }
    let first_result = cols.iter().position(|c| *c == FIRST_RESULT)?;
    let rest = &cols[first_result..];
    let base = &CSV_HEADER[DESIGN_COLUMNS.len() + 1..];
    let tails = [
        base.to_string(),
        format!("{base},{THERMAL_COLUMNS}"),
        format!("{base},{CYCLE_COLUMNS_V1}"),
        format!("{base},{CYCLE_COLUMNS_V1},{THERMAL_COLUMNS}"),
        format!("{base},{CYCLE_COLUMNS}"),
        format!("{base},{CYCLE_COLUMNS},{THERMAL_COLUMNS},life_km"),
    ];
    // The longest known layout the results start with; what follows is summary paths.
    tails
        .iter()
        .map(|t| t.split(',').collect::<Vec<_>>())
        .filter(|t| rest.len() >= t.len() && rest[..t.len()] == t[..])
        .max_by_key(|t| t.len())?;
    Some(Header {
        keys: cols[design.len()..first_result]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        first_result,
        columns: cols.len(),
    })
}

/// The scene keys a sweep CSV's header says were swept besides the design (empty for a plain
/// sweep, or a header that is not a sweep's).
pub fn swept_keys(text: &str) -> Vec<String> {
    text.lines()
        .next()
        .and_then(read_header)
        .map(|h| h.keys)
        .unwrap_or_default()
}

/// One parsed row of a sweep CSV: the design, what it did, and the line as written.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvLine {
    /// The design.
    pub point: DesignPoint,
    /// The swept scene keys' values (empty for a plain sweep).
    pub values: Vec<f64>,
    /// Whether the design locked up within the operating range.
    pub engaged: bool,
    /// Input speed at the first lock-up, rpm.
    pub full_engagement_rpm: Option<f64>,
    /// The line as written (merging copies it, so a merge is byte-identical).
    pub text: String,
}

/// A sweep CSV that cannot be used. Displays as `file: line N: what`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CsvError {
    /// No header.
    #[error("{file}: empty file")]
    Empty {
        /// The file.
        file: String,
    },
    /// The first line is not a sweep header.
    #[error("{file}: line 1: expected a sweep header like `{CSV_HEADER}`, found `{found}`")]
    Header {
        /// The file.
        file: String,
        /// The line found.
        found: String,
    },
    /// A row that cannot be read.
    #[error("{file}: line {line}: {what}")]
    Row {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// A design present in more than one row or part.
    #[error("design {0} appears more than once")]
    Duplicate(String),
}

/// Parses a sweep CSV (as written by [`to_csv`]); `name` names it in errors.
pub fn parse_csv(name: &str, text: &str) -> Result<Vec<CsvLine>, CsvError> {
    let mut lines = text.lines();
    // Files written before the thermal and the later cycle columns (the shipped source grid)
    // still read.
    let header = match lines.next() {
        Some(h) => read_header(h).ok_or_else(|| CsvError::Header {
            file: name.to_string(),
            found: h.to_string(),
        })?,
        None => {
            return Err(CsvError::Empty {
                file: name.to_string(),
            });
        }
    };
    let (columns, r) = (header.columns, header.first_result);
    let mut out = Vec::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let bad = |what: String| CsvError::Row {
            file: name.to_string(),
            line: i + 2,
            what,
        };
        if f.len() != columns {
            return Err(bad(format!(
                "expected {columns} columns, found {}",
                f.len()
            )));
        }
        let num = |k: usize| {
            f[k].parse::<f64>()
                .map_err(|_| bad(format!("column {} is not a number: {:?}", k + 1, f[k])))
        };
        let engaged = match f[r + 2] {
            "true" => true,
            "false" => false,
            other => return Err(bad(format!("engaged must be true or false, not {other:?}"))),
        };
        let config = f[0].parse::<Configuration>().map_err(bad)?;
        out.push(CsvLine {
            point: DesignPoint {
                config,
                preload: num(1)?,
                mass: num(2)?,
                scale: num(3)?,
            },
            values: (4..r).map(num).collect::<Result<_, _>>()?,
            engaged,
            full_engagement_rpm: if engaged { Some(num(r + 3)?) } else { None },
            text: line.to_string(),
        });
    }
    Ok(out)
}

/// Joins shard outputs into the file one process would have written: rows sorted into canonical
/// order; a design present twice is an error, and so are parts with different columns.
pub fn merge(parts: &[(String, String)]) -> Result<String, CsvError> {
    let mut all = Vec::new();
    let header = |text: &str| {
        text.lines()
            .next()
            .unwrap_or_default()
            .trim_end()
            .to_string()
    };
    let first = parts
        .first()
        .map(|(_, t)| header(t))
        .unwrap_or_else(|| CSV_HEADER.into());
    for (name, text) in parts {
        if header(text) != first {
            return Err(CsvError::Header {
                file: name.clone(),
                found: format!("{} (the other parts have `{first}`)", header(text)),
            });
        }
        all.extend(parse_csv(name, text)?);
    }
    let keys = swept_keys(&first);
    all.sort_by(|a, b| {
        a.point.canonical_cmp(&b.point).then_with(|| {
            a.values
                .iter()
                .zip(&b.values)
                .fold(std::cmp::Ordering::Equal, |o, (x, y)| {
                    o.then(x.total_cmp(y))
                })
        })
    });
    if let Some(w) = all
        .windows(2)
        .find(|w| w[0].point == w[1].point && w[0].values == w[1].values)
    {
        let mut what = w[0].point.to_string();
        for (k, v) in keys.iter().zip(&w[0].values) {
            what += &format!(", {k} = {v}");
        }
        return Err(CsvError::Duplicate(what));
    }
    let mut s = first;
    s.push('\n');
    for l in &all {
        s += &l.text;
        s.push('\n');
    }
    Ok(s)
}
