//! `clutchsim train`, `predict` and `heatmap`: the engagement-prediction network.

use std::path::Path;
use std::path::PathBuf;

use clap::Args;

use anyhow::Context as _;

use super::UsageError;
use super::out::outln;
use crate::physics::Configuration;
use crate::study;
use crate::surrogate::{self, Model, Sample, TrainConfig};
use crate::sweep::{self, CsvLine};
use crate::units::fmt_num;
use crate::viz::heatmap::{self, BoundaryOnMap as _, Dot, ProbabilityGrid};

/// `clutchsim train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Sweep CSV to learn from (from `clutchsim sweep`).
    #[arg(long, alias = "data", value_name = "FILE.csv")]
    pub sweep: PathBuf,
    /// Configuration to learn [default: the only one in the sweep].
    #[arg(long)]
    pub config: Option<String>,
    /// Output model file (.safetensors; complete or absent).
    #[arg(long, value_name = "FILE.safetensors")]
    pub out: PathBuf,
    /// Training epochs.
    #[arg(long, default_value_t = 1000)]
    pub epochs: usize,
    /// Random seed (split, initialisation, shuffling).
    #[arg(long, default_value_t = 42)]
    pub seed: u64,
    /// Hidden layer widths.
    #[arg(long, default_value = "64,64,64,64")]
    pub hidden: String,
    /// Mini-batch size.
    #[arg(long, default_value_t = 32)]
    pub batch: usize,
    /// Adam learning rate.
    #[arg(long, default_value_t = 1e-3)]
    pub learning_rate: f64,
    /// Held-out fraction (stratified).
    #[arg(long, default_value_t = 0.2)]
    pub test_fraction: f64,
    /// The scene the sweep ran, recorded in the model so that `heatmap` simulates its
    /// boundary on it [default: none: the heatmap then uses the source's launch scene].
    #[arg(long, value_name = "SCENE.toml")]
    pub scene: Option<PathBuf>,
    /// Overrides of --scene, as the sweep had them.
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "scene")]
    pub set: Vec<String>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `clutchsim predict`.
#[derive(Debug, Args)]
pub struct PredictArgs {
    /// Model file.
    #[arg(long, value_name = "FILE.safetensors")]
    pub model: PathBuf,
    /// Nominal spring preload, N.
    #[arg(long)]
    pub preload_n: Option<f64>,
    /// Shoe mass, kg.
    #[arg(long)]
    pub mass_kg: Option<f64>,
    /// Geometry scale.
    #[arg(long, default_value_t = 1.0)]
    pub geo_scale: f64,
    /// CSV of designs (columns spring_preload_n, shoe_mass_kg, optional geo_scale and config;
    /// a sweep CSV works).
    #[arg(long, value_name = "FILE.csv", conflicts_with_all = ["preload_n", "mass_kg"])]
    pub points: Option<PathBuf>,
    /// The configuration the model must be for [default: the model's].
    #[arg(long)]
    pub config: Option<String>,
    /// Use a model trained for another configuration than --config.
    #[arg(long)]
    pub allow_other_config: bool,
    /// Print JSON instead of CSV.
    #[arg(long)]
    pub json: bool,
    /// Refuse (exit 2) designs outside the ranges the model was trained on, instead of warning.
    #[arg(long)]
    pub strict: bool,
}

/// `clutchsim heatmap`.
#[derive(Debug, Args)]
pub struct HeatmapArgs {
    /// Model file.
    #[arg(long, value_name = "FILE.safetensors")]
    pub model: PathBuf,
    /// Sweep CSV whose designs to draw as dots and whose lock-up speed map to show
    /// [default: none].
    #[arg(long, value_name = "FILE.csv")]
    pub sweep: Option<PathBuf>,
    /// Cells per axis.
    #[arg(long, default_value_t = 200)]
    pub resolution: usize,
    /// Geometry scale of the map.
    #[arg(long, default_value_t = 1.0)]
    pub geo_scale: f64,
    /// Output recording (with --boundary-only: the boundary's CSV).
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<PathBuf>,
    /// Write only the simulated engagement boundary, as CSV (shoe_mass_kg,spring_preload_n),
    /// to --save.
    #[arg(long)]
    pub boundary_only: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

fn read_sweep(path: &Path) -> anyhow::Result<(Vec<CsvLine>, Vec<u8>)> {
    let bytes = std::fs::read(path)
        .map_err(|e| UsageError(format!("{}: cannot read: {e}", path.display())))?;
    let text = String::from_utf8(bytes.clone())
        .map_err(|_| UsageError(format!("{}: not UTF-8 text", path.display())))?;
    let lines = sweep::parse_csv(&path.display().to_string(), &text)
        .map_err(|e| UsageError(e.to_string()))?;
    // The network's inputs are the design alone: a sweep that also varied the scene would
    // teach it two answers for one input.
    let keys = sweep::swept_keys(&text);
    if !keys.is_empty() {
        return Err(UsageError(format!(
            "{}: the sweep also varies {}; the network learns (F_pre, m, geo_scale) on one scene, so sweep with --set instead of --param",
            path.display(),
            keys.join(", ")
        ))
        .into());
    }
    Ok((lines, bytes))
}

/// The configuration to use from a sweep: the one asked for, or the only one present.
fn pick_config(
    lines: &[CsvLine],
    asked: Option<&str>,
    path: &Path,
) -> anyhow::Result<Configuration> {
    let present: Vec<Configuration> = Configuration::ALL
        .into_iter()
        .filter(|c| lines.iter().any(|l| l.point.config == *c))
        .collect();
    let config = match asked {
        Some(c) => c
            .parse::<Configuration>()
            .map_err(|m| UsageError(format!("--config: {m}")))?,
        None if present.len() == 1 => present[0],
        None => {
            return Err(UsageError(format!(
                "{} holds configurations A and B: choose one with --config",
                path.display(),
            ))
            .into());
        }
    };
    if !present.contains(&config) {
        return Err(UsageError(format!(
            "{} has no rows for configuration {config}",
            path.display()
        ))
        .into());
    }
    Ok(config)
}

/// Below this many held-out designs (or 10 of either class) `train` warns that its metrics
/// say little.
const MIN_MEANINGFUL_HELD_OUT: usize = 100;

fn parse_hidden(text: &str) -> Result<Vec<usize>, UsageError> {
    text.split(',')
        .map(|s| {
            s.trim().parse::<usize>().map_err(|_| {
                UsageError(format!(
                    "--hidden {text:?}: expected widths like 64,64,64,64"
                ))
            })
        })
        .collect()
}

/// The scene a model's map is judged on: the one it records (`train --scene`), the source's
/// launch scene for the shipped networks, and otherwise the source's scene with a warning.
fn trained_scene(model: &Model, path: &std::path::Path) -> anyhow::Result<crate::scene::Scenario> {
    if let Some(t) = &model.metadata.scene {
        return crate::scene::Scenario::parse(std::path::Path::new(&t.path), &t.text, &t.overrides)
            .with_context(|| format!("the scene {} records", path.display()));
    }
    let shipped = Configuration::ALL
        .iter()
        .any(|&c| study::shipped_model(c).is_ok_and(|m| m.metadata == model.metadata));
    if !shipped {
        eprintln!(
            "warning: {} records no scene: its boundary is simulated on the source's launch scene, which is right only if its sweep ran that scene (train with --scene SCENE.toml to record it)",
            path.display()
        );
    }
    Ok(study::scene()?)
}

pub fn train(args: &TrainArgs) -> anyhow::Result<()> {
    let (lines, bytes) = read_sweep(&args.sweep)?;
    let config = pick_config(&lines, args.config.as_deref(), &args.sweep)?;
    // The scene is checked before the training starts.
    let scene = match &args.scene {
        Some(path) => {
            crate::scene::Scenario::load(path, &args.set)?;
            Some(surrogate::TrainedScene {
                path: path.display().to_string(),
                text: std::fs::read_to_string(path)?,
                overrides: args.set.clone(),
            })
        }
        None => None,
    };
    let samples: Vec<Sample> = lines
        .iter()
        .filter(|l| l.point.config == config)
        .map(|l| Sample::of(&l.point, l.engaged))
        .collect();
    let cfg = TrainConfig {
        hidden: parse_hidden(&args.hidden)?,
        epochs: args.epochs,
        batch_size: args.batch,
        learning_rate: args.learning_rate,
        test_fraction: args.test_fraction,
        seed: args.seed,
    };
    cfg.validate().map_err(|e| UsageError(e.to_string()))?;
    let bar = super::out::progress_bar(
        args.quiet,
        cfg.epochs as u64,
        "{bar:40} epoch {pos}/{len} loss {msg} eta {eta}",
    );
    let start = std::time::Instant::now();
    let outcome = surrogate::train(&samples, &cfg, &mut |_, loss| {
        bar.inc(1);
        bar.set_message(format!("{loss:.5}"));
    })
    .map_err(|e| UsageError(format!("{}: {e}", args.sweep.display())))?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let mut model = outcome.model;
    model.metadata.configuration = Some(config);
    model.metadata.data_sha256 = surrogate::sha256_hex(&bytes);
    model.metadata.scene = scene;
    model
        .save(&args.out)
        .with_context(|| format!("saving {}", args.out.display()))?;
    let m = &outcome.test_metrics;
    let (held_pos, held_neg) = (m.tp + m.fn_, m.fp + m.tn);
    if outcome.test_size < MIN_MEANINGFUL_HELD_OUT || held_pos.min(held_neg) < 10 {
        eprintln!(
            "warning: only {} held out ({held_pos} lock up, {held_neg} do not): these metrics say little; sweep a larger grid (the shipped models hold out 522)",
            super::plural(outcome.test_size as u64, "design")
        );
    }
    outln!(
        "configuration {config}: {} designs ({} train, {} held out), {} epochs in {wall:.1} s",
        samples.len(),
        outcome.train_size,
        outcome.test_size,
        cfg.epochs
    );
    outln!(
        "held-out: accuracy {:.4}, precision {:.4}, recall {:.4}, F1 {:.4}, ROC-AUC {:.4}",
        m.accuracy,
        m.precision,
        m.recall,
        m.f1,
        m.roc_auc
    );
    outln!("confusion matrix (rows: simulated, columns: predicted)");
    outln!("                 engaged  not engaged");
    outln!("  engaged     {:>10} {:>12}", m.tp, m.fn_);
    outln!("  not engaged {:>10} {:>12}", m.fp, m.tn);
    if outcome.misclassified.is_empty() {
        outln!("no held-out design is misclassified");
    } else {
        outln!("misclassified held-out designs:");
        for (s, p) in &outcome.misclassified {
            outln!(
                "  F_pre = {} N, m = {} kg, geo_scale = {}: simulated {}, predicted p = {p:.3}",
                s.spring_preload_n,
                s.shoe_mass_kg,
                s.geo_scale,
                if s.engaged { "engaged" } else { "not engaged" }
            );
        }
    }
    outln!("wrote {}", args.out.display());
    Ok(())
}

/// Loads a model and checks its configuration.
pub fn load_model(path: &Path, expected: Option<&str>, allow_other: bool) -> anyhow::Result<Model> {
    let model = Model::load(path).map_err(|e| UsageError(e.to_string()))?;
    if let Some(c) = expected {
        let c: Configuration = c
            .parse()
            .map_err(|m| UsageError(format!("--config: {m}")))?;
        model.ensure_configuration(c, allow_other).map_err(|e| {
            UsageError(format!(
                "{}: {e} (pass --allow-other-config to use it anyway)",
                path.display()
            ))
        })?;
    }
    Ok(model)
}

pub fn predict(args: &PredictArgs) -> anyhow::Result<()> {
    let model = load_model(&args.model, args.config.as_deref(), args.allow_other_config)?;
    let designs: Vec<[f64; 3]> = match (&args.points, args.preload_n, args.mass_kg) {
        (Some(path), None, None) => {
            let (designs, configs) = read_points(path)?;
            let expected = match &args.config {
                Some(c) => Some(
                    c.parse::<Configuration>()
                        .map_err(|m| UsageError(format!("--config: {m}")))?,
                ),
                None => model.metadata.configuration,
            };
            if let Some(expected) = expected
                && !args.allow_other_config
                && let Some((line, c)) = configs.iter().find(|(_, c)| *c != expected)
            {
                return Err(UsageError(format!(
                    "{}:{line}: config {c}, but the model is for configuration {expected} (pass --allow-other-config to use it anyway)",
                    path.display()
                ))
                .into());
            }
            designs
        }
        (None, Some(f), Some(m)) => vec![[f, m, args.geo_scale]],
        _ => {
            return Err(
                UsageError("give --preload-n and --mass-kg, or --points FILE.csv".into()).into(),
            );
        }
    };
    for d in &designs {
        if !(d[0] >= 0.0 && d[1] > 0.0 && d[2] > 0.0 && d.iter().all(|v| v.is_finite())) {
            return Err(UsageError(format!(
                "design {d:?}: needs preload >= 0 N, mass > 0 kg, geo_scale > 0"
            ))
            .into());
        }
    }
    // Outside the ranges it was trained on the network extrapolates: say so for each design.
    let in_domain: Vec<Option<bool>> = designs
        .iter()
        .map(|d| model.metadata.in_domain(*d))
        .collect();
    let outside: Vec<&[f64; 3]> = designs
        .iter()
        .zip(&in_domain)
        .filter(|(_, ok)| **ok == Some(false))
        .map(|(d, _)| d)
        .collect();
    if let Some(r) = model.metadata.feature_ranges {
        let ranges = format!(
            "F_pre {} to {} N, m {} to {} kg, geo_scale {} to {}",
            fmt_num(r[0][0]),
            fmt_num(r[0][1]),
            fmt_num(r[1][0]),
            fmt_num(r[1][1]),
            fmt_num(r[2][0]),
            fmt_num(r[2][1])
        );
        for d in &outside {
            eprintln!(
                "warning: F_pre = {} N, m = {} kg, geo_scale {} is outside what the model was trained on ({ranges}): its probability is an extrapolation",
                fmt_num(d[0]),
                fmt_num(d[1]),
                fmt_num(d[2])
            );
        }
        if args.strict && !outside.is_empty() {
            return Err(UsageError(format!(
                "{} outside the model's training ranges ({ranges}); drop --strict to predict anyway",
                if outside.len() == 1 {
                    "1 design is".to_string()
                } else {
                    format!("{} designs are", outside.len())
                }
            ))
            .into());
        }
    } else if args.strict {
        return Err(UsageError(format!(
            "{} records no training ranges (trained before they were recorded): --strict cannot check the designs",
            args.model.display()
        ))
        .into());
    }
    let p = model.predict_many(&designs);
    if args.json {
        let v: Vec<serde_json::Value> = designs
            .iter()
            .zip(&p)
            .zip(&in_domain)
            .map(|((d, p), ok)| {
                serde_json::json!({"spring_preload_n": d[0], "shoe_mass_kg": d[1], "geo_scale": d[2], "probability": p, "engaged": *p >= 0.5, "in_domain": ok})
            })
            .collect();
        outln!("{}", serde_json::Value::Array(v));
    } else {
        outln!("spring_preload_n,shoe_mass_kg,geo_scale,probability,engaged,in_domain");
        for ((d, p), ok) in designs.iter().zip(&p).zip(&in_domain) {
            let ok = ok.map_or(String::new(), |b| b.to_string());
            outln!("{},{},{},{p:.6},{},{ok}", d[0], d[1], d[2], *p >= 0.5);
        }
    }
    Ok(())
}

/// A row's 1-based line and the configuration it names.
type LineConfig = (usize, Configuration);

/// Reads designs from a CSV with at least `spring_preload_n,shoe_mass_kg` (and optionally
/// `geo_scale`, default 1, and `config`) columns, in any order; with the (line, configuration)
/// of every row that names one.
fn read_points(path: &Path) -> anyhow::Result<(Vec<[f64; 3]>, Vec<LineConfig>)> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| UsageError(format!("{}: cannot read: {e}", path.display())))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (Some(ip), Some(im)) = (col("spring_preload_n"), col("shoe_mass_kg")) else {
        return Err(UsageError(format!(
            "{}: line 1: needs the columns spring_preload_n and shoe_mass_kg",
            path.display()
        ))
        .into());
    };
    let ig = col("geo_scale");
    let ic = col("config");
    let mut out = Vec::new();
    let mut configs = Vec::new();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let get = |i: usize| -> anyhow::Result<f64> {
            f.get(i).and_then(|s| s.parse::<f64>().ok()).ok_or_else(|| {
                UsageError(format!(
                    "{}: line {}: column {} is not a number",
                    path.display(),
                    n + 2,
                    header[i]
                ))
                .into()
            })
        };
        out.push([
            get(ip)?,
            get(im)?,
            match ig {
                Some(i) => get(i)?,
                None => 1.0,
            },
        ]);
        if let Some(i) = ic {
            let c = f.get(i).copied().unwrap_or_default();
            let c: Configuration = c
                .parse()
                .map_err(|m| UsageError(format!("{}: line {}: {m}", path.display(), n + 2)))?;
            configs.push((n + 2, c));
        }
    }
    Ok((out, configs))
}

/// The map's preload and mass ranges: what the model was trained on (warning when the
/// geometry scale lies outside it), or the source's without a record.
fn map_ranges(args: &HeatmapArgs, model: &Model) -> ((f64, f64), (f64, f64)) {
    match model.metadata.feature_ranges {
        Some(r) => {
            if !(r[2][0] - 1e-9..=r[2][1] + 1e-9).contains(&args.geo_scale) {
                eprintln!(
                    "warning: geo_scale {} is outside what the model was trained on ({} to {}): the map is an extrapolation",
                    fmt_num(args.geo_scale),
                    fmt_num(r[2][0]),
                    fmt_num(r[2][1])
                );
            }
            ((r[0][0], r[0][1]), (r[1][0], r[1][1]))
        }
        None => {
            eprintln!(
                "warning: {} records no training ranges: drawing the source's (22.5 to 675 N, 0.01 to 0.15 kg)",
                args.model.display()
            );
            (study::PRELOAD_RANGE_N, study::MASS_RANGE_KG)
        }
    }
}

/// The sweep drawn beside the map must have rows of the model's configuration at the map's
/// geometry scale.
fn check_sweep_slice(
    lines: &[CsvLine],
    path: &Path,
    config: crate::physics::Configuration,
    geo_scale: f64,
) -> anyhow::Result<()> {
    if !lines.iter().any(|l| l.point.config == config) {
        return Err(UsageError(format!(
            "{} has no rows for configuration {config} (the model's)",
            path.display()
        ))
        .into());
    }
    if !lines.iter().any(|l| l.point.on_slice(config, geo_scale)) {
        let mut scales: Vec<f64> = lines.iter().map(|l| l.point.scale).collect();
        scales.sort_by(f64::total_cmp);
        scales.dedup();
        return Err(UsageError(format!(
            "{} has no configuration-{config} rows at geo_scale {} (it holds {}): pass --geo-scale",
            path.display(),
            fmt_num(geo_scale),
            scales
                .iter()
                .map(|s| fmt_num(*s))
                .collect::<Vec<_>>()
                .join(", ")
        ))
        .into());
    }
    Ok(())
}

pub fn heatmap(args: &HeatmapArgs) -> anyhow::Result<()> {
    let model = load_model(&args.model, None, true)?;
    if !(2..=2000).contains(&args.resolution) {
        return Err(UsageError(format!(
            "--resolution {}: allowed 2 to 2000",
            args.resolution
        ))
        .into());
    }
    let (preload_range, mass_range) = map_ranges(args, &model);
    let grid = ProbabilityGrid::predict(
        &model,
        preload_range,
        mass_range,
        args.geo_scale,
        args.resolution,
    );
    let sweep = match &args.sweep {
        Some(p) => Some(read_sweep(p)?.0),
        None => None,
    };
    let config = model.metadata.configuration.ok_or_else(|| {
        UsageError(format!(
            "{}: the model records no configuration",
            args.model.display()
        ))
    })?;
    if let (Some(lines), Some(path)) = (&sweep, &args.sweep) {
        check_sweep_slice(lines, path, config, args.geo_scale)?;
    }
    // The output is known before the expensive part (the simulated boundary) starts.
    let save = args.save.as_ref().ok_or_else(|| {
        UsageError(if args.boundary_only {
            "--boundary-only writes the boundary as CSV: give --save FILE.csv".into()
        } else {
            "give --save FILE.rrd".into()
        })
    })?;
    // The truth beside the network: where simulation of the study's scene stops locking up.
    let scene = trained_scene(&model, &args.model)?;
    let boundary = heatmap::simulated_boundary(&scene, config, &grid)?;
    if args.boundary_only {
        let mut csv = String::from("shoe_mass_kg,spring_preload_n\n");
        for (m, e) in boundary.masses.iter().zip(&boundary.edges) {
            if let crate::sweep::Edge::At(f) = e {
                csv += &format!("{m},{f}\n");
            }
        }
        crate::atomic::write(save, csv.as_bytes())?;
        if !args.quiet {
            outln!(
                "wrote {}: the simulated engagement boundary of configuration {config} at geo_scale {}",
                save.display(),
                fmt_num(args.geo_scale)
            );
        }
        return Ok(());
    }
    let dots: Vec<Dot> = sweep
        .as_ref()
        .map(|lines| heatmap::sweep_dots(&model, lines, config, args.geo_scale))
        .unwrap_or_default();
    let disagreeing = boundary.disagreeing_cells(&grid);
    let wrong_area = heatmap::share(&disagreeing);
    let name = format!("engagement heatmap, configuration {config}");
    crate::viz::output::save_recording(save, &name, |rec| {
        heatmap::log_heatmap(rec, crate::viz::paths::HEATMAP, &grid, &dots, None)?;
        boundary.log(rec, crate::viz::paths::HEATMAP, &grid, &disagreeing)?;
        let mut views = vec![
            rerun::blueprint::Spatial2DView::new(format!(
                "Engagement, configuration {config}: network p = 0.5 (orange line) vs simulation (black dashes); they disagree on {:.1} % (magenta)",
                100.0 * wrong_area
            ))
            .with_origin(crate::viz::paths::HEATMAP)
            .into(),
        ];
        if let Some(lines) = &sweep {
            crate::viz::sweep_rec::log_csv_speed_map(
                rec,
                "speed_map",
                lines,
                config,
                args.geo_scale,
            )?;
            views.push(
                rerun::blueprint::Spatial2DView::new(format!(
                    "Full-engagement speed, configuration {config} (simulated)"
                ))
                .with_origin("speed_map")
                .into(),
            );
        }
        crate::viz::output::send_layout(
            rec,
            crate::viz::blueprint::static_layout(rerun::blueprint::Horizontal::new(views)),
        )
    })?;
    let wrong = dots
        .iter()
        .filter(|d| (d.probability >= 0.5) != d.engaged)
        .count();
    if !args.quiet {
        outln!(
            "wrote {}: {}×{} probabilities at geo_scale {}, {} ({wrong} misclassified); the network disagrees with simulation on {:.2} % of the map",
            save.display(),
            args.resolution,
            args.resolution,
            fmt_num(args.geo_scale),
            super::plural(dots.len() as u64, "simulated design"),
            100.0 * wrong_area
        );
    }
    Ok(())
}
