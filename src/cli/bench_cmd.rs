//! `clutchsim bench`: the performance figures the issues set targets for, measured in this
//! process (build with --release). Medians over repeats; nothing here is a test.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::BenchArgs;
use crate::scene::Scenario;
use crate::sim::{self, NullSink};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// Median of the wall times of `repeat` calls, s.
pub fn median_secs(repeat: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..repeat.max(1))
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    if cfg!(debug_assertions) {
        eprintln!("warning: this is a debug build; figures are meaningful only with --release");
    }
    let want = |name: &str| args.only.is_empty() || args.only.iter().any(|o| o == name);
    let dir = scenes_dir();
    if want("sim") {
        for name in [
            "scooter_config_a.toml",
            "scooter_config_b.toml",
            "paper_config_a.toml",
        ] {
            let s = Scenario::load(&dir.join(name), &[])?;
            let mut summary = None;
            let wall = median_secs(args.repeat * 20, || {
                summary = Some(sim::simulate(&s.system, &s.sim, &mut NullSink));
            });
            let r = summary.expect("ran at least once")?;
            println!(
                "sim {name}: {:.1} µs per run (median of {}), {:.0} simulated s per wall s; {} steps, {} rejected, {} evaluations, {} events",
                wall * 1e6,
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
        let scene = Scenario::load(&dir.join("scooter_config_a.toml"), &[])?;
        let pre = super::parse_values("22.5:675:22.5", "preload")?;
        let mass = super::parse_values("0.01:0.15:0.005", "mass")?;
        let points = crate::sweep::grid(
            &crate::physics::Configuration::ALL,
            &pre,
            &mass,
            &[0.95, 0.975, 1.0],
        );
        let never = std::sync::atomic::AtomicBool::new(false);
        let mut per_thread = Vec::new();
        for threads in [1, 2] {
            let wall = median_secs(args.repeat, || {
                let _ = crate::sweep::run(&scene, &points, threads, &|| {}, &never);
            });
            per_thread.push(wall);
            println!(
                "sweep {} designs (source grid, A and B) on {threads} thread(s): {:.3} s, {:.0} designs/s (median of {})",
                points.len(),
                wall,
                points.len() as f64 / wall,
                args.repeat
            );
        }
        println!(
            "sweep speed-up 1 → 2 threads: {:.2}× (linear would be 2.00×)",
            per_thread[0] / per_thread[1]
        );
    }
    if want("record") {
        let tmp = tempfile_dir()?;
        let scene = dir.join("paper_config_a.toml");
        let out = tmp.join("bench.rrd");
        let wall = median_secs(args.repeat, || {
            let args = super::RunArgs {
                scene: scene.clone(),
                save: Some(out.clone()),
                spawn: false,
                connect: None,
                stdout: false,
                summary_json: None,
                quiet: true,
                set: super::SetArgs { set: Vec::new() },
            };
            if let Err(e) = super::run_cmd::run(&args) {
                eprintln!("error: {e:#}");
            }
        });
        let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
        println!(
            "record paper_config_a.toml --save: {:.3} s end to end (median of {}), {:.1} MB",
            wall,
            args.repeat,
            size as f64 / 1e6
        );
        let _ = std::fs::remove_dir_all(&tmp);
    }
    Ok(())
}

fn tempfile_dir() -> anyhow::Result<PathBuf> {
    let dir = std::env::temp_dir().join(format!("clutchsim-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}
