use super::{clutchsim, scene, text};

#[test]
fn check_accepts_every_shipped_scene() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenes: Vec<String> = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes"))
        .expect("scenes folder")
        .map(|e| e.expect("entry").path().display().to_string())
        .filter(|p| p.ends_with(".toml"))
        .collect();
    assert!(scenes.len() >= 5);
    let args: Vec<&str> = std::iter::once("check")
        .chain(scenes.iter().map(String::as_str))
        .collect();
    let out = clutchsim(dir.path(), &args);
    assert!(out.status.success(), "{:?}", text(&out));
}

#[test]
fn bad_scenes_exit_2_naming_file_key_line_and_range() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases = [
        (
            "typo.toml",
            "[clutch]\nshoe_mas_kg = 0.1\n",
            vec!["typo.toml:2", "shoe_mas_kg", "did you mean `shoe_mass_kg`"],
        ),
        (
            "range.toml",
            "[clutch]\nmu_static = 0.2\nlining_gap_mm = 7\n",
            vec![
                "range.toml:3",
                "clutch.lining_gap_mm: 7 is out of range: allowed >= 0",
                "smaller than body_clearance_mm",
            ],
        ),
        (
            "syntax.toml",
            "[clutch\n",
            vec!["syntax.toml:1", "invalid TOML"],
        ),
        (
            "lock.toml",
            "[clutch]\nmu_static = 0.9\nmu_dynamic = 0.5\n",
            vec!["self-locks", "0.738"],
        ),
        (
            "config.toml",
            "[gearbox]\nconfiguration = \"C\"\n",
            vec!["config.toml:2", "gearbox.configuration", "A or B"],
        ),
        (
            "fade.toml",
            "[thermal.friction]\ntemperature_c = [20, 200, 100]\nmu_static = [0.2, 0.2, 0.2]\nmu_dynamic = [0.1, 0.1, 0.1]\n",
            vec![
                "fade.toml:2",
                "thermal.friction.temperature_c",
                "rise strictly",
            ],
        ),
        (
            "fade_lock.toml",
            "[thermal.friction]\ntemperature_c = [20]\nmu_static = [0.75]\nmu_dynamic = [0.1]\n",
            vec!["fade_lock.toml:3", "self-lock", "0.738"],
        ),
    ];
    for (name, body, needles) in cases {
        std::fs::write(dir.path().join(name), body).expect("write");
        let out = clutchsim(dir.path(), &["check", name]);
        let (_, err) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: {err:?} should contain {n:?}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
    let out = clutchsim(dir.path(), &["check", "missing.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out).1.contains("missing.toml: cannot read"),
        "{:?}",
        text(&out)
    );
}

#[test]
fn clutch_json_has_the_documented_fields_and_values() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = clutchsim(
        dir.path(),
        &[
            "clutch",
            &scene("paper_clutch.toml"),
            "--rpm",
            "0,1761,4000",
            "--json",
        ],
    );
    assert!(out.status.success(), "{:?}", text(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let w = v["contact_speed_rad_s"].as_f64().expect("number");
    assert!((w - 184.4177).abs() < 1e-3, "{w}");
    assert!((v["self_lock_mu"].as_f64().expect("number") - 0.7383).abs() < 1e-3);
    let pts = v["points"].as_array().expect("points");
    assert_eq!(pts.len(), 3);
    assert_eq!(pts[0]["torque_static_energizing_nm"], 0.0);
    assert_eq!(pts[1]["in_contact"], false);
    let p = &pts[2];
    for key in [
        "rpm",
        "torque_dynamic_energizing_nm",
        "torque_dynamic_deenergizing_nm",
        "torque_static_energizing_nm",
        "torque_static_deenergizing_nm",
        "max_pressure_static_energizing_mpa",
        "swing_angle_deg",
        "in_contact",
    ] {
        assert!(!p[key].is_null(), "missing {key}");
    }
    let te = p["torque_static_energizing_nm"].as_f64().expect("number");
    let td = p["torque_dynamic_energizing_nm"].as_f64().expect("number");
    assert!(te > 2.0 * td, "static {te} vs dynamic {td}");
}

#[test]
fn set_overrides_and_bad_flags() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = scene("paper_clutch.toml");
    let out = clutchsim(
        dir.path(),
        &["clutch", &s, "--json", "--set", "clutch.shoe_mass_kg=0.2"],
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    // ω_e ∝ 1/sqrt(m): doubling the mass divides it by sqrt(2).
    let w = v["contact_speed_rad_s"].as_f64().expect("number");
    assert!((w - 184.4177 / 2f64.sqrt()).abs() < 1e-3, "{w}");
    let out = clutchsim(
        dir.path(),
        &["clutch", &s, "--set", "clutch.shoe_mass_kg=heavy"],
    );
    assert_eq!(out.status.code(), Some(2));
    let out = clutchsim(dir.path(), &["clutch", &s, "--rpm", "10:1:1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out).1.contains("--rpm"));
    let out = clutchsim(dir.path(), &["frobnicate"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn run_summary_json_lists_the_paper_events() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("paper_config_b.toml"),
            "--summary-json",
            "-",
            "-q",
        ],
    );
    assert!(out.status.success(), "{:?}", text(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["config"], "B");
    let kinds: Vec<&str> = v["events"]
        .as_array()
        .expect("events")
        .iter()
        .map(|e| e["kind"].as_str().expect("kind"))
        .collect();
    assert_eq!(
        kinds,
        [
            "shoe_contact",
            "upshift_start",
            "lock_up",
            "break_away",
            "downshift",
            "shoe_release",
            "operating_limit"
        ]
    );
    let fe = &v["full_engagement"];
    assert!(fe["input_rpm"].as_f64().expect("rpm") > 5000.0);
    let e = &v["energy_j"];
    let residual = e["residual"].as_f64().expect("residual").abs();
    assert!(residual < 1e-5 * e["input"].as_f64().expect("input"));
    assert!(v["steps"].as_u64().expect("steps") > 10);
    assert_eq!(v["frames_logged"], 0);
    // The shifts object: counts equal the events, durations are their time differences, and
    // no vehicle means the driven shaft's rad/s² keys (none in m/s²).
    let sh = &v["shifts"];
    let t = |k: &str| {
        v["events"]
            .as_array()
            .expect("events")
            .iter()
            .find(|e| e["kind"] == k)
            .expect(k)["t_s"]
            .as_f64()
            .expect("t")
    };
    assert_eq!(
        (sh["upshifts"].as_u64(), sh["downshifts"].as_u64()),
        (Some(1), Some(1))
    );
    let up = sh["upshift_duration_s"]["mean"].as_f64().expect("upshift");
    assert!(
        (up - (t("lock_up") - t("upshift_start"))).abs() < 1e-12,
        "{sh}"
    );
    let down = sh["downshift_duration_s"]["max"]
        .as_f64()
        .expect("downshift");
    assert!(
        (down - (t("downshift") - t("break_away"))).abs() < 1e-12,
        "{sh}"
    );
    assert!(
        sh["lock_up_accel_step_rad_s2"]["max_abs"]
            .as_f64()
            .expect("step")
            > 0.0
    );
    assert!(sh.get("lock_up_accel_step_m_s2").is_none(), "{sh}");
}

#[test]
fn bad_trace_files_exit_2_naming_the_file_and_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases = [
        (
            "unsorted.csv",
            "time_s,speed_km_h\n0,0\n5,10\n5,20\n",
            "unsorted.csv:4",
            "increase strictly",
        ),
        (
            "negative.csv",
            "time_s,speed_km_h\n0,0\n1,-3\n",
            "negative.csv:3",
            ">= 0",
        ),
        (
            "short.csv",
            "time_s,speed_km_h\n0,0\n",
            "short.csv",
            "at least 2",
        ),
        (
            "header.csv",
            "t,v\n0,0\n1,1\n",
            "header.csv:1",
            "time_s,speed_km_h",
        ),
        (
            "text.csv",
            "time_s,speed_km_h\n0,0\n1,fast\n",
            "text.csv:3",
            "not a number",
        ),
        (
            "hill.csv",
            "time_s,speed_km_h,grade_percent\n0,0,0\n1,1,2\n2,2,3\n3,3,4\n4,4,5\n5,5,6\n6,6,150\n",
            "hill.csv:8",
            "grade_percent = 150 is out of range: allowed -100 < grade_percent < 100",
        ),
        (
            "hill_columns.csv",
            "time_s,speed_km_h,grade_percent\n0,0,0\n1,1\n",
            "hill_columns.csv:3",
            "expected 3 columns",
        ),
    ];
    for (file, body, at, rule) in cases {
        std::fs::write(dir.path().join(file), body).expect("write");
        let scene = format!("[load]\nkind = \"cycle\"\ntrace = \"{file}\"\n");
        std::fs::write(dir.path().join("s.toml"), scene).expect("write");
        for cmd in ["check", "run"] {
            let out = clutchsim(dir.path(), &[cmd, "s.toml"]);
            let (_, err) = text(&out);
            assert_eq!(out.status.code(), Some(2), "{cmd} {file}: {err}");
            assert!(
                err.contains(at) && err.contains(rule),
                "{cmd} {file}: {err}"
            );
        }
    }
    // Laps need a trace that ends where it starts, and a count in range.
    std::fs::write(
        dir.path().join("open.csv"),
        "time_s,speed_km_h\n0,0\n10,20\n",
    )
    .expect("write");
    for (laps, rule) in [
        (
            "2",
            "laps > 1 needs a trace that ends at its start speed: it starts at 0 km/h and ends at 20 km/h",
        ),
        ("0", "0 is out of range"),
    ] {
        let scene = format!("[load]\nkind = \"cycle\"\ntrace = \"open.csv\"\nlaps = {laps}\n");
        std::fs::write(dir.path().join("s.toml"), scene).expect("write");
        let out = clutchsim(dir.path(), &["check", "s.toml"]);
        let (_, err) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("s.toml:4: load.laps") && err.contains(rule),
            "{err}"
        );
    }
    std::fs::write(
        dir.path().join("s.toml"),
        "[load]\nkind = \"cycle\"\ntrace = \"wmtc_part9\"\n",
    )
    .expect("write");
    let out = clutchsim(dir.path(), &["check", "s.toml"]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("s.toml:3: load.trace") && err.contains("wmtc_part1"),
        "{err}"
    );
    // A rider's key on the wrong kind of load is refused by name.
    std::fs::write(
        dir.path().join("s.toml"),
        "[load]\nkind = \"scooter\"\ndriver_kp_per_km_h = 0.2\n",
    )
    .expect("write");
    let (_, err) = text(&clutchsim(dir.path(), &["check", "s.toml"]));
    assert!(
        err.contains("s.toml:3: load.driver_kp_per_km_h") && err.contains("cycle"),
        "{err}"
    );
}

#[test]
fn a_cycle_summary_has_the_documented_cycle_object() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("wmtc_part1_config_a.toml"),
            "--summary-json",
            "-",
            "-q",
        ],
    );
    assert!(out.status.success(), "{:?}", text(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let c = v["cycle"].as_object().expect("cycle object");
    let keys: Vec<&str> = c.keys().map(String::as_str).collect();
    let mut expected = vec![
        "trace",
        "duration_s",
        "distance_km",
        "trace_distance_km",
        "speed_error_rms_km_h",
        "speed_error_max_km_h",
        "time_missed_s",
        "upshifts",
        "lock_ups",
        "break_aways",
        "downshifts",
        "stops",
        "slip_time_s",
        "roll_back_s",
        "clutch_heat_j",
        "brake_work_j",
        "energy_per_km_j",
        "laps",
    ];
    expected.sort_unstable();
    let mut keys = keys;
    keys.sort_unstable();
    assert_eq!(keys, expected);
    assert_eq!(c["trace"], "wmtc_part1");
    let events = v["events"].as_array().expect("events");
    let count = |k: &str| events.iter().filter(|e| e["kind"] == k).count();
    assert_eq!(c["stops"], count("vehicle_stop"));
    assert!(count("vehicle_stop") >= 8, "WMTC part 1 has 8 stops");
    assert_eq!(c["upshifts"], count("upshift_start"));
    assert_eq!(c["downshifts"], count("downshift"));
    assert_eq!(
        c["clutch_heat_j"].as_f64(),
        v["energy_j"]["clutch_heat"].as_f64()
    );
    // One lap, whose figures are the run's.
    let laps = c["laps"].as_array().expect("laps");
    assert_eq!(laps.len(), 1);
    let lap = laps[0].as_object().expect("lap");
    let mut lap_keys: Vec<&str> = lap.keys().map(String::as_str).collect();
    lap_keys.sort_unstable();
    assert_eq!(
        lap_keys,
        [
            "clutch_heat_j",
            "distance_km",
            "drum_end_c",
            "drum_peak_c",
            "end_s",
            "interface_peak_c",
            "shoe_end_c",
            "shoe_peak_c",
            "slip_time_s",
            "start_s"
        ]
    );
    assert_eq!(lap["clutch_heat_j"], c["clutch_heat_j"]);
    assert_eq!(lap["slip_time_s"], c["slip_time_s"]);
    assert_eq!(lap["end_s"], c["duration_s"]);
    let th = &v["thermal"];
    assert_eq!(lap["drum_peak_c"], th["drum_peak_c"]);
    assert_eq!(lap["interface_peak_c"], th["interface_peak_c"]);
    assert!(th["interface_peak_c"].as_f64() > th["drum_peak_c"].as_f64());
    // The paper scene has no cycle object.
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("paper_config_a.toml"),
            "--summary-json",
            "-",
            "-q",
        ],
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert!(v.get("cycle").is_none());
}

#[test]
fn a_closed_pipe_ends_quietly() {
    // `clutchsim ... | head -1`: the reader goes away after one line.
    let dir = tempfile::tempdir().expect("tempdir");
    for args in [
        vec![
            "run",
            &scene("paper_config_a.toml"),
            "--summary-json",
            "-",
            "-q",
        ],
        vec!["clutch", &scene("paper_clutch.toml"), "--rpm", "0:8000:1"],
    ] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_clutchsim"))
            .args(&args)
            .current_dir(dir.path())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("starts");
        let mut stdout = child.stdout.take().expect("stdout");
        let mut first = [0u8; 1];
        std::io::Read::read_exact(&mut stdout, &mut first).expect("some output");
        drop(stdout);
        let out = child.wait_with_output().expect("exits");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
    }
}

#[test]
fn connect_without_a_viewer_fails_fast_naming_the_address() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A port nobody listens on: bind one, read it, let it go.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .expect("binds")
        .local_addr()
        .expect("addr")
        .port();
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let t0 = std::time::Instant::now();
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("paper_config_a.toml"),
            "--connect",
            &url,
            "-q",
        ],
    );
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(t0.elapsed().as_secs() < 10, "took {:?}", t0.elapsed());
    assert!(
        err.contains(&url) && err.contains("--spawn") && err.contains("`rerun`"),
        "{err}"
    );
}

#[test]
fn check_says_what_comes_from_defaults_and_warns_on_lone_geometry() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(
        dir.path().join("other.toml"),
        "[clutch]\nshoes = 4\ndrum_radius_mm = 60\n",
    )
    .expect("write");
    let out = clutchsim(dir.path(), &["check", "other.toml"]);
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{err}");
    assert!(stdout.contains("gearbox: Table 1 defaults"), "{stdout}");
    assert!(stdout.contains("load: the paper's phases"), "{stdout}");
    assert!(
        err.contains("other.toml:3: clutch.drum_radius_mm is given but pin_radius_mm"),
        "{err}"
    );
    // --set reaches check too, and the header names the override.
    let out = clutchsim(
        dir.path(),
        &[
            "check",
            &scene("paper_config_b.toml"),
            "--set",
            "gearbox.configuration=A",
        ],
    );
    assert!(
        text(&out).0.contains("with gearbox.configuration=A"),
        "{:?}",
        text(&out)
    );
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("paper_config_b.toml"),
            "--set",
            "gearbox.configuration=A",
        ],
    );
    let (stdout, _) = text(&out);
    assert!(
        stdout.starts_with("Paper case, Configuration B, with gearbox.configuration=A\ndesign: configuration A, m = 0.2 kg, F_pre = 50 N"),
        "{stdout}"
    );
}

#[test]
fn wear_study_feeds_back_by_default_and_reports_the_drift() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scooter = scene("scooter_config_a.toml");
    // The control: without feedback the contact speed cannot drift.
    let out = clutchsim(
        dir.path(),
        &[
            "wear-study",
            &scooter,
            "--runs",
            "3",
            "--set",
            "wear.feedback=false",
            "--set",
            "wear.specific_wear_mm3_per_j=0.01",
        ],
    );
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{err}");
    assert!(stdout.contains("a control"), "{stdout}");
    assert!(
        stdout.contains("drift over 3 runs: contact speed +0.0 rpm, lock-up speed +0.0 rpm"),
        "{stdout}"
    );
    let out = clutchsim(
        dir.path(),
        &[
            "wear-study",
            &scooter,
            "--runs",
            "5",
            "--set",
            "wear.specific_wear_mm3_per_j=0.01",
            "--csv",
            "w.csv",
        ],
    );
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{err}");
    assert!(
        stdout.contains("drift over 5 runs: contact speed +"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(dir.path().join("w.csv")).expect("csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 6, "{csv}");
    assert!(lines[0].starts_with("run,gap_mm,toe_wear_um"));
    let contact = |l: &str| {
        l.split(',')
            .nth(4)
            .expect("column")
            .parse::<f64>()
            .expect("rpm")
    };
    assert!(contact(lines[5]) > contact(lines[1]));
}

#[test]
fn a_run_that_wears_more_than_the_lining_says_so() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scooter = scene("scooter_config_b.toml");
    let run = |extra: &[&str]| {
        let mut args = vec!["run", scooter.as_str()];
        args.extend_from_slice(extra);
        let out = clutchsim(dir.path(), &args);
        assert!(out.status.success(), "{:?}", text(&out));
        text(&out).0
    };
    assert!(!run(&[]).contains("warning: this run wears"));
    let past = run(&["--set", "wear.specific_wear_mm3_per_j=0.2"]);
    assert!(past.contains("past the 2 mm wear limit"), "{past}");
    let through = run(&["--set", "wear.specific_wear_mm3_per_j=0.5"]);
    assert!(through.contains("more than the 3 mm lining"), "{through}");
}

/// Values that are not a clutch, a vehicle or a solver setting are refused before anything
/// runs, each naming its key and range: once they ran and ended in "step size too small" or a
/// non-finite torque (1e-308 kg·m², a 1e308 N·m brake, a 1e308 gain).
#[test]
fn values_no_real_system_has_are_refused_with_their_range() {
    let dir = tempfile::tempdir().expect("tempdir");
    for (set, needle) in [
        (
            "sim.max_step_s=1e-308",
            "sim.max_step_s: 1e-308 is out of range: allowed",
        ),
        (
            "gearbox.input_inertia_kg_m2=1e-308",
            "0.00001 <= input_inertia_kg_m2 <= 100",
        ),
        ("thermal.drum_mass_kg=1e-308", "0.05 <= drum_mass_kg <= 100"),
        (
            "load.brake_max_torque_nm=1e308",
            "1 <= brake_max_torque_nm <= 10000",
        ),
        (
            "load.driver_kp_per_km_h=1e308",
            "0 <= driver_kp_per_km_h <= 10",
        ),
        ("load.vehicle_mass_kg=1", "10 <= vehicle_mass_kg <= 5000"),
    ] {
        let out = clutchsim(
            dir.path(),
            &["check", &scene("wmtc_part1_config_a.toml"), "--set", set],
        );
        let (_, err) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(
            err.contains(needle) && err.contains("(set with --set)"),
            "{set}: {err}"
        );
    }
}

/// geo_scale's documented range end to end: with the source's unscaled linkage it closes from
/// 0.735 to 1.048 and the error says so and names the correction; with the linkage scaled too
/// every scale from 0.5 to 2 checks and runs.
#[test]
fn the_geometry_scale_range_holds_end_to_end() {
    let dir = tempfile::tempdir().expect("tempdir");
    let paper = scene("paper_config_a.toml");
    for g in ["0.735", "1.048"] {
        let out = clutchsim(
            dir.path(),
            &["check", &paper, "--set", &format!("clutch.geo_scale={g}")],
        );
        assert_eq!(out.status.code(), Some(0), "{g}: {:?}", text(&out));
    }
    let out = clutchsim(
        dir.path(),
        &["check", &paper, "--set", "clutch.geo_scale=1.05"],
    );
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("clutch.geo_scale: 1.05 is out of range: allowed 0.735 <= geo_scale <= 1.048")
            && err.contains("scaled_linkage = true"),
        "{err}"
    );
    for g in ["0.5", "1.05", "2"] {
        let out = clutchsim(
            dir.path(),
            &[
                "run",
                &paper,
                "--set",
                &format!("clutch.geo_scale={g}"),
                "--set",
                "clutch.corrections.scaled_linkage=true",
                "--summary-json",
                "-",
                "-q",
            ],
        );
        let (json, err) = text(&out);
        assert_eq!(out.status.code(), Some(0), "{g}: {err}");
        let v: serde_json::Value = serde_json::from_str(&json).expect("json");
        assert_eq!(v["energy_j"]["closes"], true, "{g}");
    }
}

/// What cannot be what the user meant is refused (exit 2, the flag named, nothing written).
#[test]
fn flags_that_would_do_nothing_or_the_wrong_thing_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let paper = scene("paper_config_a.toml");
    let refused = |args: &[&str], says: &str| {
        let out = clutchsim(dir.path(), args);
        let (_, err) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    };
    refused(
        &["run", &paper, "--save", "x.csv"],
        "--save x.csv: writes a Rerun recording, FILE.rrd; for the time series as CSV use --series-csv x.csv",
    );
    assert!(!dir.path().join("x.csv").exists());
    refused(
        &["run", &paper, "--around", "lock-up"],
        "--around shapes a recording, and none is asked for",
    );
    refused(
        &["run", &paper, "--realtime"],
        "--realtime shapes a recording, and none is asked for",
    );
    refused(
        &[
            "sweep",
            &paper,
            "--preload-n",
            "50,60",
            "--mass-kg",
            "0.1",
            "--out",
            "s.csv",
            "--shard",
            "1/3",
        ],
        "--shard 1/3: 3 shards for a grid of 2 designs: each shard needs a design, so use at most 2 shards",
    );
    assert!(!dir.path().join("s.csv").exists());
    assert_eq!(std::fs::read_dir(dir.path()).expect("dir").count(), 0);
}

/// A trace a rider at rest cannot follow is run, with a warning that gives the time and figure.
#[test]
fn a_trace_no_rider_can_follow_is_warned_about() {
    let dir = tempfile::tempdir().expect("tempdir");
    let wmtc = std::fs::read_to_string(scene("wmtc_part1_config_a.toml")).expect("scene");
    let scene_text = wmtc.replace("trace = \"wmtc_part1\"", "trace = \"fast.csv\"");
    assert_ne!(scene_text, wmtc, "the scene names its trace");
    std::fs::write(dir.path().join("s.toml"), scene_text).expect("write");
    std::fs::write(
        dir.path().join("fast.csv"),
        "time_s,speed_km_h\n0,30\n10,40\n10.1,90\n20,0\n",
    )
    .expect("write");
    let out = clutchsim(dir.path(), &["run", "s.toml"]);
    let (_, err) = text(&out);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: load.trace fast: starts at 30.0 km/h at t = 0 s while the vehicle starts at rest"),
        "{err}"
    );
    // (90 − 40) km/h in 0.1 s = 138.9 m/s².
    assert!(
        err.contains(
            "asks for 138.9 m/s² of acceleration between t = 10 s and 10.1 s (40.0 to 90.0 km/h)"
        ),
        "{err}"
    );
    // The shipped trace asks for nothing of the kind.
    let out = clutchsim(dir.path(), &["check", &scene("wmtc_part1_config_a.toml")]);
    assert!(!text(&out).1.contains("warning"), "{:?}", text(&out));
    // A path given by --set is read from the scene's folder, and the error says so.
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("wmtc_part1_config_a.toml"),
            "--set",
            "load.trace=fast.csv",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out)
            .1
            .contains("a relative path is read from the scene's folder, also when given by --set"),
        "{:?}",
        text(&out)
    );
}

/// A ride whose slip reverses at the shoes' release speed (a 5.4° descent under 8.6 m/s²:
/// the drum overruns an input coasting there at 88.07 s) says that what follows is set by
/// rounding: a warning on stderr naming the time and the docs, the times in `--summary-json`
/// as `reversals_at_release_s`, exit 0; the shipped ride's JSON has no such key.
#[test]
fn a_reversal_at_the_release_speed_is_said() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = scene("wmtc_part1_config_a.toml");
    let ride = |sets: &[&str]| {
        let mut args = vec!["run", &path, "-q", "--summary-json", "-"];
        for s in sets.iter().chain(&["sim.duration_s=90"]) {
            args.extend(["--set", s]);
        }
        let out = clutchsim(dir.path(), &args);
        assert!(out.status.success(), "{:?}", text(&out));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        (v, text(&out).1)
    };
    let (v, err) = ride(&[
        "load.gravity_m_s2=8.595989905342632",
        "load.grade_deg=-5.394983443110782",
    ]);
    let t: Vec<f64> = v["reversals_at_release_s"]
        .as_array()
        .expect("reversals_at_release_s")
        .iter()
        .map(|t| t.as_f64().expect("a time"))
        .collect();
    assert!(t.len() == 1 && (t[0] - 88.0685).abs() < 1e-3, "{t:?}");
    assert!(
        err.contains("warning: wmtc_part1_config_a: the slip reversed at t = 88.06")
            && err.contains("may not be reproducible (docs/physics.md, The shoes' release band)"),
        "{err}"
    );
    let (level, err) = ride(&[]);
    assert!(level.get("reversals_at_release_s").is_none(), "{level}");
    assert!(!err.contains("reversed"), "{err}");
}
