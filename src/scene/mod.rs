//! Scene files: TOML on disk → [`raw::RawScene`] → validated [`Scenario`] in SI units.
//!
//! Every key carries its unit in its name (`_mm`, `_deg`, `_rpm`, `_n`, `_kg`, `_s`, ...). The
//! defaults are those of physics.md; a scene may omit any table whose defaults suit it.
//! `--set key.path=value` overrides edit the parsed TOML before validation, so they are checked
//! exactly like the file.

pub mod raw;

use std::path::{Path, PathBuf};

use crate::physics::clutch::SpringExtension;
use crate::physics::load::VehicleInertia;
use crate::physics::{
    Clutch, ClutchError, ClutchParams, Configuration, Drive, Gearbox, Linkage, MotorMap, Scooter,
    TorquePhase,
};
use crate::sim::integrator::Tolerances;
use crate::sim::{FrameRate, SimOptions, System};
use crate::units::{deg_to_rad, mm_to_m, n_per_mm_to_n_per_m, rpm_to_rad_s};
use raw::{RawLoad, RawScene};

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

/// A validated scene: SI units, every invariant checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Title.
    pub name: String,
    /// Free text from the file.
    pub description: String,
    /// Where it came from.
    pub path: PathBuf,
    /// The file's text (as written, before `--set` overrides).
    pub source: String,
    /// The `--set` overrides applied, as given.
    pub overrides: Vec<String>,
    /// Whether the scene fixes the spring rate (otherwise it follows the preload).
    pub spring_rate_fixed: bool,
    /// The physical system.
    pub system: System,
    /// Numerical options.
    pub sim: SimOptions,
    /// Recording options.
    pub record: RecordSettings,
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
    pub fn parse(path: &Path, source: &str, overrides: &[String]) -> Result<Scenario, SceneError> {
        let err = |key: Option<String>, line: Option<usize>, message: String| SceneError {
            file: path.to_owned(),
            key,
            line,
            message,
        };
        let mut table: toml::Table = toml::from_str(source).map_err(|e| {
            let line = e.span().map(|s| line_of(source, s.start));
            err(None, line, format!("invalid TOML: {}", e.message()))
        })?;
        for o in overrides {
            apply_override(&mut table, o)
                .map_err(|m| err(Some(o.clone()), None, format!("--set: {m}")))?;
        }
        let raw: RawScene =
            toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| {
                    let message = with_suggestion(e.message());
                    let key = unknown_key(e.message());
                    let line = key.as_deref().and_then(|k| find_key_line(source, None, k));
                    err(None, line, message)
                })?;
        let set_keys: Vec<&str> = overrides
            .iter()
            .filter_map(|o| o.split_once('=').map(|(k, _)| k.trim()))
            .collect();
        validate(raw, path, source, &set_keys, overrides)
    }

    /// The system of this scene with another design point: nominal preload (N), shoe mass (kg),
    /// geometry scale and configuration. The spring rate follows the preload (k = F_pre/δ0)
    /// unless the scene fixes it.
    pub fn with_design(
        &self,
        preload_n: f64,
        mass_kg: f64,
        geo_scale: f64,
        config: Configuration,
    ) -> Result<System, ClutchError> {
        let mut p = self.system.clutch.params().clone();
        p.spring_preload = preload_n;
        p.shoe_mass = mass_kg;
        p.geo_scale = geo_scale;
        if !self.spring_rate_fixed {
            p.spring_rate = None;
        }
        Ok(System {
            clutch: Clutch::new(p)?,
            config,
            ..self.system.clone()
        })
    }
}

/// Parses `a.b.c=value` and writes the value into the table. The value is TOML (`0.2`, `"B"`,
/// `true`, `[1, 2]`); a bare word that is not TOML is taken as a string.
fn apply_override(table: &mut toml::Table, spec: &str) -> Result<(), String> {
    let (key, value) = spec
        .split_once('=')
        .ok_or_else(|| "expected key.path=value".to_string())?;
    let value_text = value.trim();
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

fn line_of(source: &str, offset: usize) -> usize {
    source[..offset.min(source.len())].matches('\n').count() + 1
}

/// The line of `key = ...`, inside `[table]` if given (a heuristic: scene files are flat).
fn find_key_line(source: &str, table: Option<&str>, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (i, line) in source.lines().enumerate() {
        let l = line.trim();
        if let Some(h) = l.strip_prefix('[') {
            current = h
                .trim_start_matches('[')
                .trim_end_matches(']')
                .trim()
                .to_string();
            continue;
        }
        let Some((k, _)) = l.split_once('=') else {
            continue;
        };
        if k.trim() == key && table.is_none_or(|t| t == current) {
            return Some(i + 1);
        }
    }
    None
}

fn unknown_key(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    Some(rest.split('`').next()?.to_string())
}

/// Adds "did you mean `x`?" to serde's unknown-field message.
fn with_suggestion(message: &str) -> String {
    let Some(bad) = unknown_key(message) else {
        return message.to_string();
    };
    let expected: Vec<&str> = message
        .split_once("expected")
        .map(|(_, list)| list.split('`').skip(1).step_by(2).collect())
        .unwrap_or_default();
    let best = expected
        .iter()
        .map(|c| (edit_distance(&bad, c), *c))
        .min()
        .filter(|(d, c)| *d <= 3.max(c.len() / 3));
    match best {
        Some((_, c)) => format!("{message} (did you mean `{c}`?)"),
        None => message.to_string(),
    }
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            cur.push(
                (prev[j] + usize::from(ca != *cb))
                    .min(prev[j + 1] + 1)
                    .min(cur[j] + 1),
            );
        }
        prev = cur;
    }
    prev[b.len()]
}

struct Checker<'a> {
    path: &'a Path,
    source: &'a str,
    set_keys: &'a [&'a str],
}

impl Checker<'_> {
    fn error(&self, table: &str, key: &str, message: String) -> SceneError {
        let dotted = if table.is_empty() {
            key.to_string()
        } else {
            format!("{table}.{key}")
        };
        let from_cli = self.set_keys.contains(&dotted.as_str());
        let line = if from_cli {
            None
        } else {
            find_key_line(self.source, (!table.is_empty()).then_some(table), key)
        };
        let message = if from_cli {
            format!("{message} (set with --set)")
        } else {
            message
        };
        SceneError {
            file: self.path.to_owned(),
            key: Some(dotted),
            line,
            message,
        }
    }

    /// A value with a default, checked against a range.
    fn num(
        &self,
        table: &str,
        key: &str,
        value: Option<f64>,
        default: f64,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<f64, SceneError> {
        let v = value.unwrap_or(default);
        if v.is_finite() && ok(v) {
            Ok(v)
        } else {
            Err(self.error(
                table,
                key,
                format!("{v} is out of range: allowed {allowed}"),
            ))
        }
    }
}

fn validate(
    raw: RawScene,
    path: &Path,
    source: &str,
    set_keys: &[&str],
    overrides: &[String],
) -> Result<Scenario, SceneError> {
    let ck = Checker {
        path,
        source,
        set_keys,
    };
    let pos = |x: f64| x > 0.0;
    let nonneg = |x: f64| x >= 0.0;
    let d = ClutchParams::paper();
    let c = &raw.clutch;
    let t = "clutch";
    let shoes = c.shoes.unwrap_or(3);
    if !(2..=12).contains(&shoes) {
        return Err(ck.error(
            t,
            "shoes",
            format!("{shoes} is out of range: allowed an integer from 2 to 12"),
        ));
    }
    let link = c.linkage.clone().unwrap_or_default();
    let dl = Linkage::paper();
    let lt = "clutch.linkage";
    if c.spring_extension_at_contact_mm.is_some() && c.linkage.is_some() {
        return Err(ck.error(
            t,
            "spring_extension_at_contact_mm",
            "replaces the linkage: give it or a [clutch.linkage] table, not both".into(),
        ));
    }
    let spring_extension = match c.spring_extension_at_contact_mm {
        Some(ext) => SpringExtension::AtContact(mm_to_m(ck.num(
            t,
            "spring_extension_at_contact_mm",
            Some(ext),
            0.0,
            nonneg,
            ">= 0",
        )?)),
        None => SpringExtension::Linkage(Linkage {
            own_anchor: mm_to_m(ck.num(
                lt,
                "own_anchor_mm",
                link.own_anchor_mm,
                dl.own_anchor * 1e3,
                pos,
                "> 0",
            )?),
            neighbour_anchor: mm_to_m(ck.num(
                lt,
                "neighbour_anchor_mm",
                link.neighbour_anchor_mm,
                dl.neighbour_anchor * 1e3,
                pos,
                "> 0",
            )?),
            pin_to_neighbour_anchor: mm_to_m(ck.num(
                lt,
                "pin_to_neighbour_anchor_mm",
                link.pin_to_neighbour_anchor_mm,
                dl.pin_to_neighbour_anchor * 1e3,
                pos,
                "> 0",
            )?),
            rest_length: mm_to_m(ck.num(
                lt,
                "rest_length_mm",
                link.rest_length_mm,
                dl.rest_length * 1e3,
                pos,
                "> 0",
            )?),
        }),
    };
    let mu_dynamic = ck.num(
        t,
        "mu_dynamic",
        c.mu_dynamic,
        d.mu_dynamic,
        |x| x > 0.0 && x <= 2.0,
        "0 < mu_dynamic <= 2",
    )?;
    let mu_static = ck.num(
        t,
        "mu_static",
        c.mu_static,
        d.mu_static,
        |x| x >= mu_dynamic && x <= 2.0,
        "mu_dynamic <= mu_static <= 2",
    )?;
    let start = ck.num(
        t,
        "lining_start_deg",
        c.lining_start_deg,
        33.0,
        |x| (0.0..180.0).contains(&x),
        "0 <= lining_start_deg < 180",
    )?;
    let end = ck.num(
        t,
        "lining_end_deg",
        c.lining_end_deg,
        93.0,
        |x| x > start && x <= 180.0,
        "lining_start_deg < lining_end_deg <= 180",
    )?;
    let params = ClutchParams {
        shoes: shoes as u32,
        shoe_mass: ck.num(
            t,
            "shoe_mass_kg",
            c.shoe_mass_kg,
            d.shoe_mass,
            |x| x > 0.0 && x <= 10.0,
            "0 < shoe_mass_kg <= 10",
        )?,
        lining_width: mm_to_m(ck.num(t, "lining_width_mm", c.lining_width_mm, 23.0, pos, "> 0")?),
        lining_start: deg_to_rad(start),
        lining_end: deg_to_rad(end),
        pin_radius: mm_to_m(ck.num(t, "pin_radius_mm", c.pin_radius_mm, 46.0, pos, "> 0")?),
        shoe_cm_radius: mm_to_m(ck.num(
            t,
            "shoe_cm_radius_mm",
            c.shoe_cm_radius_mm,
            46.696,
            pos,
            "> 0",
        )?),
        centrifugal_arm: mm_to_m(ck.num(
            t,
            "centrifugal_arm_mm",
            c.centrifugal_arm_mm,
            39.516,
            pos,
            "> 0",
        )?),
        spring_arm_own: mm_to_m(ck.num(
            t,
            "spring_arm_own_mm",
            c.spring_arm_own_mm,
            50.655,
            nonneg,
            ">= 0",
        )?),
        spring_arm_neighbour: mm_to_m(ck.num(
            t,
            "spring_arm_neighbour_mm",
            c.spring_arm_neighbour_mm,
            0.887,
            nonneg,
            ">= 0",
        )?),
        rubber_block_force: ck.num(
            t,
            "rubber_block_force_n",
            c.rubber_block_force_n,
            d.rubber_block_force,
            nonneg,
            ">= 0",
        )?,
        rubber_block_arm: mm_to_m(ck.num(
            t,
            "rubber_block_arm_mm",
            c.rubber_block_arm_mm,
            55.0,
            nonneg,
            ">= 0",
        )?),
        drum_radius: mm_to_m(ck.num(t, "drum_radius_mm", c.drum_radius_mm, 72.5, pos, "> 0")?),
        mu_static,
        mu_dynamic,
        spring_preload: ck.num(
            t,
            "spring_preload_n",
            c.spring_preload_n,
            d.spring_preload,
            |x| (0.0..=1e5).contains(&x),
            "0 to 100000",
        )?,
        spring_rate: c
            .spring_rate_n_per_mm
            .map(|k| {
                ck.num(
                    t,
                    "spring_rate_n_per_mm",
                    Some(k),
                    0.0,
                    |x| (0.0..=1e5).contains(&x),
                    "0 to 100000",
                )
            })
            .transpose()?
            .map(n_per_mm_to_n_per_m),
        spring_pre_extension: mm_to_m(ck.num(
            t,
            "spring_pre_extension_mm",
            c.spring_pre_extension_mm,
            4.5,
            pos,
            "> 0",
        )?),
        body_clearance: mm_to_m(ck.num(
            t,
            "body_clearance_mm",
            c.body_clearance_mm,
            4.5,
            pos,
            "> 0",
        )?),
        lining_gap: mm_to_m(ck.num(t, "lining_gap_mm", c.lining_gap_mm, 0.5, nonneg, ">= 0")?),
        geo_scale: ck.num(
            t,
            "geo_scale",
            c.geo_scale,
            1.0,
            |x| (0.5..=2.0).contains(&x),
            "0.5 to 2",
        )?,
        spring_extension,
        corrections: c.corrections.unwrap_or_default(),
    };
    let clutch = Clutch::new(params).map_err(|e| match &e {
        ClutchError::OutOfRange {
            name,
            value,
            allowed,
        } => {
            let (table, key) = match name.split_once('.') {
                Some((sub, k)) => (format!("clutch.{sub}"), k.to_string()),
                None => ("clutch".to_string(), name.to_string()),
            };
            ck.error(
                &table,
                &key,
                format!("{value} is out of range: allowed {allowed}"),
            )
        }
        _ => SceneError {
            file: path.to_owned(),
            key: Some("clutch".into()),
            line: None,
            message: e.to_string(),
        },
    })?;

    // Gearbox and load.
    let g = &raw.gearbox;
    let gt = "gearbox";
    let config: Configuration = match &g.configuration {
        None => Configuration::A,
        Some(s) => s
            .parse()
            .map_err(|m: String| ck.error(gt, "configuration", m))?,
    };
    let scooter = matches!(raw.load, Some(RawLoad::Scooter(_)));
    let paper = Gearbox::paper();
    let (n1_default, n2_default) = if scooter {
        (9.0, 5.0)
    } else {
        (paper.first_ratio, paper.second_ratio)
    };
    let first_ratio = ck.num(
        gt,
        "first_ratio",
        g.first_ratio,
        n1_default,
        |x| x > 0.0 && x <= 100.0,
        "0 < first_ratio <= 100",
    )?;
    let second_ratio = ck.num(
        gt,
        "second_ratio",
        g.second_ratio,
        n2_default,
        |x| x > 0.0 && x < first_ratio,
        "0 < second_ratio < first_ratio (second gear is the faster one)",
    )?;

    let lo = "load";
    let (drive, default_inertia, default_duration) = match raw.load {
        None => {
            let phases = paper_phases();
            (Drive::Phases(phases), paper.input_inertia, 16.0)
        }
        Some(RawLoad::Phases { phases }) => {
            if phases.is_empty() {
                return Err(ck.error(
                    lo,
                    "phases",
                    "needs at least one [[load.phases]] entry".into(),
                ));
            }
            let mut start = 0.0;
            let mut out = Vec::new();
            for (i, p) in phases.iter().enumerate() {
                let table = format!("load.phases.{i}");
                let dur = ck.num(&table, "duration_s", Some(p.duration_s), 0.0, pos, "> 0")?;
                let input_torque = ck.num(
                    &table,
                    "input_torque_nm",
                    Some(p.input_torque_nm),
                    0.0,
                    |x| x.abs() <= 1e5,
                    "-100000 to 100000",
                )?;
                let load_torque = ck.num(
                    &table,
                    "load_torque_nm",
                    Some(p.load_torque_nm),
                    0.0,
                    |x| (0.0..=1e5).contains(&x),
                    "0 to 100000 (a load resists)",
                )?;
                out.push(TorquePhase {
                    start,
                    input_torque,
                    load_torque,
                });
                start += dur;
            }
            (Drive::Phases(out), paper.input_inertia, start)
        }
        Some(RawLoad::Scooter(sc)) => {
            let raw::RawScooter {
                motor_speed_step_rpm,
                motor_torque_nm,
                air_density_kg_m3,
                drag_area_m2,
                rolling_coefficient,
                vehicle_mass_kg,
                grade_deg,
                gravity_m_s2,
                rear_wheel_radius_mm,
                front_wheel_radius_mm,
                input_shaft_inertia_kg_m2,
                motor_inertia_kg_m2,
                rear_wheel_inertia_kg_m2,
                front_wheel_inertia_kg_m2,
            } = *sc;
            let s = Scooter::paper();
            let step = ck.num(
                lo,
                "motor_speed_step_rpm",
                motor_speed_step_rpm,
                100.0,
                pos,
                "> 0",
            )?;
            let torque = motor_torque_nm.unwrap_or_else(|| MotorMap::scooter().torque);
            if torque.len() < 2 || torque.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(ck.error(
                    lo,
                    "motor_torque_nm",
                    "needs at least 2 finite, non-negative torques".into(),
                ));
            }
            let mass = ck.num(
                lo,
                "vehicle_mass_kg",
                vehicle_mass_kg,
                s.vehicle_mass,
                pos,
                "> 0",
            )?;
            let rear = mm_to_m(ck.num(
                lo,
                "rear_wheel_radius_mm",
                rear_wheel_radius_mm,
                236.4,
                pos,
                "> 0",
            )?);
            let front = mm_to_m(ck.num(
                lo,
                "front_wheel_radius_mm",
                front_wheel_radius_mm,
                229.4,
                pos,
                "> 0",
            )?);
            let inertia = VehicleInertia {
                input_shaft: ck.num(
                    lo,
                    "input_shaft_inertia_kg_m2",
                    input_shaft_inertia_kg_m2,
                    3.413e-3,
                    nonneg,
                    ">= 0",
                )?,
                motor: ck.num(
                    lo,
                    "motor_inertia_kg_m2",
                    motor_inertia_kg_m2,
                    3e-3,
                    nonneg,
                    ">= 0",
                )?,
                rear_wheel: ck.num(
                    lo,
                    "rear_wheel_inertia_kg_m2",
                    rear_wheel_inertia_kg_m2,
                    0.2,
                    nonneg,
                    ">= 0",
                )?,
                front_wheel: ck.num(
                    lo,
                    "front_wheel_inertia_kg_m2",
                    front_wheel_inertia_kg_m2,
                    0.15,
                    nonneg,
                    ">= 0",
                )?,
                rear_radius: rear,
                front_radius: front,
                vehicle_mass: mass,
            }
            .shaft_inertia(second_ratio);
            let scooter = Scooter {
                motor: MotorMap {
                    spacing: rpm_to_rad_s(step),
                    torque,
                },
                air_density: ck.num(
                    lo,
                    "air_density_kg_m3",
                    air_density_kg_m3,
                    s.air_density,
                    nonneg,
                    ">= 0",
                )?,
                drag_area: ck.num(
                    lo,
                    "drag_area_m2",
                    drag_area_m2,
                    s.drag_area,
                    nonneg,
                    ">= 0",
                )?,
                rolling_coefficient: ck.num(
                    lo,
                    "rolling_coefficient",
                    rolling_coefficient,
                    s.rolling_coefficient,
                    |x| (0.0..=1.0).contains(&x),
                    "0 to 1",
                )?,
                vehicle_mass: mass,
                grade: deg_to_rad(ck.num(
                    lo,
                    "grade_deg",
                    grade_deg,
                    0.0,
                    |x| x.abs() < 45.0,
                    "-45 < grade_deg < 45",
                )?),
                gravity: ck.num(lo, "gravity_m_s2", gravity_m_s2, s.gravity, nonneg, ">= 0")?,
                rear_wheel_radius: rear,
            };
            (Drive::Scooter(scooter), inertia, 100.0)
        }
    };
    let gearbox = Gearbox {
        first_ratio,
        second_ratio,
        input_inertia: ck.num(
            gt,
            "input_inertia_kg_m2",
            g.input_inertia_kg_m2,
            default_inertia,
            |x| x > 0.0 && x <= 1e3,
            "0 < I <= 1000",
        )?,
        driven_inertia: ck.num(
            gt,
            "driven_inertia_kg_m2",
            g.driven_inertia_kg_m2,
            default_inertia,
            |x| x > 0.0 && x <= 1e3,
            "0 < I <= 1000",
        )?,
    };

    let s = &raw.sim;
    let st = "sim";
    let duration = ck.num(
        st,
        "duration_s",
        s.duration_s,
        default_duration,
        |x| x > 0.0 && x <= 1e5,
        "0 < duration_s <= 100000",
    )?;
    let tolerances = Tolerances {
        rtol: ck.num(
            st,
            "relative_tolerance",
            s.relative_tolerance,
            1e-9,
            |x| (1e-14..=1e-3).contains(&x),
            "1e-14 to 1e-3",
        )?,
        atol: ck.num(
            st,
            "absolute_tolerance",
            s.absolute_tolerance,
            1e-9,
            |x| (1e-14..=1e-3).contains(&x),
            "1e-14 to 1e-3",
        )?,
        max_step: ck.num(st, "max_step_s", s.max_step_s, 1.0, pos, "> 0")?,
    };
    let r = &raw.record;
    let rt = "record";
    let rate_hz = ck.num(
        rt,
        "rate_hz",
        r.rate_hz,
        100.0,
        |x| x > 0.0 && x <= 1e4,
        "0 < rate_hz <= 10000",
    )?;
    let frames = FrameRate {
        rate_hz,
        event_window_s: ck.num(
            rt,
            "event_window_s",
            r.event_window_s,
            0.05,
            |x| (0.0..=10.0).contains(&x),
            "0 to 10",
        )?,
        event_rate_hz: ck.num(
            rt,
            "event_rate_hz",
            r.event_rate_hz,
            2000.0,
            |x| x >= rate_hz && x <= 1e5,
            "rate_hz to 100000",
        )?,
    };
    let record = RecordSettings {
        frames,
        swing_exaggeration: ck.num(
            rt,
            "swing_exaggeration",
            r.swing_exaggeration,
            20.0,
            |x| (1.0..=100.0).contains(&x),
            "1 to 100",
        )?,
        carrier_frame: match r.view_frame.as_deref() {
            None | Some("carrier") => true,
            Some("ground") => false,
            Some(other) => {
                return Err(ck.error(
                    rt,
                    "view_frame",
                    format!("{other:?}: allowed \"carrier\" or \"ground\""),
                ));
            }
        },
    };
    let name = raw.name.unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    });
    Ok(Scenario {
        name,
        description: raw.description.unwrap_or_default(),
        path: path.to_owned(),
        source: source.to_string(),
        overrides: overrides.to_vec(),
        spring_rate_fixed: raw.clutch.spring_rate_n_per_mm.is_some(),
        system: System {
            clutch,
            config,
            gearbox,
            drive,
        },
        sim: SimOptions {
            duration,
            tolerances,
            stop_at_full_engagement: false,
            frames,
        },
        record,
    })
}

/// The paper's constant-torque case: T_in = 80 N·m, T_out = 30 N·m for 8 s, then braking with
/// T_in = 0, T_out = 250 N·m for 8 s.
pub fn paper_phases() -> Vec<TorquePhase> {
    vec![
        TorquePhase {
            start: 0.0,
            input_torque: 80.0,
            load_torque: 30.0,
        },
        TorquePhase {
            start: 8.0,
            input_torque: 0.0,
            load_torque: 250.0,
        },
    ]
}

#[cfg(test)]
mod tests;
