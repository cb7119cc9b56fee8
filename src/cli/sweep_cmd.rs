//! `clutchsim sweep`, `merge` and `design`.

use anyhow::Context as _;

use super::{DesignArgs, Interrupted, MergeArgs, SweepArgs, UsageError, parse_values};
use crate::atomic;
use crate::physics::Configuration;
use crate::physics::limits;
use crate::study;
use crate::sweep::{self, DesignError, SweepError, Unknown};
use crate::units::fmt_num;
use crate::units::rad_s_to_rpm;

fn parse_configs(text: &str) -> Result<Vec<Configuration>, UsageError> {
    text.split(',')
        .map(|c| {
            c.parse::<Configuration>()
                .map_err(|m| UsageError(format!("--configs: {m}")))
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

pub fn run_sweep(args: &SweepArgs) -> anyhow::Result<()> {
    let scene = args.set.load(&args.scene)?;
    let preloads = parse_values(&args.preload_n, "--preload-n")?;
    let masses = parse_values(&args.mass_kg, "--mass-kg")?;
    let scales = match &args.geo_scale {
        Some(s) => parse_values(s, "--geo-scale")?,
        None => vec![scene.system.clutch.params().geo_scale],
    };
    let configs = parse_configs(&args.configs)?;
    let mut points = sweep::grid(&configs, &preloads, &masses, &scales);
    if let Some(s) = &args.shard {
        let (k, n) = parse_shard(s)?;
        points = sweep::shard(&points, k, n);
    }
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
    // Validate every design before spending time on any.
    for p in &points {
        scene
            .with_design(p)
            .map_err(|e| UsageError(format!("{}: design {p}: {e}", args.scene.display())))?;
    }
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let bar = indicatif::ProgressBar::new(points.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} designs, {per_sec}, eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    };
    let cancel = super::cancel::flag();
    let start = std::time::Instant::now();
    let rows = sweep::run(&scene, &points, args.threads, &|| bar.inc(1), &cancel);
    bar.finish_and_clear();
    let rows = match rows {
        Err(SweepError::Interrupted) => return Err(Interrupted.into()),
        other => other?,
    };
    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(Interrupted.into());
    }
    let wall = start.elapsed().as_secs_f64();
    atomic::write(&args.out, sweep::to_csv(&rows).as_bytes())?;
    if let Some(rrd) = &args.save {
        crate::viz::sweep_rec::save(rrd, &scene.name, &rows)?;
    }
    if !args.quiet {
        let engaged = rows.iter().filter(|r| r.full_engagement.is_some()).count();
        eprintln!(
            "{} designs ({} engaged) in {:.3} s ({:.0} designs/s); wrote {}",
            rows.len(),
            engaged,
            wall,
            rows.len() as f64 / wall,
            args.out.display()
        );
    }
    Ok(())
}

pub fn run_merge(args: &MergeArgs) -> anyhow::Result<()> {
    let mut parts = Vec::new();
    for p in &args.parts {
        let text = std::fs::read_to_string(p)
            .map_err(|e| UsageError(format!("{}: cannot read: {e}", p.display())))?;
        parts.push((p.display().to_string(), text));
    }
    let merged = sweep::merge(&parts).map_err(|e| UsageError(e.to_string()))?;
    atomic::write(&args.out, merged.as_bytes())?;
    Ok(())
}

pub fn run_design(args: &DesignArgs) -> anyhow::Result<()> {
    let scene = args.set.load(&args.scene)?;
    let config: Configuration = match &args.config {
        Some(c) => c
            .parse()
            .map_err(|m: String| UsageError(format!("--config: {m}")))?,
        None => scene.system.config,
    };
    if !(args.target_rpm > 0.0 && args.target_rpm.is_finite()) {
        return Err(UsageError(format!("--target-rpm {}: must be > 0", args.target_rpm)).into());
    }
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
    let result = match sweep::design(
        &scene,
        config,
        unknown,
        args.target_rpm,
        (range[0], range[1]),
    ) {
        Ok(r) => r,
        Err(DesignError::Unreachable(m)) => return Err(UsageError(m).into()),
        Err(e) => return Err(e).context("design search failed"),
    };
    let row = result.row;
    let (t, w) = row
        .full_engagement
        .context("the design found does not engage")?;
    if args.json {
        let v = serde_json::json!({
            "config": config.name(),
            "spring_preload_n": row.point.preload,
            "shoe_mass_kg": row.point.mass,
            "geo_scale": row.point.scale,
            "target_rpm": args.target_rpm,
            "full_engagement_rpm": rad_s_to_rpm(w),
            "lockup_time_s": t,
            "contact_speed_rpm": rad_s_to_rpm(row.contact_speed),
            "simulations": result.evaluations,
        });
        println!("{v}");
    } else {
        println!(
            "configuration {config}: F_pre = {:.4} N, m = {:.5} kg (geo_scale {}) locks up at {:.2} rpm (target {}) after {:.3} s; contact speed {:.1} rpm; {} simulations",
            row.point.preload,
            row.point.mass,
            row.point.scale,
            rad_s_to_rpm(w),
            args.target_rpm,
            t,
            rad_s_to_rpm(row.contact_speed),
            result.evaluations
        );
    }
    Ok(())
}

fn range_or(given: &Option<Vec<f64>>, default: (f64, f64)) -> [f64; 2] {
    match given.as_deref() {
        Some([a, b]) => [*a, *b],
        _ => [default.0, default.1],
    }
}
