//! `clutchsim sweep`, `merge` and `design`.

use anyhow::Context as _;
use std::path::PathBuf;

use clap::Args;

use super::out::outln;
use super::{Interrupted, SetArgs, UsageError, parse_values};
use crate::atomic;
use crate::physics::Configuration;
use crate::physics::limits;
use crate::study;
use crate::sweep::{self, DesignError, SweepError, Unknown};
use crate::units::fmt_num;
use crate::units::rad_s_to_rpm;

/// `clutchsim sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Scene whose drive and clutch the designs vary.
    #[arg(value_name = "SCENE.toml")]
    pub scene: PathBuf,
    /// Nominal spring preloads, N: `start:stop:step` (inclusive) or a comma list
    /// [default: the scene's].
    #[arg(long, allow_hyphen_values = true)]
    pub preload_n: Option<String>,
    /// Shoe masses, kg: `start:stop:step` or a comma list [default: the scene's].
    #[arg(long, allow_hyphen_values = true)]
    pub mass_kg: Option<String>,
    /// Geometry scales [default: the scene's].
    #[arg(long, allow_hyphen_values = true)]
    pub geo_scale: Option<String>,
    /// Any numeric scene key and its values, `start:stop:step` or a comma list (repeatable):
    /// load.vehicle_mass_kg=150:250:50. Each becomes a column after the design's; the grid is
    /// every combination.
    #[arg(long = "param", value_name = "KEY=A:B:STEP")]
    pub params: Vec<String>,
    /// A number of the run summary to add as a column, by its dotted --summary-json path
    /// (repeatable): shifts.lock_up_accel_step_m_s2.max_abs.
    #[arg(long = "column", value_name = "PATH")]
    pub columns: Vec<String>,
    /// Configurations, e.g. A,B [default: the scene's].
    #[arg(long, alias = "configs", value_name = "A,B")]
    pub config: Option<String>,
    /// Output CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Also write the results as a Rerun recording [default: none].
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<PathBuf>,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Compute only shard K of N (1-based), e.g. for an array job; writes FILE.csv.meta.json
    /// beside the CSV for `merge` [default: the whole grid].
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// No progress bar or summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Scene overrides.
    #[command(flatten)]
    pub set: SetArgs,
}

/// `clutchsim merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard CSV files of `sweep --shard K/N`, in any order (each with its PART.csv.meta.json).
    #[arg(required = true, value_name = "PART.csv")]
    pub parts: Vec<PathBuf>,
    /// Output CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Print only errors and warnings.
    #[arg(long, short)]
    pub quiet: bool,
    /// Merge a set that misses shards (or parts without their .meta.json), saying what is missing.
    #[arg(long)]
    pub allow_partial: bool,
}

/// `clutchsim design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// Scene whose drive to use.
    #[arg(value_name = "SCENE.toml")]
    pub scene: PathBuf,
    /// Input speed at which the clutch should lock up, rpm.
    #[arg(
        long,
        required_unless_present = "target_km_h",
        conflicts_with = "target_km_h"
    )]
    pub target_rpm: Option<f64>,
    /// Vehicle speed at which the clutch should lock up, km/h (scenes with a vehicle: in second
    /// gear, locked, the input turns at v·n2/r_r).
    #[arg(long)]
    pub target_km_h: Option<f64>,
    /// Fixed shoe mass (solve for the preload), kg.
    #[arg(long)]
    pub mass_kg: Option<f64>,
    /// Fixed preload (solve for the shoe mass), N.
    #[arg(long)]
    pub preload_n: Option<f64>,
    /// Configuration [default: the scene's].
    #[arg(long)]
    pub config: Option<String>,
    /// Search range of the unknown [default: 22.5 675 N or 0.01 0.15 kg, the source's grid].
    #[arg(long, num_args = 2, value_names = ["LOW", "HIGH"])]
    pub range: Option<Vec<f64>>,
    /// Print JSON (also when no design reaches the target: exit code 3).
    #[arg(long)]
    pub json: bool,
    /// Print only the answer and errors (no scene warnings).
    #[arg(long, short)]
    pub quiet: bool,
    /// Scene overrides.
    #[command(flatten)]
    pub set: SetArgs,
}

fn parse_configs(text: &str) -> Result<Vec<Configuration>, UsageError> {
    text.split(',')
        .map(|c| {
            c.parse::<Configuration>()
                .map_err(|m| UsageError(format!("--config: {m}")))
        })
        .collect()
}

fn parse_shard(text: &str) -> Result<(usize, usize), UsageError> {
    let bad = || {
        UsageError(format!(
            "--shard {text:?}: expected K/N with 1 <= K <= N, e.g. 3/8"
        ))
    };
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// The scene keys the shorthand flags stand for.
const SHORTHANDS: [(&str, &str); 3] = [
    ("clutch.spring_preload_n", "--preload-n"),
    ("clutch.shoe_mass_kg", "--mass-kg"),
    ("clutch.geo_scale", "--geo-scale"),
];

/// The `--param KEY=VALUES` of a sweep, as (key, values); a shorthand's key goes to its flag.
fn parse_sweep_params(args: &SweepArgs) -> Result<Vec<(String, Vec<f64>)>, UsageError> {
    let mut out: Vec<(String, Vec<f64>)> = Vec::new();
    for p in &args.params {
        let (key, values) = p.split_once('=').ok_or_else(|| {
            UsageError(format!(
                "--param {p:?}: expected KEY=A:B:STEP or KEY=V1,V2,..., e.g. load.vehicle_mass_kg=150:250:50"
            ))
        })?;
        let key = key.trim();
        if let Some((_, flag)) = SHORTHANDS.iter().find(|(k, _)| *k == key) {
            return Err(UsageError(format!(
                "--param {key}: sweep it with {flag} (the design's own axis)"
            )));
        }
        if key == "gearbox.configuration" {
            return Err(UsageError(
                "--param gearbox.configuration: sweep it with --config A,B".into(),
            ));
        }
        if out.iter().any(|(k, _)| k == key) {
            return Err(UsageError(format!("--param {key}: given twice")));
        }
        out.push((
            key.to_string(),
            parse_values(values, &format!("--param {key}"))?,
        ));
    }
    Ok(out)
}

/// What a sweep command runs: the design grid, the swept keys' axes and the scene of each of
/// their combinations, and every job in canonical order.
struct Plan {
    designs: Vec<crate::design::DesignPoint>,
    axes: Vec<Vec<f64>>,
    variants: Vec<sweep::Variant>,
    extras: sweep::Extras,
    grid: Vec<sweep::Job>,
}

/// The sweep's grid from its flags, every value checked against its key's range.
fn plan(args: &SweepArgs, scene: &crate::scene::Scenario) -> anyhow::Result<Plan> {
    let own = crate::design::DesignPoint::of(scene.system.clutch.params(), scene.system.config);
    let axis = |given: &Option<String>, flag: &str, own: f64| match given {
        Some(s) => parse_values(s, flag),
        None => Ok(vec![own]),
    };
    let preloads = axis(&args.preload_n, "--preload-n", own.preload)?;
    let masses = axis(&args.mass_kg, "--mass-kg", own.mass)?;
    let scales = axis(&args.geo_scale, "--geo-scale", own.scale)?;
    let params = parse_sweep_params(args)?;
    if args.preload_n.is_none() && args.mass_kg.is_none() && params.is_empty() {
        return Err(UsageError(
            "give what to sweep: --preload-n, --mass-kg or --param KEY=A:B:STEP".into(),
        )
        .into());
    }
    let configs = match &args.config {
        Some(c) => parse_configs(c)?,
        None => vec![scene.system.config],
    };
    // The flags' values obey the clutch's own rules for these keys, named by flag.
    for (flag, values, limit) in [
        ("--preload-n", &preloads, limits::SPRING_PRELOAD_N),
        ("--mass-kg", &masses, limits::SHOE_MASS_KG),
        ("--geo-scale", &scales, limits::GEO_SCALE),
    ] {
        if let Some(v) = values.iter().find(|v| !limit.allows(**v)) {
            return Err(UsageError(format!(
                "{flag}: {} is out of range: allowed {}",
                fmt_num(*v),
                limit.allowed()
            ))
            .into());
        }
    }
    let designs = sweep::grid(&configs, &preloads, &masses, &scales);
    let combos: usize = params.iter().map(|(_, v)| v.len()).product();
    if designs.len().saturating_mul(combos) > 10_000_000 {
        return Err(UsageError(format!(
            "the grid would hold {} designs × {combos} scene variants: more than 10 million runs",
            designs.len()
        ))
        .into());
    }
    // One scene per combination of the swept keys, each checked like a --set of it.
    let axes: Vec<Vec<f64>> = params.iter().map(|(_, v)| v.clone()).collect();
    let variants = sweep::variants(&axes, |values| {
        let mut set = args.set.set.clone();
        set.extend(
            params
                .iter()
                .zip(values)
                .map(|((k, _), v)| format!("{k}={v}")),
        );
        crate::scene::Scenario::parse(&args.scene, &scene.source, &set).map_err(|e| {
            let e = e.to_string().replace(" (set with --set)", "");
            UsageError(format!("--param: {e}"))
        })
    })?;
    let extras = sweep::Extras {
        keys: params.iter().map(|(k, _)| k.clone()).collect(),
        columns: args.columns.clone(),
    };
    let grid = sweep::jobs(&designs, variants.len());
    Ok(Plan {
        designs,
        axes,
        variants,
        extras,
        grid,
    })
}

/// Checks every job's design and the requested columns before any time is spent.
fn check_jobs(args: &SweepArgs, plan: &Plan, jobs: &[sweep::Job]) -> anyhow::Result<()> {
    for j in jobs {
        let v = &plan.variants[j.variant];
        v.scene.with_design(&j.point).map_err(|e| {
            let mut what = j.point.to_string();
            for (k, x) in plan.extras.keys.iter().zip(&v.values) {
                what += &format!(", {k} = {}", fmt_num(*x));
            }
            UsageError(format!("{}: design {what}: {e}", args.scene.display()))
        })?;
    }
    // The columns must be numbers of the summary: checked on the first design's.
    if !plan.extras.columns.is_empty() {
        // More shards than designs are refused before this, so there is a first job.
        let first = &jobs[0];
        let v = &plan.variants[first.variant];
        let known = sweep::known_columns(&v.scene, &first.point)?;
        for c in &plan.extras.columns {
            crate::summary_paths::check("--column", c, &known).map_err(UsageError)?;
        }
    }
    Ok(())
}

/// Writes the CSV (with its shard sidecar, or removing a stale one) and the recording; says
/// what it wrote.
fn write_sweep(
    args: &SweepArgs,
    scene: &crate::scene::Scenario,
    plan: &Plan,
    shard: Option<(usize, usize)>,
    rows: &[sweep::SweepRow],
) -> anyhow::Result<Vec<String>> {
    let csv = sweep::to_csv(&sweep::Layout::of(scene, &plan.extras), rows);
    let mut wrote = vec![args.out.display().to_string()];
    match shard {
        Some((k, n)) => {
            // The sidecar says what this part is; an old one must not describe the new CSV.
            let meta_path = sweep::meta_path(&args.out);
            atomic::discard(&meta_path);
            let grid_text = sweep::grid_text(&plan.designs, &plan.extras.keys, &plan.axes);
            let overrides = scene.overrides.join("\n");
            let meta = sweep::ShardMeta {
                format: sweep::SHARD_FORMAT.into(),
                shard: k,
                shards: n,
                rows: rows.len(),
                csv_sha256: crate::surrogate::sha256_hex(csv.as_bytes()),
                grid_designs: plan.grid.len(),
                grid_sha256: crate::surrogate::sha256_hex(grid_text.as_bytes()),
                grid: grid_text,
                scene: scene.title(),
                scene_sha256: crate::surrogate::sha256_hex(
                    format!("{}\0{overrides}", scene.source).as_bytes(),
                ),
            };
            atomic::write(&args.out, csv.as_bytes())?;
            atomic::write(&meta_path, serde_json::to_string_pretty(&meta)?.as_bytes())?;
            wrote.push(meta_path.display().to_string());
        }
        None => {
            // A sidecar left from an earlier sharded run would describe another CSV.
            atomic::discard(&sweep::meta_path(&args.out));
            atomic::write(&args.out, csv.as_bytes())?;
        }
    }
    if let Some(rrd) = &args.save {
        crate::viz::sweep_rec::save(rrd, &scene.title(), &plan.extras.keys, rows)?;
        wrote.push(rrd.display().to_string());
    }
    Ok(wrote)
}

pub fn run_sweep(args: &SweepArgs) -> anyhow::Result<()> {
    let scene = args.set.load_warn(&args.scene, args.quiet)?;
    let plan = plan(args, &scene)?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let jobs = match shard {
        Some((k, n)) => sweep::shard(&plan.grid, k, n),
        None => plan.grid.clone(),
    };
    // More shards than designs leaves some empty, and `merge` a part short: every shard of
    // such a set is refused, not only the empty ones, so an array job fails at once and whole.
    if let Some((k, n)) = shard
        && n > plan.grid.len()
    {
        return Err(UsageError(format!(
            "--shard {k}/{n}: {n} shards for a grid of {}: each shard needs a design, so use at most {} shards",
            super::plural(plan.grid.len() as u64, "design"),
            plan.grid.len()
        ))
        .into());
    }
    check_jobs(args, &plan, &jobs)?;
    let bar = super::out::progress_bar(
        args.quiet,
        jobs.len() as u64,
        "{bar:40} {pos}/{len} designs, {per_sec}, eta {eta}",
    );
    let cancel = super::cancel::flag();
    let start = std::time::Instant::now();
    let rows = sweep::run_jobs(
        &plan.variants,
        &plan.extras.columns,
        &jobs,
        args.threads,
        &|| bar.inc(1),
        &cancel,
    );
    bar.finish_and_clear();
    let rows = match rows {
        Err(SweepError::Interrupted) => return Err(Interrupted.into()),
        other => other?,
    };
    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(Interrupted.into());
    }
    let wall = start.elapsed().as_secs_f64();
    if let Some(w) = sweep::open_balances(&rows) {
        eprintln!("warning: {w}");
    }
    let wrote = write_sweep(args, &scene, &plan, shard, &rows)?;
    if !args.quiet {
        let locked = rows.iter().filter(|r| r.full_engagement.is_some()).count();
        outln!(
            "{} ({locked} lock up) in {:.3} s ({:.0} designs/s); wrote {}",
            super::plural(rows.len() as u64, "design"),
            wall,
            rows.len() as f64 / wall,
            wrote.join(" and ")
        );
    }
    Ok(())
}

pub fn run_merge(args: &MergeArgs) -> anyhow::Result<()> {
    let mut parts = Vec::new();
    let mut metas = Vec::new();
    let mut unlabelled = Vec::new();
    for p in &args.parts {
        let name = p.display().to_string();
        let text = std::fs::read_to_string(p)
            .map_err(|e| UsageError(format!("{name}: cannot read: {e}")))?;
        let meta_path = sweep::meta_path(p);
        match std::fs::read_to_string(&meta_path) {
            Ok(json) => {
                let meta: sweep::ShardMeta = serde_json::from_str(&json).map_err(|e| {
                    UsageError(format!(
                        "{}: not a shard description: {e}",
                        meta_path.display()
                    ))
                })?;
                if meta.csv_sha256 != crate::surrogate::sha256_hex(text.as_bytes()) {
                    return Err(UsageError(format!(
                        "{} describes another {name}: the CSV changed after its sweep (rerun shard {}/{})",
                        meta_path.display(),
                        meta.shard,
                        meta.shards
                    ))
                    .into());
                }
                metas.push((name.clone(), meta));
            }
            Err(_) => unlabelled.push(name.clone()),
        }
        parts.push((name, text));
    }
    if !unlabelled.is_empty() && !args.allow_partial {
        return Err(UsageError(format!(
            "{} {} no .meta.json beside {}: not the output of sweep --shard K/N, or its sweep did not finish; pass --allow-partial to merge anyway",
            unlabelled.join(", "),
            if unlabelled.len() == 1 { "has" } else { "have" },
            if unlabelled.len() == 1 { "it" } else { "them" },
        ))
        .into());
    }
    let mut missing = Vec::new();
    if !metas.is_empty() {
        missing = sweep::check_shards(&metas, args.allow_partial).map_err(UsageError)?;
    }
    let merged = sweep::merge(&parts).map_err(|e| UsageError(e.to_string()))?;
    let rows = merged.lines().count() - 1;
    if let Some((_, m)) = metas.first()
        && missing.is_empty()
        && unlabelled.is_empty()
        && rows != m.grid_designs
    {
        return Err(UsageError(format!(
            "the parts hold {rows} designs, but their grid has {}",
            m.grid_designs
        ))
        .into());
    }
    atomic::write(&args.out, merged.as_bytes())?;
    let complete = missing.is_empty() && unlabelled.is_empty();
    if complete && !args.quiet {
        outln!(
            "wrote {}: {} from {}",
            args.out.display(),
            super::plural(rows as u64, "design"),
            super::plural(parts.len() as u64, "part")
        );
    }
    if !complete {
        let total = metas
            .first()
            .map_or(String::new(), |(_, m)| format!(" of {}", m.grid_designs));
        let mut what = Vec::new();
        if !missing.is_empty() {
            what.push(format!("missing {}", missing.join(", ")));
        }
        if !unlabelled.is_empty() {
            what.push(format!(
                "unchecked (no .meta.json): {}",
                unlabelled.join(", ")
            ));
        }
        eprintln!(
            "warning: partial merge: {}; {} holds {rows}{total} designs",
            what.join("; "),
            args.out.display()
        );
    }
    Ok(())
}

/// The input speed a design search aims at: `--target-rpm`, or `--target-km-h` through the
/// second gear on a scene with a vehicle.
fn target_rpm(args: &DesignArgs, scene: &crate::scene::Scenario) -> anyhow::Result<f64> {
    let target_rpm = match (args.target_rpm, args.target_km_h) {
        (Some(rpm), _) => rpm,
        (None, Some(v)) => {
            let per = scene
                .system
                .drive
                .speed_per_driven(scene.system.gearbox.second_ratio)
                .ok_or_else(|| {
                    UsageError(format!(
                        "--target-km-h: {} has no vehicle (the paper's phases); give --target-rpm",
                        args.scene.display()
                    ))
                })?;
            if !(v > 0.0 && v.is_finite()) {
                return Err(UsageError(format!("--target-km-h {v}: must be > 0")).into());
            }
            // Locked in second gear the input turns with the driven shaft: ω = v/(r_r/n2).
            rad_s_to_rpm(crate::units::km_h_to_m_s(v) / per)
        }
        (None, None) => unreachable!("clap requires one of them"),
    };
    if !(target_rpm > 0.0 && target_rpm.is_finite()) {
        return Err(UsageError(format!("--target-rpm {target_rpm}: must be > 0")).into());
    }
    Ok(target_rpm)
}

/// The design found, as JSON or a sentence, with any other roots.
fn print_design(
    args: &DesignArgs,
    config: Configuration,
    target_rpm: f64,
    result: &sweep::DesignResult,
) -> anyhow::Result<()> {
    let row = &result.row;
    let (t, w) = row
        .full_engagement
        .context("the design found does not engage")?;
    if args.json {
        let v = serde_json::json!({
            "found": true,
            "config": config.name(),
            "spring_preload_n": row.point.preload,
            "shoe_mass_kg": row.point.mass,
            "geo_scale": row.point.scale,
            "target_rpm": target_rpm,
            "full_engagement_rpm": rad_s_to_rpm(w),
            "lockup_time_s": t,
            "contact_speed_rpm": rad_s_to_rpm(row.contact_speed),
            "simulations": result.evaluations,
            "others": result.others.iter().map(|r| serde_json::json!({
                "spring_preload_n": r.point.preload,
                "shoe_mass_kg": r.point.mass,
                "full_engagement_rpm": r.full_engagement.map(|(_, w)| rad_s_to_rpm(w)),
                "lockup_time_s": r.full_engagement.map(|(t, _)| t),
            })).collect::<Vec<_>>(),
        });
        outln!("{v}");
    } else {
        outln!(
            "configuration {config}: F_pre = {} N, m = {} kg (geo_scale {}) locks up at {:.2} rpm (target {}) after {:.3} s; contact speed {:.1} rpm; {} simulations",
            fmt_num(round_to(row.point.preload, 4)),
            fmt_num(round_to(row.point.mass, 5)),
            fmt_num(row.point.scale),
            rad_s_to_rpm(w),
            fmt_num(round_to(target_rpm, 2)),
            t,
            rad_s_to_rpm(row.contact_speed),
            result.evaluations
        );
        for r in &result.others {
            let (t, w) = r.full_engagement.unwrap_or_default();
            outln!(
                "  also: F_pre = {} N, m = {} kg locks up at {:.2} rpm after {:.3} s (the lock-up speed is not monotone over this range)",
                fmt_num(round_to(r.point.preload, 4)),
                fmt_num(round_to(r.point.mass, 5)),
                rad_s_to_rpm(w),
                t
            );
        }
    }
    Ok(())
}

pub fn run_design(args: &DesignArgs) -> anyhow::Result<()> {
    let scene = args.set.load_warn(&args.scene, args.quiet)?;
    let config: Configuration = match &args.config {
        Some(c) => c
            .parse()
            .map_err(|m: String| UsageError(format!("--config: {m}")))?,
        None => scene.system.config,
    };
    let target_rpm = target_rpm(args, &scene)?;
    let (unknown, range) = match (args.mass_kg, args.preload_n) {
        (Some(m), None) => (
            Unknown::Preload { mass: m },
            range_or(&args.range, study::PRELOAD_RANGE_N),
        ),
        (None, Some(f)) => (
            Unknown::Mass { preload: f },
            range_or(&args.range, study::MASS_RANGE_KG),
        ),
        _ => return Err(UsageError("give exactly one of --mass-kg and --preload-n".into()).into()),
    };
    if !(range[0] > 0.0 && range[1] > range[0]) {
        return Err(UsageError(format!("--range {:?}: needs 0 < low < high", range)).into());
    }
    let result = match sweep::design(&scene, config, unknown, target_rpm, (range[0], range[1])) {
        Ok(r) => r,
        Err(DesignError::Unreachable(reason)) => {
            // An answer, not bad input: said on standard output, with its own exit code.
            // The answer is exit code 3 whether or not standard output is still there.
            let said = if args.json {
                let v = serde_json::json!({
                    "found": false,
                    "config": config.name(),
                    "target_rpm": target_rpm,
                    "unknown": match unknown {
                        Unknown::Preload { .. } => "spring_preload_n",
                        Unknown::Mass { .. } => "shoe_mass_kg",
                    },
                    "range": range,
                    "reason": reason,
                });
                super::out::line(format_args!("{v}"))
            } else {
                super::out::line(format_args!("configuration {config}: {reason}"))
            };
            if let Err(e) = said
                && !super::out::is_broken_pipe(&e)
            {
                return Err(e);
            }
            return Err(super::NoDesign.into());
        }
        Err(e) => return Err(e).context("design search failed"),
    };
    print_design(args, config, target_rpm, &result)
}

/// `x` rounded to `decimals` places (for display).
fn round_to(x: f64, decimals: i32) -> f64 {
    let f = 10f64.powi(decimals);
    (x * f).round() / f
}

fn range_or(given: &Option<Vec<f64>>, default: (f64, f64)) -> [f64; 2] {
    match given.as_deref() {
        Some([a, b]) => [*a, *b],
        _ => [default.0, default.1],
    }
}
