//! `clutchsim optimize`: the front is feasible, non-dominated and simulated (a rerun of a row
//! reproduces it), deterministic for a seed, robust with tolerances, and bad input is refused.

use super::{clutchsim, scene, text};

fn rows(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    (header, rows)
}

#[test]
fn a_cycle_front_is_feasible_non_dominated_and_reproducible() {
    let dir = tempfile::tempdir().expect("tempdir");
    let wmtc = scene("wmtc_part1_config_b.toml");
    let args = |out: &str| {
        vec![
            "optimize".to_string(),
            wmtc.clone(),
            "--param".into(),
            "clutch.shoe_mass_kg=0.05:0.2".into(),
            "--param".into(),
            "clutch.spring_preload_n=20:700".into(),
            "--minimize".into(),
            "cycle.clutch_heat_j".into(),
            "--minimize".into(),
            "shifts.lock_up_accel_step_m_s2.max_abs".into(),
            "--require".into(),
            "cycle.lock_ups>=1".into(),
            "--budget".into(),
            "24".into(),
            "--population".into(),
            "8".into(),
            "--seed".into(),
            "3".into(),
            "--out".into(),
            out.into(),
        ]
    };
    let mut first = args("f1.csv");
    first.extend([
        "--best-scene".into(),
        "best.toml".into(),
        "--save".into(),
        "f1.rrd".into(),
    ]);
    let first: Vec<&str> = first.iter().map(String::as_str).collect();
    let o = clutchsim(dir.path(), &first);
    let (stdout, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(stdout.contains("from 24 evaluations"), "{stdout}");
    assert!(
        stdout.contains("the budget of 24 evaluations is spent"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(dir.path().join("f1.csv")).expect("front");
    let (header, front) = rows(&csv);
    assert_eq!(
        header,
        [
            "clutch.shoe_mass_kg",
            "clutch.spring_preload_n",
            "cycle.clutch_heat_j",
            "shifts.lock_up_accel_step_m_s2.max_abs",
            "cycle.lock_ups"
        ]
    );
    assert!(!front.is_empty());
    for (i, a) in front.iter().enumerate() {
        assert!(a[4] >= 1.0, "infeasible row {a:?}");
        for b in &front {
            let dominated = b[2] <= a[2] && b[3] <= a[3] && (b[2] < a[2] || b[3] < a[3]);
            assert!(!dominated, "row {i} {a:?} is dominated by {b:?}");
        }
    }
    // Sorted by the first objective.
    assert!(front.windows(2).all(|w| w[0][2] <= w[1][2]), "{csv}");
    // A plain run of the first row's design gives its numbers to 1e-9.
    let r = &front[0];
    let run = clutchsim(
        dir.path(),
        &[
            "run",
            &wmtc,
            "--set",
            &format!("clutch.shoe_mass_kg={}", r[0]),
            "--set",
            &format!("clutch.spring_preload_n={}", r[1]),
            "--summary-json",
            "-",
            "-q",
        ],
    );
    let j: serde_json::Value = serde_json::from_slice(&run.stdout).expect("json");
    let heat = j["cycle"]["clutch_heat_j"].as_f64().expect("heat");
    assert!((heat - r[2]).abs() <= 1e-9 * heat, "{heat} vs {}", r[2]);
    let step = j["shifts"]["lock_up_accel_step_m_s2"]["max_abs"]
        .as_f64()
        .expect("step");
    assert!(
        (step - r[3]).abs() <= 1e-9 * step.abs().max(1e-12),
        "{step} vs {}",
        r[3]
    );
    // The knee's scene checks and runs to one of the front's rows.
    let o = clutchsim(
        dir.path(),
        &["run", "best.toml", "--summary-json", "-", "-q"],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let heat = j["cycle"]["clutch_heat_j"].as_f64().expect("heat");
    // The same ride to the last bit, read back within an ulp: serde_json's default float
    // parser (without its `float_roundtrip` feature) reads 15809.202686324023 as
    // 15809.202686324024, where the CSV's `str::parse` is exact.
    let same = |r: &Vec<f64>| (r[2] - heat).abs() <= 2.0 * f64::EPSILON * heat.abs();
    assert!(front.iter().any(same), "{heat} not in {csv}");
    // The recording holds the search and the knee's own ride.
    let (rec_rows, _, blueprint) = super::recording::read_back(&dir.path().join("f1.rrd"));
    assert!(blueprint);
    for path in [
        "/search/objectives/front",
        "/search/parameters/front",
        "/search/hypervolume/front",
        "/search/about",
    ] {
        assert!(rec_rows.contains_key(path), "{path} missing");
    }
    assert!(
        rec_rows
            .get("/runs/knee/plots/vehicle_km_h/vehicle")
            .is_some_and(|&n| n > 0),
        "the knee's ride is missing"
    );
    // The same seed gives the same file.
    let second = args("f2.csv");
    let second: Vec<&str> = second.iter().map(String::as_str).collect();
    assert!(clutchsim(dir.path(), &second).status.success());
    assert_eq!(
        std::fs::read(dir.path().join("f2.csv")).expect("f2"),
        csv.as_bytes()
    );
}

/// With tolerances: a tolerance of 0 % gives the nominal result; a requirement at quantile 1
/// holds for every sample (checked by running the samples' extremes).
#[test]
fn tolerances_of_zero_are_the_nominal_design_and_quantile_one_holds_for_all() {
    let dir = tempfile::tempdir().expect("tempdir");
    let paper = scene("paper_config_a.toml");
    let base = [
        "optimize",
        paper.as_str(),
        "--param",
        "clutch.spring_preload_n=30:80",
        "--minimize",
        "full_engagement.input_rpm",
        "--maximize",
        "shifts.upshift_duration_s.max",
        "--budget",
        "16",
        "--population",
        "8",
        "--json",
    ];
    let json = |extra: &[&str]| -> serde_json::Value {
        let mut a = base.to_vec();
        a.extend_from_slice(extra);
        a.extend(["--out", "f.csv"]);
        let o = clutchsim(dir.path(), &a);
        assert!(o.status.success(), "{:?}", text(&o));
        serde_json::from_slice(&o.stdout).expect("json")
    };
    let nominal = json(&[]);
    let zero = json(&[
        "--tolerance",
        "clutch.spring_preload_n=0%",
        "--samples",
        "4",
    ]);
    assert_eq!(nominal["front"], zero["front"]);
    // ±20 % on the preload, all of 4 samples must lock up below 6000 rpm.
    let robust = json(&[
        "--tolerance",
        "clutch.spring_preload_n=20%",
        "--samples",
        "4",
        "--quantile",
        "1",
        "--require",
        "full_engagement.input_rpm<6000",
    ]);
    for row in robust["front"].as_array().expect("front") {
        let f = row["clutch.spring_preload_n"].as_f64().expect("preload");
        // The lock-up speed rises with the preload: the +20 % variant is the worst case.
        let o = clutchsim(
            dir.path(),
            &[
                "run",
                &paper,
                "--set",
                &format!("clutch.spring_preload_n={}", f * 1.2),
                "--summary-json",
                "-",
                "-q",
            ],
        );
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        let rpm = j["full_engagement"]["input_rpm"]
            .as_f64()
            .expect("locks up");
        assert!(rpm < 6000.0, "preload {f} × 1.2 locks up at {rpm}");
    }
}

#[test]
fn bad_optimize_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let paper = scene("paper_config_a.toml");
    let refused = |extra: &[&str], says: &str| {
        let mut a = vec!["optimize", paper.as_str(), "--out", "f.csv"];
        a.extend_from_slice(extra);
        let o = clutchsim(dir.path(), &a);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {:?}", text(&o));
        assert!(text(&o).1.contains(says), "{extra:?}: {}", text(&o).1);
    };
    let p = ["--param", "clutch.spring_preload_n=30:80"];
    let with = |more: &[&'static str]| {
        let mut v: Vec<&str> = p.to_vec();
        v.extend_from_slice(more);
        v
    };
    refused(
        &with(&["--minimize", "energy_j.clutch_hea"]),
        "--minimize energy_j.clutch_hea: not a number of the run summary; did you mean energy_j.clutch_heat?",
    );
    // The paper's phases are not a drive cycle.
    refused(
        &with(&["--minimize", "cycle.clutch_heat_j"]),
        "--minimize cycle.clutch_heat_j: this scene's run summary has no `cycle` numbers",
    );
    refused(
        &with(&[]),
        "give at least one --minimize PATH or --maximize PATH",
    );
    refused(
        &[
            "--param",
            "clutch.spring_preload_n=80:30",
            "--minimize",
            "steps",
        ],
        "expected KEY=LO:HI with LO < HI",
    );
    refused(
        &[
            "--param",
            "clutch.spring_preload_n=30:200000",
            "--minimize",
            "steps",
        ],
        "200000 is not accepted: ",
    );
    refused(
        &with(&["--minimize", "steps", "--require", "steps"]),
        "expected PATH OP NUMBER",
    );
    refused(
        &with(&[
            "--minimize",
            "steps",
            "--tolerance",
            "clutch.spring_preload_n=10",
        ]),
        "expected KEY=P%",
    );
    refused(
        &with(&["--minimize", "steps", "--tolerance", "clutch.nope=10%"]),
        "--tolerance clutch.nope: not a number in",
    );
    assert!(!dir.path().join("f.csv").exists());
}
