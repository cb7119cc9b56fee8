use std::path::Path;

use clutchsim::physics::Configuration;
use clutchsim::scene::Scenario;
use clutchsim::surrogate::Model;

use super::{clutchsim, scene, text};

#[test]
fn shipped_models_agree_with_a_fresh_simulation() {
    // Designs inside the source grid's bounds but off its points, labelled by simulating them.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(&root.join("scenes/scooter_config_a.toml"), &[]).expect("scene");
    let mut state: u64 = 7;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for config in Configuration::ALL {
        let path = root.join(format!(
            "assets/model_config_{}.safetensors",
            config.name().to_lowercase()
        ));
        let model = Model::load(&path).expect("shipped model loads");
        model
            .ensure_configuration(config.name(), false)
            .expect("trained for this configuration");
        let (mut agree, n) = (0, 60);
        for _ in 0..n {
            let (f, m, g) = (
                22.5 + 652.5 * next(),
                0.01 + 0.14 * next(),
                0.95 + 0.05 * next(),
            );
            let p = clutchsim::sweep::DesignPoint {
                config,
                preload: f,
                mass: m,
                scale: g,
            };
            let row = clutchsim::sweep::evaluate(&s, &p).expect("simulates");
            if (model.predict(f, m, g) >= 0.5) == row.full_engagement.is_some() {
                agree += 1;
            }
        }
        assert!(agree >= n - 2, "configuration {config}: {agree}/{n} agree");
    }
}

#[test]
fn train_predict_and_heatmap_from_the_command_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("scooter_config_a.toml");
    let o = clutchsim(
        dir.path(),
        &[
            "sweep",
            &s,
            "--preload-n",
            "22.5:675:45",
            "--mass-kg",
            "0.01:0.15:0.01",
            "--configs",
            "A,B",
            "--out",
            "g.csv",
            "-q",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    // Both configurations in the data: the command asks which.
    let o = clutchsim(
        dir.path(),
        &["train", "--data", "g.csv", "--out", "m.safetensors", "-q"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("--config"), "{:?}", text(&o));
    let o = clutchsim(
        dir.path(),
        &[
            "train",
            "--data",
            "g.csv",
            "--config",
            "A",
            "--out",
            "m.safetensors",
            "--epochs",
            "150",
            "--hidden",
            "32,32",
            "-q",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    // Same data and seed: the same file, byte for byte.
    let args2 = [
        "train",
        "--data",
        "g.csv",
        "--config",
        "A",
        "--out",
        "m2.safetensors",
        "--epochs",
        "150",
        "--hidden",
        "32,32",
        "-q",
    ];
    assert!(clutchsim(dir.path(), &args2).status.success());
    assert_eq!(
        std::fs::read(dir.path().join("m.safetensors")).expect("model"),
        std::fs::read(dir.path().join("m2.safetensors")).expect("model")
    );
    let (out, _) = text(&o);
    for needle in [
        "accuracy",
        "ROC-AUC",
        "confusion matrix",
        "wrote m.safetensors",
    ] {
        assert!(out.contains(needle), "{out}");
    }
    let o = clutchsim(
        dir.path(),
        &[
            "predict",
            "--model",
            "m.safetensors",
            "--preload-n",
            "100",
            "--mass-kg",
            "0.12",
            "--json",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let p = v[0]["probability"].as_f64().expect("probability");
    assert!((0.0..=1.0).contains(&p));
    assert_eq!(v[0]["engaged"], p >= 0.5);
    assert_eq!(v[0]["geo_scale"], 1.0);
    std::fs::write(
        dir.path().join("pts.csv"),
        "shoe_mass_kg,spring_preload_n\n0.12,100\n0.02,600\n",
    )
    .expect("write");
    let o = clutchsim(
        dir.path(),
        &[
            "predict",
            "--model",
            "m.safetensors",
            "--points",
            "pts.csv",
            "--json",
        ],
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v.as_array().expect("array").len(), 2);
    assert_eq!(
        v[0]["probability"].as_f64(),
        Some(p),
        "column order does not matter"
    );
    // A model of configuration A is refused for B unless asked.
    let predict_b = |extra: &[&str]| {
        let mut a = vec![
            "predict",
            "--model",
            "m.safetensors",
            "--preload-n",
            "100",
            "--mass-kg",
            "0.1",
            "--config",
            "B",
        ];
        a.extend_from_slice(extra);
        clutchsim(dir.path(), &a)
    };
    let o = predict_b(&[]);
    assert_eq!(o.status.code(), Some(2));
    let o = predict_b(&["--allow-other-config"]);
    assert!(o.status.success());
    let o = clutchsim(
        dir.path(),
        &[
            "heatmap",
            "--model",
            "m.safetensors",
            "--sweep",
            "g.csv",
            "--resolution",
            "50",
            "--save",
            "h.rrd",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    let (rows, _, blueprint) = super::recording::read_back(&dir.path().join("h.rrd"));
    assert!(blueprint);
    for e in [
        "/heatmap/probability",
        "/heatmap/decision_boundary",
        "/heatmap/axes/labels",
        "/heatmap/simulated/engaged",
        "/speed_map/image",
    ] {
        assert!(
            rows.contains_key(e),
            "{e} missing: {:?}",
            rows.keys().collect::<Vec<_>>()
        );
    }
    // A broken model file is refused with its name.
    std::fs::write(dir.path().join("bad.safetensors"), b"not a model").expect("write");
    let o = clutchsim(
        dir.path(),
        &[
            "predict",
            "--model",
            "bad.safetensors",
            "--preload-n",
            "1",
            "--mass-kg",
            "0.1",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("bad.safetensors"), "{:?}", text(&o));
}

/// Runs a shipped scene with `--save` and whether its recording has the engagement map.
fn has_engagement_map(scene_name: &str, extra: &[&str]) -> bool {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene(scene_name);
    // Few frames: only the heatmap matters here.
    let mut args = vec![
        "run",
        s.as_str(),
        "--save",
        "r.rrd",
        "-q",
        "--set",
        "record.rate_hz=2",
        "--set",
        "record.event_window_s=0",
    ];
    args.extend_from_slice(extra);
    let o = clutchsim(dir.path(), &args);
    assert!(o.status.success(), "{:?}", text(&o));
    let (rows, _, _) = super::recording::read_back(&dir.path().join("r.rrd"));
    rows.contains_key("/heatmap/this_design")
}

#[test]
fn the_engagement_map_appears_only_for_scenes_inside_the_networks_study() {
    // The shipped networks learned the source's scooter with its own clutch; corrected physics
    // or another vehicle would make their map wrong, so it is left out there.
    assert!(has_engagement_map("scooter_config_b.toml", &[]));
    assert!(
        has_engagement_map(
            "scooter_config_a.toml",
            &["--set", "clutch.shoe_mass_kg=0.12"]
        ),
        "a design variable may change"
    );
    assert!(!has_engagement_map("scooter_config_a_corrected.toml", &[]));
    assert!(!has_engagement_map(
        "scooter_config_a.toml",
        &["--set", "load.vehicle_mass_kg=150"]
    ));
    assert!(!has_engagement_map("paper_config_a.toml", &[]));
}
