use super::*;
use crate::physics::{Configuration, Drive, Gearbox};

fn parse(text: &str) -> Result<Scenario, SceneError> {
    Scenario::parse(Path::new("test.toml"), text, &[])
}

#[test]
fn empty_scene_is_the_paper_clutch_and_case() {
    let s = parse("").expect("defaults are valid");
    let c = &s.system.clutch;
    assert!((c.contact_speed() - 184.4177).abs() < 1e-3);
    assert_eq!(s.system.config, Configuration::A);
    assert_eq!(s.sim.duration, 16.0);
    assert_eq!(s.system.gearbox, Gearbox::paper());
}

#[test]
fn unknown_key_names_line_and_suggests() {
    let e = parse("[clutch]\nshoe_mass_kg = 0.1\nshoe_mas_kg = 0.2\n").expect_err("unknown key");
    let msg = e.to_string();
    assert!(msg.contains("test.toml:3"), "{msg}");
    assert!(msg.contains("did you mean `shoe_mass_kg`"), "{msg}");
}

#[test]
fn out_of_range_names_key_value_and_range() {
    let e = parse("[clutch]\n\nshoe_mass_kg = -0.1\n").expect_err("negative mass");
    let msg = e.to_string();
    assert!(
        msg.starts_with("test.toml:3: clutch.shoe_mass_kg: -0.1 is out of range"),
        "{msg}"
    );
}

#[test]
fn toml_syntax_error_has_a_line() {
    let e = parse("[clutch]\nshoe_mass_kg = = 1\n").expect_err("syntax");
    assert_eq!(e.line, Some(2), "{e}");
}

#[test]
fn overrides_are_validated_like_the_file() {
    let s = Scenario::parse(
        Path::new("t.toml"),
        "",
        &[
            "clutch.shoe_mass_kg=0.2".into(),
            "gearbox.configuration=B".into(),
        ],
    )
    .expect("valid overrides");
    assert_eq!(s.system.clutch.params().shoe_mass, 0.2);
    assert_eq!(s.system.config, Configuration::B);
    let e =
        Scenario::parse(Path::new("t.toml"), "", &["clutch.mu_static=5".into()]).expect_err("bad");
    let msg = e.to_string();
    assert!(
        msg.contains("clutch.mu_static") && msg.contains("--set"),
        "{msg}"
    );
}

#[test]
fn self_locking_and_impossible_geometry_are_reported() {
    let e = parse("[clutch]\nmu_static = 0.8\nmu_dynamic = 0.5\n").expect_err("self-locking");
    assert!(e.to_string().contains("self-locks"), "{e}");
    let e = parse("[clutch.linkage]\nrest_length_mm = 300\n").expect_err("linkage");
    assert!(e.to_string().contains("cannot close"), "{e}");
}

#[test]
fn scooter_load_defaults_follow_the_source_and_the_vehicle() {
    let s = parse("[load]\nkind = \"scooter\"\n").expect("valid");
    let g = s.system.gearbox;
    assert_eq!((g.first_ratio, g.second_ratio), (9.0, 5.0));
    assert_eq!(s.sim.duration, 100.0);
    // By hand, Configuration A: I1 = motor 3e-3 + input shaft 3.413e-3 + carrier 0.5e-3 +
    // shoes 3·0.1·0.046696² = 6.5417e-4; I2 = vehicle 0.461451 + drum 2.8e-3.
    assert!(
        (g.input_inertia - 7.567_15e-3).abs() < 1e-8,
        "{}",
        g.input_inertia
    );
    assert!(
        (g.driven_inertia - 0.464_251).abs() < 1e-6,
        "{}",
        g.driven_inertia
    );
    assert_eq!(s.inertia.source(), "derived");
    // The derived inertias follow the vehicle's mass and the design.
    let heavy = parse("[load]\nkind = \"scooter\"\nvehicle_mass_kg = 300\n").expect("valid");
    let more = heavy.system.gearbox.driven_inertia - g.driven_inertia;
    assert!(
        (more - 100.0 * 0.2364f64.powi(2) / 25.0).abs() < 1e-12,
        "{more}"
    );
    let b = s
        .with_design(&crate::design::DesignPoint {
            config: Configuration::B,
            preload: 135.0,
            mass: 0.2,
            scale: 1.0,
        })
        .expect("valid");
    // In B the drum is on the input shaft and the (heavier) shoes on the driven one.
    assert!((b.gearbox.input_inertia - (6.413e-3 + 2.8e-3)).abs() < 1e-12);
    let shoes = 3.0 * 0.2 * 0.046696f64.powi(2);
    assert!((b.gearbox.driven_inertia - (0.461_451 + 0.5e-3 + shoes)).abs() < 1e-6);
    // Set in [gearbox], they are the scene's.
    let set = parse("[gearbox]\ninput_inertia_kg_m2 = 0.01\n[load]\nkind = \"scooter\"\n")
        .expect("valid");
    assert_eq!(set.system.gearbox.input_inertia, 0.01);
    assert_eq!(set.system.gearbox.driven_inertia, g.driven_inertia);
    assert_eq!(set.inertia.source(), "set");
}

#[test]
fn with_design_couples_rate_to_preload() {
    let s = parse("").expect("valid");
    let sys = s
        .with_design(&crate::design::DesignPoint {
            config: Configuration::B,
            preload: 135.0,
            mass: 0.1,
            scale: 1.0,
        })
        .expect("valid");
    assert!((sys.clutch.spring_rate() - 30e3).abs() < 1e-9);
    assert_eq!(sys.config, Configuration::B);
}

#[test]
fn explicit_spring_extension_replaces_the_linkage() {
    let s = parse("[clutch]\nspring_extension_at_contact_mm = 0.543855\n").expect("valid");
    // The same extension as the linkage gives: the same contact speed.
    assert!((s.system.clutch.contact_speed() - 184.4177).abs() < 1e-3);
    let e = parse(
        "[clutch]\nspring_extension_at_contact_mm = 0.5\n[clutch.linkage]\nrest_length_mm = 38\n",
    )
    .expect_err("both given");
    assert!(e.to_string().contains("not both"), "{e}");
    let e = parse("[gearbox]\nfirst_ratio = 3\nsecond_ratio = 4\n").expect_err("n2 >= n1");
    assert!(e.to_string().contains("gearbox.second_ratio"), "{e}");
}

#[test]
fn overrides_reach_into_arrays_of_tables() {
    let text = "[load]\nkind = \"phases\"\n[[load.phases]]\nduration_s = 8\ninput_torque_nm = 80\nload_torque_nm = 30\n[[load.phases]]\nduration_s = 8\ninput_torque_nm = 0\nload_torque_nm = 250\n";
    let set = |o: &str| Scenario::parse(Path::new("t.toml"), text, &[o.to_string()]);
    let s = set("load.phases.1.load_torque_nm=100").expect("valid");
    let Drive::Phases(p) = &s.system.drive else {
        panic!("phases expected");
    };
    assert_eq!((p[0].load_torque, p[1].load_torque), (30.0, 100.0));
    let e = set("load.phases.x.load_torque_nm=1").expect_err("no index");
    assert!(e.to_string().contains("give an index"), "{e}");
    let e = set("load.phases.9.load_torque_nm=1").expect_err("out of bounds");
    assert!(e.to_string().contains("has 2 entries"), "{e}");
    let e = set("load.phases.0=1").expect_err("whole entry");
    assert!(e.to_string().contains("cannot replace"), "{e}");
    // A bad value inside an entry names the entry's key.
    let e = set("load.phases.1.duration_s=-1").expect_err("negative");
    assert_eq!(e.key.as_deref(), Some("load.phases.1.duration_s"), "{e}");
}

#[test]
fn serde_level_errors_name_file_line_and_key() {
    let cases = [
        (
            "[clutch]\nshoes = 4.5\n",
            2,
            "clutch.shoes",
            "4.5 is not a whole number",
        ),
        (
            "[clutch]\nshoe_mass_kg = \"0.1\"\n",
            2,
            "clutch.shoe_mass_kg",
            "is text",
        ),
        (
            "[gearbox]\n\n[load]\nkind = \"phases\"\n",
            3,
            "load.phases",
            "needs at least one",
        ),
        (
            "[clutsh]\nshoes = 3\n",
            1,
            "clutsh",
            "did you mean [clutch]",
        ),
        (
            "[load]\nkind = \"bus\"\n",
            2,
            "load.kind",
            "allowed \"phases\" or \"scooter\"",
        ),
        // Inside [load], an unknown key is found on its own line (serde could only point at
        // the header of an internally tagged table).
        (
            "[load]\nkind = \"scooter\"\n\nvehicle_mas_kg = 180\n",
            4,
            "load.vehicle_mas_kg",
            "did you mean `vehicle_mass_kg`",
        ),
        (
            "[clutch.corrections]\nvirtual_work_spring_arm = 1\n",
            2,
            "clutch.corrections.virtual_work_spring_arm",
            "1 is not true or false",
        ),
        (
            "[load]\nkind = \"phases\"\n[[load.phases]]\nduration_s = 1\nload_torque_nm = 0\n",
            3,
            "load.phases.0",
            "needs the key `input_torque_nm`",
        ),
        (
            "[thermal.friction]\ntemperature_c = [20, \"hot\"]\nmu_static = [0.2, 0.2]\nmu_dynamic = [0.1, 0.1]\n",
            2,
            "thermal.friction.temperature_c",
            "hot in the list is not a number",
        ),
    ];
    for (text, line, key, needle) in cases {
        let e = parse(text).expect_err(text);
        assert_eq!((e.line, e.key.as_deref()), (Some(line), Some(key)), "{e}");
        assert!(e.to_string().contains(needle), "{e}");
    }
    let e = Scenario::parse(Path::new("t.toml"), "", &["clutch.shoe_mass_kg=".into()])
        .expect_err("empty");
    assert!(e.to_string().contains("no value"), "{e}");
    // A wrong type from --set says so, with no line.
    let e = Scenario::parse(Path::new("t.toml"), "", &["clutch.shoes=three".into()])
        .expect_err("text for a number");
    assert_eq!(
        (e.line, e.key.as_deref()),
        (None, Some("clutch.shoes")),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("three is text") && msg.contains("(set with --set)"),
        "{msg}"
    );
}

#[test]
fn a_rule_between_keys_blames_the_key_that_was_changed() {
    // Regression: --set clutch.drum_radius_mm=47 used to blame body_clearance_mm with
    // "4.500000000000001 is out of range".
    let e = Scenario::parse(
        Path::new("t.toml"),
        "",
        &["clutch.drum_radius_mm=47".into()],
    )
    .expect_err("too small");
    assert_eq!(e.key.as_deref(), Some("clutch.drum_radius_mm"), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("47 is out of range") && msg.contains("= 50.5"),
        "{msg}"
    );
    assert!(msg.ends_with("(set with --set)"), "{msg}");
    // Written in the file, the same rule blames the file's key, on its line.
    let e = parse("[clutch]\nbody_clearance_mm = 30\n").expect_err("too large");
    assert_eq!(
        (e.key.as_deref(), e.line),
        (Some("clutch.body_clearance_mm"), Some(2)),
        "{e}"
    );
    // The source's unscaled linkage closes only while the pins, 2·a·g·sin(π/n) apart, lie
    // within |A S2| ± L_B = 71 ± 12.5 mm: a pin radius of (58.5 to 83.5)/(2·sin 60°) = 33.775 to
    // 48.208 mm at g = 1; L_B at least |92·sin 60° − 71| = 8.675 mm; |A S2| within
    // 92·sin 60° ± 12.5 = 79.674 ± 12.5, 67.175 to 92.174 mm (rounded inwards). Each key set is
    // blamed with its own range, not geo_scale (regression: pin_radius_mm = 56.4 blamed
    // geo_scale = 1).
    for (set, key, range) in [
        (
            "clutch.pin_radius_mm=56.36",
            "clutch.pin_radius_mm",
            "33.775 <= pin_radius_mm <= 48.208",
        ),
        (
            "clutch.geo_scale=1.5",
            "clutch.geo_scale",
            "0.735 <= geo_scale <= 1.048",
        ),
        (
            "clutch.linkage.neighbour_anchor_mm=1",
            "clutch.linkage.neighbour_anchor_mm",
            "at least 8.675",
        ),
        (
            "clutch.linkage.pin_to_neighbour_anchor_mm=100",
            "clutch.linkage.pin_to_neighbour_anchor_mm",
            "67.175 <= pin_to_neighbour_anchor_mm <= 92.174",
        ),
        ("clutch.shoes=2", "clutch.shoes", "71 ± 12.5 mm"),
    ] {
        let e = Scenario::parse(Path::new("t.toml"), "", &[set.into()]).expect_err(set);
        assert_eq!(e.key.as_deref(), Some(key), "{e}");
        assert!(e.to_string().contains(range), "{e}");
    }
}

#[test]
fn a_cycle_key_on_a_scooter_names_its_line_or_the_override() {
    let e = parse("[load]\nkind = \"scooter\"\ndriver_kp_per_km_h = 0.2\n").expect_err("cycle key");
    let msg = e.to_string();
    assert!(msg.contains("test.toml:3"), "{msg}");
    assert!(msg.contains("load.driver_kp_per_km_h"), "{msg}");
    assert!(msg.contains("belongs to kind = \"cycle\""), "{msg}");
    let e = Scenario::parse(
        Path::new("t.toml"),
        "[load]\nkind = \"scooter\"\n",
        &["load.trace=\"wmtc_part1\"".into()],
    )
    .expect_err("cycle key from --set");
    let msg = e.to_string();
    assert!(msg.contains("load.trace"), "{msg}");
    assert!(msg.contains("(set with --set)"), "{msg}");
}

#[test]
fn thermal_and_wear_defaults_are_the_physics_constructors() {
    let s = parse("").expect("valid");
    let t = s.system.thermal.expect("every scene has thermal nodes");
    assert_eq!(t.heat, crate::physics::ThermalParams::default());
    assert_eq!(t.wear, crate::physics::WearParams::default());
    // Stating a default gives the same bits as omitting it.
    let stated = parse(
        "[thermal]\nambient_c = 25\ndrum_mass_kg = 0.7\nlining_max_c = 250\n[wear]\nspecific_wear_mm3_per_j = 2e-5\nlining_thickness_mm = 3\nwear_limit_mm = 2\n",
    )
    .expect("valid");
    assert_eq!(stated.system.thermal, Some(t));
}

#[test]
fn bad_thermal_tables_name_the_key_line_and_rule() {
    let cases: [(&str, &[&str]); 8] = [
        (
            "[thermal.friction]\ntemperature_c = [100, 50]\nmu_static = [0.2, 0.2]\nmu_dynamic = [0.1, 0.1]\n",
            &[
                "test.toml:2",
                "thermal.friction.temperature_c",
                "rise strictly",
            ],
        ),
        (
            "[thermal.friction]\ntemperature_c = [50, 100]\nmu_static = [0.2]\nmu_dynamic = [0.1, 0.1]\n",
            &[
                "test.toml:3",
                "thermal.friction.mu_static",
                "1 values",
                "one per temperature",
            ],
        ),
        (
            "[thermal.friction]\ntemperature_c = [50]\nmu_static = [0.2]\nmu_dynamic = [0]\n",
            &["test.toml:4", "mu_dynamic[0] = 0", "0 < mu_dynamic <= 2"],
        ),
        (
            "[thermal.friction]\ntemperature_c = [50, 300]\nmu_static = [0.3, 0.8]\nmu_dynamic = [0.2, 0.3]\n",
            &["test.toml:3", "mu_static[1] = 0.8", "self-lock", "0.738"],
        ),
        (
            "[thermal.friction]\ntemperature_c = [50]\nmu_static = [0.2]\n",
            &["needs the key `mu_dynamic`"],
        ),
        (
            "[thermal]\nambient_c = 30\nlining_max_c = 20\n",
            &[
                "test.toml:3",
                "thermal.lining_max_c",
                "ambient_c = 30 < lining_max_c",
            ],
        ),
        (
            "[thermal]\ndrum_cooling_still_w_per_k = 2\ndrum_cooling_at_10_m_s_w_per_k = 1\n",
            &[
                "test.toml:3",
                "drum_cooling_at_10_m_s_w_per_k",
                "drum_cooling_still_w_per_k = 2 <= drum_cooling_at_10_m_s_w_per_k <= 100",
            ],
        ),
        (
            "[wear]\nlining_thickness_mm = 2\nwear_limit_mm = 2.5\n",
            &[
                "test.toml:3",
                "wear.wear_limit_mm",
                "lining_thickness_mm = 2",
            ],
        ),
    ];
    for (text, needles) in cases {
        let e = parse(text).expect_err(text);
        let msg = e.to_string();
        for n in needles {
            assert!(msg.contains(n), "{msg:?} should contain {n:?}");
        }
    }
    // The fraction is a share.
    let e = parse("[thermal]\nheat_to_drum_fraction = 1.5\n").expect_err("share");
    assert!(
        e.to_string().contains("0 <= heat_to_drum_fraction <= 1"),
        "{e}"
    );
}

/// The spring's arm by virtual work is the linkage's dL/dφ at rest, built by coordinates
/// (python3: A = (0, 0), B = (|AB|, 0), S2 where |A S2| and |B S2| meet, S1 at L_A beyond
/// A→S2 by the spring triangle's angle; a central difference of |S1 S2|, h = 1e-6 rad):
/// 49.768 mm for the source's linkage (its arms give 50.655 − 0.887 = 49.768 mm), 19.079 mm
/// with L_A = 30 and L0 = 50 mm, and 44.971 mm for the source's linkage between pins at
/// geo_scale 0.95, against arms scaled to 47.280 mm.
#[test]
fn a_linkage_whose_spring_arms_do_not_fit_it_is_warned_of() {
    let linkage = "[clutch.linkage]\nown_anchor_mm = 52\nneighbour_anchor_mm = 12.5\npin_to_neighbour_anchor_mm = 71\nrest_length_mm = 38\n";
    let warned = |text: &str, sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let s = Scenario::parse(Path::new("t.toml"), text, &sets).expect("valid");
        s.warnings
            .into_iter()
            .filter(|w| w.contains("spring_arm_own_mm − spring_arm_neighbour_mm"))
            .collect::<Vec<_>>()
    };
    assert!(warned(linkage, &[]).is_empty());
    // A scene that gives no linkage keeps the source's, unwarned: the source's own convention
    // (its grid scales the clutch but not the linkage).
    assert!(warned("", &["clutch.geo_scale=0.95"]).is_empty());
    // The one warning of a run, which starts with `head` and ends with `tail`.
    let one = |sets: &[&str], head: &str, tail: &str| {
        let w = warned(linkage, sets);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].starts_with(head) && w[0].ends_with(tail), "{}", w[0]);
    };
    one(
        &[
            "clutch.linkage.own_anchor_mm=30",
            "clutch.linkage.rest_length_mm=50",
        ],
        "t.toml:1: [clutch.linkage] stretches the spring by dL/dφ = 19.079 mm per radian at rest, but spring_arm_own_mm − spring_arm_neighbour_mm gives 49.768 mm (at geo_scale 1)",
        "give arms whose difference is its dL/dφ",
    );
    one(
        &["clutch.geo_scale=0.95"],
        "t.toml:1: [clutch.linkage] stretches the spring by dL/dφ = 44.971 mm per radian at rest, but spring_arm_own_mm − spring_arm_neighbour_mm gives 47.280 mm (at geo_scale 0.95)",
        "scaled_linkage = true scales both",
    );
    assert!(
        warned(
            linkage,
            &[
                "clutch.geo_scale=0.95",
                "clutch.corrections.scaled_linkage=true"
            ]
        )
        .is_empty()
    );
}

/// A shaft's given inertia includes its clutch half, so it is at least that half's: in A the
/// shoe carrier with its shoes on the input shaft, 0.5e-3 + 3·0.1·0.046696² = 1.1542e-3 kg·m²
/// (the shoes' r_cm = 46.696 mm), and the 2.8e-3 kg·m² drum on the driven one; in B the other
/// way round. Each side of each edge.
#[test]
fn a_given_shaft_inertia_carries_its_clutch_half() {
    let carrier = 0.5e-3 + 3.0 * 0.1 * 0.046696f64.powi(2);
    let at = |config: &str, key: &str, value: f64| {
        let text = format!(
            "[clutch]\nshoe_mass_kg = 0.1\n[gearbox]\nconfiguration = \"{config}\"\n{key} = {value:e}\n"
        );
        parse(&text).map(|_| ()).map_err(|e| e.to_string())
    };
    for (config, key, half, what) in [
        (
            "A",
            "input_inertia_kg_m2",
            carrier,
            "the shoe carrier with its shoes",
        ),
        ("A", "driven_inertia_kg_m2", 2.8e-3, "the drum"),
        ("B", "input_inertia_kg_m2", 2.8e-3, "the drum"),
        (
            "B",
            "driven_inertia_kg_m2",
            carrier,
            "the shoe carrier with its shoes",
        ),
    ] {
        assert_eq!(
            at(config, key, half * (1.0 + 1e-9)),
            Ok(()),
            "{config} {key}"
        );
        let e = at(config, key, half * (1.0 - 1e-6)).expect_err("lighter than its half");
        assert!(
            e.contains(&format!("gearbox.{key}"))
                && e.contains(&format!("allowed at least {half:.4e} kg·m², {what}, which this shaft carries in Configuration {config}")),
            "{e}"
        );
    }
}

/// The wear law's doubling interval from 2 K: at 1 K the factor 2^((T_i − T_ref)/ΔT)
/// overflowed before the interface reached 1500 °C, and a launch with a 1.4 N spring and
/// n2 = 0.26 (random overrides, seed 47) ended on a non-finite wear volume at 87 s.
#[test]
fn the_wear_doubles_no_faster_than_every_2_k() {
    let at = |d: f64| parse(&format!("[wear]\ndoubling_per_k = {d}\n")).map(|_| ());
    assert!(at(2.0).is_ok());
    let e = at(1.999).expect_err("too fast").to_string();
    assert!(
        e.contains(
            "wear.doubling_per_k: 1.999 is out of range: allowed 2 <= doubling_per_k <= 1000"
        ),
        "{e}"
    );
}

/// `[sim] method` picks the pair by name: by default the 8(5,3) pair on a drive cycle and the
/// 5(4) pair elsewhere; a name it does not know is refused with the line, the key and the
/// three it does.
#[test]
fn the_integrator_is_chosen_by_name_and_a_wrong_one_is_refused() {
    use crate::sim::integrator::Method;
    let cycle = "[load]\nkind = \"cycle\"\ntrace = \"wmtc_part1\"\n";
    assert_eq!(parse("").expect("paper").sim.method, Method::Dopri5);
    assert_eq!(parse(cycle).expect("cycle").sim.method, Method::Dop853);
    for (name, method) in [
        ("dopri5", Method::Dopri5),
        ("dop853", Method::Dop853),
        ("vern9", Method::Vern9),
    ] {
        let s = parse(&format!("{cycle}[sim]\nmethod = \"{name}\"\n")).expect(name);
        assert_eq!(s.sim.method, method, "{name}");
        assert_eq!(method.name(), name);
    }
    let e = parse("[sim]\n\nmethod = \"rk4\"\n").expect_err("unknown pair");
    let msg = e.to_string();
    assert!(
        msg.starts_with(
            "test.toml:3: sim.method: \"rk4\": allowed \"dop853\", \"dopri5\" or \"vern9\""
        ),
        "{msg}"
    );
}
