//! `clutchsim train`, `predict` and `heatmap`: the engagement-prediction network.

use std::path::Path;

use anyhow::Context as _;

use super::{HeatmapArgs, PredictArgs, TrainArgs, UsageError};
use crate::physics::Configuration;
use crate::study;
use crate::surrogate::{self, Model, Sample, TrainConfig};
use crate::sweep::{self, CsvLine};
use crate::viz::heatmap::{self, Dot, ProbabilityGrid};

fn read_sweep(path: &Path) -> anyhow::Result<(Vec<CsvLine>, Vec<u8>)> {
    let bytes = std::fs::read(path)
        .map_err(|e| UsageError(format!("{}: cannot read: {e}", path.display())))?;
    let text = String::from_utf8(bytes.clone())
        .map_err(|_| UsageError(format!("{}: not UTF-8 text", path.display())))?;
    let lines = sweep::parse_csv(&path.display().to_string(), &text)
        .map_err(|e| UsageError(e.to_string()))?;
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

pub fn train(args: &TrainArgs) -> anyhow::Result<()> {
    let (lines, bytes) = read_sweep(&args.data)?;
    let config = pick_config(&lines, args.config.as_deref(), &args.data)?;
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
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(cfg.epochs as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} epoch {pos}/{len} loss {msg} eta {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let start = std::time::Instant::now();
    let outcome = surrogate::train(&samples, &cfg, &mut |_, loss| {
        bar.inc(1);
        bar.set_message(format!("{loss:.5}"));
    })
    .map_err(|e| UsageError(format!("{}: {e}", args.data.display())))?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let mut model = outcome.model;
    model.metadata.configuration = Some(config);
    model.metadata.data_sha256 = surrogate::sha256_hex(&bytes);
    model
        .save(&args.out)
        .with_context(|| format!("saving {}", args.out.display()))?;
    let m = &outcome.test_metrics;
    println!(
        "configuration {config}: {} designs ({} train, {} held out), {} epochs in {wall:.1} s",
        samples.len(),
        outcome.train_size,
        outcome.test_size,
        cfg.epochs
    );
    println!(
        "held-out: accuracy {:.4}, precision {:.4}, recall {:.4}, F1 {:.4}, ROC-AUC {:.4}",
        m.accuracy, m.precision, m.recall, m.f1, m.roc_auc
    );
    println!("confusion matrix (rows: simulated, columns: predicted)");
    println!("                 engaged  not engaged");
    println!("  engaged     {:>10} {:>12}", m.tp, m.fn_);
    println!("  not engaged {:>10} {:>12}", m.fp, m.tn);
    if outcome.misclassified.is_empty() {
        println!("no held-out design is misclassified");
    } else {
        println!("misclassified held-out designs:");
        for (s, p) in &outcome.misclassified {
            println!(
                "  F_pre = {} N, m = {} kg, geo_scale = {}: simulated {}, predicted p = {p:.3}",
                s.spring_preload_n,
                s.shoe_mass_kg,
                s.geo_scale,
                if s.engaged { "engaged" } else { "not engaged" }
            );
        }
    }
    println!("wrote {}", args.out.display());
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
        (Some(path), None, None) => read_points(path)?,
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
    let p = model.predict_many(&designs);
    if args.json {
        let v: Vec<serde_json::Value> = designs
            .iter()
            .zip(&p)
            .map(|(d, p)| {
                serde_json::json!({"spring_preload_n": d[0], "shoe_mass_kg": d[1], "geo_scale": d[2], "probability": p, "engaged": *p >= 0.5})
            })
            .collect();
        println!("{}", serde_json::Value::Array(v));
    } else {
        println!("spring_preload_n,shoe_mass_kg,geo_scale,probability,engaged");
        for (d, p) in designs.iter().zip(&p) {
            println!("{},{},{},{p:.6},{}", d[0], d[1], d[2], *p >= 0.5);
        }
    }
    Ok(())
}

/// Reads designs from a CSV with at least `spring_preload_n,shoe_mass_kg` (and optionally
/// `geo_scale`, default 1) columns, in any order.
fn read_points(path: &Path) -> anyhow::Result<Vec<[f64; 3]>> {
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
    let mut out = Vec::new();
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
    }
    Ok(out)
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
    let grid = ProbabilityGrid::predict(
        &model,
        study::PRELOAD_RANGE_N,
        study::MASS_RANGE_KG,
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
    let dots: Vec<Dot> = sweep
        .as_ref()
        .map(|lines| heatmap::sweep_dots(&model, lines, config, args.geo_scale))
        .unwrap_or_default();
    let name = format!("engagement heatmap, configuration {config}");
    crate::viz::output::save_recording(&args.save, &name, |rec| {
        heatmap::log_heatmap(rec, crate::viz::paths::HEATMAP, &grid, &dots, None)?;
        let mut views = vec![
            rerun::blueprint::Spatial2DView::new(format!(
                "Engagement probability, configuration {config} (network)"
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
            rerun::blueprint::Blueprint::new(rerun::blueprint::Horizontal::new(views))
                .with_auto_views(false),
        )
    })?;
    let wrong = dots
        .iter()
        .filter(|d| (d.probability >= 0.5) != d.engaged)
        .count();
    eprintln!(
        "wrote {}: {}×{} probabilities at geo_scale {}, {} simulated designs ({} misclassified)",
        args.save.display(),
        args.resolution,
        args.resolution,
        args.geo_scale,
        dots.len(),
        wrong
    );
    Ok(())
}
