//! Property tests of the clutch characteristic over valid parameter ranges.

use clutchsim::physics::{Clutch, ClutchParams, Friction, ShoeAction};
use proptest::prelude::*;

fn clutch_strategy() -> impl Strategy<Value = Clutch> {
    (
        0.01f64..0.3,   // shoe mass, kg
        5.0f64..700.0,  // preload, N
        0.95f64..1.0,   // geometry scale (above ~1.047 the linkage cannot close)
        0.05f64..0.15,  // μ_d
        1.0f64..2.5,    // μ_s / μ_d
        25.0f64..40.0,  // θ1, deg
        85.0f64..110.0, // θ2, deg
        0.0f64..20.0,   // rubber block force, N
    )
        .prop_map(|(m, f, g, mu_d, ratio, t1, t2, rbr)| {
            let mut p = ClutchParams::paper();
            p.shoe_mass = m;
            p.spring_preload = f;
            p.geo_scale = g;
            p.mu_dynamic = mu_d;
            p.mu_static = mu_d * ratio;
            p.lining_start = t1.to_radians();
            p.lining_end = t2.to_radians();
            p.rubber_block_force = rbr;
            Clutch::new(p).expect("the ranges are valid")
        })
}

const ALL: [(Friction, ShoeAction); 4] = [
    (Friction::Static, ShoeAction::Energizing),
    (Friction::Static, ShoeAction::Deenergizing),
    (Friction::Dynamic, ShoeAction::Energizing),
    (Friction::Dynamic, ShoeAction::Deenergizing),
];

proptest! {
    #[test]
    fn torque_is_zero_below_contact_and_continuous_at_it(c in clutch_strategy(), below in 0.0f64..0.9999) {
        let we = c.contact_speed();
        for (f, a) in ALL {
            prop_assert_eq!(c.torque(we * below, f, a), 0.0);
            // Continuous at ω_e: just above it the torque is tiny compared with its scale.
            let scale = c.torque(2.0 * we, f, a);
            prop_assert!(c.torque(we * (1.0 + 1e-9), f, a) <= 1e-6 * scale + 1e-12);
        }
    }

    #[test]
    fn torque_is_non_decreasing_above_contact(c in clutch_strategy(), x in 1.0f64..5.0, dx in 0.0f64..1.0) {
        let we = c.contact_speed();
        for (f, a) in ALL {
            prop_assert!(c.torque(we * (x + dx), f, a) >= c.torque(we * x, f, a));
        }
    }

    #[test]
    fn energizing_beats_deenergizing_and_static_beats_dynamic(c in clutch_strategy(), x in 0.0f64..5.0) {
        let w = c.contact_speed() * x;
        for f in [Friction::Static, Friction::Dynamic] {
            prop_assert!(c.torque(w, f, ShoeAction::Energizing) >= c.torque(w, f, ShoeAction::Deenergizing));
        }
        for a in [ShoeAction::Energizing, ShoeAction::Deenergizing] {
            prop_assert!(c.torque(w, Friction::Static, a) >= c.torque(w, Friction::Dynamic, a));
        }
        for (f, a) in ALL {
            prop_assert!(c.pressure(w, f, a) >= 0.0);
        }
    }

    #[test]
    fn swing_angle_grows_from_lift_off_to_contact(c in clutch_strategy(), x in 0.0f64..1.0, dx in 0.0f64..0.2) {
        let (lo, hi) = (c.lift_off_speed(), c.contact_speed());
        let w = lo + (hi - lo) * x;
        let a = c.swing_angle(w, true);
        let b = c.swing_angle(w + (hi - lo) * dx, true);
        prop_assert!(a >= 0.0 && a <= c.contact_rotation());
        prop_assert!(b + 1e-12 >= a);
    }
}

const KEYS: [&str; 12] = [
    "clutch.shoe_mass_kg",
    "clutch.lining_end_deg",
    "clutch.drum_radius_mm",
    "clutch.pin_radius_mm",
    "clutch.spring_preload_n",
    "clutch.lining_gap_mm",
    "clutch.geo_scale",
    "clutch.mu_static",
    "clutch.linkage.rest_length_mm",
    "gearbox.second_ratio",
    "sim.duration_s",
    "record.rate_hz",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Fuzz property: any text is either a scene or an error that names the file, never a
    /// panic.
    #[test]
    fn fuzz_scene_parse_does_not_panic(text in "\\PC{0,200}") {
        match clutchsim::scene::Scenario::parse(std::path::Path::new("fuzz.toml"), &text, &[]) {
            Ok(s) => prop_assert!(s.system.clutch.contact_speed().is_finite()),
            Err(e) => prop_assert_eq!(e.file, std::path::PathBuf::from("fuzz.toml")),
        }
    }

    /// Any values of real keys give a valid scene or an error that names the key.
    #[test]
    fn wild_values_are_rejected_by_name(k in 0..KEYS.len(), v in prop_oneof![
        Just(f64::NAN), Just(f64::INFINITY), Just(-1.0), Just(0.0), Just(1e9), -1e4f64..1e4
    ]) {
        let set = format!("{}={}", KEYS[k], if v.is_nan() { "nan".to_string() } else if v.is_infinite() { "inf".to_string() } else { v.to_string() });
        match clutchsim::scene::Scenario::parse(std::path::Path::new("fuzz.toml"), "", std::slice::from_ref(&set)) {
            Ok(s) => prop_assert!(s.system.clutch.contact_speed().is_finite()),
            Err(e) => {
                let msg = e.to_string();
                // The error blames the key that was set, says so, and gives no line (the value
                // is not in the file) ...
                if e.key.as_deref() == Some(KEYS[k]) {
                    prop_assert!(msg.ends_with("(set with --set)"), "{msg}");
                    prop_assert!(e.line.is_none(), "{msg}");
                } else {
                    // ... unless no single key is to blame: a geometry that cannot close or a
                    // shoe that self-locks, which only these keys can cause.
                    let whole_clutch = [
                        "clutch.lining_end_deg", "clutch.drum_radius_mm", "clutch.pin_radius_mm",
                        "clutch.lining_gap_mm", "clutch.geo_scale", "clutch.mu_static",
                        "clutch.linkage.rest_length_mm",
                    ];
                    prop_assert!(whole_clutch.contains(&KEYS[k]), "{}: blamed {:?}: {msg}", KEYS[k], e.key);
                    prop_assert_eq!(e.key.as_deref(), Some("clutch"));
                    prop_assert!(msg.contains("impossible geometry") || msg.contains("self-locks"), "{msg}");
                }
            }
        }
    }
}
