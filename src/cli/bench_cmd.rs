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
            let r = summary.ok_or_else(|| anyhow::anyhow!("no run was timed"))??;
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
    if want("surrogate") {
        bench_surrogate(&dir, args.repeat)?;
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

/// Random designs inside the source grid's bounds (not on the grid), from a fixed seed.
pub fn random_designs(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut state = seed;
    let mut next = move || {
        // splitmix64
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            [
                22.5 + 652.5 * next(),
                0.01 + 0.14 * next(),
                0.95 + 0.05 * next(),
            ]
        })
        .collect()
}

fn bench_surrogate(dir: &Path, repeat: usize) -> anyhow::Result<()> {
    use crate::physics::Configuration;
    use crate::surrogate::Model;
    let scene = Scenario::load(&dir.join("scooter_config_a.toml"), &[])?;
    let designs = random_designs(2000, 2026);
    for config in Configuration::ALL {
        let Some(path) = super::surrogate_cmd::shipped_model(config) else {
            println!("surrogate {config}: no shipped model in assets/");
            continue;
        };
        let model = Model::load(&path)?;
        let mut correct = 0;
        for d in &designs {
            let point = crate::sweep::DesignPoint {
                config,
                preload: d[0],
                mass: d[1],
                scale: d[2],
            };
            let row = crate::sweep::evaluate(&scene, &point)?;
            if (model.predict(d[0], d[1], d[2]) >= 0.5) == row.full_engagement.is_some() {
                correct += 1;
            }
        }
        println!(
            "surrogate {config}: accuracy {:.4} on {} random off-grid designs labelled by simulation ({})",
            correct as f64 / designs.len() as f64,
            designs.len(),
            path.display()
        );
        let grid_secs = median_secs(repeat * 4, || {
            let _ = crate::viz::heatmap::ProbabilityGrid::predict(
                &model,
                (22.5, 675.0),
                (0.01, 0.15),
                1.0,
                200,
            );
        });
        let one = median_secs(repeat * 4, || {
            for d in &designs {
                std::hint::black_box(model.predict(d[0], d[1], d[2]));
            }
        }) / designs.len() as f64;
        let sim = median_secs(repeat * 4, || {
            for d in designs.iter().take(200) {
                let point = crate::sweep::DesignPoint {
                    config,
                    preload: d[0],
                    mass: d[1],
                    scale: d[2],
                };
                let _ = std::hint::black_box(crate::sweep::evaluate(&scene, &point));
            }
        }) / 200.0;
        // The source's way: the same model in 10⁶ fixed steps of 0.1 ms over the 100 s drive.
        let mut fixed = scene.clone();
        fixed.sim.tolerances.max_step = 1e-4;
        let d0 = designs[0];
        let fixed_secs = median_secs(repeat.min(3), || {
            let point = crate::sweep::DesignPoint {
                config,
                preload: d0[0],
                mass: d0[1],
                scale: d0[2],
            };
            let _ = std::hint::black_box(crate::sweep::evaluate(&fixed, &point));
        });
        println!(
            "surrogate {config}: one design in 10^6-step fixed-step style (max step 0.1 ms) {:.0} ms, {:.0}× the prediction",
            fixed_secs * 1e3,
            fixed_secs / one
        );
        println!(
            "surrogate {config}: 200×200 heatmap {:.1} ms; one design {:.2} µs predicted vs {:.1} µs simulated ({:.0}× faster)",
            grid_secs * 1e3,
            one * 1e6,
            sim * 1e6,
            sim / one
        );
    }
    // Training the paper's network for 1000 epochs on the source grid.
    let text = std::fs::read_to_string(dir.join("../assets/source_grid.csv"))?;
    let lines = crate::sweep::parse_csv("source_grid.csv", &text).map_err(anyhow::Error::msg)?;
    let samples: Vec<crate::surrogate::Sample> = lines
        .iter()
        .filter(|l| l.key.0 == "A")
        .map(|l| crate::surrogate::Sample {
            spring_preload_n: l.key.1,
            shoe_mass_kg: l.key.2,
            geo_scale: l.key.3,
            engaged: l.engaged,
        })
        .collect();
    let cfg = crate::surrogate::TrainConfig::default();
    let wall = median_secs(1, || {
        let _ = crate::surrogate::train(&samples, &cfg, &mut |_, _| {});
    });
    println!(
        "surrogate training: {} epochs on {} designs (A) in {:.2} s",
        cfg.epochs,
        samples.len(),
        wall
    );
    Ok(())
}
