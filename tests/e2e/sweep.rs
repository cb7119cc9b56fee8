use super::{clutchsim, scene, text};

const GRID: [&str; 6] = [
    "--preload-n",
    "60:300:80",
    "--mass-kg",
    "0.05,0.1",
    "--geo-scale",
    "0.975,1.0",
];

#[test]
fn shards_merge_to_the_single_process_csv_byte_for_byte() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("scooter_config_a.toml");
    let mut args = vec![
        "sweep",
        s.as_str(),
        "--out",
        "whole.csv",
        "-q",
        "--threads",
        "2",
    ];
    args.extend(GRID);
    assert!(clutchsim(dir.path(), &args).status.success());
    for k in ["1/3", "2/3", "3/3"] {
        let out = format!("part{}.csv", &k[..1]);
        let mut a = vec![
            "sweep",
            s.as_str(),
            "--out",
            out.as_str(),
            "-q",
            "--threads",
            "1",
            "--shard",
            k,
        ];
        a.extend(GRID);
        let o = clutchsim(dir.path(), &a);
        assert!(o.status.success(), "{:?}", text(&o));
    }
    let o = clutchsim(
        dir.path(),
        &[
            "merge",
            "part3.csv",
            "part1.csv",
            "part2.csv",
            "--out",
            "merged.csv",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    // A merge says what it wrote.
    assert_eq!(text(&o).0, "wrote merged.csv: 16 designs from 3 parts\n");
    let whole = std::fs::read(dir.path().join("whole.csv")).expect("whole");
    assert_eq!(
        std::fs::read(dir.path().join("merged.csv")).expect("merged"),
        whole
    );
    let csv = String::from_utf8(whole).expect("utf8");
    assert!(csv.starts_with(
        "config,spring_preload_n,shoe_mass_kg,geo_scale,contact_speed_rad_s,contact_speed_rpm,engaged,full_engagement_rpm,lockup_time_s,drum_peak_c,shoe_peak_c,interface_peak_c,wear_mm3\n"
    ));
    // The scene's configuration only (A), 4 preloads × 2 masses × 2 scales.
    assert_eq!(csv.lines().count(), 1 + 4 * 2 * 2);
}

#[test]
fn bad_sweep_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("scooter_config_a.toml");
    for (flag, value, needle) in [
        ("--preload-n", "100:10:5", "--preload-n"),
        ("--mass-kg", "-0.1", "--mass-kg"),
        ("--shard", "4/3", "--shard"),
        ("--config", "A,C", "--config"),
    ] {
        let mut args = vec![
            "sweep",
            s.as_str(),
            "--out",
            "x.csv",
            "--preload-n",
            "100",
            "--mass-kg",
            "0.1",
        ];
        args.extend([flag, value]);
        let o = clutchsim(dir.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{flag} {value}: {:?}", text(&o));
        assert!(text(&o).1.contains(needle), "{:?}", text(&o));
        assert!(!dir.path().join("x.csv").exists());
    }
    std::fs::write(dir.path().join("junk.csv"), "a,b\n1,2\n").expect("write");
    let o = clutchsim(dir.path(), &["merge", "junk.csv", "--out", "m.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).1.contains("junk.csv has no .meta.json"),
        "{:?}",
        text(&o)
    );
    let o = clutchsim(
        dir.path(),
        &["merge", "junk.csv", "--out", "m.csv", "--allow-partial"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("junk.csv: line 1"), "{:?}", text(&o));
}

/// Over a drive cycle the first lock-up speed rises with the shoe mass (0.06 kg: 3266 rpm,
/// 0.08: 3300, 0.1: 3349 at 180 N over WMTC part 1 in A; by `run --set`), where a launch has it
/// falling: the search must not assume a direction. A vehicle speed is a target too: locked in
/// second gear, 60 km/h is v·n2/r_r = 16.667 × 5/0.2364 rad/s = 3366.2 rpm.
#[test]
fn design_finds_roots_whichever_way_the_lock_up_speed_goes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("wmtc_part1_config_a.toml");
    let o = clutchsim(
        dir.path(),
        &[
            "design",
            &s,
            "--target-rpm",
            "3300",
            "--preload-n",
            "180",
            "--range",
            "0.06",
            "0.1",
            "--json",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let rpm = v["full_engagement_rpm"].as_f64().expect("rpm");
    assert!((rpm - 3300.0).abs() < 0.33, "{v}");
    let m = v["shoe_mass_kg"].as_f64().expect("mass");
    assert!(m > 0.06 && m < 0.1, "{v}");
    // A vehicle speed, converted by hand above.
    let o = clutchsim(
        dir.path(),
        &[
            "design",
            &s,
            "--target-km-h",
            "60",
            "--preload-n",
            "180",
            "--range",
            "0.1",
            "0.12",
            "--json",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let target = v["target_rpm"].as_f64().expect("target");
    assert!((target - 3366.2).abs() < 0.05, "{v}");
    // No vehicle, no vehicle speed.
    let o = clutchsim(
        dir.path(),
        &[
            "design",
            &scene("paper_config_a.toml"),
            "--target-km-h",
            "60",
            "--mass-kg",
            "0.2",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("has no vehicle"), "{:?}", text(&o));
}

#[test]
fn design_finds_the_preload_for_a_target_speed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("scooter_config_b.toml");
    let o = clutchsim(
        dir.path(),
        &[
            "design",
            s.as_str(),
            "--target-rpm",
            "5500",
            "--mass-kg",
            "0.1",
            "--json",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["config"], "B");
    let rpm = v["full_engagement_rpm"].as_f64().expect("rpm");
    assert!((rpm - 5500.0).abs() < 5.5, "{rpm}");
    let o = clutchsim(
        dir.path(),
        &[
            "design",
            s.as_str(),
            "--target-rpm",
            "20000",
            "--mass-kg",
            "0.1",
        ],
    );
    // "No design reaches the target" is an answer: exit 3, said on standard output.
    assert_eq!(o.status.code(), Some(3), "{:?}", text(&o));
    assert!(
        text(&o).0.contains("no preload from 22.5 to 675 N"),
        "{:?}",
        text(&o)
    );
    let json = vec![
        "design",
        s.as_str(),
        "--target-rpm",
        "20000",
        "--mass-kg",
        "0.1",
        "--json",
    ];
    let o = clutchsim(dir.path(), &json);
    assert_eq!(o.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["found"], false);
}

#[test]
fn merge_refuses_a_partial_set_and_says_what_is_missing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("scooter_config_a.toml");
    for k in ["1/4", "2/4", "4/4"] {
        let out = format!("p{}.csv", &k[..1]);
        let mut a = vec![
            "sweep",
            s.as_str(),
            "--out",
            out.as_str(),
            "-q",
            "--shard",
            k,
        ];
        a.extend(GRID);
        let o = clutchsim(dir.path(), &a);
        assert!(o.status.success(), "{:?}", text(&o));
        assert!(dir.path().join(format!("{out}.meta.json")).exists());
    }
    let o = clutchsim(
        dir.path(),
        &["merge", "p1.csv", "p2.csv", "p4.csv", "--out", "m.csv"],
    );
    assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
    assert!(
        text(&o).1.contains("missing 3/4 (3 of 4 shards given)"),
        "{:?}",
        text(&o)
    );
    assert!(!dir.path().join("m.csv").exists(), "nothing is written");
    // Duplicates and a shard of another grid are refused too.
    let o = clutchsim(dir.path(), &["merge", "p1.csv", "p1.csv", "--out", "m.csv"]);
    assert!(text(&o).1.contains("given twice"), "{:?}", text(&o));
    let mut a = vec![
        "sweep",
        s.as_str(),
        "--out",
        "x3.csv",
        "-q",
        "--shard",
        "3/4",
    ];
    a.extend(["--preload-n", "60,140,200,300", "--mass-kg", "0.1"]);
    assert!(clutchsim(dir.path(), &a).status.success());
    let o = clutchsim(
        dir.path(),
        &[
            "merge", "p1.csv", "p2.csv", "x3.csv", "p4.csv", "--out", "m.csv",
        ],
    );
    assert!(text(&o).1.contains("another grid"), "{:?}", text(&o));
    // An edited CSV no longer matches its description.
    std::fs::copy(dir.path().join("p1.csv"), dir.path().join("e.csv")).expect("copy");
    std::fs::copy(
        dir.path().join("p2.csv.meta.json"),
        dir.path().join("e.csv.meta.json"),
    )
    .expect("copy");
    let o = clutchsim(dir.path(), &["merge", "e.csv", "--out", "m.csv"]);
    assert!(text(&o).1.contains("describes another"), "{:?}", text(&o));
    // --allow-partial merges and says what is missing.
    let o = clutchsim(
        dir.path(),
        &[
            "merge",
            "p1.csv",
            "p2.csv",
            "p4.csv",
            "--out",
            "m.csv",
            "--allow-partial",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    assert!(text(&o).1.contains("missing 3/4"), "{:?}", text(&o));
}

#[test]
fn a_sweep_recording_reads_back_with_its_maps_and_series() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("scooter_config_a.toml");
    let mut args = vec![
        "sweep",
        s.as_str(),
        "--out",
        "g.csv",
        "--save",
        "g.rrd",
        "-q",
        "--configs",
        "A,B",
    ];
    args.extend(GRID);
    let o = clutchsim(dir.path(), &args);
    assert!(o.status.success(), "{:?}", text(&o));
    let (rows, _, blueprint) = super::recording::read_back(&dir.path().join("g.rrd"));
    assert!(blueprint, "a layout is stored");
    for c in ["A", "B"] {
        assert!(
            rows.keys().any(|k| k.starts_with(&format!("/sweep/{c}/"))),
            "configuration {c}: {:?}",
            rows.keys().collect::<Vec<_>>()
        );
    }
    // The maps get the window: both side panels and the time panel collapsed (2).
    let rrd = dir.path().join("g.rrd");
    for panel in ["/selection_panel", "/blueprint_panel", "/time_panel"] {
        assert_eq!(
            super::recording::panel_state(&rrd, panel),
            Some(2),
            "{panel}"
        );
    }
    // The heading names what was swept, both configurations and the grid.
    let about = super::recording::document_text(&rrd, "/sweep/about");
    assert!(
        about.starts_with(
            "## Sweep of Electric scooter: configurations A and B, preload 60…300 N (4 values) × shoe mass 0.05…0.1 kg (2 values), geo_scale 0.975…1 (2 values)"
        ),
        "{about}"
    );
    // One tab set per configuration, the map in front, and every title its own.
    let texts = super::recording::blueprint_texts(&rrd);
    let titles: Vec<&String> = texts
        .iter()
        .filter(|t| t.starts_with("A: ") || t.starts_with("B: "))
        .collect();
    let mut unique = titles.clone();
    unique.sort();
    unique.dedup();
    assert!(
        titles.len() >= 8 && unique.len() == titles.len(),
        "{titles:?}"
    );
}

#[test]
fn a_sweep_over_a_cycle_adds_the_ride_columns() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = clutchsim(
        dir.path(),
        &[
            "sweep",
            &scene("wmtc_part1_config_a.toml"),
            "--preload-n",
            "90,135",
            "--mass-kg",
            "0.1",
            "--out",
            "c.csv",
            "-q",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    let csv = std::fs::read_to_string(dir.path().join("c.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "config,spring_preload_n,shoe_mass_kg,geo_scale,contact_speed_rad_s,contact_speed_rpm,\
             engaged,full_engagement_rpm,lockup_time_s,upshifts,downshifts,slip_time_s,\
             clutch_heat_j,speed_error_rms_km_h,lock_ups,time_missed_s,drum_peak_c,shoe_peak_c,\
             interface_peak_c,wear_mm3,life_km"
        )
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2, "2 preloads × the scene's configuration");
    for r in &rows {
        assert_eq!(r.len(), 21);
        let upshifts: usize = r[9].parse().expect("count");
        let lock_ups: usize = r[14].parse().expect("count");
        assert!(upshifts >= 1 && lock_ups <= upshifts, "{r:?}");
        // The thermal columns: peaks above a 25 °C ambient, the interface above the drum, the
        // drum the hotter node, some wear.
        let num = |k: usize| r[k].parse::<f64>().expect("number");
        let (drum, shoe, interface, wear) = (num(16), num(17), num(18), num(19));
        assert!(
            interface > drum && drum > shoe && shoe > 25.0 && wear > 0.0,
            "{r:?}"
        );
        // Part 1 is 4.07 km: the lining's life is that distance times the wear limit over the
        // wear, far more than one ride.
        assert!(num(15) >= 0.0 && num(20) > 1000.0, "{r:?}");
    }
}

/// `--param` sweeps any scene key and `--column` adds any summary number: a row's figures are
/// the ones `run --set` of its design gives, a cycle sweep has the default cycle columns, the
/// shards of such a grid merge into the whole, and the network refuses to learn from it.
#[test]
fn a_sweep_over_any_key_reports_any_number_and_merges() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("wmtc_part1_config_b.toml");
    let base = [
        "sweep",
        s.as_str(),
        "--preload-n",
        "135",
        "--mass-kg",
        "0.1",
        "--param",
        "load.vehicle_mass_kg=150,250",
        "--column",
        "shifts.lock_up_accel_step_m_s2.max_abs",
        "-q",
    ];
    let mut whole = base.to_vec();
    whole.extend(["--out", "whole.csv"]);
    let o = clutchsim(dir.path(), &whole);
    assert!(o.status.success(), "{:?}", text(&o));
    let csv = std::fs::read_to_string(dir.path().join("whole.csv")).expect("csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(header[4], "load.vehicle_mass_kg");
    for c in ["lock_ups", "time_missed_s", "drum_peak_c", "life_km"] {
        assert!(header.contains(&c), "{c}: {header:?}");
    }
    assert_eq!(
        header.last(),
        Some(&"shifts.lock_up_accel_step_m_s2.max_abs")
    );
    let heavy: Vec<&str> = lines.nth(1).expect("the 250 kg row").split(',').collect();
    assert_eq!(heavy[4], "250");
    let col = |name: &str| {
        let k = header.iter().position(|h| *h == name).expect(name);
        heavy[k].parse::<f64>().expect("a number")
    };
    let o = clutchsim(
        dir.path(),
        &[
            "run",
            s.as_str(),
            "--set",
            "load.vehicle_mass_kg=250",
            "--summary-json",
            "run.json",
            "-q",
        ],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("run.json")).expect("json"))
            .expect("parses");
    assert_eq!(
        col("lock_ups"),
        run["cycle"]["lock_ups"].as_f64().expect("n")
    );
    assert_eq!(
        col("clutch_heat_j"),
        run["cycle"]["clutch_heat_j"].as_f64().expect("n")
    );
    assert_eq!(col("life_km"), run["wear"]["life_km"].as_f64().expect("n"));
    assert_eq!(
        col("shifts.lock_up_accel_step_m_s2.max_abs"),
        run["shifts"]["lock_up_accel_step_m_s2"]["max_abs"]
            .as_f64()
            .expect("n")
    );
    for k in ["1/2", "2/2"] {
        let out = format!("part{}.csv", &k[..1]);
        let mut a = base.to_vec();
        a.extend(["--out", out.as_str(), "--shard", k]);
        let o = clutchsim(dir.path(), &a);
        assert!(o.status.success(), "{:?}", text(&o));
    }
    let o = clutchsim(
        dir.path(),
        &["merge", "part2.csv", "part1.csv", "--out", "merged.csv"],
    );
    assert!(o.status.success(), "{:?}", text(&o));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("merged.csv")).expect("merged"),
        csv
    );
    let o = clutchsim(
        dir.path(),
        &["train", "--sweep", "whole.csv", "--out", "m.safetensors"],
    );
    assert_eq!(o.status.code(), Some(2), "{:?}", text(&o));
    assert!(
        text(&o).1.contains("also varies load.vehicle_mass_kg"),
        "{:?}",
        text(&o)
    );
    assert!(!dir.path().join("m.safetensors").exists());
}

/// Each refusal of `--param` and `--column` names the flag, the key or path and what is
/// allowed, exits 2 and writes nothing.
#[test]
fn bad_params_and_columns_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("scooter_config_a.toml");
    for (args, needle) in [
        (
            &["--param", "load.vehicle_mass=150:250:50"][..],
            "load.vehicle_mass: unknown key `vehicle_mass` (did you mean `vehicle_mass_kg`?)",
        ),
        (
            &["--param", "load.vehicle_mass_kg=0:200:100"][..],
            "load.vehicle_mass_kg: 0 is out of range: allowed 10 <= vehicle_mass_kg <= 5000",
        ),
        (
            &["--param", "clutch.shoe_mass_kg=0.1,0.2"][..],
            "sweep it with --mass-kg",
        ),
        (
            &["--param", "load.vehicle_mass_kg"][..],
            "expected KEY=A:B:STEP",
        ),
        (
            &["--mass-kg", "0.1", "--column", "wear.volume_mm"][..],
            "--column wear.volume_mm: not a number of the run summary; did you mean wear.volume_mm3?",
        ),
        (
            &["--mass-kg", "0.1", "--column", "cycle.lock_ups"][..],
            "this scene's run summary has no `cycle` numbers",
        ),
        (&[][..], "give what to sweep"),
    ] {
        let mut a = vec!["sweep", s.as_str(), "--out", "x.csv"];
        a.extend(args);
        let o = clutchsim(dir.path(), &a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {:?}", text(&o));
        assert!(text(&o).1.contains(needle), "{args:?}: {:?}", text(&o));
        assert!(!dir.path().join("x.csv").exists());
    }
}

/// The shipped grid (`assets/source_grid.csv`, the networks' training data) is what the
/// simulator gives now: a slice of it (two preloads, every mass, two scales, A and B, 232
/// designs) swept again matches its rows, text fields exactly and numbers to 1e-9 (another
/// platform's libm may round `exp` or `powf` an ulp the other way). A change of the physics
/// that moves a figure must regenerate the grid and the models (README, "Shipped models").
#[test]
fn the_shipped_grid_is_what_the_sweep_gives_now() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("scooter_config_a.toml");
    let args = [
        "sweep",
        s.as_str(),
        "--preload-n",
        "135,562.5",
        "--mass-kg",
        "0.01:0.15:0.005",
        "--geo-scale",
        "0.95,1.0",
        "--config",
        "A,B",
        "--out",
        "slice.csv",
        "-q",
    ];
    let o = clutchsim(dir.path(), &args);
    assert!(o.status.success(), "{:?}", text(&o));
    let slice = std::fs::read_to_string(dir.path().join("slice.csv")).expect("slice");
    let shipped = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/source_grid.csv"),
    )
    .expect("shipped grid");
    let key = |row: &str| row.splitn(5, ',').take(4).collect::<Vec<_>>().join(",");
    let rows: std::collections::HashMap<String, &str> =
        shipped.lines().skip(1).map(|r| (key(r), r)).collect();
    let mut lines = slice.lines();
    assert_eq!(lines.next(), shipped.lines().next(), "the header");
    let mut n = 0;
    for row in lines {
        let want = rows
            .get(&key(row))
            .unwrap_or_else(|| panic!("{} not in the grid", key(row)));
        let (got, shipped_row): (Vec<_>, Vec<_>) =
            (row.split(',').collect(), want.split(',').collect());
        assert_eq!(got.len(), shipped_row.len());
        for (a, b) in got.iter().zip(&shipped_row) {
            let same = match (a.parse::<f64>(), b.parse::<f64>()) {
                (Ok(x), Ok(y)) => (x - y).abs() <= 1e-9 * y.abs().max(1e-300),
                _ => a == b,
            };
            assert!(
                same,
                "{row}\nagainst the shipped\n{want}\nregenerate assets/source_grid.csv and the models"
            );
        }
        n += 1;
    }
    assert_eq!(n, 2 * 29 * 2 * 2);
}
