use super::*;
use crate::physics::Configuration;
use crate::units::rad_s_to_rpm;
use std::path::Path;

fn scooter() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/scooter_config_a.toml");
    Scenario::load(&path, &[]).expect("valid")
}

#[test]
fn grid_is_canonical_and_shards_cover_it_once() {
    let pts = grid(
        &[Configuration::B, Configuration::A],
        &[200.0, 100.0, 100.0],
        &[0.1, 0.05],
        &[1.0],
    );
    assert_eq!(pts.len(), 8);
    assert_eq!(
        pts[0],
        DesignPoint {
            config: Configuration::A,
            preload: 100.0,
            mass: 0.05,
            scale: 1.0
        }
    );
    assert_eq!(pts[7].config, Configuration::B);
    let mut union: Vec<DesignPoint> = (1..=3).flat_map(|k| shard(&pts, k, 3)).collect();
    assert_eq!(union.len(), pts.len());
    union.sort_by(|a, b| a.preload.total_cmp(&b.preload));
    for p in &pts {
        assert!(union.contains(p));
    }
}

#[test]
fn shards_merge_to_the_single_process_file_byte_for_byte() {
    let scene = scooter();
    let pts = grid(
        &Configuration::ALL,
        &[60.0, 135.0, 300.0],
        &[0.05, 0.1],
        &[0.975, 1.0],
    );
    let never = AtomicBool::new(false);
    let whole = to_csv(
        &Layout::of(&scene, &Extras::default()),
        &run(&scene, &pts, 2, &|| {}, &never).expect("runs"),
    );
    let parts: Vec<(String, String)> = (1..=3)
        .map(|k| {
            let rows = run(&scene, &shard(&pts, k, 3), 1, &|| {}, &never).expect("runs");
            (
                format!("part{k}"),
                to_csv(&Layout::of(&scene, &Extras::default()), &rows),
            )
        })
        .collect();
    assert_eq!(merge(&parts).expect("merges"), whole);
    let one_thread = to_csv(
        &Layout::of(&scene, &Extras::default()),
        &run(&scene, &pts, 1, &|| {}, &never).expect("runs"),
    );
    assert_eq!(one_thread, whole);
    let dup = vec![parts[0].clone(), parts[0].clone()];
    assert!(merge(&dup).is_err());
}

#[test]
fn the_engagement_edge_separates_designs_that_lock_up_from_those_that_do_not() {
    let scene = scooter();
    let masses = [0.07, 0.085, 0.1];
    let tol = 0.5;
    let edges =
        engagement_edges(&scene, Configuration::A, 1.0, &masses, (22.5, 675.0), tol).expect("runs");
    for (m, e) in masses.iter().zip(&edges) {
        let Edge::At(f) = *e else {
            panic!("m = {m}: {e:?}");
        };
        let locks = |f: f64| {
            evaluate(
                &scene,
                &DesignPoint {
                    config: Configuration::A,
                    preload: f,
                    mass: *m,
                    scale: 1.0,
                },
            )
            .expect("runs")
            .full_engagement
            .is_some()
        };
        assert!(locks(f - tol) && !locks(f + tol), "m = {m}: edge {f}");
    }
    // Heavier shoes lock up against stiffer springs.
    let f = |e: &Edge| if let Edge::At(f) = e { *f } else { f64::NAN };
    assert!(
        f(&edges[0]) < f(&edges[1]) && f(&edges[1]) < f(&edges[2]),
        "{edges:?}"
    );
}

#[test]
fn a_cancelled_sweep_stops_with_interrupted() {
    let scene = scooter();
    let pts = grid(&[Configuration::A], &[60.0, 135.0], &[0.1], &[1.0]);
    let cancelled = AtomicBool::new(true);
    let r = run(&scene, &pts, 1, &|| {}, &cancelled);
    assert!(matches!(r, Err(SweepError::Interrupted)), "{r:?}");
}

#[test]
fn contact_speed_column_is_the_clutch_model() {
    let scene = scooter();
    let p = DesignPoint {
        config: Configuration::B,
        preload: 135.0,
        mass: 0.1,
        scale: 1.0,
    };
    let row = evaluate(&scene, &p).expect("runs");
    let sys = scene.with_design(&p).expect("valid");
    assert_eq!(row.contact_speed, sys.clutch.contact_speed());
    let line = parse_csv(
        "x",
        &to_csv(
            &Layout::of(&scene, &Extras::default()),
            std::slice::from_ref(&row),
        ),
    )
    .expect("parses");
    assert_eq!(
        line[0].full_engagement_rpm,
        row.full_engagement.map(|(_, w)| rad_s_to_rpm(w))
    );
}

#[test]
fn design_round_trips_through_a_sweep() {
    let scene = scooter();
    let target = 5000.0;
    let r = design(
        &scene,
        Configuration::A,
        Unknown::Preload { mass: 0.1 },
        target,
        (22.5, 675.0),
    )
    .expect("reachable");
    let check = evaluate(&scene, &r.row.point).expect("runs");
    let rpm = rad_s_to_rpm(check.full_engagement.expect("engages").1);
    assert!((rpm - target).abs() < 1e-3 * target, "{rpm}");
    let m = design(
        &scene,
        Configuration::A,
        Unknown::Mass { preload: 135.0 },
        target,
        (0.01, 0.15),
    )
    .expect("reachable");
    let rpm = rad_s_to_rpm(
        evaluate(&scene, &m.row.point)
            .expect("runs")
            .full_engagement
            .expect("engages")
            .1,
    );
    assert!((rpm - target).abs() < 1e-3 * target, "{rpm}");
    let err = design(
        &scene,
        Configuration::A,
        Unknown::Preload { mass: 0.1 },
        20_000.0,
        (22.5, 675.0),
    )
    .expect_err("too fast");
    assert!(err.to_string().contains("no preload"), "{err}");
}

/// A sweep over a scene key: one scene per value, in ascending order within each design;
/// the key's column sits after the design's, a summary path's last; its shards merge into the
/// whole, and a design given twice (key and all) is an error.
#[test]
fn a_sweep_over_a_scene_key_lays_out_reads_back_and_merges() {
    let scene = scooter();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/scooter_config_a.toml");
    let variants = variants(&[vec![250.0, 150.0, 150.0]], |v| {
        Scenario::load(&path, &[format!("load.vehicle_mass_kg={}", v[0])])
    })
    .expect("valid");
    assert_eq!(
        variants
            .iter()
            .map(|v| v.values.clone())
            .collect::<Vec<_>>(),
        vec![vec![150.0], vec![250.0]]
    );
    let pts = grid(&[Configuration::A], &[135.0], &[0.08, 0.1], &[1.0]);
    let jobs = jobs(&pts, variants.len());
    assert_eq!(
        jobs.iter()
            .map(|j| (j.point.mass, j.variant))
            .collect::<Vec<_>>(),
        vec![(0.08, 0), (0.08, 1), (0.1, 0), (0.1, 1)]
    );
    let extras = Extras {
        keys: vec!["load.vehicle_mass_kg".into()],
        columns: vec!["energy_j.clutch_heat".into(), "nothing.here".into()],
    };
    let layout = Layout::of(&scene, &extras);
    let header = layout.header();
    assert!(
        header.starts_with("config,spring_preload_n,shoe_mass_kg,geo_scale,load.vehicle_mass_kg,contact_speed_rad_s,"),
        "{header}"
    );
    assert!(
        header.ends_with(",wear_mm3,energy_j.clutch_heat,nothing.here"),
        "{header}"
    );
    let never = AtomicBool::new(false);
    let rows = run_jobs(&variants, &extras.columns, &jobs, 2, &|| {}, &never).expect("runs");
    // A heavier scooter asks more of the clutch: more heat in the same launch.
    let heat = |r: &SweepRow| r.columns[0].expect("a number");
    assert!(heat(&rows[1]) > heat(&rows[0]), "{rows:?}");
    assert_eq!(rows[0].columns[1], None);
    let whole = to_csv(&layout, &rows);
    let first_row = whole.lines().nth(1).expect("a row");
    assert!(first_row.starts_with("A,135,0.08,1,150,"), "{first_row}");
    assert!(
        first_row.ends_with(','),
        "the missing number is an empty cell: {first_row}"
    );
    let lines = parse_csv("whole", &whole).expect("reads");
    assert_eq!(lines[1].values, vec![250.0]);
    assert_eq!(swept_keys(&whole), vec!["load.vehicle_mass_kg".to_string()]);
    let parts: Vec<(String, String)> = (1..=3)
        .map(|k| {
            let part = shard(&jobs, k, 3);
            let rows =
                run_jobs(&variants, &extras.columns, &part, 1, &|| {}, &never).expect("runs");
            (format!("part{k}"), to_csv(&layout, &rows))
        })
        .collect();
    assert_eq!(merge(&parts).expect("merges"), whole);
    let e = merge(&[parts[0].clone(), parts[0].clone()]).expect_err("twice");
    assert!(e.to_string().contains("load.vehicle_mass_kg = 150"), "{e}");
}

/// Every header this program wrote still reads, the new cycle columns included, and a file
/// whose results do not start like one is refused.
#[test]
fn every_written_layout_reads_and_others_do_not() {
    let d = "config,spring_preload_n,shoe_mass_kg,geo_scale";
    let r = "contact_speed_rad_s,contact_speed_rpm,engaged,full_engagement_rpm,lockup_time_s";
    let row = |extra: usize| {
        let mut v = vec![
            "B", "135", "0.1", "1", "300", "2864.8", "true", "4000", "2.5",
        ];
        v.extend(std::iter::repeat_n("1", extra));
        v.join(",")
    };
    for (tail, extra) in [
        (String::new(), 0),
        (format!(",{THERMAL_COLUMNS}"), 4),
        (
            ",upshifts,downshifts,slip_time_s,clutch_heat_j,speed_error_rms_km_h".into(),
            5,
        ),
        (format!(",{CYCLE_COLUMNS},{THERMAL_COLUMNS},life_km"), 12),
    ] {
        let text = format!("{d},{r}{tail}\n{}\n", row(extra));
        let l = parse_csv("f", &text).unwrap_or_else(|e| panic!("{tail}: {e}"));
        assert_eq!(l[0].full_engagement_rpm, Some(4000.0));
    }
    let cycle = Layout {
        cycle: true,
        thermal: true,
        ..Layout::default()
    };
    assert!(cycle.header().ends_with("speed_error_rms_km_h,lock_ups,time_missed_s,drum_peak_c,shoe_peak_c,interface_peak_c,wear_mm3,life_km"));
    for bad in [
        format!("{r},{d}"),
        format!("{d},x.y"),
        format!("{d},contact_speed_rad_s,engaged"),
    ] {
        assert!(
            matches!(
                parse_csv("f", &format!("{bad}\n")),
                Err(CsvError::Header { .. })
            ),
            "{bad}"
        );
    }
}
