//! `clutchsim sweep`, `merge` and `design`.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;

use super::{DesignArgs, Interrupted, MergeArgs, SweepArgs, UsageError, parse_values};
use crate::physics::Configuration;
use crate::sweep::{self, DesignError, SweepError, Unknown};
use crate::units::rad_s_to_rpm;
use crate::viz::output::write_atomic;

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

fn cancel_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    let _ = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed));
    flag
}

fn check_range(
    values: &[f64],
    what: &str,
    ok: impl Fn(f64) -> bool,
    allowed: &str,
) -> Result<(), UsageError> {
    match values.iter().find(|v| !ok(**v)) {
        Some(v) => Err(UsageError(format!(
            "{what}: {v} is out of range: allowed {allowed}"
        ))),
        None => Ok(()),
    }
}

pub fn run_sweep(args: &SweepArgs) -> anyhow::Result<()> {
    let scene = args.set.load(&args.scene)?;
    let preloads = parse_values(&args.preload_n, "--preload-n")?;
    let masses = parse_values(&args.mass_kg, "--mass-kg")?;
    let scales = match &args.geo_scale {
        Some(s) => parse_values(s, "--geo-scale")?,
        None => vec![scene.system.clutch.params().geo_scale],
    };
    check_range(
        &preloads,
        "--preload-n",
        |v| (0.0..=1e5).contains(&v),
        "0 to 100000 N",
    )?;
    check_range(
        &masses,
        "--mass-kg",
        |v| v > 0.0 && v <= 10.0,
        "0 < m <= 10 kg",
    )?;
    check_range(
        &scales,
        "--geo-scale",
        |v| (0.5..=2.0).contains(&v),
        "0.5 to 2",
    )?;
    let configs = parse_configs(&args.configs)?;
    let mut points = sweep::grid(&configs, &preloads, &masses, &scales);
    if let Some(s) = &args.shard {
        let (k, n) = parse_shard(s)?;
        points = sweep::shard(&points, k, n);
    }
    // Validate every design before spending time on any.
    for p in &points {
        scene
            .with_design(p.preload, p.mass, p.scale, p.config)
            .map_err(|e| {
                UsageError(format!(
                    "{}: design F_pre = {} N, m = {} kg, geo_scale = {}: {e}",
                    args.scene.display(),
                    p.preload,
                    p.mass,
                    p.scale
                ))
            })?;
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
    let cancel = cancel_flag();
    let start = std::time::Instant::now();
    let rows = sweep::run(&scene, &points, args.threads, &|| bar.inc(1), &cancel);
    bar.finish_and_clear();
    let rows = match rows {
        Err(SweepError::Interrupted) => return Err(Interrupted.into()),
        other => other?,
    };
    let wall = start.elapsed().as_secs_f64();
    write_atomic(&args.out, sweep::to_csv(&rows).as_bytes())?;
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
    let merged = sweep::merge(&parts).map_err(UsageError)?;
    write_atomic(&args.out, merged.as_bytes())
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
            range_or(&args.range, [22.5, 675.0]),
        ),
        (None, Some(f)) => (
            Unknown::Mass { preload: f },
            range_or(&args.range, [0.01, 0.15]),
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

fn range_or(given: &Option<Vec<f64>>, default: [f64; 2]) -> [f64; 2] {
    match given.as_deref() {
        Some([a, b]) => [*a, *b],
        _ => default,
    }
}
