//! `clutchsim bench`: the performance figures the issues set targets for, measured in this
//! process (build with --release). Medians over repeats; nothing here is a test.

use crate::units::{s_to_ms, s_to_us};
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

use super::out::outln;
use crate::design::DesignPoint;
use crate::physics::Configuration;
use crate::scene::Scenario;
use crate::sim::{self, NullSink};
use crate::study;

/// `clutchsim bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Sections to run (sim, sweep, thermal, cycle, surrogate, optimize, record); all when none
    /// is given.
    pub only: Vec<String>,
    /// Repeats of the slow sections (the fast ones repeat 20× more); the median is reported.
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
}

/// The shipped scenes the bench measures, compiled in so an installed binary can run it.
const SCENES: [(&str, &str); 5] = [
    (
        "scooter_config_a.toml",
        include_str!("../../scenes/scooter_config_a.toml"),
    ),
    (
        "scooter_config_b.toml",
        include_str!("../../scenes/scooter_config_b.toml"),
    ),
    (
        "paper_config_a.toml",
        include_str!("../../scenes/paper_config_a.toml"),
    ),
    (
        "wmtc_part1_config_a.toml",
        include_str!("../../scenes/wmtc_part1_config_a.toml"),
    ),
    (
        "wmtc_part1_config_b.toml",
        include_str!("../../scenes/wmtc_part1_config_b.toml"),
    ),
];

fn shipped(name: &str) -> anyhow::Result<Scenario> {
    let (_, text) = SCENES
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| anyhow::anyhow!("no shipped scene {name}"))?;
    Ok(Scenario::parse(Path::new(name), text, &[])?)
}

/// The thermal nodes' cost on the scooter launches: the same run with and without them
/// (`System::thermal = None`), medians of interleaved repeats so drift hits both alike.
fn bench_thermal(repeat: usize) -> anyhow::Result<()> {
    for name in ["scooter_config_a.toml", "scooter_config_b.toml"] {
        let s = shipped(name)?;
        let mut bare = s.system.clone();
        bare.thermal = None;
        let (mut with, mut without) = (Vec::new(), Vec::new());
        let (mut r_with, mut r_without) = (None, None);
        for _ in 0..repeat.max(1) * 20 {
            without.push(median_secs(1, || {
                r_without = Some(sim::simulate(&bare, &s.sim, &mut NullSink));
            }));
            with.push(median_secs(1, || {
                r_with = Some(sim::simulate(&s.system, &s.sim, &mut NullSink));
            }));
        }
        let (r_with, r_without) = match (r_with, r_without) {
            (Some(a), Some(b)) => (a?, b?),
            _ => anyhow::bail!("no run was timed"),
        };
        let n = with.len();
        let (w, wo) = (median(with), median(without));
        // What bounds the difference: the work per evaluation (the cooling law's power) or
        // the steps (the nodes' error in the step control).
        outln!(
            "thermal {name}: {:.1} µs with the thermal nodes, {:.1} µs without, {:+.1} % (target at most +10 %; median of {}); {} against {} evaluations",
            s_to_us(w),
            s_to_us(wo),
            100.0 * (w / wo - 1.0),
            n,
            r_with.evaluations,
            r_without.evaluations
        );
    }
    Ok(())
}

/// The median of a non-empty list.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median of the wall times of `repeat` calls, s.
pub fn median_secs(repeat: usize, mut f: impl FnMut()) -> f64 {
    median(
        (0..repeat.max(1))
            .map(|_| {
                let start = Instant::now();
                f();
                start.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    if cfg!(debug_assertions) {
        eprintln!("warning: this is a debug build; figures are meaningful only with --release");
    }
    const SECTIONS: [&str; 7] = [
        "sim",
        "sweep",
        "thermal",
        "cycle",
        "surrogate",
        "optimize",
        "record",
    ];
    if let Some(bad) = args.only.iter().find(|o| !SECTIONS.contains(&o.as_str())) {
        return Err(super::UsageError(format!(
            "bench {bad}: no such section; the sections are {}",
            SECTIONS.join(", ")
        ))
        .into());
    }
    let want = |name: &str| args.only.is_empty() || args.only.iter().any(|o| o == name);
    if want("sim") {
        for (name, _) in &SCENES[..3] {
            let s = shipped(name)?;
            let mut summary = None;
            let wall = median_secs(args.repeat * 20, || {
                summary = Some(sim::simulate(&s.system, &s.sim, &mut NullSink));
            });
            let r = summary.ok_or_else(|| anyhow::anyhow!("no run was timed"))??;
            // The targets of the README's performance table (issue 21 for the paper scene).
            let target = if name.starts_with("paper") {
                "at most 30 µs"
            } else {
                "under 1 ms"
            };
            outln!(
                "sim {name}: {:.1} µs per run (target {target}; median of {}), {:.0} simulated s per wall s; {} steps, {} rejected, {} evaluations, {} events",
                s_to_us(wall),
                args.repeat * 20,
                s.sim.duration / wall,
                r.steps,
                r.rejected_steps,
                r.evaluations,
                r.events.len()
            );
        }
    }
    if want("sweep") {
        // The source's grid: 30 preloads × 29 masses × 3 scales × 2 configurations.
        let scene = study::scene()?;
        let pre = super::parse_values(study::PRELOAD_GRID, "preload")?;
        let mass = super::parse_values(study::MASS_GRID, "mass")?;
        let points = crate::sweep::grid(&Configuration::ALL, &pre, &mass, &study::SCALES);
        let never = std::sync::atomic::AtomicBool::new(false);
        let mut per_thread = Vec::new();
        for threads in [1, 2] {
            let mut result = Ok(Vec::new());
            let wall = median_secs(args.repeat, || {
                result = crate::sweep::run(&scene, &points, threads, &|| {}, &never);
            });
            result?;
            per_thread.push(wall);
            outln!(
                "sweep {} designs (source grid, A and B) on {threads} thread(s): {:.3} s, {:.0} designs/s (median of {})",
                points.len(),
                wall,
                points.len() as f64 / wall,
                args.repeat
            );
        }
        outln!(
            "sweep speed-up 1 → 2 threads: {:.2}× (linear would be 2.00×)",
            per_thread[0] / per_thread[1]
        );
    }
    if want("thermal") {
        bench_thermal(args.repeat)?;
    }
    if want("cycle") {
        bench_cycle(args.repeat)?;
    }
    if want("surrogate") {
        bench_surrogate(args.repeat)?;
    }
    if want("optimize") {
        bench_optimize()?;
    }
    if want("record") {
        let tmp = tempfile_dir()?;
        let scene = tmp.join("paper_config_a.toml");
        std::fs::write(&scene, SCENES[2].1)?;
        let out = tmp.join("bench.rrd");
        let wall = median_secs(args.repeat, || {
            let args = record_args(&scene, &out);
            if let Err(e) = super::run_cmd::run(&args) {
                eprintln!("error: {e:#}");
            }
        });
        let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
        outln!(
            "record paper_config_a.toml --save: {:.3} s end to end (median of {}), {:.1} MB",
            wall,
            args.repeat,
            size as f64 / 1e6
        );
        // Pacing: 16 simulated seconds at 8× should take 2 s; what it adds beyond is the cost
        // of pacing (the e2e test checks only the 2 s floor, which load cannot break).
        let paced = median_secs(1, || {
            let mut args = record_args(&scene, &out);
            args.realtime = Some(8.0);
            if let Err(e) = super::run_cmd::run(&args) {
                eprintln!("error: {e:#}");
            }
        });
        let sim_time = shipped("paper_config_a.toml")?.sim.duration;
        let ideal = sim_time / 8.0;
        outln!(
            "record paper_config_a.toml --realtime 8: {paced:.3} s for {ideal:.3} s of paced time ({:+.1} %)",
            100.0 * (paced / ideal - 1.0)
        );
        let _ = std::fs::remove_dir_all(&tmp);
    }
    Ok(())
}

/// The design-search targets: the front after 600 evaluations against a dense 40 × 40 grid
/// over WMTC part 1, and the same search with two toleranced keys and 16 samples.
fn bench_optimize() -> anyhow::Result<()> {
    let tmp = tempfile_dir()?;
    for (name, text) in &SCENES[3..5] {
        let path = tmp.join(name);
        std::fs::write(&path, text)?;
        let tolerance = (*name == "wmtc_part1_config_b.toml").then_some(16);
        let (hv, hv_grid, secs, grid_secs, tol) =
            super::optimize_cmd::bench_front(&path, 600, 40, tolerance)?;
        outln!(
            "optimize {name}: 600 evaluations reach {:.1} % of the 40 × 40 grid's hypervolume ({hv:.4} vs {hv_grid:.4}) in {secs:.1} s (grid {grid_secs:.1} s)",
            100.0 * hv / hv_grid
        );
        if let Some(t) = tol {
            outln!("optimize {name} --tolerance (2 keys, 16 samples, 600 designs): {t:.1} s");
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    Ok(())
}

/// The drive-cycle targets: one WMTC part 1 ride, the source's grid over it, and a recording.
fn bench_cycle(repeat: usize) -> anyhow::Result<()> {
    let scene = shipped("wmtc_part1_config_a.toml")?;
    let pre = super::parse_values(study::PRELOAD_GRID, "preload")?;
    let mass = super::parse_values(study::MASS_GRID, "mass")?;
    let points = crate::sweep::grid(&Configuration::ALL, &pre, &mass, &study::SCALES);
    let never = std::sync::atomic::AtomicBool::new(false);
    let mut result = Ok(Vec::new());
    let wall = median_secs(repeat.min(3), || {
        result = crate::sweep::run(&scene, &points, 2, &|| {}, &never);
    });
    let rows = result?;
    let locked = rows.iter().filter(|r| r.full_engagement.is_some()).count();
    outln!(
        "cycle sweep {} designs over WMTC part 1 (source grid, A and B) on 2 threads: {:.2} s (target at most 8 s), {:.2} ms per design-thread (median of {}); {} lock up at least once",
        points.len(),
        wall,
        s_to_ms(wall * 2.0 / points.len() as f64),
        repeat.min(3),
        locked
    );
    let tmp = tempfile_dir()?;
    for (name, text) in &SCENES[3..] {
        let s = shipped(name)?;
        let mut summary = None;
        let wall = median_secs(repeat * 4, || {
            summary = Some(sim::simulate(&s.system, &s.sim, &mut NullSink));
        });
        let r = summary.ok_or_else(|| anyhow::anyhow!("no run was timed"))??;
        outln!(
            "cycle {name}: {:.2} ms per 600 s ride (target at most 2 ms; median of {}); {} steps, {} rejected, {} evaluations, {} events",
            s_to_ms(wall),
            repeat * 4,
            r.steps,
            r.rejected_steps,
            r.evaluations,
            r.events.len()
        );
        let path = tmp.join(name);
        std::fs::write(&path, text)?;
        let out = tmp.join("cycle.rrd");
        let wall = median_secs(repeat, || {
            let args = record_args(&path, &out);
            if let Err(e) = super::run_cmd::run(&args) {
                eprintln!("error: {e:#}");
            }
        });
        let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
        outln!(
            "cycle {name} --save: {:.2} s end to end (target at most 1.5 s; median of {repeat}), {:.1} MB (at most 30 MB)",
            wall,
            size as f64 / 1e6,
        );
    }
    let _ = std::fs::remove_dir_all(&tmp);
    Ok(())
}

fn record_args(scene: &Path, out: &Path) -> super::RunArgs {
    super::RunArgs {
        scenes: vec![scene.to_owned()],
        vary: None,
        realtime: None,
        solver_trace: false,
        around: None,
        window: 0.2,
        save: Some(out.to_owned()),
        spawn: false,
        connect: None,
        stdout: false,
        summary_json: None,
        events: false,
        series_csv: None,
        quiet: true,
        set: super::SetArgs { set: Vec::new() },
    }
}

fn tempfile_dir() -> anyhow::Result<PathBuf> {
    let dir = std::env::temp_dir().join(format!("clutchsim-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

fn bench_surrogate(repeat: usize) -> anyhow::Result<()> {
    let scene = study::scene()?;
    for config in Configuration::ALL {
        let designs = study::random_designs(2000, 2026, config);
        let model = study::shipped_model(config)?;
        let mut correct = 0;
        let p = model.predict_designs(&designs);
        for (d, p) in designs.iter().zip(&p) {
            let row = crate::sweep::evaluate(&scene, d)?;
            if (*p >= 0.5) == row.full_engagement.is_some() {
                correct += 1;
            }
        }
        outln!(
            "surrogate {config}: accuracy {:.4} on {} random off-grid designs labelled by simulation",
            correct as f64 / designs.len() as f64,
            designs.len(),
        );
        let grid_secs = median_secs(repeat * 4, || {
            let _ = crate::viz::heatmap::ProbabilityGrid::predict(
                &model,
                study::PRELOAD_RANGE_N,
                study::MASS_RANGE_KG,
                1.0,
                200,
            );
        });
        let one = median_secs(repeat * 4, || {
            for d in &designs {
                std::hint::black_box(model.predict(d.preload, d.mass, d.scale));
            }
        }) / designs.len() as f64;
        let sim = median_secs(repeat * 4, || {
            for d in designs.iter().take(200) {
                let _ = std::hint::black_box(crate::sweep::evaluate(&scene, d));
            }
        }) / 200.0;
        // The source's way: the same model in 10⁶ fixed steps of 0.1 ms over the 100 s drive.
        let mut fixed = scene.clone();
        fixed.sim.tolerances.max_step = 1e-4;
        let d0: DesignPoint = designs[0];
        let fixed_secs = median_secs(repeat.min(3), || {
            let _ = std::hint::black_box(crate::sweep::evaluate(&fixed, &d0));
        });
        outln!(
            "surrogate {config}: one design in 10^6-step fixed-step style (max step 0.1 ms) {:.0} ms, {:.0}× the prediction",
            s_to_ms(fixed_secs),
            fixed_secs / one
        );
        outln!(
            "surrogate {config}: 200×200 heatmap {:.1} ms; one design {:.2} µs predicted vs {:.1} µs simulated ({:.0}× faster)",
            s_to_ms(grid_secs),
            s_to_us(one),
            s_to_us(sim),
            sim / one
        );
    }
    // Training the paper's network for 1000 epochs on the source grid.
    let samples: Vec<crate::surrogate::Sample> = study::source_grid()?
        .iter()
        .filter(|l| l.point.config == Configuration::A)
        .map(|l| crate::surrogate::Sample::of(&l.point, l.engaged))
        .collect();
    let cfg = crate::surrogate::TrainConfig::default();
    let wall = median_secs(1, || {
        let _ = crate::surrogate::train(&samples, &cfg, &mut |_, _| {});
    });
    outln!(
        "surrogate training: {} epochs on {} designs (A) in {:.2} s",
        cfg.epochs,
        samples.len(),
        wall
    );
    Ok(())
}
