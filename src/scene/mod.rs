//! Scene files: TOML on disk → `raw::RawScene` → validated [`Scenario`] in SI units.
//!
//! Every key carries its unit in its name (`_mm`, `_deg`, `_rpm`, `_n`, `_kg`, `_s`, ...). The
//! defaults are those of physics.md; a scene may omit any table whose defaults suit it.
//! `--set key.path=value` overrides edit the parsed TOML before validation, so they are checked
//! exactly like the file.

mod clutch;
pub mod cycle;
mod drive;
mod options;
mod raw;
pub mod schema;
mod spans;
mod thermal;

use std::path::{Path, PathBuf};

use crate::design::DesignPoint;
use crate::physics::limits::Limit;
use crate::physics::{Clutch, ClutchError};
use crate::sim::{FrameRate, SimOptions, System};
use crate::units::fmt_num;
pub use drive::Inertia;
use raw::RawScene;
use spans::{Spans, join};

/// A scene that cannot be used. Displays as `file:line: key = value: what is allowed`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.render())]
pub struct SceneError {
    /// The scene file.
    pub file: PathBuf,
    /// The dotted key, if one is to blame.
    pub key: Option<String>,
    /// 1-based line in the file, if known.
    pub line: Option<usize>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl SceneError {
    fn render(&self) -> String {
        let mut s = self.file.display().to_string();
        if let Some(line) = self.line {
            s += &format!(":{line}");
        }
        s += ": ";
        if let Some(key) = &self.key {
            s += &format!("{key}: ");
        }
        s + &self.message
    }
}

/// Recording options that only the visualization uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordSettings {
    /// Frame sampling.
    pub frames: FrameRate,
    /// Factor by which the shoes' swing is exaggerated in the 3D view (labelled there).
    pub swing_exaggeration: f64,
    /// Whether the 3D clutch is drawn in the rotating shoe carrier's frame (the drum turns at
    /// the slip angle; readable at any frame rate) or in the ground frame (both turn at their
    /// shafts' angles; aliases at high speed).
    pub carrier_frame: bool,
}

impl Default for RecordSettings {
    /// 100 frames/s, ±50 ms windows at 2 kHz around events, the shoes' swing ×20, the view
    /// from the rotating shoe carrier.
    fn default() -> Self {
        RecordSettings {
            frames: FrameRate::default(),
            swing_exaggeration: 20.0,
            carrier_frame: true,
        }
    }
}

impl RecordSettings {
    /// A drive cycle's defaults: 600 s with dozens of events stays a comfortable file at
    /// 10 frames/s between events and 500 Hz in the ±50 ms windows around them.
    pub fn cycle() -> Self {
        RecordSettings {
            frames: FrameRate {
                rate_hz: 10.0,
                event_window_s: 0.05,
                event_rate_hz: 500.0,
            },
            ..RecordSettings::default()
        }
    }
}

/// A validated scene: SI units, every invariant checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Title.
    pub name: String,
    /// The file's text (as written, before `--set` overrides).
    pub source: String,
    /// The `--set` overrides applied, as given.
    pub overrides: Vec<String>,
    /// Whether the scene fixes the spring rate (otherwise it follows the preload).
    pub spring_rate_fixed: bool,
    /// Where the shafts' inertias come from (a design of the scene derives them again).
    pub inertia: Inertia,
    /// The physical system.
    pub system: System,
    /// Numerical options.
    pub sim: SimOptions,
    /// Recording options.
    pub record: RecordSettings,
    /// The tables that come from defaults, in words ("gearbox: Table 1 defaults ...").
    pub defaults: Vec<String>,
    /// What looks like a mistake but is valid: keys changed without the keys they go with.
    pub warnings: Vec<String>,
}

impl Scenario {
    /// Reads and validates a scene file, with `--set` overrides (`key.path=value`).
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scenario, SceneError> {
        let source = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: path.to_owned(),
            key: None,
            line: None,
            message: format!("cannot read the scene file: {e}"),
        })?;
        Self::parse(path, &source, overrides)
    }

    /// Validates scene text; `path` names it in messages.
    ///
    /// The `--set` overrides are applied to the parsed table first, and the result is checked
    /// like the file: every key against the schema of its table ([`schema`]), then every value
    /// against its range. An error names the file's line from the parser's spans, or says the
    /// value came from `--set`.
    pub fn parse(path: &Path, source: &str, overrides: &[String]) -> Result<Scenario, SceneError> {
        let mut table: toml::Table = toml::from_str(source).map_err(|e| SceneError {
            file: path.to_owned(),
            key: None,
            line: e.span().map(|s| spans::line_of(source, s.start)),
            message: format!("invalid TOML: {}", e.message()),
        })?;
        let set_keys: Vec<&str> = overrides
            .iter()
            .filter_map(|o| o.split_once('=').map(|(k, _)| k.trim()))
            .collect();
        for o in overrides {
            apply_override(&mut table, o).map_err(|m| {
                let key = o.split_once('=').map_or(o.as_str(), |(k, _)| k.trim());
                SceneError {
                    file: path.to_owned(),
                    key: Some(key.to_string()),
                    line: None,
                    message: format!("{m} (set with --set)"),
                }
            })?;
        }
        let ck = Checker {
            path,
            source,
            spans: Spans::of(source),
            set_keys: &set_keys,
        };
        schema::check(&table, RawScene::KEYS, "").map_err(|v| {
            let message = match allowed_for(&v.key) {
                Some(allowed) => format!("{}: allowed {allowed}", v.message),
                None => v.message,
            };
            ck.error_at(&v.key, message)
        })?;
        // The schema admits only what the raw structs read, so this conversion fails only on
        // what the schema does not see (a number too large for its type, say).
        let raw: RawScene = toml::Value::Table(table.clone())
            .try_into()
            .map_err(|e: toml::de::Error| ck.error_at("", e.message().to_string()))?;
        let mut scenario = validate(raw, &ck, overrides)?;
        scenario.defaults = defaulted_tables(&table, &scenario);
        scenario.warnings = coupled_geometry_warnings(&table, &ck);
        scenario
            .warnings
            .extend(spring_arm_warning(&table, &ck, &scenario.system.clutch));
        if let crate::physics::Drive::Cycle(c) = &scenario.system.drive {
            scenario.warnings.extend(cycle::trace_warnings(&c.trace));
        }
        Ok(scenario)
    }

    /// The system of this scene with another design point. The spring rate follows the preload
    /// (k = F_pre/δ0) unless the scene fixes it.
    ///
    /// Inertias derived from the vehicle follow the design: its shoes' mass and which shaft
    /// carries them.
    pub fn with_design(&self, point: &DesignPoint) -> Result<System, ClutchError> {
        let mut p = self.system.clutch.params().clone();
        point.apply(&mut p, self.spring_rate_fixed);
        let clutch = Clutch::new(p)?;
        let mut gearbox = self.system.gearbox;
        self.inertia.apply(&mut gearbox, &clutch, point.config);
        Ok(System {
            clutch,
            config: point.config,
            gearbox,
            ..self.system.clone()
        })
    }

    /// The scene's title with the `--set` overrides, as headers show it: "Paper case,
    /// Configuration B, with gearbox.configuration=A".
    pub fn title(&self) -> String {
        if self.overrides.is_empty() {
            self.name.clone()
        } else {
            format!("{}, with {}", self.name, self.overrides.join(", "))
        }
    }

    /// The scene's own design.
    pub fn design(&self) -> DesignPoint {
        DesignPoint::of(self.system.clutch.params(), self.system.config)
    }
}

/// Parses `a.b.c=value` and writes the value into the table. The value is TOML (`0.2`, `"B"`,
/// `true`, `[1, 2]`); a bare word that is not TOML is taken as a string.
fn apply_override(table: &mut toml::Table, spec: &str) -> Result<(), String> {
    let (key, value) = spec
        .split_once('=')
        .ok_or_else(|| "expected key.path=value".to_string())?;
    let value_text = value.trim();
    if value_text.is_empty() {
        return Err(format!("no value: give one, e.g. {}=0.12", key.trim()));
    }
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value_text}")) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(value_text.into())),
        Err(_) => toml::Value::String(value_text.into()),
    };
    let parts: Vec<&str> = key.trim().split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("bad key path {key:?}"));
    }
    let mut cur = table;
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        if last {
            cur.insert((*part).to_string(), value);
            return Ok(());
        }
        let entry = cur
            .entry((*part).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            toml::Value::Array(items) => {
                // load.phases.0.duration_s: index into an array of tables.
                let idx: usize = parts[i + 1]
                    .parse()
                    .map_err(|_| format!("{part} is an array: give an index, e.g. {part}.0"))?;
                let len = items.len();
                let item = items
                    .get_mut(idx)
                    .ok_or_else(|| format!("{part} has {len} entries, no index {idx}"))?;
                let toml::Value::Table(t) = item else {
                    return Err(format!("{part}.{idx} is not a table"));
                };
                if i + 2 == parts.len() {
                    return Err("cannot replace a whole array entry".into());
                }
                return set_path(t, &parts[i + 2..], value);
            }
            _ => return Err(format!("{part} is a value, not a table")),
        };
    }
    Ok(())
}

fn set_path(table: &mut toml::Table, parts: &[&str], value: toml::Value) -> Result<(), String> {
    match parts {
        [last] => {
            table.insert((*last).to_string(), value);
            Ok(())
        }
        [first, rest @ ..] => match table
            .entry((*first).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        {
            toml::Value::Table(t) => set_path(t, rest, value),
            _ => Err(format!("{first} is a value, not a table")),
        },
        [] => Err("empty key".into()),
    }
}

/// The range of a key whose rule is a plain [`limits::Limit`], to say with a type error.
fn allowed_for(dotted: &str) -> Option<String> {
    use crate::physics::limits;
    let limit = match dotted.strip_prefix("clutch.")? {
        "shoes" => return Some("an integer from 2 to 12".into()),
        "shoe_mass_kg" => limits::SHOE_MASS_KG,
        "spring_preload_n" => limits::SPRING_PRELOAD_N,
        "spring_rate_n_per_mm" => limits::SPRING_RATE_N_PER_MM,
        "geo_scale" => limits::GEO_SCALE,
        "mu_dynamic" => limits::MU_DYNAMIC,
        _ => return None,
    };
    Some(limit.allowed())
}

/// Maps a table and key to the scene file's line, and a rule's failure to a [`SceneError`].
pub(super) struct Checker<'a> {
    path: &'a Path,
    source: &'a str,
    spans: Spans,
    set_keys: &'a [&'a str],
}

impl Checker<'_> {
    fn dotted(table: &str, key: &str) -> String {
        join(table, key)
    }

    /// The scene file's path (relative files in it are found beside it).
    pub(super) fn scene_path(&self) -> &Path {
        self.path
    }

    /// Whether `table.key` was set with `--set`.
    pub(super) fn set_on_cli(&self, dotted: &str) -> bool {
        self.set_keys.contains(&dotted)
    }

    /// Whether `table.key` is written in the file.
    pub(super) fn in_file(&self, table: &str, key: &str) -> bool {
        self.spans.line(&Self::dotted(table, key)).is_some()
    }

    /// The error for `table.key`: on the key's line (or its table's header) unless the value
    /// came from `--set`, which the message then says.
    pub(super) fn error(&self, table: &str, key: &str, message: String) -> SceneError {
        self.error_at(&Self::dotted(table, key), message)
    }

    /// [`Checker::error`] for a dotted key (empty: the whole file).
    pub(super) fn error_at(&self, dotted: &str, message: String) -> SceneError {
        let from_cli = self.set_on_cli(dotted);
        let (line, message) = if from_cli {
            (None, format!("{message} (set with --set)"))
        } else {
            (self.spans.line_or_table(dotted), message)
        };
        SceneError {
            file: self.path.to_owned(),
            key: (!dotted.is_empty()).then(|| dotted.to_string()),
            line,
            message,
        }
    }

    /// The value of a key a table must have, or the error on the table that lacks it.
    pub(super) fn required<T>(
        &self,
        table: &str,
        key: &str,
        v: Option<T>,
    ) -> Result<T, SceneError> {
        v.ok_or_else(|| self.error_at(table, format!("needs the key `{key}`")))
    }

    /// "V is out of range: allowed ALLOWED", V printed as a person typed it.
    pub(super) fn out_of_range(&self, value: f64, allowed: &str) -> String {
        format!("{} is out of range: allowed {allowed}", fmt_num(value))
    }

    /// Checks a final value (given or default) of `table.key` against its range (`limit`'s
    /// key is the key).
    pub(super) fn limit(&self, table: &str, limit: Limit, v: f64) -> Result<f64, SceneError> {
        limit
            .check(v)
            .map_err(|e| self.error(table, e.key, self.out_of_range(e.value, &e.allowed)))
    }

    /// Checks a value the scene gives, if it gives one (the defaults are the constructors').
    pub(super) fn given(
        &self,
        table: &str,
        limit: Limit,
        v: Option<f64>,
    ) -> Result<Option<f64>, SceneError> {
        v.map(|v| self.limit(table, limit, v)).transpose()
    }

    /// Maps an error of [`Clutch::new`] to the key it concerns. For a rule between keys, the
    /// key the user changed is blamed: one set with `--set`, else one written in the file.
    pub(super) fn clutch_error(&self, e: ClutchError) -> SceneError {
        let table_key = |name: &str| match name.split_once('.') {
            Some((sub, k)) => (format!("clutch.{sub}"), k.to_string()),
            None => ("clutch".to_string(), name.to_string()),
        };
        match e {
            ClutchError::OutOfRange {
                name,
                value,
                allowed,
            } => {
                let (table, key) = table_key(name);
                self.error(&table, &key, self.out_of_range(value, &allowed))
            }
            ClutchError::Relation { bounds } => {
                let pick = bounds
                    .iter()
                    .find(|(name, ..)| {
                        let (t, k) = table_key(name);
                        self.set_on_cli(&Self::dotted(&t, &k))
                    })
                    .or_else(|| {
                        bounds.iter().find(|(name, ..)| {
                            let (t, k) = table_key(name);
                            self.in_file(&t, &k)
                        })
                    })
                    .or(bounds.first());
                match pick {
                    Some((name, value, allowed)) => {
                        let (table, key) = table_key(name);
                        self.error(&table, &key, self.out_of_range(*value, allowed))
                    }
                    None => self.error_at("clutch", "parameters that do not fit together".into()),
                }
            }
            other => SceneError {
                key: Some("clutch".into()),
                line: self.spans.line("clutch"),
                ..self.error_at("clutch", other.to_string())
            },
        }
    }
}

fn validate(raw: RawScene, ck: &Checker, overrides: &[String]) -> Result<Scenario, SceneError> {
    let clutch = clutch::clutch(&raw.clutch, ck)?;
    let thermal = thermal::thermal(&raw.thermal, &raw.wear, &clutch, ck)?;
    let d = drive::drive(&raw.gearbox, raw.load.as_ref(), &clutch, ck)?;
    let cycle = matches!(d.drive, crate::physics::Drive::Cycle(_));
    let sim = options::sim(&raw.sim, d.duration, ck, cycle)?;
    let record = options::record(&raw.record, cycle, ck)?;
    let name = raw.name.unwrap_or_else(|| {
        ck.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    });
    Ok(Scenario {
        name,
        source: ck.source.to_string(),
        overrides: overrides.to_vec(),
        spring_rate_fixed: raw.clutch.spring_rate_n_per_mm.is_some(),
        inertia: d.inertia,
        system: System {
            clutch,
            config: d.config,
            gearbox: d.gearbox,
            drive: d.drive,
            thermal: Some(thermal),
        },
        sim: SimOptions {
            frames: record.frames,
            ..sim
        },
        record,
        defaults: Vec::new(),
        warnings: Vec::new(),
    })
}

/// Which whole tables the scene leaves to the defaults, said so a person notices.
fn defaulted_tables(table: &toml::Table, s: &Scenario) -> Vec<String> {
    let has = |k: &str| table.contains_key(k);
    let mut out = Vec::new();
    if !has("clutch") {
        out.push("clutch: the source's clutch (m = 0.1 kg, F_pre = 100 N, 72.5 mm drum)".into());
    }
    if !has("gearbox") {
        let g = &s.system.gearbox;
        out.push(match s.system.drive {
            crate::physics::Drive::Phases(_) => format!(
                "gearbox: Table 1 defaults (n1 = {}, n2 = {}, I1 = I2 = {} kg·m², configuration A)",
                fmt_num(g.first_ratio),
                fmt_num(g.second_ratio),
                fmt_num(g.input_inertia)
            ),
            _ => format!(
                "gearbox: the scooter's (n1 = {}, n2 = {}, the inertias from the vehicle, configuration A)",
                fmt_num(g.first_ratio),
                fmt_num(g.second_ratio),
            ),
        });
    }
    if !has("load") {
        out.push(
            "load: the paper's phases (80 N·m against 30 N·m for 8 s, then braking with 250 N·m for 8 s)"
                .into(),
        );
    }
    out
}

/// Keys of the clutch's geometry that go together: changing the first alone keeps the others
/// at the source's values, drawn for a 72.5 mm drum.
pub const COUPLED_KEYS: [(&str, &[&str]); 3] = [
    (
        "drum_radius_mm",
        &[
            "pin_radius_mm",
            "body_clearance_mm",
            "lining_start_deg",
            "lining_end_deg",
            "linkage",
        ],
    ),
    (
        "pin_radius_mm",
        &[
            "drum_radius_mm",
            "shoe_cm_radius_mm",
            "centrifugal_arm_mm",
            "spring_arm_own_mm",
            "linkage",
        ],
    ),
    ("shoes", &["lining_start_deg", "lining_end_deg", "linkage"]),
];

/// A scene's own linkage with spring arms that do not fit it. The linkage fixes the spring's
/// line, so its arm by virtual work, dL/dφ at rest, is r_s1 − r_s2 (49.768 mm for the source's
/// linkage and arms); the moments use the arms as given, which do not follow a changed linkage.
fn spring_arm_warning(
    table: &toml::Table,
    ck: &Checker,
    clutch: &crate::physics::Clutch,
) -> Option<String> {
    let given = table
        .get("clutch")
        .and_then(|c| c.as_table())
        .is_some_and(|c| c.contains_key("linkage"));
    let linkage = clutch.linkage().filter(|_| given)?;
    let p = clutch.params();
    let arms = (p.spring_arm_own - p.spring_arm_neighbour) * p.geo_scale;
    let rate = linkage.stretch_rate(0.0);
    if (rate - arms).abs() <= 0.01 * rate.abs() {
        return None;
    }
    let at = match ck.spans.line("clutch.linkage") {
        Some(l) => format!("{}:{l}", ck.path.display()),
        None => format!("{} (--set)", ck.path.display()),
    };
    let remedy = if p.geo_scale != 1.0 && !p.corrections.scaled_linkage {
        "geo_scale scales the arms but not the linkage: [clutch.corrections] scaled_linkage = true scales both"
    } else {
        "give arms whose difference is its dL/dφ"
    };
    Some(format!(
        "{at}: [clutch.linkage] stretches the spring by dL/dφ = {:.3} mm per radian at rest, but spring_arm_own_mm − spring_arm_neighbour_mm gives {:.3} mm (at geo_scale {}): the spring's moment uses the arms, which do not follow the linkage; {remedy}",
        crate::units::m_to_mm(rate),
        crate::units::m_to_mm(arms),
        crate::units::fmt_num(p.geo_scale)
    ))
}

fn coupled_geometry_warnings(table: &toml::Table, ck: &Checker) -> Vec<String> {
    let Some(clutch) = table.get("clutch").and_then(|c| c.as_table()) else {
        return Vec::new();
    };
    let given = |k: &str| {
        clutch.contains_key(k)
            || (k == "linkage" && clutch.contains_key("spring_extension_at_contact_mm"))
    };
    COUPLED_KEYS
        .iter()
        .filter(|(key, _)| given(key))
        .filter_map(|(key, deps)| {
            let missing: Vec<&str> = deps.iter().copied().filter(|d| !given(d)).collect();
            if missing.is_empty() {
                return None;
            }
            let at = match ck.spans.line(&format!("clutch.{key}")) {
                Some(l) => format!("{}:{l}", ck.path.display()),
                None => format!("{} (--set)", ck.path.display()),
            };
            Some(format!(
                "{at}: clutch.{key} is given but {} keep the source's values (drawn for its 72.5 mm drum); give them too, or scale the whole clutch with geo_scale",
                missing
                    .iter()
                    .map(|m| if *m == "linkage" { "[clutch.linkage]".to_string() } else { m.to_string() })
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
        .collect()
}

#[cfg(test)]
mod tests;
