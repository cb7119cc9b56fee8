use super::integrator::Dopri5;
use super::state::{N, State};
use super::*;
use crate::physics::{ClutchParams, TorquePhase, c_to_k, k_to_c};
use crate::scene::Scenario;
use crate::units::rad_s_to_rpm;
use std::path::Path;

/// The step limit of the tests' runs is [`TEST_MAX_STEPS`], the default of every unit test's
/// `SimOptions` (at 200 000 a mutant that shrank the steps to 1e-8 s took 24 s to fail, past
/// the mutation measure's timeout when two such tests shared the cores).
fn scene(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    Scenario::load(&path, &[]).expect("shipped scene is valid")
}

fn run(s: &Scenario) -> RunSummary {
    simulate(&s.system, &s.sim, &mut NullSink).expect("simulation runs")
}

/// A scene run with every frame and event kept in memory.
fn recorded(s: &Scenario) -> (RunSummary, VecSink) {
    let mut sink = VecSink::default();
    let r = simulate(&s.system, &s.sim, &mut sink).expect("runs");
    (r, sink)
}

fn kinds(r: &RunSummary) -> Vec<&'static str> {
    r.events.iter().map(|e| e.kind.name()).collect()
}

const PAPER_SEQUENCE: [&str; 7] = [
    "shoe_contact",
    "upshift_start",
    "lock_up",
    "break_away",
    "downshift",
    "shoe_release",
    "operating_limit",
];

#[test]
fn paper_scenes_upshift_lock_break_away_and_downshift_once_each() {
    for name in ["paper_config_a.toml", "paper_config_b.toml"] {
        let r = run(&scene(name));
        assert_eq!(kinds(&r), PAPER_SEQUENCE, "{name}");
        // Lock-up happens in the drive phase, break-away after the switch to braking at 8 s.
        assert!(
            r.events[2].t < 8.0 && r.events[3].t > 8.0,
            "{name}: {:?}",
            r.events
        );
    }
}

#[test]
fn scooter_scenes_engage_once_and_stay_engaged() {
    for name in ["scooter_config_a.toml", "scooter_config_b.toml"] {
        let r = run(&scene(name));
        assert_eq!(
            kinds(&r),
            [
                "shoe_contact",
                "upshift_start",
                "lock_up",
                "operating_limit"
            ],
            "{name}"
        );
        let (t, w) = r.full_engagement.expect("engages");
        assert!(t > 0.0 && rad_s_to_rpm(w) < 9500.0);
    }
}

#[test]
fn configuration_b_locks_up_above_a() {
    let a = run(&scene("paper_config_a.toml"))
        .full_engagement
        .expect("A engages");
    let b = run(&scene("paper_config_b.toml"))
        .full_engagement
        .expect("B engages");
    assert!(b.1 > a.1, "A {a:?}, B {b:?}");
}

#[test]
fn energy_balance_closes() {
    for name in [
        "paper_config_a.toml",
        "paper_config_b.toml",
        "scooter_config_a.toml",
        "scooter_config_b.toml",
    ] {
        let r = run(&scene(name));
        let e = r.energy;
        assert!(e.clutch_heat > 0.0 && e.input > 0.0);
        assert!(
            e.residual.abs() < 1e-5 * e.input,
            "{name}: residual {} of input {}",
            e.residual,
            e.input
        );
    }
}

#[test]
fn events_converge_when_the_tolerance_tightens() {
    for name in ["paper_config_a.toml", "scooter_config_b.toml"] {
        let s = scene(name);
        let base = run(&s);
        let mut tight = s.clone();
        tight.sim.tolerances.rtol /= 10.0;
        tight.sim.tolerances.atol /= 10.0;
        let fine = run(&tight);
        assert_eq!(kinds(&base), kinds(&fine));
        for (a, b) in base.events.iter().zip(&fine.events) {
            assert!(
                (a.t - b.t).abs() < 1e-3,
                "{name} {}: {} vs {}",
                a.kind.name(),
                a.t,
                b.t
            );
            let rel = (a.input_speed - b.input_speed).abs() / b.input_speed.abs().max(1.0);
            assert!(rel < 5e-4, "{name} {}: speed {rel}", a.kind.name());
        }
    }
}

#[test]
fn identical_runs_give_identical_frames() {
    let s = scene("paper_config_b.toml");
    let mut one = VecSink::default();
    let mut two = VecSink::default();
    simulate(&s.system, &s.sim, &mut one).expect("runs");
    simulate(&s.system, &s.sim, &mut two).expect("runs");
    assert!(!one.frames.is_empty());
    assert_eq!(one.frames, two.frames);
    assert_eq!(one.events, two.events);
}

fn no_contact_system(phases: Vec<TorquePhase>) -> System {
    let mut p = ClutchParams::paper();
    p.spring_preload = 50_000.0; // contact far above any speed reached
    System {
        clutch: Clutch::new(p).expect("valid"),
        config: Configuration::A,
        gearbox: Gearbox::paper(),
        drive: Drive::Phases(phases),
        thermal: None,
    }
}

#[test]
fn first_gear_with_an_open_clutch_matches_the_closed_form() {
    // With the clutch open, first gear is one rigid inertia I1 + I2·r21² under
    // T_in − T_out/n1: ω1 = α·t, then braking stops it at t1 + ω1(t1)/|α_b| and it rests.
    let phases = vec![
        TorquePhase {
            start: 0.0,
            input_torque: 80.0,
            load_torque: 30.0,
        },
        TorquePhase {
            start: 4.0,
            input_torque: 0.0,
            load_torque: 250.0,
        },
    ];
    let sys = no_contact_system(phases);
    let g = sys.gearbox;
    let inertia = g.input_inertia + g.driven_inertia * g.r21().powi(2);
    let alpha = (80.0 - 30.0 / g.first_ratio) / inertia;
    let brake = (250.0 / g.first_ratio) / inertia;
    let t_stop = 4.0 + alpha * 4.0 / brake;
    let opts = SimOptions {
        duration: 10.0,
        ..SimOptions::default()
    };
    let mut sink = VecSink::default();
    let r = simulate(&sys, &opts, &mut sink).expect("runs");
    assert_eq!(kinds(&r), ["operating_limit"]);
    for f in &sink.frames {
        let expected = if f.t <= 4.0 {
            alpha * f.t
        } else {
            (alpha * 4.0 - brake * (f.t - 4.0)).max(0.0)
        };
        assert!(
            (f.input.speed - expected).abs() < 1e-6 * (alpha * 4.0),
            "t {}: {} vs {expected}",
            f.t,
            f.input.speed
        );
        assert!((f.driven.speed - g.r21() * f.input.speed).abs() < 1e-9 * (alpha * 4.0));
    }
    let resting = sink
        .frames
        .iter()
        .find(|f| f.gear == Gear::Rest && f.t > 4.0)
        .expect("comes to rest");
    assert!(
        resting.t >= t_stop - 1e-6 && resting.t < t_stop + 0.011,
        "{} vs {t_stop}",
        resting.t
    );
    // Energy: everything put in went to the load.
    assert!(r.energy.residual.abs() < 1e-6 * r.energy.input);
    assert!(r.energy.clutch_heat == 0.0);
}

#[test]
fn clutch_torque_is_continuous_at_contact_and_slip_closes_at_lock_up() {
    let s = scene("paper_config_a.toml");
    let (_, sink) = recorded(&s);
    let contact = sink
        .frames
        .iter()
        .position(|f| f.event == Some(0))
        .expect("contact frame");
    let just_after = &sink.frames[contact];
    assert!(just_after.shoe.on_drum);
    assert!(
        just_after.clutch_torque.abs() < 1e-6,
        "{}",
        just_after.clutch_torque
    );
    // After lock-up the shafts turn together and the clutch carries τ_req below its capacity.
    let lock = sink
        .frames
        .iter()
        .position(|f| f.event == Some(2))
        .expect("lock-up frame");
    for f in sink.frames[lock..]
        .iter()
        .take_while(|f| f.gear == Gear::Second)
    {
        assert!(
            f.slip_speed.abs() < 1e-6,
            "slip {} at {}",
            f.slip_speed,
            f.t
        );
        assert!(
            f.clutch_torque.abs() <= f.static_capacity * (1.0 + 1e-9) + 1e-9,
            "t {}",
            f.t
        );
        assert_eq!(f.clutch, ClutchPhase::Locked);
    }
    // Each event has a frame before and after it at the same time, and time never runs back.
    for w in sink.frames.windows(2) {
        assert!(w[1].t >= w[0].t);
        assert_eq!(w[1].index, w[0].index + 1);
    }
    for e in &sink.events {
        let post = sink
            .frames
            .iter()
            .position(|f| f.event == Some(e.index))
            .expect("event frame");
        assert_eq!(sink.frames[post].t, e.t);
        assert_eq!(sink.frames[post - 1].t, e.t);
    }
}

#[test]
fn dense_frames_around_events() {
    let s = scene("paper_config_a.toml");
    let (_, sink) = recorded(&s);
    let lock_t = sink.events[2].t;
    let near = sink
        .frames
        .iter()
        .filter(|f| (f.t - lock_t).abs() < 0.05)
        .count();
    // ±50 ms at 2 kHz is 200 frames; the regular 100 Hz grid alone would give 10.
    assert!(near >= 190, "{near}");
}

#[test]
fn non_finite_input_is_a_typed_error() {
    let sys = no_contact_system(vec![TorquePhase {
        start: 0.0,
        input_torque: f64::NAN,
        load_torque: 0.0,
    }]);
    let err = simulate(&sys, &SimOptions::default(), &mut NullSink).expect_err("NaN torque");
    assert_eq!(
        err,
        SimError::NonFinite {
            t: 0.0,
            quantity: "input torque"
        }
    );
}

#[test]
fn hysteresis_releases_the_shoes_below_the_contact_speed() {
    let mut s = scene("paper_config_a.toml");
    let mut p = s.system.clutch.params().clone();
    p.corrections.disengagement_hysteresis = true;
    s.system.clutch = Clutch::new(p).expect("valid");
    let (r, sink) = recorded(&s);
    // Between the release and contact speeds the shoes rest on the drum without pressure.
    let (we, wr) = (
        s.system.clutch.contact_speed(),
        s.system.clutch.release_speed(),
    );
    let band: Vec<&Frame> = sink
        .frames
        .iter()
        .filter(|f| f.t > 8.0 && f.input.speed < we * 0.999 && f.input.speed > wr * 1.001)
        .collect();
    assert!(!band.is_empty());
    for f in band {
        assert!(
            f.shoe.on_drum && f.clutch_torque == 0.0 && f.shoe.peak_pressure == 0.0,
            "t {}",
            f.t
        );
    }
    let contact = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::ShoeContact)
        .expect("contact");
    let release = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::ShoeRelease)
        .expect("release");
    assert!(release.input_speed < contact.input_speed - 1.0);
    // The shoes leave 1e-7 of the release speed below it (the release band).
    let leave = s.system.clutch.release_speed() * (1.0 - crate::sim::drivetrain::RELEASE_BAND);
    assert!((release.input_speed - leave).abs() < 1e-6);
}

#[test]
fn stop_at_full_engagement_ends_the_run_at_lock_up() {
    let mut s = scene("scooter_config_a.toml");
    s.sim.stop_at_full_engagement = true;
    let r = run(&s);
    assert_eq!(kinds(&r), ["shoe_contact", "upshift_start", "lock_up"]);
    assert_eq!(r.end_time, r.full_engagement.expect("engages").0);
}

/// Solver statistics of the shipped scenes, pinned: a change here is numerical drift (or a
/// deliberate change of the integrator or model, in which case update the numbers and say why).
#[test]
fn solver_statistics_are_pinned() {
    let expected = [
        ("paper_config_a.toml", 66, 7),
        ("paper_config_b.toml", 59, 7),
        ("scooter_config_a.toml", 187, 4),
        ("scooter_config_b.toml", 197, 4),
    ];
    for (name, steps, events) in expected {
        let r = run(&scene(name));
        assert_eq!((r.steps, r.events.len()), (steps, events), "{name}");
    }
}

#[test]
fn a_braked_input_stops_and_is_held_while_the_driven_shaft_coasts() {
    // Strong regenerative braking on the input with no load: the input shaft decelerates to
    // rest while the driven shaft overruns it. Speeds stay >= 0, as in the source: the input is
    // held at zero instead of the run failing.
    let mut s = scene("paper_config_a.toml");
    if let Drive::Phases(p) = &mut s.system.drive {
        p[1].input_torque = -150.0;
        p[1].load_torque = 0.0;
    }
    let (r, sink) = recorded(&s);
    let held: Vec<&Frame> = sink
        .frames
        .iter()
        .filter(|f| f.t > 8.0 && f.input.speed == 0.0)
        .collect();
    assert!(!held.is_empty());
    for f in &held {
        assert!(
            f.driven.speed > 0.0 && f.input.acceleration == 0.0 && f.gear == Gear::Shift,
            "t {}",
            f.t
        );
    }
    assert!(
        sink.frames
            .iter()
            .all(|f| f.input.speed >= 0.0 && f.driven.speed >= 0.0)
    );
    assert!(r.energy.residual.abs() < 1e-5 * r.energy.input.abs());
}

#[test]
fn the_motor_table_segments_are_crossed_as_events_and_its_top_ends_the_run() {
    // A three-point table (0, 1000, 2000 rpm): the run crosses one segment boundary at
    // 1000 rpm (a located breakpoint, no event) and ends at the top with operating_limit.
    let mut s = scene("scooter_config_a.toml");
    let Drive::Scooter(sc) = &mut s.system.drive else {
        panic!("scooter drive");
    };
    sc.motor = crate::physics::MotorMap {
        spacing: crate::units::rpm_to_rad_s(1000.0),
        torque: vec![35.0, 30.0, 20.0],
    };
    let (r, sink) = recorded(&s);
    let last = r.events.last().expect("events");
    assert_eq!(last.kind, EventKind::OperatingLimit);
    assert!(
        (rad_s_to_rpm(last.input_speed) - 2000.0).abs() < 1e-6,
        "{}",
        rad_s_to_rpm(last.input_speed)
    );
    assert!(
        last.detail.contains("top of the motor map"),
        "{}",
        last.detail
    );
    // On each side of 1000 rpm the input torque follows its own segment exactly.
    let map = |w: f64| {
        let x = rad_s_to_rpm(w) / 1000.0;
        if x <= 1.0 {
            35.0 - 5.0 * x
        } else {
            30.0 - 10.0 * (x - 1.0)
        }
    };
    for f in &sink.frames {
        assert!(
            (f.input_torque - map(f.input.speed)).abs() < 1e-9,
            "t {}",
            f.t
        );
    }
}

#[test]
fn a_held_input_is_released_when_the_drive_torque_returns() {
    // Brake the input hard (it stops while the driven shaft coasts: held), then drive it
    // again: the hold ends (Unhold) and the input turns forward from rest.
    let mut s = scene("paper_config_a.toml");
    if let Drive::Phases(p) = &mut s.system.drive {
        p[1].input_torque = -150.0;
        p[1].load_torque = 0.0;
        p.push(TorquePhase {
            start: 12.0,
            input_torque: 80.0,
            load_torque: 0.0,
        });
    }
    let (_, sink) = recorded(&s);
    let held = sink
        .frames
        .iter()
        .filter(|f| f.t > 8.0 && f.t < 12.0 && f.input.speed == 0.0)
        .count();
    assert!(held > 0, "the input is held before 12 s");
    let after: Vec<&Frame> = sink.frames.iter().filter(|f| f.t > 12.01).collect();
    assert!(!after.is_empty());
    assert!(
        after
            .iter()
            .all(|f| f.input.acceleration > 0.0 || f.input.speed > 0.0)
    );
    assert!(after.last().expect("frames").input.speed > 0.0);
}

/// The events of two shipped scenes, to the last bit, as they were before the drive-cycle and
/// structure work: a change here is numerical drift, not a refactoring. One moved on purpose:
/// the paper's shoe release, 1.3e-7 s later since the shoes leave 1e-7 of the release speed
/// below it (the release band; it was 15.725789610893406 s).
#[test]
fn shipped_scene_events_are_bit_for_bit_unchanged() {
    let expected: [(&str, &[(&str, f64)]); 2] = [
        (
            "paper_config_a.toml",
            &[
                ("shoe_contact", 0.9979019694010949),
                ("upshift_start", 5.265492499378941),
                ("lock_up", 7.612060439744912),
                ("break_away", 11.93793613421622),
                ("downshift", 12.803280464586951),
                ("shoe_release", 15.725789741176905),
                ("operating_limit", 16.0),
            ],
        ),
        (
            "scooter_config_b.toml",
            &[
                ("shoe_contact", 7.261232457735336),
                ("upshift_start", 19.2851728002752),
                ("lock_up", 31.770425475760053),
                ("operating_limit", 100.0),
            ],
        ),
    ];
    for (name, events) in expected {
        let r = run(&scene(name));
        let got: Vec<(&str, f64)> = r.events.iter().map(|e| (e.kind.name(), e.t)).collect();
        assert_eq!(got, events, "{name}");
    }
}

fn cycle_scene(trace_csv: &str, extra: &str) -> (Scenario, tempfile::TempDir) {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("trace.csv"), trace_csv).expect("writes");
    let text = format!(
        "[clutch]\nshoe_mass_kg = 0.1\nspring_preload_n = 135.0\n[load]\nkind = \"cycle\"\ntrace = \"trace.csv\"\n{extra}"
    );
    let path = dir.path().join("c.toml");
    std::fs::write(&path, &text).expect("writes");
    (Scenario::load(&path, &[]).expect("valid"), dir)
}

/// The times of a run's events of one kind within [lo, hi] s.
fn times_within(r: &RunSummary, kind: EventKind, lo: f64, hi: f64) -> Vec<f64> {
    r.events
        .iter()
        .filter(|e| e.kind == kind && (lo..=hi).contains(&e.t))
        .map(|e| e.t)
        .collect()
}

/// A steady cruise between a configuration's two limits keeps the state it was reached in.
/// The limits of the source's design, worked by hand (README, "Drive cycles"): the long-shoe
/// capacity of docs/physics.md §2 against the road load R = ½ρ·CdA·v² + f_w·M·g at the
/// 0.2364 m wheel through n2 = 5. A slipping clutch closes at a steady speed only where its
/// dynamic capacity at the drum's speed beats the load (A above 57.5 km/h, B above 51.0), and
/// a locked one holds while its static capacity does (A down to 46.4 km/h, B to 41.6). So a
/// 52 km/h cruise in A slips through when reached from rest and stays locked when reached from
/// 62 km/h (where it locks), and a 40 km/h one breaks away however it is reached; B at 46 km/h
/// drags in first gear from below and stays locked from above.
#[test]
fn between_its_limits_a_cruise_keeps_the_state_it_was_reached_in() {
    use EventKind::{BreakAway, Downshift, LockUp, UpshiftStart};
    let ride = |trace: &str, extra: &str| {
        let csv = format!("time_s,speed_km_h\n{}\n", trace.replace(' ', "\n"));
        let (s, _dir) = cycle_scene(&csv, extra);
        run(&s)
    };
    let b = "[gearbox]\nconfiguration = \"B\"\n";

    // A, from rest to a 52 km/h cruise (22 to 82 s): shifting (slipping) all through it.
    let r = ride("0,0 2,0 22,52 82,52 102,0 110,0", "");
    assert!(
        !times_within(&r, UpshiftStart, 0.0, 22.0).is_empty(),
        "{:?}",
        kinds(&r)
    );
    for kind in [LockUp, BreakAway, Downshift] {
        let t = times_within(&r, kind, 22.0, 82.0);
        assert!(t.is_empty(), "{} at {t:?} s in the cruise", kind.name());
    }
    // From 62 km/h (locked there) down to a cruise from 47 to 107 s: locked all through.
    let stays_locked = |v_km_h: u32, extra: &str| {
        let r = ride(
            &format!("0,0 2,0 27,62 42,62 47,{v_km_h} 107,{v_km_h} 127,0 135,0"),
            extra,
        );
        let locks = times_within(&r, LockUp, 0.0, 42.0);
        assert!(!locks.is_empty(), "{v_km_h} km/h: {:?}", kinds(&r));
        let t = times_within(&r, BreakAway, 42.0, 107.0);
        assert!(
            t.is_empty(),
            "{v_km_h} km/h: break-away at {t:?} s in the cruise"
        );
    };
    // A, the same 52 km/h.
    stays_locked(52, "");
    // A, from 62 km/h to 40 km/h, below the static limit: it breaks away as the cruise begins
    // (49 s) and slips to its end (109 s).
    let r = ride("0,0 2,0 27,62 42,62 49,40 109,40 125,0 133,0", "");
    let t = times_within(&r, BreakAway, 42.0, 55.0);
    assert_eq!(t.len(), 1, "{:?}", kinds(&r));
    let t = times_within(&r, LockUp, 55.0, 109.0);
    assert!(t.is_empty(), "lock-up at {t:?} s below the static limit");
    // B, from rest to a 46 km/h cruise: in first gear, the shoes dragging, until the trace slows.
    let csv = "time_s,speed_km_h\n0,0\n2,0\n22,46\n82,46\n102,0\n110,0\n";
    let (s, _dir) = cycle_scene(csv, b);
    let (r, sink) = recorded(&s);
    let t = times_within(&r, UpshiftStart, 0.0, 82.0);
    assert!(t.is_empty(), "upshift at {t:?} s");
    let cruise: Vec<_> = sink
        .frames
        .iter()
        .filter(|f| (23.0..=82.0).contains(&f.t))
        .collect();
    assert!(cruise.len() > 100, "{} frames", cruise.len());
    for f in cruise {
        assert!(
            f.gear == Gear::First && f.shoe.on_drum,
            "t {} s: {:?}",
            f.t,
            f.gear
        );
    }
    // B, from 62 km/h to the same 46 km/h.
    stays_locked(46, b);
}

/// A gentle trace: 0 → 30 km/h in 30 s, 30 s of cruise, 15 s to rest, 10 s stopped.
const GENTLE: &str = "time_s,speed_km_h\n0,0\n5,0\n35,30\n65,30\n80,0\n90,0\n";

#[test]
fn the_rider_follows_a_trace_the_vehicle_can_follow() {
    let (s, _dir) = cycle_scene(GENTLE, "");
    let r = run(&s);
    let c = r.cycle.clone().expect("a cycle");
    assert!(
        c.speed_error_rms * 3.6 < 0.5,
        "RMS error {} km/h",
        c.speed_error_rms * 3.6
    );
    assert!(
        c.speed_error_max * 3.6 < 2.0,
        "max {} km/h",
        c.speed_error_max * 3.6
    );
    assert_eq!(c.time_missed, 0.0);
    assert!(!r.events.iter().any(|e| e.kind == EventKind::TraceMissStart));
    assert!(
        (c.distance - c.trace_distance).abs() < 0.01 * c.trace_distance,
        "{c:?}"
    );
    let stops = r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::VehicleStop)
        .count();
    assert_eq!(stops, 1, "{:?}", kinds(&r));
}

#[test]
fn a_trace_too_steep_to_follow_is_reported_as_missed() {
    // 0 → 60 km/h in 3 s asks for 5.6 m/s²; the source's scooter manages about 1.5.
    let (s, _dir) = cycle_scene("time_s,speed_km_h\n0,0\n2,0\n5,60\n40,60\n", "");
    let r = run(&s);
    let c = r.cycle.clone().expect("a cycle");
    assert!(c.time_missed > 1.0, "{c:?}");
    assert!(c.trace_max_acceleration > 5.0);
    let starts = r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::TraceMissStart)
        .count();
    let ends = r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::TraceMissEnd)
        .count();
    assert!(starts >= 1 && starts - ends <= 1, "{:?}", kinds(&r));
    // The time off the trace is the events' own: each end less its start, and the run's end
    // less a start still open.
    let (mut want, mut since) = (0.0, None);
    for e in &r.events {
        match e.kind {
            EventKind::TraceMissStart => since = Some(e.t),
            EventKind::TraceMissEnd => want += e.t - since.take().expect("a start"),
            _ => {}
        }
    }
    want += since.map_or(0.0, |t| c.duration - t);
    assert!(
        (c.time_missed - want).abs() < 1e-12,
        "{} vs {want} s",
        c.time_missed
    );
}

#[test]
fn at_a_stop_the_vehicle_is_held_without_creep_or_chattering() {
    let (s, _dir) = cycle_scene(GENTLE, "");
    let (r, sink) = recorded(&s);
    // Stopped from the start until the rider lets go of the brake (a preview before the trace
    // rises at 5 s) and again from the stop on: speeds exactly zero, the brake held, and no
    // event between the stop and the end of the run.
    let preview = match &s.system.drive {
        Drive::Cycle(c) => c.rider.preview,
        _ => panic!("a cycle"),
    };
    for f in sink.frames.iter().filter(|f| f.t < 5.0 - preview) {
        assert_eq!((f.input.speed, f.driven.speed), (0.0, 0.0), "t {}", f.t);
        assert_eq!(f.rider.expect("rider").brake, 1.0, "t {}", f.t);
    }
    let stop = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::VehicleStop)
        .expect("stops");
    assert!(stop.t < 81.0, "{}", stop.t);
    let after: Vec<&str> = r
        .events
        .iter()
        .filter(|e| e.t > stop.t)
        .map(|e| e.kind.name())
        .collect();
    assert_eq!(after, ["operating_limit"]);
    for f in sink.frames.iter().filter(|f| f.t > stop.t) {
        assert_eq!((f.input.speed, f.driven.speed), (0.0, 0.0), "t {}", f.t);
    }
    assert!(
        sink.frames
            .iter()
            .all(|f| f.input.speed >= 0.0 && f.driven.speed >= 0.0)
    );
}

#[test]
fn the_energy_balance_closes_over_a_whole_cycle() {
    for name in ["wmtc_part1_config_a.toml", "wmtc_part2_config_b.toml"] {
        let r = run(&scene(name));
        let e = r.energy;
        assert!(e.brake > 0.0 && e.clutch_heat > 0.0);
        assert!(
            e.residual.abs() < 1e-8 * e.input,
            "{name}: residual {} of {}",
            e.residual,
            e.input
        );
        // Every stop of the trace is a stop of the vehicle.
        let c = r.cycle.expect("cycle");
        assert_eq!(c.duration, 600.0, "{name} ran the whole cycle");
    }
}

#[test]
fn the_shipped_traces_integrate_to_their_published_distances() {
    for (name, km, stops) in [("wmtc_part1", 4.07, 8), ("wmtc_part2", 9.11, 2)] {
        let s = Scenario::parse(
            Path::new("t.toml"),
            &format!("[load]\nkind = \"cycle\"\ntrace = \"{name}\"\n"),
            &[],
        )
        .expect("valid");
        let Drive::Cycle(c) = &s.system.drive else {
            panic!("a cycle");
        };
        let d = c.trace.distance() / 1e3;
        assert!((d - km).abs() < 0.01 * km, "{name}: {d} km");
        assert_eq!(c.trace.span(), (0.0, 600.0));
        let times = c.trace.times();
        let rests = (1..times.len())
            .filter(|&k| c.trace.speed(times[k]) == 0.0 && c.trace.speed(times[k - 1]) > 0.0)
            .count();
        assert_eq!(rests, stops, "{name}");
    }
    // The rider stops at every stop of WMTC part 1 (by the time the trace rests), and stops
    // nowhere else but just before the trace rests (a rider who brakes a little early stops
    // with the trace below 3 km/h).
    let s = scene("wmtc_part1_config_a.toml");
    let Drive::Cycle(c) = &s.system.drive else {
        panic!("a cycle");
    };
    let r = run(&s);
    let stops: Vec<f64> = r
        .events
        .iter()
        .filter(|e| e.kind == EventKind::VehicleStop)
        .map(|e| e.t)
        .collect();
    let times = c.trace.times();
    for k in 1..times.len() {
        let (t0, t1) = (times[k - 1], times[k]);
        if c.trace.speed(t1) == 0.0 && c.trace.speed(t0) > 0.0 {
            assert!(
                stops.iter().any(|&t| t > t1 - 5.0 && t <= t1 + 1.0),
                "no stop at the trace's stop at {t1} s: {stops:?}"
            );
        }
    }
    for &t in &stops {
        assert!(
            c.trace.speed(t) <= 3.0 / 3.6,
            "a stop at {t} s with the trace at {} m/s",
            c.trace.speed(t)
        );
    }
}

/// Regression: a 10 Hz trace with a 0.05 s preview put a knot minus the preview an ulp away
/// from a trace time; the step between the two was too small to take and the run failed.
#[test]
fn breakpoints_an_ulp_apart_are_one() {
    let mut csv = String::from("time_s,speed_km_h\n");
    for k in 0..=600 {
        let t = f64::from(k) / 10.0;
        let v = if t < 5.0 { 0.0 } else { (t - 5.0).min(20.0) };
        csv += &format!("{t},{v}\n");
    }
    let (s, _dir) = cycle_scene(&csv, "driver_preview_s = 0.05\n");
    let r = run(&s);
    assert_eq!(r.end_time, 60.0);
    assert!(r.cycle.expect("cycle").speed_error_rms * 3.6 < 1.0);
}

fn with_sets(name: &str, sets: &[&str]) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::load(&path, &sets).expect("valid overrides")
}

fn event_bits(r: &RunSummary) -> Vec<(&'static str, u64, u64, u64)> {
    r.events
        .iter()
        .map(|e| {
            (
                e.kind.name(),
                e.t.to_bits(),
                e.input_speed.to_bits(),
                e.driven_speed.to_bits(),
            )
        })
        .collect()
}

#[test]
fn the_thermal_states_change_no_event_and_no_energy() {
    for name in [
        "paper_config_a.toml",
        "scooter_config_b.toml",
        "scooter_config_a.toml",
    ] {
        let s = scene(name);
        let with = run(&s);
        let mut bare = s.system.clone();
        bare.thermal = None;
        let without = simulate(&bare, &s.sim, &mut NullSink).expect("runs");
        assert_eq!(event_bits(&with), event_bits(&without), "{name}");
        assert_eq!(with.energy, without.energy, "{name}");
        assert!(with.thermal.is_some() && without.thermal.is_none());
    }
}

#[test]
fn a_constant_friction_table_reproduces_the_scalar_mu_bit_for_bit() {
    let plain = run(&scene("scooter_config_b.toml"));
    let table = run(&with_sets(
        "scooter_config_b.toml",
        &[
            "thermal.friction.temperature_c=[0, 300]",
            "thermal.friction.mu_static=[0.2, 0.2]",
            "thermal.friction.mu_dynamic=[0.1, 0.1]",
        ],
    ));
    assert_eq!(event_bits(&plain), event_bits(&table));
    assert_eq!(plain.energy, table.energy);
    assert_eq!(plain.thermal, table.thermal);
}

#[test]
fn a_fading_lining_on_a_hot_launch_prevents_lock_up() {
    // Configuration B's launch slips for 24 s and its friction interface passes 150 °C while
    // slipping. A lining whose μ halves above 150 °C never locks up: the halved capacity
    // cannot close the slip, the interface keeps heating and passes the rating.
    let steady = run(&scene("scooter_config_b.toml"));
    let (t_lock, _) = steady.full_engagement.expect("engages without fade");
    let peak = k_to_c(steady.thermal.expect("thermal").interface_peak);
    assert!(peak > 150.0, "the launch must be hot: {peak} °C");
    let faded = run(&with_sets(
        "scooter_config_b.toml",
        &[
            "thermal.friction.temperature_c=[150, 160]",
            "thermal.friction.mu_static=[0.2, 0.1]",
            "thermal.friction.mu_dynamic=[0.1, 0.05]",
        ],
    ));
    assert_eq!(
        faded.full_engagement, None,
        "locked at {t_lock} s without fade"
    );
    assert_eq!(faded.count(EventKind::LockUp), 0);
    assert_eq!(faded.count(EventKind::LiningOverTemperature), 1);
    let th = faded.thermal.expect("thermal");
    assert!(th.time_over_limit > 0.0 && th.interface_peak > c_to_k(250.0));
    // The heat balance still closes with temperature-dependent friction.
    assert!(th.residual.abs() < 1e-9 * th.heat_in, "{th:?}");
}

#[test]
fn without_cooling_the_stored_heat_is_the_slip_heat() {
    let sets = [
        "thermal.drum_cooling_still_w_per_k=0",
        "thermal.drum_cooling_at_10_m_s_w_per_k=0",
        "thermal.shoe_cooling_still_w_per_k=0",
        "thermal.shoe_cooling_at_10_m_s_w_per_k=0",
        "thermal.drum_emissivity=0",
    ];
    let r = run(&with_sets("scooter_config_a.toml", &sets));
    let th = r.thermal.expect("thermal");
    // With no conduction between the nodes either, each keeps its share of the partition:
    // C_d·ΔT_d = f·Q and C_s·ΔT_s = (1 − f)·Q.
    let isolated = with_sets(
        "scooter_config_a.toml",
        &[sets.as_slice(), &["thermal.contact_conductance_w_per_k=0"]].concat(),
    );
    let ri = run(&isolated);
    let ti = ri.thermal.expect("thermal");
    let t = isolated.system.thermal.as_ref().expect("thermal");
    let f = t.heat.drum_fraction();
    let c_d = t.heat.drum_capacity();
    let c_s = t.heat.shoe_capacity(&isolated.system.clutch);
    let q = ti.heat_in;
    assert!((c_d * (ti.drum_final - t.heat.ambient) - f * q).abs() < 1e-9 * q);
    assert!((c_s * (ti.shoe_final - t.heat.ambient) - (1.0 - f) * q).abs() < 1e-9 * q);
    assert_eq!(th.cooled, 0.0);
    assert!(th.heat_in > 20e3, "{th:?}");
    assert!(
        (th.stored - th.heat_in).abs() < 1e-9 * th.heat_in,
        "Σ C·ΔT = {} J vs slip heat {} J",
        th.stored,
        th.heat_in
    );
    assert_eq!(th.heat_in, r.energy.clutch_heat);
}

#[test]
fn the_heat_balance_closes_on_every_shipped_scene() {
    for name in [
        "paper_config_a.toml",
        "paper_config_b.toml",
        "scooter_config_a.toml",
        "scooter_config_b.toml",
    ] {
        let r = run(&scene(name));
        let th = r.thermal.expect("thermal");
        assert_eq!(th.heat_in, r.energy.clutch_heat, "{name}");
        assert!(th.cooled > 0.0 && th.stored > 0.0, "{name}: {th:?}");
        assert!(
            th.residual.abs() < 1e-9 * th.heat_in,
            "{name}: residual {} J of {} J",
            th.residual,
            th.heat_in
        );
        // The drum takes most of the heat and is the hotter node on these launches.
        assert!(th.drum_peak > th.shoe_peak, "{name}: {th:?}");
        assert!(th.drum_peak >= th.drum_final && th.shoe_peak >= th.shoe_final);
    }
}

#[test]
fn a_node_heated_at_constant_power_settles_at_ambient_plus_p_over_g() {
    // One node (the drum takes all heat, no contact), constant cooling G and heat P:
    // T(t) = T_a + P/G·(1 − exp(−G·t/C)), integrated by the run's own stepper.
    let c = Clutch::new(ClutchParams::paper()).expect("valid");
    let params = crate::physics::ThermalParams {
        heat_to_drum_fraction: Some(1.0),
        drum_cooling: crate::physics::Cooling {
            still: 2.0,
            at_10_m_s: 2.0,
        },
        drum_emissivity: 0.0,
        ..Default::default()
    };
    let nodes = crate::physics::thermal::Nodes::new(&params, &c);
    let (p, g, cap, ta) = (500.0, 2.0, nodes.drum_capacity, nodes.ambient);
    let f = |_t: f64, y: &State| {
        let r = nodes.rates(y[0], ta, p, 7.0, 0.0, false);
        let mut d = [0.0; N];
        d[0] = r.drum;
        d
    };
    let mut stepper = Dopri5::new(
        Tolerances {
            rtol: 1e-10,
            atol: 1e-10,
            max_step: 50.0,
        },
        1e-3,
    );
    let (mut t, mut y) = (0.0, [0.0; N]);
    y[0] = ta;
    let mut f0 = f(0.0, &y);
    let mut steps = 0;
    for t_check in [50.0, 300.0, 2000.0] {
        while t < t_check {
            let step = stepper
                .step(&mut { f }, t, &y, &f0, t_check - t)
                .expect("steps");
            t = step.t1();
            y = step.y1;
            f0 = step.f1;
            steps += 1;
            assert!(steps < TEST_MAX_STEPS, "runaway: {steps} steps by t = {t}");
        }
        let want = ta + p / g * (1.0 - (-g * t / cap).exp());
        assert!(
            (y[0] - want).abs() < 1e-7 * want,
            "t = {t}: {} vs {want}",
            y[0]
        );
    }
    // 2000 s is 6.6 time constants C/G = 302 s: within 0.2 % of the steady T_a + P/G.
    assert!((y[0] - (ta + p / g)).abs() < 2e-3 * p / g);
}

#[test]
fn lock_up_events_carry_the_heat_of_their_shift() {
    let r = run(&scene("scooter_config_b.toml"));
    let up = &r.events[1];
    let lock = &r.events[2];
    assert_eq!(
        (up.kind, lock.kind),
        (EventKind::UpshiftStart, EventKind::LockUp)
    );
    let q = lock.shift_heat.expect("shift heat");
    // All the heat after the upshift start: the run's heat less what first gear slipped.
    assert!(q > 0.0 && q < r.energy.clutch_heat, "{q}");
    assert!(lock.detail.contains("shift heat"), "{}", lock.detail);
    assert!(r.events.iter().filter(|e| e.shift_heat.is_some()).count() == 1);
}

/// The frames' one-way clutch torque closes the driven shaft's balance in first gear
/// (docs/physics.md §4: I2·α2 = τ_c + λ − T_out/n2, from the frame's own acceleration and
/// torques), and is zero while the one-way clutch overruns (the shift, second gear).
#[test]
fn the_frames_one_way_clutch_torque_closes_the_driven_shafts_balance() {
    let s = scene("scooter_config_a.toml");
    let (_, sink) = recorded(&s);
    let g = &s.system.gearbox;
    let (mut carrying, mut free) = (0, 0);
    for f in &sink.frames {
        match f.gear {
            Gear::First => {
                let lambda = g.driven_inertia * f.driven.acceleration - f.clutch_torque
                    + f.load_torque / g.second_ratio;
                assert!(
                    (f.owc_torque - lambda).abs() <= 1e-9 * lambda.abs().max(1.0),
                    "t {} s: λ {} N·m in the frame, {lambda} N·m from the balance",
                    f.t,
                    f.owc_torque
                );
                carrying += usize::from(f.owc_torque > 1.0);
            }
            Gear::Shift | Gear::Second => {
                assert_eq!(f.owc_torque, 0.0, "t {} s, {:?}", f.t, f.gear);
                free += 1;
            }
            Gear::Rest => {}
        }
    }
    assert!(carrying > 10 && free > 10, "{carrying} and {free} frames");
}

#[test]
fn the_wear_summary_matches_the_profile_and_the_life_divides_the_limit() {
    let s = scene("scooter_config_a.toml");
    let r = run(&s);
    let w = r.wear.expect("wear");
    let t = s.system.thermal.as_ref().expect("thermal");
    // Below the reference temperature the volume is the specific wear times the slip heat.
    assert!(r.thermal.expect("thermal").shoe_peak < t.wear.reference);
    assert!((w.volume - t.wear.specific_wear * r.energy.clutch_heat).abs() < 1e-9 * w.volume);
    let prof = crate::physics::WearProfile::of(&s.system.clutch, w.volume, 601);
    let (depth, at) = prof.max();
    assert!((depth - w.max_depth).abs() < 1e-6 * depth);
    assert!((at - w.max_depth_angle).abs() < 1e-3);
    assert!((prof.toe() - w.toe_depth).abs() < 1e-12 * depth);
    match w.life {
        Some(WearLife::Launches(n)) => {
            assert!((n * w.max_depth - t.wear.wear_limit).abs() < 1e-9 * t.wear.wear_limit)
        }
        other => panic!("a launch scene's life is in launches: {other:?}"),
    }
}

/// A rest with the clutch still warm is stepped for its cooling, where a cold rest is skipped:
/// a scene that stops warm and drives off again must keep its events and energies to the last
/// bit all the same (the cooling's steps do not set the step the mechanics resumes with).
#[test]
fn a_warm_rest_leaves_the_later_steps_and_events_as_they_were() {
    let text = "[[load.phases]]\nduration_s = 8\ninput_torque_nm = 80\nload_torque_nm = 30\n\
                [[load.phases]]\nduration_s = 12\ninput_torque_nm = 0\nload_torque_nm = 250\n\
                [[load.phases]]\nduration_s = 5\ninput_torque_nm = 0\nload_torque_nm = 30\n\
                [[load.phases]]\nduration_s = 8\ninput_torque_nm = 80\nload_torque_nm = 30\n\
                [clutch]\nshoe_mass_kg = 0.2\nspring_preload_n = 50\n[load]\nkind = \"phases\"\n";
    let text = text.replace("[load]\nkind = \"phases\"\n", "");
    let text = format!("[load]\nkind = \"phases\"\n{text}");
    let s = Scenario::parse(Path::new("rest.toml"), &text, &[]).expect("valid");
    let with = run(&s);
    let mut bare = s.system.clone();
    bare.thermal = None;
    let without = simulate(&bare, &s.sim, &mut NullSink).expect("runs");
    // The vehicle stops, rests warm, and locks up again after driving off.
    assert!(with.count(EventKind::LockUp) >= 2, "{:?}", kinds(&with));
    assert_eq!(event_bits(&with), event_bits(&without));
    assert_eq!(with.energy, without.energy);
    // The rest was stepped for its cooling: more steps than the skipped rest, and heat cooled.
    assert!(
        with.steps > without.steps,
        "{} vs {}",
        with.steps,
        without.steps
    );
    assert!(with.thermal.expect("thermal").cooled > 0.0);
}

/// The road load and the brake against a peer that nobody here wrote: the WMTC traces
/// integrated exactly per 1 s segment for the same scooter (M = 200 kg, CdA = 0.6 m²,
/// ρ = 1.167, Crr = 0.02, level road), which NREL FASTSim 3.1 matches to 0.1 %
/// (`python3 tests/peer/fastsim_wmtc.py`): drag + rolling 156.30 + 159.49 = 315.80 kJ on
/// part 1 and 1153.46 + 357.44 = 1510.90 kJ on part 2; braking the decelerations need with the
/// wheels' inertia (M_eq = 206.4 kg) 82.12 and 117.95 kJ. With the vehicle's inertia on the
/// driven shaft the ride's road-load work is the trace's within 1 %, and its brake work within
/// 15 % (the motor and the clutch add their own inertia, and the rider is not the trace).
#[test]
fn the_road_load_and_the_brake_match_the_traces_own_budget() {
    for (name, road_kj, brake_kj) in [
        ("wmtc_part1_config_a.toml", 315.80, 82.12),
        ("wmtc_part1_config_b.toml", 315.80, 82.12),
        ("wmtc_part2_config_b.toml", 1510.90, 117.95),
    ] {
        let r = run(&scene(name));
        let (road, brake) = (r.energy.load / 1e3, r.energy.brake / 1e3);
        assert!(
            (road - road_kj).abs() < 0.01 * road_kj,
            "{name}: road load {road} kJ, the trace needs {road_kj}"
        );
        assert!(
            (brake - brake_kj).abs() < 0.15 * brake_kj,
            "{name}: brake {brake} kJ, the trace needs {brake_kj}"
        );
    }
}

fn with(name: &str, sets: &[&str]) -> RunSummary {
    run(&with_sets(name, sets))
}

/// Regression: in the paper's case with A, 337.5 N and 0.10 kg the load step at t = 8 s
/// releases the one-way clutch at that very instant. Its overrun started at zero, rose for a
/// few milliseconds and fell again inside the first step; nothing saw it cross, there was no
/// downshift, and 55.4 kJ of 243 kJ input vanished at the stop (17 of the source grid's 1740
/// designs lost 19 to 41 % so). Now the downshift is located and the balance closes.
#[test]
fn an_upshift_at_a_load_step_is_followed_by_its_downshift_and_the_energy_closes() {
    let r = with(
        "paper_config_b.toml",
        &[
            "gearbox.configuration=A",
            "clutch.spring_preload_n=337.5",
            "clutch.shoe_mass_kg=0.10",
        ],
    );
    let t = |k: &str| r.events.iter().find(|e| e.kind.name() == k).map(|e| e.t);
    assert_eq!(t("upshift_start"), Some(8.0), "{:?}", kinds(&r));
    assert!(t("downshift").is_some_and(|d| d > 8.0), "{:?}", kinds(&r));
    assert!(r.energy.closes(), "{:?}", r.energy);
    assert!(
        r.energy.residual.abs() < 1e-9 * r.energy.input,
        "{:?}",
        r.energy
    );
}

/// Regression: on an 8° downhill a downshift was located at −0.0 rpm at the instant the
/// vehicle stopped; the downshift won, first gear's stop guard then started at −0 and never
/// crossed, the stop was lost and the brake drove the vehicle backwards (6 of 8 stops, RMS
/// 16.9 km/h). Both guards are now handled at that instant: every stop is a stop and the
/// brake holds the vehicle there.
#[test]
fn a_downhill_stop_is_a_stop_and_the_brake_holds_it() {
    for config in ["A", "B"] {
        let r = with(
            "wmtc_part1_config_a.toml",
            &[
                "load.grade_deg=-8",
                &format!("gearbox.configuration={config}"),
            ],
        );
        let c = r.cycle.as_ref().expect("cycle");
        assert!(
            r.count(EventKind::VehicleStop) >= 8,
            "{config}: {:?}",
            kinds(&r)
        );
        assert_eq!(r.count(EventKind::RollBack), 0, "{config}");
        assert_eq!(c.roll_back_time, 0.0);
        assert!(
            c.speed_error_rms < 1.5 / 3.6,
            "{config}: {}",
            c.speed_error_rms
        );
        assert!(r.energy.closes(), "{config}: {:?}", r.energy);
    }
}

/// Two guards made to coincide on purpose: the load step of the paper's case moved to the
/// instant of its lock-up. The lock-up still happens and the break-away follows.
#[test]
fn a_lock_up_at_the_instant_of_a_load_step() {
    let first = run(&scene("paper_config_a.toml"));
    let t_lock = first
        .events
        .iter()
        .find(|e| e.kind == EventKind::LockUp)
        .expect("locks up")
        .t;
    let r = with(
        "paper_config_a.toml",
        &[&format!("load.phases.0.duration_s={t_lock:?}")],
    );
    assert_eq!(
        &kinds(&r)[..5],
        [
            "shoe_contact",
            "upshift_start",
            "lock_up",
            "break_away",
            "downshift"
        ],
        "{:?}",
        kinds(&r)
    );
    let lock = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::LockUp)
        .expect("lock");
    assert!((lock.t - t_lock).abs() < 1e-9, "{} vs {t_lock}", lock.t);
    assert!(r.energy.closes(), "{:?}", r.energy);
}

/// Nothing holds a vehicle but its brake and its rolling resistance: on a 15° hill with a
/// 100 N·m brake (the grade pulls 232·sin 15°/sin 30° = 120 N·m at the wheel) the scooter
/// rolls back at every stop, the run says for how long, its speeds go negative only then, and
/// the balance closes. (On 30° it rolled back so fast that the motor passed its map's top
/// backwards, which now ends the operating range.)
#[test]
fn a_grade_the_brake_cannot_hold_rolls_the_vehicle_back() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/wmtc_part1_config_a.toml");
    let s = Scenario::load(
        &path,
        &[
            "load.grade_deg=15".into(),
            "load.brake_max_torque_nm=100".into(),
            "record.rate_hz=2".into(),
        ],
    )
    .expect("valid");
    let (r, sink) = recorded(&s);
    let backs = r.count(EventKind::RollBack);
    assert!(backs >= 8, "{:?}", kinds(&r));
    let c = r.cycle.as_ref().expect("cycle");
    assert!(c.roll_back_time > 10.0, "{}", c.roll_back_time);
    assert!(sink.frames.iter().any(|f| f.input.speed < -1.0));
    assert!(r.energy.closes(), "{:?}", r.energy);
    // Held by 600 N·m instead, it never rolls back and never turns backwards.
    let held = with(
        "wmtc_part1_config_a.toml",
        &["load.grade_deg=15", "load.brake_max_torque_nm=600"],
    );
    assert_eq!(held.count(EventKind::RollBack), 0, "{:?}", kinds(&held));
}

/// A roll-back is judged with the command the rider gives rolling back: the feedforward's road
/// load turns round with the rolling resistance. Judged with the command from before, random
/// overrides (WMTC part 1, a 35.5° grade, an 11.4 kg·m² motor, thin air) started roll-backs
/// that the new command stopped again at once, each nearer the last (68.720 38, 68.721 61,
/// then 68.721 610 062 s), until the run refused at one instant: "cannot settle". Now it
/// rides to the trace's end, rolls back 20 times, and each roll-back lasts.
#[test]
fn a_roll_back_is_judged_with_the_command_given_rolling_back() {
    let r = with(
        "wmtc_part1_config_a.toml",
        &[
            "load.air_density_kg_m3=0.8107070791676585",
            "load.grade_deg=35.50676216908703",
            "load.motor_inertia_kg_m2=11.433861864973043",
        ],
    );
    assert!(r.count(EventKind::RollBack) >= 10, "{:?}", kinds(&r));
    // Every roll-back ends at a later stop, not at its own instant.
    for (k, e) in r.events.iter().enumerate() {
        if e.kind == EventKind::RollBack {
            let end = r.events[k + 1..]
                .iter()
                .find(|n| n.kind == EventKind::VehicleStop)
                .map_or(f64::INFINITY, |n| n.t);
            assert!(end > e.t + 1e-3, "roll-back at {} s ends at {end} s", e.t);
        }
    }
    assert!(r.energy.closes(), "{:?}", r.energy);
}

#[test]
fn the_energy_balance_is_judged_against_its_largest_flow() {
    let e = Energy {
        input: 200.0,
        load: -1.0e6,
        brake: 1.0e6 + 200.0,
        kinetic_change: 0.0,
        clutch_heat: 0.0,
        residual: 0.9,
    };
    // 0.9 J of a 1 MJ flow closes (9e-7), though it is 4.5e-3 of the input work.
    assert_eq!(e.scale(), 1.0e6 + 200.0);
    assert!(e.closes());
    assert!(!Energy { residual: 1.1, ..e }.closes());
    assert!(Energy::default().closes());
}

/// A hilly route: a trace with a `grade_percent` column. The ride climbs a 6 % hill and comes
/// down it: the grade's work is M·g·Δh both ways (zero over the loop), the road load on the
/// climb is the level road's plus M·g·sin θ·v, and the balance closes.
#[test]
fn a_trace_with_a_grade_column_rides_up_and_down_its_hill() {
    let mut csv = String::from("time_s,speed_km_h,grade_percent\n");
    for k in 0..=120 {
        let v = if k < 10 {
            3.0 * f64::from(k)
        } else if k > 110 {
            3.0 * f64::from(120 - k)
        } else {
            30.0
        };
        let g = if (20..=50).contains(&k) {
            6.0
        } else if (60..=90).contains(&k) {
            -6.0
        } else {
            0.0
        };
        csv += &format!("{k},{v},{g}\n");
    }
    let (graded, _dir) = cycle_scene(&csv, "");
    let level_csv: String = csv
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                "time_s,speed_km_h\n".to_string()
            } else {
                let f: Vec<&str> = l.split(',').collect();
                format!("{},{}\n", f[0], f[1])
            }
        })
        .collect();
    let (level, _dir2) = cycle_scene(&level_csv, "");
    let (r, flat) = (run(&graded), run(&level));
    assert!(r.energy.closes() && flat.energy.closes());
    let c = r.cycle.as_ref().expect("cycle");
    assert!(c.speed_error_rms < 1.0 / 3.6, "{}", c.speed_error_rms);
    // Up and down the same hill at the same speed: the grade's work cancels to within the
    // rider's small speed differences (its ramps between grades, ~4 m of height each way).
    let grade_work = r.energy.load - flat.energy.load;
    assert!(grade_work.abs() < 0.02 * flat.energy.load, "{grade_work} J");
    // The climb alone: 30 s at ~30 km/h on 6 % lifts 200 kg by 8.33·30·0.0599 = 15 m.
    assert!(r.energy.input > flat.energy.input, "climbing costs drive");
    // A scene grade and a graded trace together are refused.
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("hill.csv"), &csv).expect("writes");
    let e = Scenario::parse(
        &dir.path().join("s.toml"),
        "[load]\nkind = \"cycle\"\ntrace = \"hill.csv\"\ngrade_deg = 2\n",
        &[],
    )
    .expect_err("both");
    assert!(
        e.to_string().contains("load.grade_deg") && e.to_string().contains("one or the other"),
        "{e}"
    );
}

/// The grade matrix's always-on part: the steep ends and a few grades between, on WMTC part 1
/// in A and B with the physical inertias, each finishing, closing its balance to 1e-8 of its
/// largest flow and never turning backwards without a roll-back (the invariant stops a run
/// that does). The whole matrix is `the_grade_matrix_finishes_everywhere`.
#[test]
fn downhill_and_uphill_rides_finish_and_close() {
    for (config, grade) in [
        ("A", -15),
        ("B", -15),
        ("A", -8),
        // At the former 1e-9 this one closed only to 1.8e-8: cycles now integrate at 5e-10.
        ("B", -2),
        ("B", 8),
        ("A", 15),
        ("B", 15),
    ] {
        let r = with(
            "wmtc_part1_config_a.toml",
            &[
                &format!("gearbox.configuration={config}"),
                &format!("load.grade_deg={grade}"),
            ],
        );
        let e = r.energy;
        assert!(
            e.residual.abs() <= 1e-8 * e.scale(),
            "{config} {grade}°: {e:?}"
        );
        assert_eq!(r.cycle.as_ref().expect("cycle").duration, 600.0);
    }
}

/// Every grade from −15° to 15° in 1° steps, on both parts and both configurations, with the
/// physical and the source's lumped inertias: each finishes and closes its balance to 1e-8 of
/// its largest flow. (Minutes in a debug build: run with --ignored, or in release.)
#[test]
#[ignore]
fn the_grade_matrix_finishes_everywhere() {
    for scene_name in ["wmtc_part1_config_a.toml", "wmtc_part2_config_b.toml"] {
        for config in ["A", "B"] {
            for inertia in ["", "0.46786443939051797"] {
                for grade in -15..=15 {
                    let mut sets = vec![
                        format!("gearbox.configuration={config}"),
                        format!("load.grade_deg={grade}"),
                    ];
                    if !inertia.is_empty() {
                        sets.push(format!("gearbox.input_inertia_kg_m2={inertia}"));
                        sets.push(format!("gearbox.driven_inertia_kg_m2={inertia}"));
                    }
                    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
                    let r = with(scene_name, &sets);
                    let e = r.energy;
                    assert!(
                        e.residual.abs() <= 1e-8 * e.scale(),
                        "{scene_name} {config} {grade}° {inertia}: {e:?}"
                    );
                }
            }
        }
    }
}

/// The peaks (°C) of scooter B's launch: drum, interface. The interface sits a few kelvin
/// above the drum while the clutch slips (wall gradient and flash, docs/thermal.md §3).
fn launch_peaks_c() -> (f64, f64) {
    let th = run(&scene("scooter_config_b.toml"))
        .thermal
        .expect("thermal");
    let (drum, interface) = (k_to_c(th.drum_peak), k_to_c(th.interface_peak));
    assert!(interface - drum > 1.0, "{drum} °C vs {interface} °C");
    (drum, interface)
}

#[test]
fn the_rating_is_read_at_the_friction_interface() {
    // A rating between the drum's peak and the interface's is passed; the shoes (53 °C) and
    // the drum never reach it.
    let (drum, interface) = launch_peaks_c();
    let between = format!("thermal.lining_max_c={}", 0.5 * (drum + interface));
    let r = run(&with_sets("scooter_config_b.toml", &[&between]));
    assert_eq!(r.count(EventKind::LiningOverTemperature), 1);
    assert_eq!(r.count(EventKind::LiningCooled), 1);
    let th = r.thermal.expect("thermal");
    assert!(
        th.time_over_limit > 0.0 && th.time_over_limit < 10.0,
        "{th:?}"
    );
    assert!(k_to_c(th.drum_peak) < 0.5 * (drum + interface));
    let above = format!("thermal.lining_max_c={}", interface + 1.0);
    let cool = run(&with_sets("scooter_config_b.toml", &[&above]));
    assert_eq!(cool.count(EventKind::LiningOverTemperature), 0);
    assert_eq!(cool.thermal.expect("thermal").time_over_limit, 0.0);
}

#[test]
fn the_fade_table_is_read_at_the_friction_interface() {
    // A table that fades only between the drum's peak and the interface's changes the run;
    // the same fade above the interface's peak leaves it bit for bit as with constant μ.
    let (drum, interface) = launch_peaks_c();
    let fade_from = |t0: f64| {
        run(&with_sets(
            "scooter_config_b.toml",
            &[
                &format!("thermal.friction.temperature_c=[{t0}, {}]", t0 + 10.0),
                "thermal.friction.mu_static=[0.2, 0.2]",
                "thermal.friction.mu_dynamic=[0.1, 0.09]",
            ],
        ))
    };
    let plain = run(&scene("scooter_config_b.toml"));
    let beyond = fade_from(interface + 1.0);
    assert_eq!(event_bits(&beyond), event_bits(&plain));
    assert_eq!(beyond.energy, plain.energy);
    let faded = fade_from(drum + 0.3 * (interface - drum));
    assert_ne!(faded.energy, plain.energy);
    // Less μ, less torque: the faded clutch locks up later.
    let lock = |r: &RunSummary| r.full_engagement.expect("locks up").0;
    assert!(
        lock(&faded) > lock(&plain),
        "{} vs {}",
        lock(&faded),
        lock(&plain)
    );
}

#[test]
fn the_wear_law_is_read_at_the_friction_interface() {
    // Below the wear law's reference temperature the volume is the specific wear times the
    // slip heat; a reference between the drum's peak and the interface's adds wear.
    let (drum, interface) = launch_peaks_c();
    let with_reference = |c: f64| {
        let r = run(&with_sets(
            "scooter_config_b.toml",
            &[&format!("wear.reference_c={c}"), "wear.doubling_per_k=2"],
        ));
        (r.wear.expect("wear").volume, r.energy.clutch_heat)
    };
    let k = crate::physics::WearParams::default().specific_wear;
    let (cold, q) = with_reference(interface + 1.0);
    assert!((cold - k * q).abs() < 1e-12 * cold, "{cold} vs {}", k * q);
    let (hot, _) = with_reference(drum + 0.3 * (interface - drum));
    assert!(hot > cold * (1.0 + 1e-6), "{hot} vs {cold}");
}

#[test]
fn two_laps_from_cold_are_one_cold_lap_then_one_warm_lap() {
    let two = run(&with_sets("wmtc_part1_config_a.toml", &["load.laps=2"]));
    let laps = &two.cycle.as_ref().expect("cycle").laps;
    assert_eq!(laps.len(), 2);
    let (first, second) = (laps[0], laps[1]);
    let cold = run(&scene("wmtc_part1_config_a.toml"));
    let one = cold.cycle.as_ref().expect("cycle").laps[0];
    // The first lap is the single lap, to the integrator's tolerance.
    assert!((first.clutch_heat - one.clutch_heat).abs() < 1e-6 * one.clutch_heat);
    assert_eq!((first.start, first.end, second.end), (0.0, 600.0, 1200.0));
    let t1 = first.temperatures.expect("thermal");
    let warm = run(&with_sets(
        "wmtc_part1_config_a.toml",
        &[
            &format!("thermal.initial_drum_c={}", k_to_c(t1.drum_end)),
            &format!("thermal.initial_shoe_c={}", k_to_c(t1.shoe_end)),
        ],
    ));
    let w = warm.cycle.as_ref().expect("cycle").laps[0];
    // A warm start's heat balance counts from its start temperatures.
    let th = warm.thermal.expect("thermal");
    assert!(th.residual.abs() < 1e-9 * th.heat_in, "{th:?}");
    let (t2, tw) = (
        second.temperatures.expect("thermal"),
        w.temperatures.expect("thermal"),
    );
    for (what, a, b) in [
        ("drum peak", t2.drum_peak, tw.drum_peak),
        ("interface peak", t2.interface_peak, tw.interface_peak),
        ("shoe peak", t2.shoe_peak, tw.shoe_peak),
        ("drum end", t2.drum_end, tw.drum_end),
    ] {
        assert!((a - b).abs() < 0.05, "{what}: {a} K vs {b} K");
    }
    assert!((second.clutch_heat - w.clutch_heat).abs() < 1e-3 * w.clutch_heat);
    assert!(
        (second.slip_time - w.slip_time).abs() < 0.1,
        "{second:?} vs {w:?}"
    );
    // Heat builds up: the second lap starts warm and peaks higher than the first.
    assert!(t2.drum_peak > t1.drum_peak + 5.0, "{t1:?} vs {t2:?}");
    // The run's totals cover both laps.
    let c = two.cycle.as_ref().expect("cycle");
    assert_eq!(c.duration, 1200.0);
    // Each lap rides the trace's lap, within the rider's 1 %, and the two make the run.
    for lap in [first, second] {
        let d = c.trace_distance / 2.0;
        assert!((lap.distance - d).abs() < 0.01 * d, "{lap:?} vs {d} m");
    }
    assert!((first.distance + second.distance - c.distance).abs() < 1e-9 * c.distance);
    assert!((first.clutch_heat + second.clutch_heat - two.energy.clutch_heat).abs() < 1e-6);
    assert_eq!(
        two.thermal.expect("thermal").drum_peak,
        t2.drum_peak.max(t1.drum_peak)
    );
}

/// Shift quality by hand on the paper's case A. After lock-up both shafts turn together:
/// α = (T_in − T_out/n2)/(I1 + I2) = (80 − 30/n2)/(2 × 0.468) with the scene's n2; before it the
/// driven shaft alone carried the clutch's torque, so α2 drops at lock-up (a rigid driveline's
/// step). Counts equal the events; the durations are the events' time differences.
#[test]
fn paper_shift_quality_by_hand() {
    let s = scene("paper_config_a.toml");
    let r = run(&s);
    let g = &s.system.gearbox;
    assert_eq!((g.input_inertia, g.driven_inertia), (0.468, 0.468));
    let after = (80.0 - 30.0 / g.second_ratio) / (0.468 + 0.468);
    let sh = &r.shifts;
    assert_eq!(sh.lock_up_accels.len(), 1);
    let [before, at] = sh.lock_up_accels[0];
    assert!((at - after).abs() < 1e-9 * after, "{at} vs {after}");
    assert!(
        before > at,
        "the driven shaft alone accelerated faster: {before} vs {at}"
    );
    let t = |k: EventKind| r.events.iter().find(|e| e.kind == k).expect("event").t;
    let count = |k: EventKind| r.events.iter().filter(|e| e.kind == k).count();
    assert_eq!(sh.upshifts, count(EventKind::UpshiftStart));
    assert_eq!(sh.downshifts, count(EventKind::Downshift));
    assert_eq!(
        sh.upshift_durations,
        [t(EventKind::LockUp) - t(EventKind::UpshiftStart)]
    );
    assert_eq!(
        sh.downshift_durations,
        [t(EventKind::Downshift) - t(EventKind::BreakAway)]
    );
}

/// Regression: a max_step that divides the trace's 1 s spacing (0.2, 0.1, 0.05 s) added its
/// steps up to an ulp short of a trace point, and the 2e-16 s left was "too small to step":
/// the run failed on values the ranges accept. Those ends now count as on the breakpoint.
#[test]
fn steps_that_add_up_an_ulp_short_of_a_breakpoint_arrive_there() {
    for max_step in ["0.2", "0.1", "0.05"] {
        let r = with(
            "wmtc_part1_config_a.toml",
            &[&format!("sim.max_step_s={max_step}"), "sim.duration_s=12"],
        );
        assert!(r.energy.closes(), "max_step {max_step}");
        assert_eq!(r.end_time, 12.0, "max_step {max_step}");
    }
}

/// Found by fuzzing the overrides: with the rubber block released in contact, WMTC part 1 in A
/// reached an instant (t = 116.04 s) where the contact and release transitions undid each
/// other at the start of every step, and the run looped for ever; it then stopped there and
/// said why (`MAX_SETTLE`). The release band puts the release below the contact speed, so
/// the shoes touch at 116.036 s and the ride goes on with its energy closed.
#[test]
fn transitions_that_undid_each_other_now_separate() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/wmtc_part1_config_a.toml");
    let s = Scenario::load(
        &path,
        &[
            "clutch.corrections.rubber_block_released_in_contact=true".into(),
            "sim.duration_s=120".into(),
        ],
    )
    .expect("valid");
    let r = simulate(&s.system, &s.sim, &mut NullSink).expect("runs through");
    assert_eq!(r.end_time, 120.0);
    assert!(r.energy.closes());
    assert!(
        r.events
            .iter()
            .any(|e| e.kind == EventKind::ShoeContact && (e.t - 116.0357).abs() < 1e-3),
        "{:?}",
        r.events
    );
}

/// Also found by fuzzing: 50 kN·m into the paper's clutch heats the drum past any steel within
/// a tenth of a second, and the wear rate (doubling every 30 K) overflowed to a non-finite wear
/// volume. The run stops at 1500 °C and says why.
#[test]
fn a_drum_that_would_melt_stops_the_run_with_its_reason() {
    let r = Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/paper_config_a.toml"),
        &["load.phases.0.input_torque_nm=50000".into()],
    )
    .expect("valid");
    let e = simulate(&r.system, &r.sim, &mut NullSink).expect_err("melts");
    assert!(
        matches!(&e, SimError::OutsideModel { what, .. } if what.contains("1500 °C")),
        "{e}"
    );
}

/// The default ride against a tight reference of the same model (rtol and atol 1e-12), taken
/// with the other family of pairs (Verner's 9(8), not the Dormand–Prince pair the ride uses,
/// so a fault of the ride's own stepper cannot pass as its reference): the same events in the
/// same order, each within 1e-6 s, and the ride's integrals and the nodes' located peaks to
/// 1e-7 of the reference (the interface peak, sampled at step ends and events, is not among
/// them: it is good to about 5e-5).
#[test]
fn the_default_ride_matches_a_tight_reference() {
    for name in [
        "wmtc_part1_config_a.toml",
        "wmtc_part1_config_b.toml",
        "wmtc_part2_config_b.toml",
        "paper_config_a.toml",
        "paper_config_b.toml",
        "paper_clutch.toml",
        "scooter_config_a.toml",
        "scooter_config_a_corrected.toml",
        "scooter_config_b.toml",
    ] {
        let ride = run(&scene(name));
        let reference = run(&with_sets(
            name,
            &[
                "sim.relative_tolerance=1e-12",
                "sim.absolute_tolerance=1e-12",
                "sim.method=vern9",
            ],
        ));
        assert_eq!(kinds(&ride), kinds(&reference), "{name}");
        for (a, b) in ride.events.iter().zip(&reference.events) {
            assert!(
                (a.t - b.t).abs() < 1e-6,
                "{name} {}: {} vs {}",
                a.kind.name(),
                a.t,
                b.t
            );
        }
        let (th, tr) = (
            ride.thermal.expect("thermal"),
            reference.thermal.expect("thermal"),
        );
        let mut figures = vec![
            ("input work", ride.energy.input, reference.energy.input),
            (
                "clutch heat",
                ride.energy.clutch_heat,
                reference.energy.clutch_heat,
            ),
            ("load work", ride.energy.load, reference.energy.load),
            ("cooled", th.cooled, tr.cooled),
            ("drum peak", th.drum_peak, tr.drum_peak),
            ("shoe peak", th.shoe_peak, tr.shoe_peak),
        ];
        if let (Some(c), Some(cr)) = (&ride.cycle, &reference.cycle) {
            figures.push(("slip time", c.slip_time, cr.slip_time));
            figures.push(("brake work", c.brake_work, cr.brake_work));
        }
        for (what, x, r) in figures {
            assert!((x - r).abs() <= 1e-7 * r.abs(), "{name} {what}: {x} vs {r}");
        }
    }
}

/// The summary's peaks are at least every frame's temperature, and within 0.01 K of the
/// highest frame on these runs (frames every 10 ms, 0.5 ms around events; near a lock-up, where
/// the flash falls as √|Δω|, a true peak can sit 40 mK above the frames). The interface's peak
/// lies inside a step while the clutch slips; read only at the steps' ends it was 26 mK low on
/// scooter B's launch and 21 mK on the second design here.
#[test]
fn the_peaks_are_the_frames_highest_or_a_little_above() {
    for sets in [
        vec![],
        vec![
            "gearbox.configuration=B",
            "clutch.spring_preload_n=93.467",
            "clutch.shoe_mass_kg=0.13597",
        ],
        vec![
            "gearbox.configuration=A",
            "clutch.spring_preload_n=313.3",
            "clutch.shoe_mass_kg=0.0809",
            "clutch.geo_scale=0.975",
        ],
    ] {
        let s = with_sets("scooter_config_b.toml", &sets);
        let (r, sink) = recorded(&s);
        let th = r.thermal.expect("thermal");
        let peaks = (th.drum_peak, th.shoe_peak, th.interface_peak);
        assert_peaks_top_the_frames(
            &format!("{sets:?}"),
            peaks,
            &sink.frames,
            f64::MIN,
            f64::MAX,
        );
    }
}

/// Peaks (drum, shoes, interface; K) at least the frames' highest within [a, b], and at most
/// 0.01 K above them.
fn assert_peaks_top_the_frames(
    run: &str,
    peaks: (f64, f64, f64),
    frames: &[Frame],
    a: f64,
    b: f64,
) {
    let highest = |of: fn(&ThermalFrame) -> f64| {
        frames
            .iter()
            .filter(|f| (a..=b).contains(&f.t))
            .filter_map(|f| f.thermal.as_ref().map(of))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    for (what, peak, frames) in [
        ("drum", peaks.0, highest(|t| t.drum_temperature)),
        ("shoes", peaks.1, highest(|t| t.lining_temperature)),
        ("interface", peaks.2, highest(|t| t.interface_temperature)),
    ] {
        assert!(
            peak >= frames - 1e-9 && peak <= frames + 0.01,
            "{run}: the {what}'s peak {peak} K, the frames' highest {frames} K"
        );
    }
}

/// A brisk launch to 45 km/h in 10 s, 20 s of cruise, 15 s to rest, 10 s stopped.
const LAUNCHES: &str = "time_s,speed_km_h\n0,0\n5,0\n15,45\n35,45\n50,0\n60,0\n";

/// Each lap's peaks are at least its frames' highest, and within 0.01 K of them: two laps of
/// [`LAUNCHES`] in A started at 160 °C. The second lap heats above its start but stays below
/// the first's peak, so its searches must compare with the lap's peak so far, not the run's.
#[test]
fn each_laps_peaks_are_its_frames_highest_or_a_little_above() {
    let (s, _dir) = cycle_scene(
        LAUNCHES,
        "laps = 2\n[thermal]\ninitial_drum_c = 160\ninitial_shoe_c = 160\n",
    );
    let (r, sink) = recorded(&s);
    let laps = &r.cycle.as_ref().expect("a cycle").laps;
    assert_eq!(laps.len(), 2);
    for (k, lap) in laps.iter().enumerate() {
        let th = lap.temperatures.expect("thermal");
        let peaks = (th.drum_peak, th.shoe_peak, th.interface_peak);
        assert_peaks_top_the_frames(&format!("lap {k}"), peaks, &sink.frames, lap.start, lap.end);
    }
    let [first, second] = [0, 1].map(|k| laps[k].temperatures.expect("thermal"));
    assert!(
        second.interface_peak < first.interface_peak,
        "{first:?} {second:?}"
    );
    // The second lap heats above its start (the first's end) and stays below the first.
    assert!(
        second.interface_peak > first.drum_end + 1.0,
        "{first:?} {second:?}"
    );
}

/// A located event sits where its condition holds, read from the event's own speeds rather
/// than from the guard that located it: at shoe contact the carrier (the input shaft in A, the
/// driven shaft in B) turns at the contact speed ω_e, and at lock-up both shafts turn alike,
/// each to 1e-9. On the scooter's launch neither speed is linear in time over a step (the
/// motor's torque falls with speed), so a root taken from the step's end values alone misses.
#[test]
fn located_events_sit_where_their_conditions_hold() {
    for name in [
        "scooter_config_a.toml",
        "scooter_config_b.toml",
        "paper_config_a.toml",
    ] {
        let s = scene(name);
        let r = run(&s);
        let we = s.system.clutch.contact_speed();
        let (mut contacts, mut locks) = (0, 0);
        for e in &r.events {
            match e.kind {
                EventKind::ShoeContact => {
                    let carrier = match s.system.config {
                        Configuration::A => e.input_speed,
                        Configuration::B => e.driven_speed,
                    };
                    assert!(
                        (carrier - we).abs() < 1e-9 * we,
                        "{name}: {carrier} against ω_e {we}"
                    );
                    contacts += 1;
                }
                EventKind::LockUp => {
                    let (w1, w2) = (e.input_speed, e.driven_speed);
                    assert!(
                        (w1 - w2).abs() < 1e-9 * w1,
                        "{name}: {w1} and {w2} rad/s at lock-up"
                    );
                    locks += 1;
                }
                _ => {}
            }
        }
        assert!(contacts >= 1 && locks >= 1, "{name}: {:?}", kinds(&r));
    }
}

/// The step limit counts attempts, rejected ones too: the paper scene in A takes 66 steps
/// and rejects 20, so a limit of 75 stops it (at the 76th attempt or just after) and 86 does not.
#[test]
fn the_step_limit_counts_the_rejected_attempts() {
    let mut s = scene("paper_config_a.toml");
    let r = run(&s);
    assert_eq!((r.steps, r.rejected_steps), (66, 20));
    s.sim.max_steps = 75;
    match simulate(&s.system, &s.sim, &mut NullSink) {
        Err(SimError::StepLimit { steps, .. }) => assert!((76..=86).contains(&steps), "{steps}"),
        other => panic!("a limit of 75 attempts must stop 86: {other:?}"),
    }
    s.sim.max_steps = 86;
    simulate(&s.system, &s.sim, &mut NullSink).expect("86 attempts are allowed");
}

/// The peak search on a step's dense output ends after its fixed iterations on any interval,
/// also one narrower than the floating-point spacing of its times (a tolerance on the width
/// once looped for ever at t = 400 s), and finds the maximum of a parabola.
#[test]
fn the_peak_search_ends_and_finds_the_maximum() {
    let m = super::run::interior_max(|t| 3.0 - (t - 400.3).powi(2), 400.0, 401.0);
    assert!((m - 3.0).abs() < 1e-12, "{m}");
    let tiny = super::run::interior_max(|t| t, 400.0, 400.0 + 1e-13);
    assert!((400.0..=400.0 + 1e-13).contains(&tiny));
}

/// A person names an event by its JSON name or its label, in any case, with spaces, dashes or
/// underscores (`run --around lock-up:1`); anything else is no event.
#[test]
fn event_kinds_parse_from_their_names_and_labels_and_nothing_else() {
    for k in EventKind::ALL {
        assert_eq!(EventKind::parse(k.name()), Some(k), "{}", k.name());
        assert_eq!(EventKind::parse(k.label()), Some(k), "{}", k.label());
    }
    assert_eq!(EventKind::parse("  Lock-Up "), Some(EventKind::LockUp));
    assert_eq!(
        EventKind::parse("End of the operating range"),
        Some(EventKind::OperatingLimit)
    );
    assert_eq!(
        EventKind::parse("Shoe_Contact"),
        Some(EventKind::ShoeContact)
    );
    for bad in ["", "lock", "lockup", "lock_up_", "shoe contact start"] {
        assert_eq!(EventKind::parse(bad), None, "{bad:?}");
    }
}

/// A lock-up due with the shafts apart (a slip that turned round unseen, from rest say) is no
/// lock-up: the clutch slips the other way, without an event, and the shafts keep their
/// speeds (equalising 10 and 20 rad/s would throw energy away).
#[test]
fn a_lock_up_due_with_the_shafts_apart_slips_the_other_way() {
    use super::drivetrain::DrivetrainGuard;
    use super::guards::Transition;
    use super::model::{Mode, Model};
    let s = scene("paper_config_b.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    for ((w1, w2), before, after) in [((10.0, 20.0), 1.0, -1.0), ((20.0, 10.0), -1.0, 1.0)] {
        let mut y = m.initial_state();
        (y[super::state::OMEGA1], y[super::state::OMEGA2]) = (w1, w2);
        let mut out = Transition {
            ctx: super::model::Ctx {
                mode: Mode::Shift(before),
                ..m.initial_ctx()
            },
            y,
            event: None,
            stop: None,
        };
        DrivetrainGuard::LockUp.fire(&m, &mut out, 1.0);
        assert_eq!(out.ctx.mode, Mode::Shift(after), "{w1} and {w2} rad/s");
        assert!(out.event.is_none(), "{:?}", out.event);
        assert_eq!(out.y, y, "the speeds stay");
    }
}

/// A held input (stopped while the driven shaft still turns) that the drive torque turns
/// forward again starts from ω1 = 0 < ω2: its clutch slips with the driven shaft ahead, the
/// shift's slip direction −1, and the shafts keep their speeds.
#[test]
fn a_released_input_slips_behind_the_driven_shaft() {
    use super::drivetrain::DrivetrainGuard;
    use super::guards::Transition;
    use super::model::{Mode, Model};
    let s = scene("paper_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let mut y = m.initial_state();
    (y[super::state::OMEGA1], y[super::state::OMEGA2]) = (0.0, 30.0);
    let mut out = Transition {
        ctx: super::model::Ctx {
            mode: Mode::Held,
            ..m.initial_ctx()
        },
        y,
        event: None,
        stop: None,
    };
    DrivetrainGuard::Unhold.fire(&m, &mut out, 10.0);
    assert_eq!(out.ctx.mode, Mode::Shift(-1.0));
    assert_eq!(out.y, y, "the speeds stay");
}

/// An upshift from rest has no slip to read its direction from: it takes the sign of the free
/// shafts' accelerations. With 5 N·m on the input and the load driving the output backwards
/// (−100 N·m: a steep downhill) the driven shaft runs ahead, α2 = (100/n2)/I2 = 60 rad/s²
/// against α1 = 5/I1 = 11 rad/s², so the clutch slips backwards; with 30 N·m against the drive
/// (α2 = −18 rad/s²) it slips forwards. Locked in first gear the shafts would turn together,
/// both forwards in either case, and say nothing of the slip.
#[test]
fn an_upshift_from_rest_slips_the_way_the_free_shafts_go() {
    use super::drivetrain::DrivetrainGuard;
    use super::guards::Transition;
    use super::model::{Mode, Model};
    for (load, want) in [(-100.0, -1.0), (30.0, 1.0)] {
        let mut s = scene("paper_config_a.toml");
        if let Drive::Phases(p) = &mut s.system.drive {
            (p[0].input_torque, p[0].load_torque) = (5.0, load);
        }
        let m = Model::new(&s.system, s.sim.tolerances.max_step);
        let mut out = Transition {
            ctx: super::model::Ctx {
                mode: Mode::First,
                ..m.initial_ctx()
            },
            y: m.initial_state(),
            event: None,
            stop: None,
        };
        DrivetrainGuard::Upshift.fire(&m, &mut out, 0.0);
        assert_eq!(out.ctx.mode, Mode::Shift(want), "load {load} N·m");
    }
}

/// The output shaft turns at the driven shaft's speed over the second stage's ratio, the
/// scene's n2 = 3.538, in every frame (the driven shaft is geared to it in both gears).
#[test]
fn the_output_shaft_turns_at_the_driven_speed_over_n2() {
    let s = scene("paper_config_b.toml");
    let (_, sink) = recorded(&s);
    assert!(sink.frames.iter().any(|f| f.driven.speed > 100.0));
    for f in &sink.frames {
        let want = f.driven.speed / 3.538;
        assert!(
            (f.output_speed - want).abs() <= 1e-12 * want.abs().max(1.0),
            "t = {} s: {} rad/s, want {want}",
            f.t,
            f.output_speed
        );
    }
}

/// The model's initial state with the vehicle at `v` m/s (the driven shaft at the wheel's
/// speed in second gear's ratio to the output), for the rider's tests on a drive cycle.
fn riding_at(m: &super::model::Model, v: f64) -> super::state::State {
    let c = m.cycle().expect("a cycle");
    let mut y = m.initial_state();
    y[super::state::OMEGA2] = v / c.scooter.rear_wheel_radius * m.sys.gearbox.second_ratio;
    y
}

/// The rider's command is the PI law's value while free and the limit it saturated at
/// otherwise: at 72 km/h with the trace at rest (t = 0), the error is −20 m/s and the law asks
/// for about kp·e ≈ −22, far past full brake; saturated low the command is −1, saturated
/// high +1, holding at a stop −1.
#[test]
fn the_riders_command_is_its_limit_while_saturated() {
    use super::model::Model;
    let s = scene("wmtc_part1_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let y = riding_at(&m, 20.0);
    let mut ctx = m.initial_ctx();
    ctx.rider.hold = false;
    let command = |ctx: &super::model::Ctx| m.rider(ctx, 0.0, &y).expect("a rider");
    let free = command(&ctx);
    assert!((free.error + 20.0).abs() < 1e-9, "{free:?}");
    assert!(free.unsaturated < -10.0, "{free:?}");
    assert_eq!(free.command, free.unsaturated);
    for (saturated, want) in [(-1, -1.0), (1, 1.0)] {
        ctx.rider.saturated = saturated;
        assert_eq!(command(&ctx).command, want, "saturated {saturated}");
    }
    ctx.rider.saturated = 0;
    ctx.rider.set_hold(true);
    assert_eq!(command(&ctx).command, -1.0, "held");
}

/// The paper's case A driven gently, 5 N·m for 8 s (the shoes never reach the drum), then
/// braked with 30 N·m at the output to a stop.
fn gentle_then_braked() -> Scenario {
    let mut s = scene("paper_config_a.toml");
    if let Drive::Phases(p) = &mut s.system.drive {
        (p[0].input_torque, p[0].load_torque) = (5.0, 0.0);
        (p[1].input_torque, p[1].load_torque) = (0.0, 30.0);
    }
    s
}

/// A run whose shoes never touch the drum wears nothing and has no lining life to give (not
/// an infinite one), and puts no heat in.
#[test]
fn a_run_that_never_slips_has_no_wear_life() {
    let r = run(&gentle_then_braked());
    let wear = r.wear.expect("thermal nodes");
    assert_eq!((wear.volume, wear.max_depth), (0.0, 0.0));
    assert_eq!(wear.life, None);
    assert_eq!(r.energy.clutch_heat, 0.0);
}

/// The frames keep the record's rate through a rest too. The paper's case A driven gently
/// (5 N·m for 8 s: the shoes never reach the drum, no heat) and then braked with 30 N·m at the
/// output stops before 14.5 s, at ambient: the rest to 16 s is skipped in one stretch (nothing
/// moves or cools), and its frames still come every 1/100 s up to the end.
#[test]
fn frames_keep_their_rate_through_a_rest() {
    let s = gentle_then_braked();
    let (_, sink) = recorded(&s);
    let stop = sink
        .frames
        .iter()
        .find(|f| f.t > 8.0 && f.input.speed == 0.0)
        .expect("a stop")
        .t;
    assert!(stop < 14.5, "stops at {stop} s");
    let times: Vec<f64> = sink.frames.iter().map(|f| f.t).collect();
    assert_eq!(times.first(), Some(&0.0));
    assert_eq!(times.last(), Some(&16.0));
    for w in times.windows(2) {
        assert!(
            w[1] >= w[0] && w[1] - w[0] <= 0.01 + 1e-9,
            "{} → {} s",
            w[0],
            w[1]
        );
    }
    let rest = sink.frames.iter().filter(|f| f.t > stop + 0.01);
    assert!(rest.clone().count() > 150);
    // At rest nothing moves: every frame has the shafts where they stopped.
    let at_stop = sink
        .frames
        .iter()
        .find(|f| f.t >= stop)
        .expect("the stop's frame");
    assert!(at_stop.input.angle > 100.0, "{} rad", at_stop.input.angle);
    for f in rest {
        assert_eq!((f.input.speed, f.driven.speed), (0.0, 0.0), "t = {} s", f.t);
        assert_eq!(
            (f.input.angle, f.driven.angle),
            (at_stop.input.angle, at_stop.driven.angle),
            "t = {} s",
            f.t
        );
    }
}

/// The recorded clutch phase follows the shoes: open at rest on their stops, swinging out
/// before they touch the drum, slipping on it, locked in second gear. The paper's run passes
/// through all four in that order, and every frame's phase agrees with its shoe's swing and
/// contact.
#[test]
fn the_clutch_phase_of_each_frame_follows_its_shoes() {
    let s = scene("paper_config_b.toml");
    let (_, sink) = recorded(&s);
    let mut order = Vec::new();
    for f in &sink.frames {
        let want = match (f.shoe.on_drum, f.gear) {
            (true, Gear::Second) => ClutchPhase::Locked,
            (true, _) => ClutchPhase::Slipping,
            (false, _) if f.shoe.swing_angle > 0.0 => ClutchPhase::Swinging,
            (false, _) => ClutchPhase::Open,
        };
        assert_eq!(f.clutch, want, "t = {} s", f.t);
        if !order.contains(&f.clutch) {
            order.push(f.clutch);
        }
    }
    assert_eq!(
        order,
        [
            ClutchPhase::Open,
            ClutchPhase::Swinging,
            ClutchPhase::Slipping,
            ClutchPhase::Locked
        ]
    );
}

/// After a change of context, a guard sitting exactly at zero and falling is due at once (a
/// second crossing at the same instant), one above zero is not. In a shift with the shoes
/// off the drum and the shafts at ω1 = n1, ω2 = n2 rad/s, the one-way clutch's overrun
/// ω2/n2 − ω1/n1 is exactly 0 and falls (the paper's 80 N·m speed the input up, the 30 N·m
/// load slows the driven shaft): the downshift is due. Nudged 1e-3 rad/s apart it is not.
#[test]
fn a_guard_at_zero_and_falling_is_due_at_once() {
    use super::drivetrain::DrivetrainGuard;
    use super::guards::Guard;
    use super::model::{Ctx, Mode, Model};
    let s = scene("paper_config_b.toml");
    let g = &s.system.gearbox;
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let mut y = m.initial_state();
    (y[super::state::OMEGA1], y[super::state::OMEGA2]) = (g.first_ratio, g.second_ratio);
    assert_eq!(g.overrun(g.first_ratio, g.second_ratio), 0.0);
    let mut ctx = Ctx {
        mode: Mode::Shift(1.0),
        ..m.initial_ctx()
    };
    assert_eq!(
        m.settle(&mut ctx, 0.0, &y, None, &[]),
        Some(Guard::Drivetrain(DrivetrainGuard::Downshift))
    );
    y[super::state::OMEGA2] += 1e-3;
    assert_eq!(m.settle(&mut ctx, 0.0, &y, None, &[]), None);
}

/// The thermal nodes join the step control only when they are too fast to ride on the
/// mechanics' steps: their largest rate (2·G_c + G_still + (G_10 − G_still)·(50/10)^0.8)/C
/// times the largest step above 1. With G_c = 0, G_still = 1 W/K, G_10 = 11 W/K and
/// 5^0.8 = 3.623 898, the drum's rate is 37.238 98/C_d: C_d = 37 J/K gives 1.0065 per second
/// (stiff at a 1 s step), 37.5 J/K gives 0.9930 (not).
#[test]
fn thermal_nodes_join_the_step_control_only_when_too_fast() {
    use super::model::Model;
    use crate::physics::Cooling;
    let s = scene("scooter_config_a.toml");
    let base = Model::new(&s.system, 1.0).heat.expect("thermal nodes");
    let controlled = |c_d: f64| {
        let mut m = Model::new(&s.system, 1.0);
        m.heat = Some(crate::physics::thermal::Nodes {
            drum_capacity: c_d,
            shoe_capacity: 1e9,
            contact: 0.0,
            drum_cooling: Cooling {
                still: 1.0,
                at_10_m_s: 11.0,
            },
            shoe_cooling: Cooling {
                still: 0.0,
                at_10_m_s: 0.0,
            },
            ..base
        });
        m.layout().controlled().contains(&super::state::DRUM_T)
    };
    assert!(controlled(37.0));
    assert!(!controlled(37.5));
    assert!(
        !Model::new(&s.system, 1.0)
            .layout()
            .controlled()
            .contains(&super::state::DRUM_T),
        "the defaults ride on the mechanics' steps"
    );
}

/// A context that rolls backwards reads the road load for that direction even when the
/// rider's command was worked out going forwards (the roll-back guard asks exactly that):
/// rolling resistance then pushes forward. At 1 rad/s of output on WMTC part 1, the load is
/// the scooter's own load_torque(ω, backward = true), not the forward one.
#[test]
fn a_backward_context_reads_the_backward_road_load() {
    use super::model::{Ctx, Mode, Model};
    let s = scene("wmtc_part1_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let Drive::Cycle(c) = &s.system.drive else {
        panic!("a cycle")
    };
    let g = &s.system.gearbox;
    let mut y = m.initial_state();
    (y[super::state::OMEGA1], y[super::state::OMEGA2]) = (g.first_ratio, g.second_ratio);
    let mut ctx = Ctx {
        mode: Mode::First,
        ..m.initial_ctx()
    };
    ctx.rider.set_hold(false);
    ctx.rider.braking = false;
    let t = 20.0;
    ctx.phase = c.trace.segment(t);
    let forward = m.rider(&ctx, t, &y).expect("a rider");
    let back = Ctx {
        backward: true,
        ..ctx
    };
    let d = m.dynamics_with(&back, t, &y, Some(&forward));
    let w_out = 1.0;
    let want = c.load_torque(ctx.phase, t, w_out, true);
    assert!(
        (want - c.load_torque(ctx.phase, t, w_out, false)).abs() > 1.0,
        "the directions differ"
    );
    assert_eq!(d.t_out, want);
}

/// The trace-miss guard measures the speed error against the tolerance from the side the
/// context is on: 0.1 m/s behind the trace, with the default 2 km/h (0.5556 m/s) tolerance,
/// it reads tol − 0.1 = 0.4556 on the trace (no miss coming) and 0.1 − tol = −0.4556 when
/// missing (back on the trace: the miss ends).
#[test]
fn the_trace_miss_guard_reads_the_error_against_the_tolerance() {
    use super::guards::Memo;
    use super::model::{Ctx, Mode, Model};
    use super::rider::RiderGuard;
    let s = scene("wmtc_part1_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let Drive::Cycle(c) = &s.system.drive else {
        panic!("a cycle")
    };
    let t = 20.0;
    let v = c.trace.speed(t) - 0.1;
    let n2 = s.system.gearbox.second_ratio;
    let mut y = m.initial_state();
    y[super::state::OMEGA2] = v * n2 / c.scooter.rear_wheel_radius;
    y[super::state::OMEGA1] = y[super::state::OMEGA2] * s.system.gearbox.first_ratio / n2;
    let mut ctx = Ctx {
        mode: Mode::First,
        ..m.initial_ctx()
    };
    ctx.phase = c.trace.segment(t);
    let tol = 2.0 / 3.6;
    for (missing, want) in [(false, tol - 0.1), (true, 0.1 - tol)] {
        ctx.rider.missing = missing;
        let g = RiderGuard::Miss.value(&m, &ctx, t, &y, &mut Memo::default());
        assert!((g - want).abs() < 1e-12, "missing {missing}: {g} vs {want}");
    }
}

/// In first gear the one-way clutch ties the shafts (ω2 = r21·ω1), and the drum's cooling
/// factor is taken as the shoes' times (drum speed / carrier speed)^0.8, worked out once.
/// It must equal the factor read at the drum's own speed, as a shift computes it. With
/// n2/n1 = 5/9 that ratio is (5/9)^0.8 = 0.625 in A and (9/5)^0.8 = 1.600 in B, so a factor
/// applied the wrong way round moves the drum's rate by about 2.6 times.
#[test]
fn first_gear_cools_the_drum_as_its_own_speed_says() {
    use super::model::{Ctx, Mode, Model};
    for name in ["scooter_config_a.toml", "scooter_config_b.toml"] {
        let s = scene(name);
        let m = Model::new(&s.system, s.sim.tolerances.max_step);
        let g = &s.system.gearbox;
        let mut y = m.initial_state();
        (y[super::state::OMEGA1], y[super::state::OMEGA2]) = (600.0, 600.0 * g.r21());
        y[super::state::DRUM_T] += 80.0;
        y[super::state::LINING_T] += 60.0;
        let rates = |mode| {
            let ctx = Ctx {
                mode,
                on_drum: true,
                ..m.initial_ctx()
            };
            let mut f = [0.0; N];
            m.thermal_rates(&ctx, &y, 1000.0, &mut f);
            (f[super::state::DRUM_T], f[super::state::LINING_T])
        };
        let (first, shift) = (rates(Mode::First), rates(Mode::Shift(1.0)));
        assert!(
            (first.0 - shift.0).abs() < 1e-12 * shift.0.abs(),
            "{name}: {first:?} vs {shift:?}"
        );
        assert!((first.1 - shift.1).abs() < 1e-12 * shift.1.abs(), "{name}");
    }
}

/// A located root's search in the solver trace: its iterations lie inside the step that
/// bracketed it, and the last of them is the located time.
fn assert_root_located_in_its_step(
    name: &str,
    guard: &str,
    (t0, t1): (f64, f64),
    iterations: &[(f64, f64)],
    t: f64,
) {
    assert!(!iterations.is_empty(), "{name}: {guard} at {t}");
    for &(ti, _) in iterations {
        assert!(
            t0 <= ti && ti <= t1,
            "{name}: {guard} iterates at {ti} s outside [{t0}, {t1}]"
        );
    }
    let last = iterations.last().map_or(f64::NAN, |i| i.0);
    assert!(
        (last - t).abs() < 1e-9,
        "{name}: {guard} at {t} s, last iteration at {last} s"
    );
}

/// Asks for no frames but for the solver trace, and keeps it.
#[derive(Default)]
struct TraceSink {
    records: Vec<SolverRecord>,
}

impl FrameSink for TraceSink {
    fn wants_frames(&self) -> bool {
        false
    }
    fn frame(&mut self, _: &Frame) -> Result<(), SinkClosed> {
        Ok(())
    }
    fn event(&mut self, _: &Event) -> Result<(), SinkClosed> {
        Ok(())
    }
    fn wants_solver_trace(&self) -> bool {
        true
    }
    fn solver(&mut self, record: &SolverRecord) -> Result<(), SinkClosed> {
        self.records.push(record.clone());
        Ok(())
    }
}

/// The solver trace of the paper's case B: each located crossing's root-finder iterations lie
/// inside the step that bracketed it, the last of them is the located time, and the lock-up's
/// time is the lock-up event's. A sink that does not ask for the trace gets none, and the
/// events are the same either way.
#[test]
fn the_solver_trace_locates_each_root_inside_its_step() {
    let s = scene("paper_config_b.toml");
    let mut traced = TraceSink::default();
    let with = simulate(&s.system, &s.sim, &mut traced).expect("runs");
    let roots: Vec<_> = traced
        .records
        .iter()
        .filter_map(|r| match r {
            SolverRecord::Root {
                guard,
                bracket,
                iterations,
                t,
                ..
            } => Some((*guard, *bracket, iterations, *t)),
            SolverRecord::Step { .. } => None,
        })
        .collect();
    assert!(roots.len() >= 4, "{} roots", roots.len());
    // Every shift of the paper's run slips forwards (the input ahead), and the steps say so.
    let modes: Vec<&str> = traced
        .records
        .iter()
        .filter_map(|r| match r {
            SolverRecord::Step { mode, .. } => Some(*mode),
            SolverRecord::Root { .. } => None,
        })
        .collect();
    assert!(modes.contains(&"shift (slip +)"), "{modes:?}");
    // Each attempt says whether it passed by its own error norm, and the passes are the run's
    // steps.
    let mut passed = 0;
    for r in &traced.records {
        if let SolverRecord::Step {
            error_norm,
            accepted,
            ..
        } = r
        {
            assert_eq!(*accepted, *error_norm <= 1.0, "error norm {error_norm}");
            passed += usize::from(*accepted);
        }
    }
    assert_eq!(passed as u64, with.steps);
    assert!(!modes.contains(&"shift (slip −)"), "{modes:?}");
    for (guard, bracket, iterations, t) in &roots {
        assert_root_located_in_its_step("paper_config_b.toml", guard, *bracket, iterations, *t);
    }
    let lock_up = roots
        .iter()
        .find(|r| r.0 == "lock_up")
        .expect("a lock-up root");
    let event = with
        .events
        .iter()
        .find(|e| e.kind == EventKind::LockUp)
        .expect("a lock-up");
    assert!((lock_up.3 - event.t).abs() < 1e-12);

    // A sink that takes solver records but does not say it wants them.
    #[derive(Default)]
    struct Unasked(usize);
    impl FrameSink for Unasked {
        fn frame(&mut self, _: &Frame) -> Result<(), SinkClosed> {
            Ok(())
        }
        fn event(&mut self, _: &Event) -> Result<(), SinkClosed> {
            Ok(())
        }
        fn solver(&mut self, _: &SolverRecord) -> Result<(), SinkClosed> {
            self.0 += 1;
            Ok(())
        }
    }
    let mut quiet = Unasked::default();
    let without = simulate(&s.system, &s.sim, &mut quiet).expect("runs");
    assert_eq!(quiet.0, 0, "solver records unasked");
    let times = |r: &RunSummary| r.events.iter().map(|e| (e.kind, e.t)).collect::<Vec<_>>();
    assert_eq!(times(&without), times(&with));
}

/// The shoes' action in each frame follows the way the clutch's torque acts: in B they
/// energize while the input drives the driven shaft (τ_c > 0) and de-energize when the driven
/// shaft drives the input (τ_c < 0); A is the mirror (physics.md §2). In the paper's runs the
/// input drives throughout, braking included (its inertia then pushes the driven shaft).
#[test]
fn the_shoe_action_of_each_frame_follows_the_clutch_torque() {
    use crate::physics::ShoeAction::{Deenergizing, Energizing};
    for (name, forward, backward) in [
        ("paper_config_b.toml", Energizing, Deenergizing),
        ("paper_config_a.toml", Deenergizing, Energizing),
    ] {
        let s = scene(name);
        let (_, sink) = recorded(&s);
        let mut seen = (0, 0);
        for f in sink.frames.iter().filter(|f| f.shoe.on_drum) {
            if f.clutch_torque > 1e-9 {
                assert_eq!(f.shoe_action, forward, "{name} at {} s", f.t);
                seen.0 += 1;
            } else if f.clutch_torque < -1e-9 {
                assert_eq!(f.shoe_action, backward, "{name} at {} s", f.t);
                seen.1 += 1;
            }
        }
        assert!(
            seen.0 > 1000,
            "{name}: {seen:?} frames forward and backward"
        );
    }
}

/// The slip time counts the time the shoes are on the drum and the clutch is not locked: from
/// each shoe contact to its release, less the stretches in second gear (lock-up to
/// break-away). Read off the WMTC ride's events, that is the summary's 349 s, to rounding.
#[test]
fn the_slip_time_is_the_time_on_the_drum_out_of_second_gear() {
    let r = run(&scene("wmtc_part1_config_a.toml"));
    let (mut on_drum, mut locked, mut since) = (false, false, 0.0);
    let mut slip = 0.0;
    for e in &r.events {
        let slipping = on_drum && !locked;
        match e.kind {
            EventKind::ShoeContact => on_drum = true,
            EventKind::ShoeRelease => on_drum = false,
            EventKind::LockUp => locked = true,
            EventKind::BreakAway => locked = false,
            _ => continue,
        }
        if slipping {
            slip += e.t - since;
        }
        since = e.t;
    }
    if on_drum && !locked {
        slip += r.end_time - since;
    }
    let c = r.cycle.expect("a cycle");
    assert!(slip > 300.0, "{slip} s");
    assert!(
        (c.slip_time - slip).abs() < 1e-6,
        "{} s vs {slip} s",
        c.slip_time
    );
}

/// A sink passed on by reference asks for what the sink behind it asks for (a headless run
/// through a forwarded `NullSink` samples no frames, only a tracing sink gets the trace) and
/// passes on everything it is sent.
#[test]
fn a_forwarded_sink_asks_for_what_its_target_asks_for() {
    fn asks(s: &mut dyn FrameSink) -> (bool, bool) {
        (s.wants_frames(), s.wants_solver_trace())
    }
    let (mut null, mut vec, mut traced) = (NullSink, VecSink::default(), TraceSink::default());
    assert_eq!(asks(&mut &mut null), (false, false));
    assert_eq!(asks(&mut &mut vec), (true, false));
    assert_eq!(asks(&mut &mut traced), (false, true));
    // And it passes on what it is sent: the same frames, events and solver records.
    let s = scene("paper_config_b.toml");
    let (_, direct) = recorded(&s);
    simulate(&s.system, &s.sim, &mut &mut vec).expect("runs");
    assert_eq!(vec.frames, direct.frames);
    assert_eq!(vec.events, direct.events);
    simulate(&s.system, &s.sim, &mut &mut traced).expect("runs");
    let mut direct = TraceSink::default();
    simulate(&s.system, &s.sim, &mut direct).expect("runs");
    assert!(!traced.records.is_empty());
    assert_eq!(traced.records, direct.records);
}

/// The rider's integral runs at the speed error while the command is free; saturated, the
/// back-calculation (u − u_unsat)/(k_i·T_t), T_t = 1 s, pulls it back towards the limit. At
/// 72 km/h with the trace at rest (e = −20 m/s) and the command saturated at −1, that is
/// −20 + (−1 − u_unsat)/k_i, less negative than −20; held at a stop it is frozen.
#[test]
fn the_riders_integral_winds_back_while_saturated() {
    use super::model::Model;
    use super::state::ERROR_INTEGRAL;
    let s = scene("wmtc_part1_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let c = m.cycle().expect("a cycle");
    let y = riding_at(&m, 20.0);
    let mut ctx = m.initial_ctx();
    ctx.rider.hold = false;
    let rate = |ctx: &super::model::Ctx| m.rhs(ctx, 0.0, &y)[ERROR_INTEGRAL];
    let u = m.rider(&ctx, 0.0, &y).expect("a rider").unsaturated;
    assert!(u < -10.0, "{u}");
    assert!((rate(&ctx) + 20.0).abs() < 1e-9, "free: {}", rate(&ctx));
    ctx.rider.saturated = -1;
    let want = -20.0 + (-1.0 - u) / c.rider.ki;
    assert!(want > -20.0 + 1.0, "{want}");
    assert!(
        (rate(&ctx) - want).abs() < 1e-9,
        "saturated: {} vs {want}",
        rate(&ctx)
    );
    ctx.rider.set_hold(true);
    assert_eq!(rate(&ctx), 0.0, "held");
}

/// A frame sampler of scene `s` holding two steps at rest, over [0, 1] and [1, 2] s.
fn sampler_over_two_steps(s: &Scenario, m: &super::model::Model) -> super::frames::FrameSampler {
    use super::integrator::Step;
    let (y, ctx) = (m.initial_state(), m.initial_ctx());
    let mut fs = super::frames::FrameSampler::new(s.sim.frames);
    fs.push(Step::constant(0.0, 1.0, y), ctx);
    fs.push(Step::constant(1.0, 1.0, y), ctx);
    fs
}

/// The dense frames of an event window reach back before the event: the sampler holds the
/// steps that end within a window's half-width (50 ms) of the newest, so an event found later
/// still gets its frames before it. Two steps of 1 s, the first flushed (it ends before
/// 1.5 s), the second held; an event at 1.98 s then gives the held step a frame every
/// 1/2000 s in (1.93, 2], 140 of them, besides its 100 at 100 Hz.
#[test]
fn the_sampler_holds_steps_for_an_event_window() {
    let s = scene("paper_config_b.toml");
    let m = super::model::Model::new(&s.system, s.sim.tolerances.max_step);
    let mut fs = sampler_over_two_steps(&s, &m);
    let mut times = Vec::new();
    let mut take = |f: Frame| {
        times.push(f.t);
        Ok::<(), ()>(())
    };
    fs.flush_older_than(&m, 1.5, &mut take).expect("flushed");
    fs.open_window(1.98);
    fs.flush_older_than(&m, f64::INFINITY, &mut take)
        .expect("flushed");
    let first = times.iter().filter(|&&t| t <= 1.0).count();
    let dense = times.iter().filter(|&&t| t > 1.93 + 1e-9).count();
    let regular = times.iter().filter(|&&t| t > 1.0 && t <= 1.93).count();
    assert_eq!((first, regular, dense), (100, 93, 140), "{times:?}");
}

/// Two events closer than a window (1.0 and 1.06 s, windows of ±0.05 s) share one window
/// that reaches the later one's end: frames every 1/2000 s over (0.95, 1.11], 320 of them
/// (the 100 Hz frames there fall on the same times), and 100 Hz again after it.
#[test]
fn overlapping_event_windows_merge_to_the_later_ones_end() {
    let s = scene("paper_config_b.toml");
    let m = super::model::Model::new(&s.system, s.sim.tolerances.max_step);
    let mut fs = sampler_over_two_steps(&s, &m);
    fs.open_window(1.0);
    fs.open_window(1.06);
    let mut times = Vec::new();
    fs.flush_older_than(&m, f64::INFINITY, |f: Frame| {
        times.push(f.t);
        Ok::<(), ()>(())
    })
    .expect("flushed");
    let dense = times
        .iter()
        .filter(|&&t| t > 0.95 + 1e-9 && t <= 1.11 + 1e-9)
        .count();
    let after = times.iter().filter(|&&t| t > 1.11 + 1e-9).count();
    assert_eq!((dense, after), (320, 89), "{times:?}");
}

/// The summary's RMS speed error is the frames' own: over the WMTC ride, e² integrated over the
/// frames by the trapezoid rule, divided by the 600 s and square-rooted, agrees with the
/// integrated ∫e² dt/T to 2 %.
#[test]
fn the_rms_speed_error_is_the_frames_own() {
    let s = scene("wmtc_part1_config_a.toml");
    let (r, sink) = recorded(&s);
    let e2: Vec<(f64, f64)> = sink
        .frames
        .iter()
        .filter_map(|f| f.rider.as_ref().map(|rf| (f.t, rf.error * rf.error)))
        .collect();
    assert!(e2.len() > 5000, "{} frames", e2.len());
    let integral: f64 = e2
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum();
    let sampled = (integral / 600.0).sqrt();
    let rms = r.cycle.expect("a cycle").speed_error_rms;
    assert!(sampled > 0.01, "{sampled} m/s");
    assert!(
        (rms - sampled).abs() < 0.02 * sampled,
        "{rms} vs {sampled} m/s"
    );
}

/// The rider's lane state: accelerating where the trace rises faster than 0.1 m/s² and the
/// rider is on the throttle, cruising where it rises slower (or falls) on the throttle. Read
/// against the trace's own speeds a frame either side over the WMTC ride, inside its pieces:
/// every accelerating frame has the trace rising faster than 0.1 m/s², every cruising frame
/// slower, and there are plenty of each.
#[test]
fn the_riders_state_follows_the_traces_slope() {
    let s = scene("wmtc_part1_config_a.toml");
    let (_, sink) = recorded(&s);
    let rf: Vec<(f64, &RiderFrame)> = sink
        .frames
        .iter()
        .filter_map(|f| f.rider.as_ref().map(|r| (f.t, r)))
        .collect();
    let (mut accelerating, mut cruising) = (0, 0);
    for w in rf.windows(3) {
        let ((tp, p), (t0, a), (t1, b)) = (w[0], w[1], w[2]);
        if t1 - t0 < 1e-3 || t0 - tp < 1e-3 {
            continue;
        }
        // Only inside a piece of the trace (a knot between the frames would mix two slopes).
        let slope = (b.trace_speed - a.trace_speed) / (t1 - t0);
        if (slope - (a.trace_speed - p.trace_speed) / (t0 - tp)).abs() > 1e-6 {
            continue;
        }
        match a.state {
            RiderState::Accelerating => {
                accelerating += 1;
                assert!(
                    slope > 0.1 - 1e-6,
                    "accelerating at {t0} s on a slope of {slope} m/s²"
                );
            }
            RiderState::Cruising => {
                cruising += 1;
                assert!(
                    slope <= 0.1 + 1e-6,
                    "cruising at {t0} s on a slope of {slope} m/s²"
                );
            }
            _ => {}
        }
    }
    assert!(
        accelerating > 500 && cruising > 500,
        "{accelerating} and {cruising} frames"
    );
}

/// The simulation thread's channel carries every frame and event in order, the same as a
/// sink in memory; with the logger gone (the receiver dropped) the run stops, cancelled, at
/// its first frame instead of simulating for nobody.
#[test]
fn the_channel_carries_every_frame_and_a_closed_one_cancels_the_run() {
    let s = scene("paper_config_b.toml");
    let (_, direct) = recorded(&s);
    let (mut tx, rx) = crossbeam_channel::unbounded();
    simulate(&s.system, &s.sim, &mut tx).expect("runs");
    drop(tx);
    let (mut frames, mut events) = (Vec::new(), Vec::new());
    for m in rx {
        match m {
            SimMessage::Frame(f) => frames.push(*f),
            SimMessage::Event(e) => events.push(e),
            SimMessage::Solver(_) => panic!("no solver trace was asked for"),
        }
    }
    assert_eq!(frames, direct.frames);
    assert_eq!(events, direct.events);

    let (mut tx, rx) = crossbeam_channel::unbounded::<SimMessage>();
    drop(rx);
    let r = simulate(&s.system, &s.sim, &mut tx).expect("runs");
    assert_eq!(r.stop, StopReason::Cancelled);
    assert_eq!(r.end_time, 0.0);
}

/// The channel carries the solver trace too (`run --solver-trace` sends it to the logger
/// thread this way): a traced run of the paper's case B sends through it, in order among its
/// frames and events, the records a sink in memory keeps.
#[test]
fn the_channel_carries_the_solver_trace() {
    // The channel with the trace asked for, as `run --solver-trace` asks (frames and events
    // go through it too).
    struct Traced(crossbeam_channel::Sender<SimMessage>);
    impl FrameSink for Traced {
        fn frame(&mut self, frame: &Frame) -> Result<(), SinkClosed> {
            self.0.frame(frame)
        }
        fn event(&mut self, event: &Event) -> Result<(), SinkClosed> {
            self.0.event(event)
        }
        fn wants_solver_trace(&self) -> bool {
            true
        }
        fn solver(&mut self, record: &SolverRecord) -> Result<(), SinkClosed> {
            self.0.solver(record)
        }
    }
    let s = scene("paper_config_b.toml");
    let mut kept = TraceSink::default();
    simulate(&s.system, &s.sim, &mut kept).expect("runs");
    let (tx, rx) = crossbeam_channel::unbounded();
    let mut traced = Traced(tx);
    simulate(&s.system, &s.sim, &mut traced).expect("runs");
    drop(traced);
    let sent: Vec<SolverRecord> = rx
        .iter()
        .filter_map(|m| match m {
            SimMessage::Solver(r) => Some(*r),
            _ => None,
        })
        .collect();
    assert!(sent.len() > 50, "{} records", sent.len());
    assert_eq!(sent, kept.records);
}

/// A ride cancelled before it starts (its logger gone at once) reports nothing ridden: no lap,
/// not one of zero length, and an RMS speed error of 0, not 0/0.
#[test]
fn a_ride_cancelled_at_its_start_has_no_lap_and_no_error() {
    let s = scene("wmtc_part1_config_a.toml");
    let (mut tx, rx) = crossbeam_channel::unbounded::<SimMessage>();
    drop(rx);
    let r = simulate(&s.system, &s.sim, &mut tx).expect("runs");
    assert_eq!((r.stop, r.end_time), (StopReason::Cancelled, 0.0));
    let c = r.cycle.expect("a cycle");
    assert!(c.laps.is_empty(), "{:?}", c.laps);
    assert_eq!(c.speed_error_rms, 0.0);
}

/// Every event of the WMTC ride has its dense frames on both sides: within 90 % of the event
/// window before and after it, consecutive frames are at most one event-rate period apart,
/// however many steps the stretch before it took (the step loop holds steps until they are
/// older than the window). So does every event of the paper's case B with a 2 s window, wider
/// than the steps before its events: the steps are held for the window's own width.
#[test]
fn every_event_has_dense_frames_on_both_sides() {
    for (name, sets) in [
        ("wmtc_part1_config_a.toml", vec![]),
        ("paper_config_b.toml", vec!["record.event_window_s=2"]),
    ] {
        let s = with_sets(name, &sets);
        let (half, period) = (
            0.9 * s.sim.frames.event_window_s,
            1.0 / s.sim.frames.event_rate_hz,
        );
        let (r, sink) = recorded(&s);
        let times: Vec<f64> = sink.frames.iter().map(|f| f.t).collect();
        assert!(sink.events.len() > 5, "{name}");
        for e in &sink.events {
            let near: Vec<f64> = times
                .iter()
                .copied()
                .filter(|&t| (t - e.t).abs() < half && t > 0.0 && t < r.end_time)
                .collect();
            for w in near.windows(2) {
                assert!(
                    w[1] - w[0] <= period + 1e-9,
                    "{name}: {:?} at {} s: frames {} and {} s",
                    e.kind,
                    e.t,
                    w[0],
                    w[1]
                );
            }
        }
    }
}

/// The rider reads the trace's acceleration `preview` ahead, so its feedforward changes form
/// at every knot minus the preview: each of those instants in the ride is a step boundary,
/// as each trace point is. (With the default preview of 0.5 s on a 1 Hz trace the knots, the
/// seconds' midpoints, minus the preview are trace points themselves; 0.3 s tells them
/// apart.)
#[test]
fn steps_break_at_each_knot_minus_the_preview() {
    let s = with_sets("wmtc_part1_config_a.toml", &["load.driver_preview_s=0.3"]);
    let Drive::Cycle(c) = &s.system.drive else {
        panic!("a cycle")
    };
    let mut traced = TraceSink::default();
    simulate(&s.system, &s.sim, &mut traced).expect("runs");
    let mut starts: Vec<f64> = traced
        .records
        .iter()
        .filter_map(|r| match r {
            SolverRecord::Step { t, accepted, .. } if *accepted => Some(*t),
            _ => None,
        })
        .collect();
    starts.sort_by(f64::total_cmp);
    let is_start = |t: f64| {
        let i = starts.partition_point(|&s| s < t - 1e-9);
        starts.get(i).is_some_and(|&s| (s - t).abs() <= 1e-9)
    };
    let mut checked = 0;
    for &k in c.trace.acceleration_knots() {
        let t = k - c.rider.preview;
        if t > 0.0 && t < 599.0 {
            assert!(
                is_start(t),
                "no step starts at the knot {k} s minus the preview"
            );
            checked += 1;
        }
    }
    for &t in c.trace.times() {
        if t > 0.0 && t < 599.0 {
            assert!(is_start(t), "no step starts at the trace point {t} s");
        }
    }
    assert!(checked > 500, "{checked} knots");
}

/// A ride's lining life is a distance: the ride's distance times how many rides wear the
/// deepest point to the limit, d·(wear limit / deepest wear). Over WMTC part 1 (about 4 km,
/// micrometres of wear) that is thousands of kilometres.
#[test]
fn a_rides_lining_life_is_its_distance_times_the_rides_to_the_limit() {
    let r = run(&scene("wmtc_part1_config_a.toml"));
    let c = r.cycle.expect("a cycle");
    let w = r.wear.expect("wear");
    let limit = crate::physics::WearParams::default().wear_limit;
    let want = c.distance * limit / w.max_depth;
    assert!(
        c.distance > 3000.0 && want > 1e6,
        "{} m, life {want} m",
        c.distance
    );
    match w.life {
        Some(WearLife::Distance(d)) => assert!((d - want).abs() < 1e-9 * want, "{d} vs {want}"),
        other => panic!("{other:?}"),
    }
}

/// With the input held at rest the driven shaft overruns it, and the clutch drags it back: in
/// Configuration B (the shoes on the driven shaft, spinning at twice the contact speed) the
/// held mode's clutch torque is the backward slip's, negative, the same as a shift slipping
/// backwards, and the held input does not accelerate.
#[test]
fn a_held_input_drags_the_driven_shaft_back() {
    use super::model::{Mode, Model};
    let s = scene("paper_config_b.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let mut y = m.initial_state();
    let w = 2.0 * s.system.clutch.contact_speed();
    (y[super::state::OMEGA1], y[super::state::OMEGA2]) = (0.0, w);
    let at = |mode| {
        let ctx = super::model::Ctx {
            mode,
            on_drum: true,
            ..m.initial_ctx()
        };
        m.dynamics(&ctx, 0.5, &y)
    };
    let (held, backward) = (at(Mode::Held), at(Mode::Shift(-1.0)));
    assert!(held.tau_c < 0.0, "τ_c = {} N·m", held.tau_c);
    assert_eq!(held.tau_c, backward.tau_c);
    assert_eq!(held.alpha2, backward.alpha2);
    assert_eq!(held.alpha1, 0.0);
}

/// A break-away says whether the torque asked of the locked clutch exceeds its capacity (a
/// torque step past it, here 300 N·m on the input at 1.5 × the contact speed) or only
/// reaches it (the root of a smooth crossing, here with no torque at all).
#[test]
fn a_break_away_says_whether_the_torque_exceeds_the_capacity() {
    use super::drivetrain::DrivetrainGuard;
    use super::guards::Transition;
    use super::model::{Mode, Model};
    for (input, want) in [(300.0, "exceeds T_s"), (0.0, "reaches the static capacity")] {
        let mut s = scene("paper_config_a.toml");
        if let Drive::Phases(p) = &mut s.system.drive {
            (p[0].input_torque, p[0].load_torque) = (input, 0.0);
        }
        let m = Model::new(&s.system, s.sim.tolerances.max_step);
        let mut y = m.initial_state();
        let w = 1.5 * s.system.clutch.contact_speed();
        (y[super::state::OMEGA1], y[super::state::OMEGA2]) = (w, w);
        let mut out = Transition {
            ctx: super::model::Ctx {
                mode: Mode::Second,
                on_drum: true,
                ..m.initial_ctx()
            },
            y,
            event: None,
            stop: None,
        };
        DrivetrainGuard::BreakAway.fire(&m, &mut out, 0.5);
        let (kind, detail) = out.event.expect("an event");
        assert_eq!(kind, EventKind::BreakAway);
        assert!(detail.contains(want), "{input} N·m: {detail}");
    }
}

/// The rider's lane shows "accelerating" only where the trace rises faster than 0.1 m/s²: on
/// a ramp of exactly 0.1 m/s² (0 to 36 km/h in 100 s: 10 m/s over 100 s, exact in floating
/// point) every frame on the throttle is cruising; on one a hair steeper (36.5 km/h) they
/// are accelerating.
#[test]
fn the_riders_lane_says_accelerating_only_above_0_1_m_per_s2() {
    for (top, want) in [
        ("36", RiderState::Cruising),
        ("36.5", RiderState::Accelerating),
    ] {
        let csv = format!("time_s,speed_km_h\n0,0\n5,0\n105,{top}\n115,{top}\n");
        let (s, _dir) = cycle_scene(&csv, "[sim]\nduration_s = 100\n");
        if let Drive::Cycle(c) = &s.system.drive {
            let slope = c.trace.slope(c.trace.segment(50.0), 50.0);
            assert_eq!(slope == 0.1, top == "36", "slope {slope} m/s²");
        }
        let (_, sink) = recorded(&s);
        let on_ramp: Vec<RiderState> = sink
            .frames
            .iter()
            .filter(|f| f.t > 20.0 && f.t < 100.0)
            .filter_map(|f| f.rider.as_ref().map(|r| r.state))
            .collect();
        assert!(on_ramp.len() > 100, "{} frames", on_ramp.len());
        assert!(
            on_ramp.iter().all(|&st| st == want),
            "{top} km/h: {:?}",
            on_ramp.iter().find(|&&st| st != want)
        );
    }
}

/// No frame shows the friction interface hotter than the run's interface peak, in either
/// configuration, beyond the peak's sampling: the frames read the interface at their own
/// instants (the event frames at the events), the peak only at step ends and events, so a
/// frame inside a step may see a little more: 1.2 mK at 380 K in A, 25 mK at 460 K in B
/// (5.6e-5), within the 1e-4 allowed. In the scooter's launch in B the peak sits at a step
/// cut at an event (a cut step that read the slip heat at its uncut end put it 0.28 K, 6e-4,
/// low), so the frames there must find the same value.
#[test]
fn no_frame_is_hotter_at_the_interface_than_the_runs_peak() {
    for name in ["scooter_config_a.toml", "scooter_config_b.toml"] {
        let (r, sink) = recorded(&scene(name));
        let peak = r.thermal.expect("thermal").interface_peak;
        let hottest = sink
            .frames
            .iter()
            .filter_map(|f| f.thermal.map(|t| t.interface_temperature))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            hottest <= peak * (1.0 + 1e-4),
            "{name}: frame {hottest} K, peak {peak} K"
        );
        assert!(
            hottest > peak - 1.0,
            "{name}: frame {hottest} K, peak {peak} K"
        );
    }
}

/// The rider's guards are the command's distances to its limits (positive while the context
/// holds): with the law asking for u (about −22 at 72 km/h over a trace at rest, +0.5 set by
/// hand through the integral), saturating high is 1 − u away, low u + 1, the pedal u on the
/// throttle and −u on the brake, and a command saturated at s comes off it at s·u − 1.
#[test]
fn the_riders_guards_are_the_commands_distances_to_its_limits() {
    use super::guards::Memo;
    use super::model::Model;
    use super::rider::RiderGuard as G;
    let s = scene("wmtc_part1_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let c = m.cycle().expect("a cycle");
    let mut ctx = m.initial_ctx();
    (ctx.rider.hold, ctx.rider.braking) = (false, false);
    for v in [20.0, 0.0] {
        let mut y = riding_at(&m, v);
        if v == 0.0 {
            // At rest on a trace at rest the law is its integral's term alone: k_i·∫e = 0.5.
            y[super::state::ERROR_INTEGRAL] = 0.5 / c.rider.ki;
        }
        let u = m.rider(&ctx, 0.0, &y).expect("a rider").unsaturated;
        let value = |g: G, ctx: &super::model::Ctx| g.value(&m, ctx, 0.0, &y, &mut Memo::default());
        assert_eq!(value(G::SaturateHigh, &ctx), 1.0 - u, "u = {u}");
        assert_eq!(value(G::SaturateLow, &ctx), u + 1.0, "u = {u}");
        let mut braking = ctx;
        braking.rider.braking = true;
        assert_eq!(value(G::Pedal, &ctx), u);
        assert_eq!(value(G::Pedal, &braking), -u);
        for sat in [1, -1] {
            let mut saturated = ctx;
            saturated.rider.saturated = sat;
            assert_eq!(value(G::Unsaturate, &saturated), f64::from(sat) * u - 1.0);
        }
    }
}

/// After a change of context the rider's pedal follows the command's sign (braking where
/// u < 0), except right after the pedal's own guard fired, whose value sits at zero; and its
/// saturation follows the command's value.
#[test]
fn the_pedal_is_re_derived_unless_its_own_guard_fired() {
    use super::guards::Guard;
    use super::model::Model;
    use super::rider::RiderGuard;
    let s = scene("wmtc_part1_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    // 72 km/h over a trace at rest: u ≈ −22, a brake.
    let y = riding_at(&m, 20.0);
    let mut ctx = m.initial_ctx();
    ctx.rider.hold = false;
    ctx.rider.braking = false;
    let mut derived = ctx;
    m.derive_rider(&mut derived, 0.0, &y, None);
    assert!(derived.rider.braking, "{:?}", derived.rider);
    let mut after_pedal = ctx;
    m.derive_rider(
        &mut after_pedal,
        0.0,
        &y,
        Some(Guard::Rider(RiderGuard::Pedal)),
    );
    assert!(!after_pedal.rider.braking, "{:?}", after_pedal.rider);
    // The saturation follows the command's value too: −1 at or below −1, +1 at or above 1,
    // free between (at rest with 100 m of error integrated, u is k_i·100 m ≈ 10).
    let mut seen = [false; 3];
    for (v, integral) in [(20.0, 0.0), (0.5, 0.0), (0.05, 0.0), (0.0, 100.0)] {
        let mut y = riding_at(&m, v);
        y[super::state::ERROR_INTEGRAL] = integral;
        let u = m.rider(&ctx, 0.0, &y).expect("a rider").unsaturated;
        let want = if u >= 1.0 {
            1
        } else if u <= -1.0 {
            -1
        } else {
            0
        };
        let mut derived = ctx;
        m.derive_rider(&mut derived, 0.0, &y, None);
        assert_eq!(derived.rider.saturated, want, "v {v} m/s: u = {u}");
        seen[(want + 1) as usize] = true;
    }
    assert_eq!(seen, [true; 3], "each side and between");
}

/// The anti-windup's guards watch only what can change its branch: the one on the feedforward's
/// share while the rider rides saturated with an integral that winds (k_i > 0), the one on the
/// feedback's share only with the feedforward past the limit; neither while free, held at a
/// stop, or with k_i = 0 (the rate is then e in every branch).
#[test]
fn the_windup_guards_are_armed_only_where_the_branch_matters() {
    use super::model::Model;
    use super::rider::RiderGuard as G;
    for ki in [0.0, 0.1] {
        let s = with_sets(
            "wmtc_part1_config_a.toml",
            &[&format!("load.driver_ki_per_m={ki}")],
        );
        let m = Model::new(&s.system, s.sim.tolerances.max_step);
        for hold in [false, true] {
            for saturated in [-1, 0, 1] {
                for ff_beyond in [false, true] {
                    let mut ctx = m.initial_ctx();
                    ctx.rider.hold = hold;
                    (ctx.rider.saturated, ctx.rider.ff_beyond) = (saturated, ff_beyond);
                    let armed = !hold && saturated != 0 && ki > 0.0;
                    let what = format!("k_i {ki}, hold {hold}, sat {saturated}, {ff_beyond}");
                    assert_eq!(G::WindupFeedforward.active(&m, &ctx), armed, "{what}");
                    assert_eq!(
                        G::WindupFeedback.active(&m, &ctx),
                        armed && ff_beyond,
                        "{what}"
                    );
                }
            }
        }
    }
}

/// The road distance per driven-shaft radian is r_r/n2: a 250 mm wheel behind a second gear of
/// 5 rides 0.05 m per radian; a launch scene, with no road, 0.
#[test]
fn the_distance_per_driven_radian_is_the_wheel_over_the_second_gear() {
    use super::model::Model;
    let sets = ["load.rear_wheel_radius_mm=250", "gearbox.second_ratio=5"];
    let s = with_sets("wmtc_part1_config_a.toml", &sets);
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    assert_eq!(m.metres_per_driven_rad(), 0.05);
    let p = scene("paper_config_a.toml");
    assert_eq!(
        Model::new(&p.system, p.sim.tolerances.max_step).metres_per_driven_rad(),
        0.0
    );
}

/// The windup's branch follows the values after a change of context, except the flag whose
/// own guard just fired: with a 26.8 kg·m² input shaft the feedforward alone asks for more than
/// full throttle while the gentle trace accelerates ahead (t = 5 s: u_ff = 1.43), so the rider saturates
/// high with the feedforward past the limit; at 1 m/s with +100 m of error integrated the
/// feedback pushes further past it (k_i·100 m ≈ 10 against kp·e ≈ −1.1), at 0.1 m/s with none
/// it pulls off it (kp·e ≈ −0.11, still saturated at u ≈ 1.3).
#[test]
fn the_windup_branch_is_re_derived_unless_its_own_guard_fired() {
    use super::guards::Guard;
    use super::model::Model;
    use super::rider::RiderGuard;
    let (s, _dir) = cycle_scene(GENTLE, "[gearbox]\ninput_inertia_kg_m2 = 26.8\n");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let c = m.cycle().expect("a cycle");
    let mut ctx = m.initial_ctx();
    ctx.rider.hold = false;
    ctx.rider.preview_segment = c.trace.acceleration_piece(5.0 + c.rider.preview);
    for (v, integral, out) in [(1.0, 100.0, true), (0.1, 0.0, false)] {
        let mut y = riding_at(&m, v);
        y[super::state::OMEGA1] =
            y[super::state::OMEGA2] / m.sys.gearbox.second_ratio * m.sys.gearbox.first_ratio;
        y[super::state::ERROR_INTEGRAL] = integral;
        let mut derived = ctx;
        m.derive_rider(&mut derived, 5.0, &y, None);
        let r = m.rider(&derived, 5.0, &y).expect("a rider");
        assert!(r.feedforward > 1.0, "u_ff = {}", r.feedforward);
        let d = derived.rider;
        assert_eq!(
            (d.saturated, d.ff_beyond, d.feedback_out),
            (1, true, out),
            "{d:?}"
        );
        let mut after = ctx;
        let fired = Guard::Rider(RiderGuard::WindupFeedforward);
        m.derive_rider(&mut after, 5.0, &y, Some(fired));
        assert!(!after.rider.ff_beyond, "{:?}", after.rider);
        let mut after = ctx;
        after.rider.feedback_out = !out;
        let fired = Guard::Rider(RiderGuard::WindupFeedback);
        m.derive_rider(&mut after, 5.0, &y, Some(fired));
        assert_eq!(after.rider.feedback_out, !out, "{:?}", after.rider);
    }
    let mut free = ctx;
    free.rider.ff_beyond = true;
    let y = riding_at(&m, 0.0);
    let (s0, _d0) = cycle_scene(GENTLE, "");
    let m0 = Model::new(&s0.system, s0.sim.tolerances.max_step);
    m0.derive_rider(&mut free, 1.0, &y, None);
    assert_eq!(
        (free.rider.ff_beyond, free.rider.feedback_out),
        (false, false)
    );
}

/// A lock-up due with both shafts at rest is no slip turned round (the speeds match, at
/// zero): it goes through the lock-up's own check, and with the shoes at rest the clutch holds
/// nothing, so it slips the way the torque asks. Here the output is driven (a load of
/// −30 N·m, downhill) with no drive: the driven shaft would run ahead, the clutch is asked
/// backwards (τ_req < 0), and it slips at −1, not at the +1 of zero's sign.
#[test]
fn a_lock_up_at_rest_slips_the_way_the_torque_asks() {
    use super::drivetrain::DrivetrainGuard;
    use super::guards::Transition;
    use super::model::{Mode, Model};
    let mut s = scene("paper_config_a.toml");
    if let Drive::Phases(p) = &mut s.system.drive {
        (p[0].input_torque, p[0].load_torque) = (0.0, -30.0);
    }
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let y = m.initial_state();
    let ctx = super::model::Ctx {
        mode: Mode::Shift(1.0),
        on_drum: true,
        ..m.initial_ctx()
    };
    let second = super::model::Ctx {
        mode: Mode::Second,
        ..ctx
    };
    let tau_req = m.dynamics(&second, 0.5, &y).tau_req;
    assert!(tau_req < 0.0, "τ_req = {tau_req} N·m");
    let mut out = Transition {
        ctx,
        y,
        event: None,
        stop: None,
    };
    DrivetrainGuard::LockUp.fire(&m, &mut out, 0.5);
    assert_eq!(out.ctx.mode, Mode::Shift(-1.0));
    assert!(out.event.is_none(), "{:?}", out.event);
}

/// Events far apart get windows of their own: between the paper's upshift (5.27 s) and its
/// lock-up (7.61 s), outside both windows (half-width 10 ms), the frames come at the scene's
/// 100 Hz, not at the event rate, while inside each window they come at 1 kHz. The window is
/// narrower than the steps, so the step that runs into the lock-up's window starts well
/// before it: a window that merged with the last one, however far, would sample that step's
/// whole length densely.
#[test]
fn events_far_apart_get_dense_windows_of_their_own() {
    let s = with_sets(
        "paper_config_a.toml",
        &["record.event_window_s=0.01", "record.event_rate_hz=1000"],
    );
    let (r, sink) = recorded(&s);
    let at = |kind: EventKind| r.events.iter().find(|e| e.kind == kind).expect("event").t;
    let (up, lock) = (at(EventKind::UpshiftStart), at(EventKind::LockUp));
    assert!(lock - up > 1.0, "{up} and {lock} s");
    let times = |a: f64, b: f64| -> Vec<f64> {
        sink.frames
            .iter()
            .map(|f| f.t)
            .filter(|&t| t > a && t < b)
            .collect()
    };
    let between = times(up + 0.02, lock - 0.02);
    assert!(between.len() > 100, "{} frames", between.len());
    assert!(
        between
            .windows(2)
            .all(|w| (w[1] - w[0] - 0.01).abs() < 1e-9),
        "{between:?}"
    );
    // Inside, every gap is at most 1 ms (the event's own two frames, before and after it,
    // add a gap of zero).
    let inside = times(up - 0.009, up + 0.009);
    assert!(inside.len() >= 17, "{inside:?}");
    assert!(
        inside.windows(2).all(|w| w[1] - w[0] < 0.001 + 1e-9),
        "{inside:?}"
    );
}

/// Zero counts as forward: a slip direction or a torque's side taken from an exact zero is +1.
#[test]
fn the_sign_of_zero_is_forward() {
    use super::model::sign;
    assert_eq!(sign(0.0), 1.0);
    assert_eq!(sign(3.0), 1.0);
    assert_eq!(sign(-1e-300), -1.0);
}

/// The nodes are at ambient only when both are: a warm lining or a warm drum alone is
/// something to cool (a rest with either is stepped, not skipped).
#[test]
fn the_nodes_are_at_ambient_only_when_both_are() {
    use super::model::Model;
    let s = scene("paper_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let y = m.initial_state();
    assert!(m.at_ambient(&y));
    for i in [super::state::DRUM_T, super::state::LINING_T] {
        let mut warm = y;
        warm[i] += 1.0;
        assert!(!m.at_ambient(&warm), "node {i} 1 K warm");
    }
}

/// The stop guard watches the shaft that stops first: while shifting the slower of the two
/// (either may lead: ω1 = 10, ω2 = 2 rad/s gives 2, and so does ω1 = 2, ω2 = 10); with the
/// input held the driven shaft (ω2 = 3); in first gear or in second the input, ω1 = 7 forwards
/// and −7 rolling backwards.
#[test]
fn the_stop_guard_watches_the_shaft_that_stops_first() {
    use super::drivetrain::DrivetrainGuard;
    use super::guards::Memo;
    use super::model::{Ctx, Mode, Model};
    let s = scene("paper_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let stop = |mode: Mode, backward: bool, w1: f64, w2: f64| {
        let mut y = m.initial_state();
        (y[super::state::OMEGA1], y[super::state::OMEGA2]) = (w1, w2);
        let ctx = Ctx {
            mode,
            backward,
            ..m.initial_ctx()
        };
        DrivetrainGuard::Stop.value(&m, &ctx, 0.0, &y, &mut Memo::default())
    };
    assert_eq!(stop(Mode::Shift(1.0), false, 10.0, 2.0), 2.0);
    assert_eq!(stop(Mode::Shift(-1.0), false, 2.0, 10.0), 2.0);
    assert_eq!(stop(Mode::Shift(1.0), true, 10.0, 2.0), 2.0);
    assert_eq!(stop(Mode::Held, false, 0.0, 3.0), 3.0);
    assert_eq!(stop(Mode::First, false, 7.0, 1.4), 7.0);
    assert_eq!(stop(Mode::Second, false, 7.0, 7.0), 7.0);
    assert_eq!(stop(Mode::First, true, -7.0, -1.4), 7.0);
}

/// The frames' clutch heat power, integrated over the run by the trapezoid rule, gives back
/// the slip heat the integrator accumulated (a state of its own, not read from the frames):
/// the paper scene in A, at 100 frames/s and 2000/s around its events, to 1e-5 (it closes
/// to 2.8e-6: the trapezoid's error over the slip's curvature).
#[test]
fn the_frames_heat_power_integrates_to_the_slip_heat() {
    let (r, sink) = recorded(&scene("paper_config_a.toml"));
    let heat: f64 = sink
        .frames
        .windows(2)
        .map(|w| 0.5 * (w[0].clutch_heat_power + w[1].clutch_heat_power) * (w[1].t - w[0].t))
        .sum();
    let want = r.energy.clutch_heat;
    assert!(want > 100.0, "the scene slips: {want} J");
    assert!(
        (heat - want).abs() < 1e-5 * want,
        "frames {heat} J, integrator {want} J"
    );
    // A lock-up's shift heat is the slip heat since its shift began (the upshift, or the
    // break-away from second gear): the same trapezoid over the frames between the two events.
    let mut start = None;
    let mut locks = 0;
    for e in &r.events {
        match e.kind {
            EventKind::UpshiftStart | EventKind::BreakAway => start = Some(e.t),
            EventKind::LockUp => {
                let (a, b) = (start.take().expect("a shift before the lock-up"), e.t);
                let within: Vec<_> = sink
                    .frames
                    .iter()
                    .filter(|f| (a..=b).contains(&f.t))
                    .collect();
                let heat: f64 = within
                    .windows(2)
                    .map(|w| {
                        0.5 * (w[0].clutch_heat_power + w[1].clutch_heat_power) * (w[1].t - w[0].t)
                    })
                    .sum();
                let q = e.shift_heat.expect("a lock-up has its shift's heat");
                assert!(
                    q > 10.0 && (q - heat).abs() < 1e-4 * q,
                    "{a} to {b} s: {q} J, frames {heat} J"
                );
                locks += 1;
            }
            _ => {}
        }
    }
    assert!(locks >= 1, "{:?}", kinds(&r));
}

/// The clutch's slip direction by mode: a shift's own (−1 stays −1), backwards with the
/// input held, forwards in first gear, and stuck or at rest the required torque's sign.
#[test]
fn the_slip_direction_is_the_modes() {
    use super::model::Mode;
    assert_eq!(Mode::Shift(-1.0).slip_direction(5.0), -1.0);
    assert_eq!(Mode::Shift(1.0).slip_direction(-5.0), 1.0);
    assert_eq!(Mode::Held.slip_direction(5.0), -1.0);
    assert_eq!(Mode::First.slip_direction(-5.0), 1.0);
    for mode in [Mode::Rest, Mode::Second] {
        assert_eq!(mode.slip_direction(-3.0), -1.0, "{mode:?}");
        assert_eq!(mode.slip_direction(3.0), 1.0, "{mode:?}");
    }
}

/// What each of the rider's guards changes when it fires: saturating high holds the command
/// at +1, low at −1 (full brake), unsaturating frees it; the pedal and the feedforward's side
/// turn over; nothing else moves. (What the command is in each context is
/// `the_riders_command_is_its_limit_while_saturated`.)
#[test]
fn the_riders_guards_set_what_they_say() {
    use super::guards::Transition;
    use super::model::Model;
    use super::rider::RiderGuard as G;
    let s = scene("wmtc_part1_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let y = riding_at(&m, 10.0);
    let mut ctx = m.initial_ctx();
    (ctx.rider.hold, ctx.rider.braking, ctx.rider.ff_drive) = (false, false, true);
    let fired = |g: G, ctx: super::model::Ctx| {
        let mut out = Transition {
            ctx,
            y,
            event: None,
            stop: None,
        };
        g.fire(&m, &mut out);
        out.ctx.rider
    };
    let free = ctx.rider;
    let high = fired(G::SaturateHigh, ctx);
    assert_eq!(high.saturated, 1);
    let low = fired(G::SaturateLow, ctx);
    assert_eq!(low.saturated, -1);
    let mut saturated = ctx;
    saturated.rider.saturated = -1;
    assert_eq!(fired(G::Unsaturate, saturated).saturated, 0);
    assert_eq!(fired(G::Pedal, ctx).braking, !free.braking);
    assert_eq!(fired(G::Feedforward, ctx).ff_drive, !free.ff_drive);
    assert_eq!(fired(G::WindupFeedforward, ctx).ff_beyond, !free.ff_beyond);
    assert_eq!(
        fired(G::WindupFeedback, ctx).feedback_out,
        !free.feedback_out
    );
    for (g, changed) in [(G::SaturateHigh, high), (G::SaturateLow, low)] {
        let mut expect = free;
        expect.saturated = changed.saturated;
        assert_eq!(changed, expect, "{g:?} changes only the saturation");
    }
}

/// The friction interface reads the slip, ω1 − ω2: its flash grows as 1/√|Δω| (a passage
/// under a lining lasts arc/|Δω|, below the wall's diffusion time at these slips), so with
/// rise(Δω) = p·(wall + flash·√(arc/|Δω|)) the differences over Δω = 10, 40, 160 rad/s stand
/// in the ratio (1/√10 − 1/√40)/(1/√40 − 1/√160) = 2 whatever the wall and flash are. The
/// driven shaft turns at 100 rad/s throughout, so ω1 + ω2 would give another ratio; a slip
/// of −10 rad/s rises as +10 does.
#[test]
fn the_interface_reads_the_slip_between_the_shafts() {
    use super::model::Model;
    use super::state::{DRUM_T, OMEGA1, OMEGA2};
    let s = scene("scooter_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let rise = |w1: f64| {
        let mut y = m.initial_state();
        (y[OMEGA1], y[OMEGA2], y[DRUM_T]) = (w1, 100.0, 350.0);
        m.interface_temperature(&y, 500.0) - 350.0
    };
    let (r10, r40, r160) = (rise(110.0), rise(140.0), rise(260.0));
    assert!(
        r10 > r40 && r40 > r160 && r160 > 0.0,
        "{r10} {r40} {r160} K"
    );
    let ratio = (r10 - r40) / (r40 - r160);
    assert!((ratio - 2.0).abs() < 1e-9, "ratio {ratio}");
    assert!(
        (rise(90.0) - r10).abs() < 1e-12 * r10,
        "a slip of −10 rad/s"
    );
}

/// The feedforward asks for the model's inertia at the current ratio: at rest and in first
/// gear that ratio is n1 exactly (ω1 = n1·ω_out, so (ω1 + n1·w0)/(ω_out + w0) = n1 whatever
/// w0), and F_ff − R/r_r = (I1·n1² + I2·n2²)/r_r²·a_trace. On the gentle trace at t = 5 s
/// the preview reads a_trace(5.5 s), above zero; at rest and at ω_out = 1 rad/s (where the
/// regularisation weighs most) the force is that, to rounding, and in second gear the ratio
/// is the regularised one between the gears.
#[test]
fn the_feedforward_asks_for_the_first_gear_inertia_at_rest_and_in_first() {
    use super::model::Model;
    use super::state::{OMEGA1, OMEGA2};
    let (s, _dir) = cycle_scene(GENTLE, "");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let c = m.cycle().expect("a cycle");
    let g = &m.sys.gearbox;
    let t = 5.0;
    let piece = c.trace.acceleration_piece(t + c.rider.preview);
    let slope = c.trace.acceleration_on(piece, t + c.rider.preview);
    assert!(slope > 0.01, "the trace accelerates ahead: {slope} m/s²");
    let r_r = c.scooter.rear_wheel_radius;
    let mut ctx = m.initial_ctx();
    (
        ctx.rider.hold,
        ctx.rider.ff_drive,
        ctx.rider.preview_segment,
    ) = (false, true, piece);
    // (ω1, ω2, the ratio the feedforward should read): at rest and in first gear at
    // ω_out = 1 rad/s n1; in second gear at ω_out = 1 rad/s (ω1 = n2) (n2 + 0.1·n1)/1.1,
    // between the gears.
    let (n1, n2) = (g.first_ratio, g.second_ratio);
    for (w1, w2, ratio) in [
        (0.0, 0.0, n1),
        (n1, n2, n1),
        (n2, n2, (n2 + 0.1 * n1) / 1.1),
    ] {
        let mut y = m.initial_state();
        (y[OMEGA1], y[OMEGA2]) = (w1, w2);
        let r = m.rider(&ctx, t, &y).expect("a rider");
        let inertial = r.ff_force - r.road_torque / r_r;
        let inertia = g.input_inertia * ratio * ratio + g.driven_inertia * n2 * n2;
        let want = inertia / (r_r * r_r) * slope;
        assert!(
            (inertial - want).abs() <= 1e-12 * want,
            "ω1 = {w1}, ω2 = {w2} rad/s: {inertial} N against {want} N"
        );
    }
}

/// A vehicle too heavy for its hill rolls back and turns the motor backwards. The map's top
/// speed bounds that too: 300 kg on a 44.9° launch stops at −9500 rpm, where before the motor
/// ran on to any speed backwards with the map's torque.
#[test]
fn a_motor_turned_backwards_past_its_map_ends_the_operating_range() {
    let s = with_sets(
        "scooter_config_a.toml",
        &[
            "load.grade_deg=44.9",
            "load.vehicle_mass_kg=300",
            "sim.duration_s=100",
        ],
    );
    let r = run(&s);
    let last = r.events.last().expect("events");
    assert_eq!(last.kind, EventKind::OperatingLimit);
    assert!(
        (rad_s_to_rpm(last.input_speed) + 9500.0).abs() < 1e-6,
        "{}",
        rad_s_to_rpm(last.input_speed)
    );
    assert!(last.detail.contains("turned backwards"), "{}", last.detail);
    assert!(last.t < 100.0, "{}", last.t);
}

/// A ride that ends behind its start has no distance to count its wear against: 300 kg up a
/// 60 % grade at 40 km/h (after 20 s on the flat that engage the clutch) rolls back 4.4 km.
/// Its wear is real; a life of "−1e4 km" is not, and none is given.
#[test]
fn a_ride_that_ends_behind_its_start_has_no_lining_life() {
    let mut s = with_sets(
        "wmtc_part1_config_a.toml",
        &["load.vehicle_mass_kg=300", "sim.duration_s=300"],
    );
    let Drive::Cycle(c) = &mut s.system.drive else {
        panic!("a cycle");
    };
    let v = 40.0 / 3.6;
    let hill = 0.6f64.atan();
    c.trace = crate::physics::SpeedTrace::new(
        "hill",
        &[
            (0.0, 0.0),
            (5.0, 0.0),
            (15.0, v),
            (20.0, v),
            (21.0, v),
            (300.0, v),
        ],
    )
    .and_then(|t| t.with_grades(vec![0.0, 0.0, 0.0, 0.0, hill, hill]))
    .expect("a trace");
    let r = run(&s);
    let ride = r.cycle.as_ref().expect("a ride");
    assert!(ride.distance < -1e3, "{} m", ride.distance);
    let wear = r.wear.as_ref().expect("wear");
    assert!(wear.volume > 0.0, "the clutch slipped on the flat");
    assert_eq!(wear.life, None);
}

/// A brake too weak for the trace (1 N·m at the wheel, the range's floor) asks for a
/// feedforward of −50 and more: the command sits at full brake. The back-calculation used to
/// absorb the feedforward's excess into the integral, which then opened the throttle when the
/// feedforward came back: the scooter rode to 80.9 km/h on a 60 km/h trace, 7.28 km for
/// 4.07. With only the feedback's share of the excess pulled back, the top speed is the
/// trace's (the scooter still cannot slow down: it coasts ahead of the trace, and the summary
/// says for how long).
#[test]
fn a_brake_too_weak_for_the_trace_does_not_wind_the_rider_up() {
    let s = with_sets(
        "wmtc_part1_config_a.toml",
        &["load.brake_max_torque_nm=1", "record.rate_hz=2"],
    );
    let (r, sink) = recorded(&s);
    let top = sink
        .frames
        .iter()
        .filter_map(|f| f.rider.map(|x| x.speed))
        .fold(0.0, f64::max);
    assert!(top < 61.0 / 3.6, "top {} km/h", top * 3.6);
    let c = r.cycle.as_ref().expect("a ride");
    assert!(
        c.distance < 1.3 * c.trace_distance,
        "{} of {} m",
        c.distance,
        c.trace_distance
    );
    assert!(c.time_missed > 100.0, "{} s off the trace", c.time_missed);
    assert!(r.energy.closes(), "{:?}", r.energy);
}

/// The heat is made at the friction interface and flows into the lining, so a lining's node
/// hotter than the interface means the interface model (the drum's share of the heat on the
/// drum's temperature) does not hold. With the effusivity split (93.6 % to the drum) it never
/// happens on the shipped scenes; sending 30 % to the drum, WMTC part 1 has the lining 90 K
/// above the interface (an independent check found it), and the run says so.
#[test]
fn a_lining_hotter_than_its_interface_is_reported() {
    let cold = run(&scene("wmtc_part1_config_a.toml"));
    assert_eq!(cold.thermal.expect("thermal").interface_below_lining, 0.0);
    let s = with_sets(
        "wmtc_part1_config_a.toml",
        &["thermal.heat_to_drum_fraction=0.3"],
    );
    let r = run(&s);
    let below = r.thermal.expect("thermal").interface_below_lining;
    assert!(below > 80.0 && below < 100.0, "{below} K");
    let text = crate::report::RunReport::new(&s, &r).text(false);
    assert!(
        text.contains(&format!(
            "warning: the lining ran up to {below:.1} K above the friction interface"
        )),
        "{text}"
    );
    let quiet =
        crate::report::RunReport::new(&scene("wmtc_part1_config_a.toml"), &cold).text(false);
    assert!(!quiet.contains("above the friction interface"), "{quiet}");
}

/// The feedforward beyond the limit on the other side of the one the command saturates at: a
/// 5000 kg scooter far behind WMTC part 2 is at full throttle while the feedforward asks the
/// brake for more than it has. A back-calculation that clamped the feedforward was not zero
/// where the command met its limit, and the saturation and its release undid each other at
/// one instant for ever (random overrides, seed 23). The rate pulls back the feedback's share
/// of the excess, which is zero there.
#[test]
fn a_feedforward_beyond_the_brake_at_full_throttle_does_not_chatter() {
    let r = with(
        "wmtc_part2_config_b.toml",
        &[
            "load.vehicle_mass_kg=5000",
            "clutch.mu_dynamic=0.06754587233859953",
            "sim.duration_s=60",
        ],
    );
    assert!(r.count(EventKind::TraceMissStart) > 0, "{:?}", kinds(&r));
    assert!(r.energy.closes(), "{:?}", r.energy);
}

/// A slip reversal hidden before the first guard that crosses in a step: random overrides
/// (seed 29) put a 50 times heavier drum and 1.7 g under WMTC part 2, and at 163.49 s a step
/// whose slip went through zero and back was cut at another guard's root. The cut step had
/// less clutch heat than it started with, and the run stopped on the invariant ("its slip
/// direction is not the slip's"); it was then retried at half the cut. Since the speed
/// guards are read at the stages the lock-up's dip is seen first, and the step is cut at
/// it: the lock-up is found at 163.29 s either way. The run's steps are the solver trace's
/// accepted attempts, and its rejections the trace's.
#[test]
fn a_reversal_hidden_before_another_guard_is_found() {
    let s = with_sets(
        "wmtc_part2_config_b.toml",
        &[
            "thermal.contact_conductance_w_per_k=0.00010552856969129637",
            "clutch.drum_inertia_kg_m2=0.1427797972456078",
            "load.gravity_m_s2=16.906727104943506",
            "sim.duration_s=170",
        ],
    );
    let mut traced = TraceSink::default();
    let r = simulate(&s.system, &s.sim, &mut traced).expect("runs");
    let (mut accepted, mut rejected) = (0, 0);
    for record in &traced.records {
        if let SolverRecord::Step { accepted: a, .. } = record {
            if *a {
                accepted += 1;
            } else {
                rejected += 1;
            }
        }
    }
    assert_eq!(
        accepted, r.steps,
        "accepted attempts against the run's steps"
    );
    assert_eq!(rejected, r.rejected_steps, "rejected attempts");
    let lock = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::LockUp && e.t > 160.0)
        .expect("the lock-up after 160 s");
    assert!((lock.t - 163.29).abs() < 0.01, "{}", lock.t);
    assert!(r.energy.closes(), "{:?}", r.energy);
}

/// A rider with no integral (k_i = 0, the range's floor) has no back-calculation to do: its
/// integral's rate is the speed error, saturated or not, and never divides by k_i. With a
/// 20 N·m brake the command saturates at full brake by 61 s of WMTC part 1, where a division
/// by k_i made the speed error's integral non-finite.
#[test]
fn a_rider_without_an_integral_saturates_and_rides_on() {
    let r = with(
        "wmtc_part1_config_a.toml",
        &[
            "load.driver_ki_per_m=0",
            "load.brake_max_torque_nm=20",
            "sim.duration_s=90",
        ],
    );
    assert!(r.energy.closes(), "{:?}", r.energy);
    assert!(
        r.cycle.as_ref().expect("a ride").time_missed > 0.0,
        "the brake is too weak"
    );
}

/// A step that starts at a shoe contact, where the slip heat is still zero, and whose heat
/// rises and falls inside it is searched for the interface's peak. Hand-made ends at a
/// constant 200 rad/s slip on a drum at rest in temperature: the heat goes from p0 = 0 to
/// p1 = 100 W over h = 0.1 s with 60 J released (a mean of 600 W), so the cubic through the
/// heat has slopes (6·600 − 0 − 2·100)/0.1 = +34 000 W/s at the start and
/// (−6·600 + 0 + 4·100)/0.1 = −32 000 W/s at the end: it peaks inside at about 900 W, nine
/// times the end's heat, and the interface (the drum plus a rise ∝ the heat) with it.
#[test]
fn a_step_from_no_slip_heat_is_searched_for_the_interfaces_peak() {
    use super::integrator::Step;
    use super::model::Model;
    use super::run::interface_may_peak;
    use super::state as st;
    let s = scene("scooter_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let mut y0 = m.initial_state();
    (y0[st::OMEGA1], y0[st::OMEGA2]) = (300.0, 100.0);
    let f0 = [0.0; N];
    let (mut y1, mut f1) = (y0, [0.0; N]);
    y1[st::CLUTCH_HEAT] = 60.0;
    f1[st::CLUTCH_HEAT] = 100.0;
    let step = Step::without_dense(0.0, 0.1, y1, f1);
    let drum = y0[st::DRUM_T];
    let end = m.interface_temperature(&y1, 100.0);
    assert!(
        end > drum,
        "the end's interface {end} K over the drum's {drum} K"
    );
    assert!(interface_may_peak(&m, (&y0, &f0), &step, drum));
    // Not where the peak kept is far above anything this step could reach, nor without heat.
    assert!(!interface_may_peak(
        &m,
        (&y0, &f0),
        &step,
        drum + 100.0 * (end - drum)
    ));
    let mut cold = step;
    (cold.y1[st::CLUTCH_HEAT], cold.f1[st::CLUTCH_HEAT]) = (0.0, 0.0);
    assert!(!interface_may_peak(&m, (&y0, &f0), &cold, drum));
}

/// The lining's excess over the friction interface is read only while slip heat flows: with no
/// heat the interface is the drum, and a lining hotter than the drum is heat the two-node
/// model carries back through the contact, not a fault of the interface model. Shoes that
/// start 35 K above the drum (60 °C, the drum at 25 °C) cool towards it until the first
/// contact, so the excess read once heat flows is below the start's 35 K (34.7 K on the
/// scooter's launch); read at the start, with no heat, it would be 35 K exactly.
#[test]
fn the_lining_above_its_interface_is_read_only_while_heat_flows() {
    let below = with("scooter_config_a.toml", &["thermal.initial_shoe_c=60"])
        .thermal
        .expect("thermal")
        .interface_below_lining;
    assert!(below > 30.0 && below < 35.0 - 0.1, "{below} K");
}

/// At a held stop the wheel brake holds the road's load, so a frame shows no load on the
/// output: not the road plus the brake's whole capacity, which the model keeps to decide a
/// roll-back (it was 459 N·m at the output at every stop of WMTC part 1). On the level and on
/// a 5° hill, whose pull M·g·sin 5° = 200 kg · 9.80665 m/s² · 0.08716 = 171 N at the wheel the
/// brake holds. Once the vehicle moves, the load is by hand the road's, R·r_r with
/// R = ½ρ·CdA·v² + f_w·M·g·cos θ + M·g·sin θ, and the brake's, its share of the capacity.
#[test]
fn a_held_stop_shows_no_load_on_the_output() {
    for (sets, grade_deg) in [(vec![], 0.0), (vec!["load.grade_deg=5"], 5.0_f64)] {
        let s = with_sets("wmtc_part1_config_a.toml", &sets);
        let Drive::Cycle(c) = &s.system.drive else {
            panic!("a cycle")
        };
        let v = &c.scooter;
        let (_, sink) = recorded(&s);
        let mut held = 0;
        let mut moving = 0;
        for f in &sink.frames {
            let r = f.rider.expect("a rider");
            if f.gear == Gear::Rest && r.brake == 1.0 {
                assert_eq!(f.load_torque, 0.0, "t {} s, grade {grade_deg}°", f.t);
                held += 1;
            } else if f.gear != Gear::Rest && r.speed > 1.0 {
                let theta = grade_deg.to_radians();
                let weight = v.vehicle_mass * v.gravity;
                let road = 0.5 * v.air_density * v.drag_area * r.speed * r.speed
                    + v.rolling_coefficient * weight * theta.cos()
                    + weight * theta.sin();
                // The brake, where the rider squeezes it, against the motion.
                let want = road * v.rear_wheel_radius + r.brake * c.rider.brake_max_torque;
                assert!(
                    (f.load_torque - want).abs() <= 1e-9 * want,
                    "t {} s: {} N·m, by hand {want} N·m",
                    f.t,
                    f.load_torque
                );
                moving += 1;
            }
        }
        assert!(held > 1000 && moving > 1000, "{held} held, {moving} moving");
    }
}

/// The rider's guards read again where another guard cuts a step (`Run::first_crossing`) are
/// located where they cross: on every shipped scene each located root has its guard at zero
/// (|g| at most 1e-6 in the guard's unit: a command, a speed, a torque; the ride's roots sit
/// at 3e-10 and below). WMTC part 2 in B has the dip that needs it: the command comes off
/// full throttle and goes back inside one step that a motor-segment crossing cuts at
/// 539.167 s. Its two roots are where a 1e-12 reference (Verner's 9(8)) puts them, within
/// 1e-6 s, each located once, and every search's iterations lie inside its step, the last at
/// the located time. A bracket ended in the wrong place (`/` turned to `*`) keeps
/// firing short of the root, each time re-derived back: seven transitions, |g| up to 6e-3.
#[test]
fn every_located_root_has_its_guard_at_zero() {
    let roots = |name: &str, sets: &[&str]| {
        let s = with_sets(name, sets);
        let mut traced = TraceSink::default();
        simulate(&s.system, &s.sim, &mut traced).expect("runs");
        let mut dip = Vec::new();
        for r in &traced.records {
            if let SolverRecord::Root {
                guard,
                t,
                residual,
                bracket,
                iterations,
            } = r
            {
                assert!(
                    *residual <= 1e-6,
                    "{name}: {guard} at {t} s, |g| {residual}"
                );
                assert_root_located_in_its_step(name, guard, *bracket, iterations, *t);
                if (539.0..539.4).contains(t) && guard.contains("saturate") {
                    dip.push((*guard, *t));
                }
            }
        }
        dip
    };
    for name in [
        "wmtc_part1_config_a.toml",
        "wmtc_part1_config_b.toml",
        "paper_config_a.toml",
        "paper_config_b.toml",
        "scooter_config_a.toml",
        "scooter_config_b.toml",
    ] {
        roots(name, &[]);
    }
    let ride = roots("wmtc_part2_config_b.toml", &[]);
    let reference = roots(
        "wmtc_part2_config_b.toml",
        &[
            "sim.relative_tolerance=1e-12",
            "sim.absolute_tolerance=1e-12",
            "sim.method=vern9",
        ],
    );
    let kinds = |r: &[(&'static str, f64)]| r.iter().map(|&(g, _)| g).collect::<Vec<_>>();
    assert_eq!(kinds(&ride), ["unsaturate", "saturate_high"], "{ride:?}");
    assert_eq!(kinds(&ride), kinds(&reference), "{reference:?}");
    for ((g, t), (_, t_ref)) in ride.iter().zip(&reference) {
        assert!((t - t_ref).abs() < 1e-6, "{g}: {t} s vs {t_ref} s");
    }
}

/// The rate of the rider's integral, by hand, with k_i = 0.25 /m and T_t = 1 s (Åström and
/// Hägglund's back-calculation, and the feedback's share of it where the feedforward alone is
/// beyond the limit; `Model::integral_rate`). Speed error e = 0.2 m/s throughout.
/// * free: e = 0.2;
/// * at full throttle, u_ff = 0.5, u_unsat = 1.4: e + (1 − 1.4)/(0.25·1) = 0.2 − 1.6 = −1.4;
/// * at full brake with u_ff = −50 (a brake far too weak: the windup branch past the limit),
///   u_unsat = −50.3: the feedback's share −1·(−50.3 + 50) = 0.3 pushes past the limit, so
///   e − (−1)·0.3/0.25 = 0.2 + 1.2 = 1.4;
/// * the same with u_unsat = −45 and the branch where the feedback pulls off the limit: the
///   rate is e;
/// * held at a stop: 0.
///
/// The branch is the context's, each continued past its boundary: at u_ff = −1 exactly (the
/// boundary of the branch past the limit, u_unsat = −1.3) the plain rate 0.2 + (−1 + 1.3)/0.25
/// = 1.4 and the feedback's share 0.2 − (−1)·(−1·(−1.3 + 1))/0.25 = 1.4 agree; at a share of
/// zero (u_unsat = u_ff = −50) both branches past the limit give e.
#[test]
fn the_riders_integral_rate_by_hand() {
    use super::model::Model;
    use super::rider::RiderOut;
    let s = with_sets("wmtc_part1_config_a.toml", &["load.driver_ki_per_m=0.25"]);
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let out = |feedforward: f64, unsaturated: f64, command: f64| RiderOut {
        trace_speed: 10.2,
        speed: 10.0,
        error: 0.2,
        ff_force: 0.0,
        feedforward,
        unsaturated,
        command,
        road_torque: 0.0,
        backward: false,
        motor_torque: None,
    };
    let mut ctx = m.initial_ctx();
    ctx.rider.hold = false;
    // (saturated, past the limit, feedback out)
    let rate = |(saturated, beyond, out): (i8, bool, bool), r: &RiderOut| {
        let mut c = ctx;
        c.rider.saturated = saturated;
        (c.rider.ff_beyond, c.rider.feedback_out) = (beyond, out);
        m.integral_rate(&c, r)
    };
    let close = |x: f64, want: f64| (x - want).abs() < 1e-12;
    let free = rate((0, false, false), &out(0.3, 0.5, 0.5));
    assert!(close(free, 0.2), "free: {free}");
    let high = rate((1, false, false), &out(0.5, 1.4, 1.0));
    assert!(close(high, -1.4), "full throttle: {high}");
    let weak = rate((-1, true, true), &out(-50.0, -50.3, -1.0));
    assert!(close(weak, 1.4), "a brake too weak: {weak}");
    let back = rate((-1, true, false), &out(-50.0, -45.0, -1.0));
    assert!(close(back, 0.2), "feedback off the limit: {back}");
    let edge = out(-1.0, -1.3, -1.0);
    let (plain, share) = (
        rate((-1, false, false), &edge),
        rate((-1, true, true), &edge),
    );
    assert!(
        close(plain, 1.4) && close(share, 1.4),
        "at u_ff = −1: {plain}, {share}"
    );
    let nil = out(-50.0, -50.0, -1.0);
    let (pulled, left) = (rate((-1, true, true), &nil), rate((-1, true, false), &nil));
    assert!(
        close(pulled, 0.2) && close(left, 0.2),
        "at no share: {pulled}, {left}"
    );
    ctx.rider.set_hold(true);
    let held = m.integral_rate(&ctx, &out(-50.0, -50.3, -1.0));
    assert_eq!(held, 0.0, "held at a stop");
}

/// The anti-windup's branch is a located crossing, not read from the values at every
/// evaluation. A 26.8 kg·m² input shaft (39 t at the road in first gear) has the feedforward
/// alone past full throttle while the trace accelerates, and WMTC part 1 in B with it
/// (μ_s = 0.315) unsaturates at 461.9696 s with the share crossing 1 inside a 0.36 s step:
/// with the branch read from the values, the rate's kink there put the unsaturation 0.25 ms
/// late and every later event up to 5e-4 s off its 1e-12 reference (random overrides against
/// their references, seed 41, 2026-12-25). The trace misses from 530 to 540 s, ridden to
/// 540 s, stand in for them: each within 1e-6 s of the reference's (5.8e-6 s off with the
/// branch read from the values).
#[test]
fn the_windup_branch_is_a_located_crossing() {
    let sets = [
        "clutch.mu_static=0.3152223653249482",
        "gearbox.input_inertia_kg_m2=26.79140592321545",
        "sim.duration_s=540",
    ];
    let kinds = [EventKind::TraceMissStart, EventKind::TraceMissEnd];
    let t = events_as_the_reference(
        "wmtc_part1_config_b.toml",
        &sets,
        &kinds,
        (530.0, 540.0),
        1e-6,
    );
    let end = t[1].iter().any(|&x| (x - 537.2725).abs() < 1e-4);
    assert!(end, "{t:?}");
}

/// A slip that touches zero inside one step, between two slipping ends: with a rider of 23
/// times the default gain (7.03 per km/h) and a light rear wheel (0.0169 kg·m²), WMTC part 1
/// in A locks up at 195.125 s, where a Verner 9(8) reference at 1e-12 puts it (within 6e-8 s).
/// Read only at its step's ends the slip never showed below zero, and the clutch slipped on
/// for ten more seconds: lock-up at 205.08 s (random overrides against their references,
/// 2026-12-25). The located root is the lock-up guard's, from a dip a stage saw.
#[test]
fn a_slip_that_touches_zero_inside_a_step_locks_up() {
    let lock_up = |extra: &[&str]| {
        let mut sets = vec![
            "load.driver_kp_per_km_h=7.028662513475398",
            "load.rear_wheel_inertia_kg_m2=0.01692832425465649",
            "sim.duration_s=196",
        ];
        sets.extend_from_slice(extra);
        let s = with_sets("wmtc_part1_config_a.toml", &sets);
        let mut traced = TraceSink::default();
        let r = simulate(&s.system, &s.sim, &mut traced).expect("runs");
        let t = times_within(&r, EventKind::LockUp, 190.0, 196.0);
        assert_eq!(t.len(), 1, "{extra:?}: lock-ups {t:?}");
        let located = traced.records.iter().any(
            |rec| matches!(rec, SolverRecord::Root { guard: "lock_up", t: at, .. } if *at == t[0]),
        );
        (t[0], located)
    };
    let (ride, located) = lock_up(&[]);
    let (reference, _) = lock_up(&["sim.method=vern9", "sim.relative_tolerance=1e-12"]);
    assert!((ride - reference).abs() < 1e-6, "{ride} s vs {reference} s");
    assert!(located, "the lock-up at {ride} s is a located root");
}

/// The kinds and times of a run's trace-miss events within [lo, hi] s.
fn misses_within(r: &RunSummary, lo: f64, hi: f64) -> Vec<(EventKind, f64)> {
    r.events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::TraceMissStart | EventKind::TraceMissEnd))
        .filter(|e| (lo..=hi).contains(&e.t))
        .map(|e| (e.kind, e.t))
        .collect()
}

/// What `read` gives of a ride of `scene` with `sets`, and of its tight reference (the same
/// with Verner's 9(8) pair at 1e-12).
fn with_reference<T>(scene: &str, sets: &[&str], read: impl Fn(&RunSummary) -> T) -> (T, T) {
    let ride = |extra: &[&str]| {
        let all: Vec<&str> = sets.iter().chain(extra).copied().collect();
        read(&run(&with_sets(scene, &all)))
    };
    (
        ride(&[]),
        ride(&["sim.method=vern9", "sim.relative_tolerance=1e-12"]),
    )
}

/// The ride's trace-miss events in [lo, hi] s and its tight reference's (Verner 9(8) at 1e-12)
/// are the same kinds at the same times, to 1e-6 s; the ride's are returned.
fn misses_as_the_reference(scene: &str, sets: &[&str], (lo, hi): (f64, f64)) -> Vec<f64> {
    let (ride, reference) = with_reference(scene, sets, |r| misses_within(r, lo, hi));
    let kinds = |m: &[(EventKind, f64)]| m.iter().map(|e| e.0).collect::<Vec<_>>();
    assert_eq!(kinds(&ride), kinds(&reference), "{ride:?} vs {reference:?}");
    for (a, b) in ride.iter().zip(&reference) {
        assert!((a.1 - b.1).abs() < 1e-6, "{ride:?} vs {reference:?}");
    }
    ride.iter().map(|e| e.1).collect()
}

/// The times of each of `kinds` within [lo, hi] s of a ride with `sets` and of its tight
/// reference (Verner 9(8) at 1e-12): the same number of each, each within `tol` s of its
/// reference's; the ride's are returned, by kind.
fn events_as_the_reference(
    scene: &str,
    sets: &[&str],
    kinds: &[EventKind],
    (lo, hi): (f64, f64),
    tol: f64,
) -> Vec<Vec<f64>> {
    let (ride, reference) = with_reference(scene, sets, |r| {
        let times = kinds.iter().map(|&k| times_within(r, k, lo, hi));
        times.collect::<Vec<_>>()
    });
    for ((kind, a), b) in kinds.iter().zip(&ride).zip(&reference) {
        assert_eq!(a.len(), b.len(), "{kind:?}: {a:?} vs {b:?}");
        let close = a.iter().zip(b).all(|(x, y)| (x - y).abs() < tol);
        assert!(close, "{kind:?}: {a:?} vs the reference's {b:?}");
    }
    ride
}

/// The trace miss reads |e| alone, and each stage's derivative carries e², so it too is read
/// at a step's stages. WMTC part 2 in B with a 0.183 km/h tolerance comes back within it at
/// 432.241 s and leaves it again at 432.402 s, as its reference does; read only at the steps'
/// ends the error never showed inside the tolerance within that step, and the pair was lost
/// (random overrides against their references, 2026-12-25).
#[test]
fn a_trace_miss_that_ends_and_starts_inside_a_step_is_seen() {
    let sets = [
        "load.trace_tolerance_km_h=0.1827198455829586",
        "sim.duration_s=433",
    ];
    let t = misses_as_the_reference("wmtc_part2_config_b.toml", &sets, (432.0, 433.0));
    assert_eq!(t.len(), 2, "{t:?}");
    assert!(
        (t[0] - 432.241).abs() < 1e-3 && (t[1] - 432.402).abs() < 1e-3,
        "{t:?}"
    );
}

/// A return to the trace shorter than the gaps between a step's samples is sought on the dense
/// output where the error's rate could reach the tolerance between two of them
/// (`Run::miss_grazes`). WMTC part 1 in A with a 1 N·m wheel brake and a 0.0136 km/h
/// tolerance comes back within it for 18 ms at 61.04 s and for 16 ms at 216.23 s; the ride
/// saw both at its stages and its 1e-12 reference neither, which a 1e-11 one saw the first of
/// (random overrides against their references, seed 40, 2026-12-25).
#[test]
fn a_return_to_the_trace_between_two_samples_is_found() {
    let sets = [
        "load.brake_max_torque_nm=1",
        "load.trace_tolerance_km_h=0.013568518767255525",
        "sim.duration_s=217",
    ];
    let t = misses_as_the_reference("wmtc_part1_config_a.toml", &sets, (60.0, 217.0));
    let near = |x: f64| t.iter().any(|&y| (y - x).abs() < 1e-4);
    for x in [61.0417, 61.0593, 216.2272, 216.2431] {
        assert!(near(x), "{x} not among {t:?}");
    }
}

/// Just after the trace miss's own crossing its guard sits at its root, and a graze search of
/// the stretch from the step's start would find rounding there: WMTC part 1 in A with a
/// 0.01 km/h tolerance and a stiff rider leaves the trace at 418.32 s with the error grazing
/// it, and its 1e-12 reference had come back 5e-13 s later and left again 1.3e-12 s after
/// that, until that stretch was left out (`Run::miss_grazes`).
#[test]
fn a_graze_search_does_not_find_the_crossing_just_taken() {
    let sets = [
        "load.driver_kp_per_km_h=6.273421733008055",
        "load.trace_tolerance_km_h=0.01",
        "sim.duration_s=419",
    ];
    let t = misses_as_the_reference("wmtc_part1_config_a.toml", &sets, (418.0, 418.7));
    assert_eq!(t.len(), 1, "{t:?}");
    assert!((t[0] - 418.31986).abs() < 1e-4, "{t:?}");
}

/// A guard just taken sits at its root, and where it grazes zero a root search over the next
/// step can return that root again. WMTC part 1 in B with a 1.09 N·m wheel brake leaves the
/// trace at 225.127 s with the error grazing its tolerance, and comes back at 225.232 s, as its
/// reference does; the end had been put 3e-14 s after the start (0.105 s early), and with the
/// miss read at the stages a third event 3e-14 s later again (`Run::first_crossing`).
#[test]
fn a_trace_miss_that_starts_grazing_ends_where_its_reference_does() {
    let sets = [
        "load.brake_max_torque_nm=1.0872452067197118",
        "sim.duration_s=226",
    ];
    let t = misses_as_the_reference("wmtc_part1_config_b.toml", &sets, (225.0, 226.0));
    assert_eq!(t.len(), 2, "{t:?}");
    assert!((t[1] - 225.232).abs() < 1e-3, "{t:?}");
}

/// Uniform draws in [lo, hi) from a xorshift64 generator seeded with `seed` (nonzero): the
/// random states of the property tests below, the same on every run.
fn uniform_draws(mut seed: u64) -> impl FnMut(f64, f64) -> f64 {
    move |lo, hi| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        lo + (hi - lo) * (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The upshift guard read from a state's rates (`Model::upshift_from_rates`, what a step's
/// stages are read for) is the guard itself: the one-way clutch's torque λ of the dynamics, in
/// first gear, at random speeds and times, on and off the drum, throttle and brake, in both
/// configurations of the WMTC rider's scooter (rider, brake, thermal nodes and all).
#[test]
fn the_upshift_read_from_a_states_rates_is_its_guard() {
    use crate::sim::guards::{PRECEDENCE, UPSHIFT};
    use crate::sim::model::{Ctx, Mode, Model};
    use crate::sim::state as st;
    let mut uniform = uniform_draws(0x9e37_79b9_7f4a_7c15_u64);
    let mut checked = 0;
    for config in ["A", "B"] {
        let s = with_sets(
            "wmtc_part1_config_a.toml",
            &[&format!("gearbox.configuration=\"{config}\"")],
        );
        let m = Model::new(&s.system, s.sim.tolerances.max_step);
        for (on_drum, braking) in [(false, false), (true, false), (true, true)] {
            let mut ctx = Ctx {
                mode: Mode::First,
                on_drum,
                ..m.initial_ctx()
            };
            ctx.rider.braking = braking;
            for _ in 0..200 {
                let mut y = m.initial_state();
                y[st::OMEGA1] = uniform(20.0, 1200.0);
                y[st::OMEGA2] = uniform(5.0, 800.0);
                y[st::ERROR_INTEGRAL] = uniform(-20.0, 20.0);
                let t = uniform(0.0, 20.0);
                let f = m.rhs(&ctx, t, &y);
                let guard = m.guard(&ctx, PRECEDENCE[UPSHIFT], t, &y);
                let from_rates = m.upshift_from_rates(&f);
                // Against the torques' own size: λ is a difference of them.
                let scale = (f[st::INPUT_WORK] / y[st::OMEGA1]).abs() + guard.abs() + 1.0;
                assert!(
                    (from_rates - guard).abs() <= 1e-12 * scale,
                    "{config}, on drum {on_drum}, braking {braking}: {from_rates} vs {guard}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 1200);
}

/// The ratio the rider reads, (ω1 + n1·w0)/(ω_out + w0), read back from its feedforward
/// (u_ff = F_ff·r_r/(ratio·T_motor)): clamped to [n2, n1] in first gear; while shifting not at
/// n1 (the downshift's root), and with the clutch slipping forwards not at n2 either (past the
/// lock-up's root) down to half of n2; slipping backwards still at n2 (docs/physics.md, Kinks
/// at a guard's root).
#[test]
fn the_ratio_the_rider_reads_is_clamped_by_mode() {
    use crate::sim::model::{Mode, Model};
    use crate::sim::rider::RATIO_REGULARISATION_RAD_S as W0;
    use crate::sim::state as st;
    let s = scene("wmtc_part1_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let g = &s.system.gearbox;
    let (n1, n2) = (g.first_ratio, g.second_ratio);
    let w_out = 40.0;
    let read = |mode: Mode, w1: f64| {
        let mut ctx = m.initial_ctx();
        ctx.mode = mode;
        ctx.rider.hold = false;
        ctx.rider.ff_drive = true;
        let mut y = m.initial_state();
        (y[st::OMEGA1], y[st::OMEGA2]) = (w1, w_out * n2);
        let r = m.rider(&ctx, 30.0, &y).expect("a cycle's rider");
        let r_r = m.cycle().expect("cycle").scooter.rear_wheel_radius;
        r.ff_force * r_r / (r.feedforward * r.motor_torque.expect("driving"))
    };
    let raw = |w1: f64| (w1 + n1 * W0) / (w_out + W0);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    let (above, below, far_below) = (1.02 * n1 * w_out, 0.98 * n2 * w_out, 0.3 * n2 * w_out);
    for (mode, w1, want) in [
        (Mode::First, above, n1),
        (Mode::First, below, n2),
        (Mode::Shift(1.0), above, raw(above)),
        (Mode::Shift(1.0), below, raw(below)),
        (Mode::Shift(1.0), far_below, 0.5 * n2),
        (Mode::Shift(-1.0), above, raw(above)),
        (Mode::Shift(-1.0), below, n2),
    ] {
        let got = read(mode, w1);
        assert!(close(got, want), "{mode:?} at ω1 = {w1}: {got} vs {want}");
    }
}

/// The rider's guards on its command and its feedforward (`COMMAND_GUARDS`) are each monotone
/// in the command, the feedforward force or the feedforward's share, or (the windup's
/// feedback) in the command less that share, so that the least of the four corners of a box
/// of readings bounds them over the readings (what `Run::stage_dips` takes for granted):
/// checked for random sets of ten readings, in every combination of the rider's pedal,
/// saturation, feedforward side and windup branch.
#[test]
fn the_command_guards_are_bounded_by_their_readings_corners() {
    use crate::sim::guards::{COMMAND_GUARDS, Guard, PRECEDENCE};
    use crate::sim::model::Model;
    use crate::sim::rider::{Reading, RiderGuard};
    let mut uniform = uniform_draws(0x2545_f491_4f6c_dd1d_u64);
    let s = scene("wmtc_part1_config_a.toml");
    let m = Model::new(&s.system, s.sim.tolerances.max_step);
    let mut checked = 0;
    for braking in [false, true] {
        for saturated in [-1, 0, 1] {
            for ff_drive in [false, true] {
                for (ff_beyond, feedback_out) in [(false, false), (true, false), (true, true)] {
                    let mut ctx = m.initial_ctx();
                    (ctx.rider.braking, ctx.rider.saturated) = (braking, saturated);
                    (ctx.rider.ff_beyond, ctx.rider.feedback_out) = (ff_beyond, feedback_out);
                    ctx.rider.ff_drive = ff_drive;
                    for _ in 0..20 {
                        let readings: Vec<Reading> = (0..10)
                            .map(|_| Reading {
                                unsaturated: uniform(-1.5, 1.5),
                                ff_force: uniform(-300.0, 300.0),
                                feedforward: uniform(-1.5, 1.5),
                                error: uniform(-1.0, 1.0),
                            })
                            .collect();
                        let corners = Reading::corners(readings.iter());
                        for k in COMMAND_GUARDS {
                            let Guard::Rider(g) = PRECEDENCE[k] else {
                                panic!("{k} is not a rider's guard");
                            };
                            let least = |rs: &[Reading]| {
                                rs.iter()
                                    .map(|r| g.of(&m, &ctx, r))
                                    .fold(f64::INFINITY, f64::min)
                            };
                            let (bound, over) = (least(&corners), least(&readings));
                            assert!(bound <= over, "{g:?}: corners {bound} above {over}");
                            // The bound is a reading's own value for a guard of one variable.
                            if g != RiderGuard::WindupFeedback {
                                assert!(over - bound < 1e-12 * over.abs().max(1.0), "{g:?}");
                            }
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    assert_eq!(checked, 2 * 3 * 2 * 3 * 20 * COMMAND_GUARDS.len());
}

/// The first stage to see a shallow dip of the rider's command may be one the dense output
/// puts just above zero (a stage's state is of lower order): the later nodes are read on the
/// dense output too. WMTC part 1 in A with 83 times the default integral gain and air 7.6
/// times as dense lets go of the throttle for 40 ms from 314.516 s inside one 0.14 s step
/// while shifting; its first stage read u = −2.9e-5 where the dense output has +2.3e-5, the
/// brake was lost, and the downshift at 314.973 s came 0.25 ms after its 1e-12 reference's
/// (random overrides against their references, seed 41, 2026-12-25).
#[test]
fn a_dip_is_taken_from_the_first_node_the_dense_output_confirms() {
    let sets = [
        "load.driver_ki_per_m=8.32448265754278",
        "load.air_density_kg_m3=7.575251616758063",
        "sim.duration_s=316",
    ];
    let kinds = [EventKind::UpshiftStart, EventKind::Downshift];
    let t = events_as_the_reference(
        "wmtc_part1_config_a.toml",
        &sets,
        &kinds,
        (313.0, 316.0),
        1e-6,
    );
    assert!(t[1].iter().any(|&x| (x - 314.97296).abs() < 1e-4), "{t:?}");
}

/// The mirror of the guard just taken sits at zero too (a one-way clutch that released has no
/// overrun yet), and where it grazes zero a root search over the next step can return the start
/// again: it is sought past it, as the taken guard is. WMTC part 1 in B with no lining gap and
/// 54 times the default integral gain starts an upshift at 111.2900 s that lasts until its
/// downshift at 111.4234 s, as its 1e-12 reference does; the ride had downshifted 1e-13 s after
/// the upshift and upshifted again 1e-12 s after that (random overrides against their
/// references, seed 43, 2026-12-25). The upshift grazes its root: its time is within 1.4e-6 s
/// of the reference's.
#[test]
fn the_mirror_of_the_guard_just_taken_is_sought_past_it() {
    let sets = [
        "wear.specific_wear_mm3_per_j=6.435463608934115e-05",
        "clutch.lining_gap_mm=0",
        "load.driver_ki_per_m=5.366015337169352",
        "sim.duration_s=112",
    ];
    let kinds = [EventKind::UpshiftStart, EventKind::Downshift];
    let t = events_as_the_reference(
        "wmtc_part1_config_b.toml",
        &sets,
        &kinds,
        (111.2, 111.5),
        1e-5,
    );
    assert_eq!((t[0].len(), t[1].len()), (1, 1), "{t:?}");
    assert!((t[1][0] - 111.42342).abs() < 1e-4, "{t:?}");
}

/// A dip of a guard of the dynamics between two stages, none of which sees it: WMTC part 2 in
/// B with 55 times the default integral gain and a 0.21 kg·m² rear wheel asks past the static
/// capacity for 27 ms from 187.4449 s, by up to 7.9e-3 N·m, between the stages at 0.33 and 0.6
/// of a 0.136 s step; its least sample leans towards zero (`leaning_stretch`), the dense output
/// is searched there, and it breaks away and downshifts as its 1e-12 reference does. It had
/// stayed locked (random overrides against their references, seed 44, 2026-12-25).
#[test]
fn a_break_away_between_two_stages_is_found() {
    let sets = [
        "load.rear_wheel_inertia_kg_m2=0.20962365170551736",
        "load.driver_ki_per_m=9.940773852021273",
        "sim.duration_s=188",
    ];
    let kinds = [EventKind::BreakAway, EventKind::Downshift];
    let t = events_as_the_reference(
        "wmtc_part2_config_b.toml",
        &sets,
        &kinds,
        (187.0, 188.0),
        1e-6,
    );
    assert!(t[0].iter().any(|&x| (x - 187.44491).abs() < 1e-4), "{t:?}");
}

/// A dip of the upshift guard inside one step, read at its stages: WMTC part 1 in A with a
/// rider of 21 times the default integral gain (2.06 per m), air 8.5 times as dense and a
/// 100 km/h trace tolerance starts an upshift at 238.07 s and downshifts 0.33 s later, as its
/// reference does; read only at the steps' ends, λ never showed below zero and the pair was
/// lost (random overrides against their references, 2026-12-25).
#[test]
fn an_upshift_that_starts_and_ends_inside_a_step_is_seen() {
    let sets = [
        "load.driver_ki_per_m=2.055946000677318",
        "load.air_density_kg_m3=9.901916349948273",
        "load.trace_tolerance_km_h=100",
        "sim.duration_s=239",
    ];
    let kinds = [EventKind::UpshiftStart, EventKind::Downshift];
    let t = events_as_the_reference(
        "wmtc_part1_config_a.toml",
        &sets,
        &kinds,
        (237.0, 239.0),
        1e-6,
    );
    let [up, down] = [&t[0], &t[1]];
    assert_eq!(
        (up.len(), down.len()),
        (1, 1),
        "upshifts {up:?}, downshifts {down:?}"
    );
    assert!((up[0] - 238.07).abs() < 0.01 && (down[0] - up[0] - 0.33).abs() < 0.01);
}

/// The rider's guards on its command are read at a step's stages from the commands their
/// evaluations computed. WMTC part 1 in A with k_i = 9.2 per m lets go of the brake at
/// 449.231 s and brakes again at 449.299 s, both inside one 0.109 s step; read only at the
/// steps' ends the throttle blip was lost, the input shaft stayed at the contact speed it was
/// coasting at, and the downshift came 3.1 ms late, with the shoes' release 2 µs after it
/// instead of 3.2 ms (random overrides against their references, 2026-12-25).
#[test]
fn a_brake_let_go_for_70_ms_inside_a_step_is_seen() {
    let sets = [
        "load.driver_ki_per_m=9.201674827071137",
        "sim.duration_s=450",
    ];
    let kinds = [EventKind::Downshift, EventKind::ShoeRelease];
    let t = events_as_the_reference(
        "wmtc_part1_config_a.toml",
        &sets,
        &kinds,
        (449.0, 450.0),
        1e-6,
    );
    let [down, release] = [&t[0], &t[1]];
    assert_eq!((down.len(), release.len()), (1, 1), "{down:?} {release:?}");
    assert!((down[0] - 449.3446).abs() < 1e-4, "{down:?}");
    assert!((release[0] - down[0] - 3.2e-3).abs() < 1e-4, "{release:?}");
}

/// A stiff rider: 24 times the default gain (7.2 per km/h) closes the speed loop at about
/// 160 /s, and the 8(5,3) pair, left to itself, stepped at the edge of its stability (h·|λ|
/// about 6.1), where its dense output inside a step is far worse than its ends. The one-way
/// clutch's torque creeps to zero at 0.1 N·m/s before 334.25 s (WMTC part 1 in A), and its
/// upshift came 2.2 ms after the reference's; with the steps held to h·|λ| ≤ 4
/// (`dop853::STIFF_STEP`) it comes where the reference has it.
#[test]
fn a_stiff_riders_upshift_comes_where_its_reference_has_it() {
    let sets = [
        "load.driver_kp_per_km_h=7.218400435491828",
        "sim.duration_s=335",
    ];
    let kinds = [EventKind::UpshiftStart];
    let t = events_as_the_reference(
        "wmtc_part1_config_a.toml",
        &sets,
        &kinds,
        (334.0, 335.0),
        1e-6,
    );
    assert_eq!(t[0].len(), 1, "{t:?}");
    assert!((t[0][0] - 334.2501).abs() < 1e-4, "{t:?}");
}

/// The upshift is read again where another guard cuts a step (`Model::cut_guards`): WMTC
/// part 2 in B at −24 °C with k_i = 9.4 per m shifts for 52 ms from 337.640 s, a dip of the
/// one-way clutch's torque that no stage of its 0.19 s step showed. A motor segment's crossing
/// cut the step inside it, and the upshift, found at the cut, fired there, 21 ms late.
#[test]
fn an_upshift_inside_a_step_that_another_guard_cuts_is_located_before_the_cut() {
    let sets = [
        "thermal.ambient_c=-24.04747064346677",
        "load.driver_ki_per_m=9.358997550219463",
        "sim.duration_s=338",
    ];
    let kinds = [EventKind::UpshiftStart, EventKind::Downshift];
    let t = events_as_the_reference(
        "wmtc_part2_config_b.toml",
        &sets,
        &kinds,
        (337.5, 337.8),
        1e-5,
    );
    let [up, down] = [&t[0], &t[1]];
    assert_eq!((up.len(), down.len()), (1, 1), "{up:?} {down:?}");
    assert!((up[0] - 337.6405).abs() < 1e-4 && (down[0] - up[0] - 0.052).abs() < 1e-3);
}

/// The break-away is read at a step's stages, from the dynamics their evaluations computed
/// (`Model::dynamics_guard`). WMTC part 2 in B with a 1.07 N·m wheel brake, locked in second
/// gear, asks |τ_req| past the static capacity from 332.538 s for 0.14 s (by up to 0.03 N·m),
/// and breaks away there, then downshifts at 332.837 s; its tight reference, read only at the
/// steps' ends, stepped over the dip and stayed locked (random overrides against their
/// references, 2026-12-25).
#[test]
fn a_break_away_inside_a_step_is_seen() {
    let sets = [
        "load.brake_max_torque_nm=1.072159280520241",
        "sim.duration_s=333",
    ];
    let kinds = [EventKind::BreakAway, EventKind::Downshift];
    let t = events_as_the_reference(
        "wmtc_part2_config_b.toml",
        &sets,
        &kinds,
        (332.0, 333.0),
        1e-6,
    );
    let [away, down] = [&t[0], &t[1]];
    assert_eq!((away.len(), down.len()), (1, 1), "{away:?} {down:?}");
    assert!((away[0] - 332.5380).abs() < 1e-4 && (down[0] - 332.8367).abs() < 1e-4);
}

/// While shifting, the rider's reading of the current ratio is not clamped at n1: it reaches n1
/// where the one-way clutch's overrun returns to zero, the downshift's root, and a clamp there
/// put a kink into the stages past the root, which read it into the dense output before it.
/// WMTC part 1 in B with no spring rate and a 2.3° descent downshifts at 287.7513 s, inside a
/// 0.64 s step; with the clamp the input speed was 8e-3 rpm off inside the step and the
/// downshift 0.1 ms early.
#[test]
fn a_downshift_at_the_end_of_a_long_shift_step_comes_where_its_reference_has_it() {
    let sets = [
        "wear.specific_wear_mm3_per_j=0.732876405293969",
        "clutch.spring_rate_n_per_mm=0",
        "load.grade_deg=-2.2842592971935787",
        "sim.duration_s=288",
    ];
    let kinds = [EventKind::Downshift];
    let t = events_as_the_reference(
        "wmtc_part1_config_b.toml",
        &sets,
        &kinds,
        (287.5, 288.0),
        1e-6,
    );
    assert_eq!(t[0].len(), 1, "{t:?}");
    assert!((t[0][0] - 287.7513).abs() < 1e-4, "{t:?}");
}

/// The guards that a step's stages are read for (`Guard::reads_speeds_only`) read nothing but
/// the two speeds (not the time, nor the other components), change by at most
/// `Model::speed_guard_slope` times |Δω1| + |Δω2|, and are concave in them, so that the least
/// of a box's corners bounds them over the box (what `Run::stage_dips` takes for granted). Checked at random pairs of speeds, in every mode of
/// both configurations, on the scooter (its motor map) with a second ratio of 0.4 (slope 2.5).
#[test]
fn the_speed_guards_read_the_speeds_alone_within_their_slope_and_concave() {
    use crate::sim::guards::{PRECEDENCE, SPEED_GUARDS};
    use crate::sim::model::{Ctx, Mode, Model};
    let mut uniform = uniform_draws(0x2545_f491_4f6c_dd1d_u64);
    for config in ["A", "B"] {
        let s = with_sets(
            "scooter_config_a.toml",
            &[
                &format!("gearbox.configuration=\"{config}\""),
                "gearbox.second_ratio=0.4",
            ],
        );
        let m = Model::new(&s.system, s.sim.tolerances.max_step);
        let slope = m.speed_guard_slope();
        assert_eq!(slope, 2.5);
        let y0 = m.initial_state();
        let modes = [
            Mode::Rest,
            Mode::First,
            Mode::Second,
            Mode::Held,
            Mode::Shift(1.0),
            Mode::Shift(-1.0),
        ];
        for mode in modes {
            for (on_drum, backward, motor_segment) in
                [(false, false, 3), (true, false, 20), (true, true, 0)]
            {
                let ctx = Ctx {
                    mode,
                    on_drum,
                    backward,
                    motor_segment,
                    ..m.initial_ctx()
                };
                for _ in 0..200 {
                    let mut ya = y0;
                    let mut yb = y0;
                    for i in [crate::sim::state::OMEGA1, crate::sim::state::OMEGA2] {
                        ya[i] = uniform(-100.0, 1200.0);
                        yb[i] = uniform(-100.0, 1200.0);
                    }
                    let mut ym = ya;
                    for i in 0..ym.len() {
                        ym[i] = 0.5 * (ya[i] + yb[i]);
                    }
                    // The other components moved far: the speed guards must not see them.
                    let mut yo = ya;
                    for (i, v) in yo.iter_mut().enumerate() {
                        if i != crate::sim::state::OMEGA1 && i != crate::sim::state::OMEGA2 {
                            *v = uniform(-1e3, 1e3);
                        }
                    }
                    for k in SPEED_GUARDS {
                        let g = |y: &State| m.guard(&ctx, PRECEDENCE[k], 0.0, y);
                        let (a, b, mid) = (g(&ya), g(&yb), g(&ym));
                        if !(a.is_finite() && b.is_finite()) {
                            assert_eq!((a, b), (f64::INFINITY, f64::INFINITY), "{mode:?}");
                            continue;
                        }
                        let dw = (ya[crate::sim::state::OMEGA1] - yb[crate::sim::state::OMEGA1])
                            .abs()
                            + (ya[crate::sim::state::OMEGA2] - yb[crate::sim::state::OMEGA2]).abs();
                        let name = PRECEDENCE[k].name();
                        assert_eq!(g(&yo), a, "{name} in {mode:?} reads more than the speeds");
                        let later = m.guard(&ctx, PRECEDENCE[k], uniform(1.0, 600.0), &ya);
                        assert_eq!(later, a, "{name} in {mode:?} reads the time");
                        assert!(
                            (a - b).abs() <= slope * dw * (1.0 + 1e-12) + 1e-9,
                            "{name}: slope"
                        );
                        assert!(
                            mid >= 0.5 * (a + b) - 1e-9,
                            "{name} in {mode:?}: not concave"
                        );
                    }
                }
            }
        }
    }
}

/// An input that coasts with the motor off, the shoes on the drum, nears their release speed
/// exponentially (their torque vanishes there); on a 5.4° descent under 8.6 m/s² the drum
/// then overruns it at 88.07 s, a slip reversal whose torque speeds up the input (A). The
/// shoes' pressure grows back from what rounding left of the approach: the 1e-12 reference
/// locks up at 93.3 s, the default ride never (its speed had come inside the release band).
/// Both say so (`Model::reverses_at_release`), at the same instant; the shipped ride, on the
/// level, never reverses there.
#[test]
fn a_slip_that_reverses_at_the_release_speed_is_said_unresolved() {
    let sets = [
        "load.gravity_m_s2=8.595989905342632",
        "load.grade_deg=-5.394983443110782",
        "sim.duration_s=90",
    ];
    let (ride, reference) = with_reference("wmtc_part1_config_a.toml", &sets, |r| {
        r.reversals_at_release.clone()
    });
    assert_eq!(
        (ride.len(), reference.len()),
        (1, 1),
        "{ride:?} {reference:?}"
    );
    assert!((ride[0] - 88.0685).abs() < 1e-3, "{ride:?}");
    assert!(
        (ride[0] - reference[0]).abs() < 1e-6,
        "{ride:?} {reference:?}"
    );
    let level = run(&with_sets(
        "wmtc_part1_config_a.toml",
        &["sim.duration_s=90"],
    ));
    assert!(level.reversals_at_release.is_empty(), "the shipped ride");
}

/// Which reversals are unresolved, by hand: the shoes on the drum within 1e-4 of the release
/// speed ω_r (their carrier the input in A, the driven shaft in B), and the new slip's torque
/// speeding up the carrier's shaft (slip −1 in A: the drum ahead of the input; +1 in B: the
/// input ahead of the driven shaft); not off the drum, not 2e-4 above ω_r, not outside a shift.
#[test]
fn the_unresolved_reversals_are_those_at_the_release_speed_that_speed_up_the_carrier() {
    use super::model::{Ctx, Mode, Model};
    use super::state::{OMEGA1, OMEGA2};
    for (name, carrier, up) in [
        ("paper_config_a.toml", OMEGA1, -1.0),
        ("paper_config_b.toml", OMEGA2, 1.0),
    ] {
        let s = scene(name);
        let m = Model::new(&s.system, s.sim.tolerances.max_step);
        let w_r = s.system.clutch.release_speed();
        let said = |mode: Mode, on_drum: bool, share: f64| {
            let ctx = Ctx {
                mode,
                on_drum,
                ..m.initial_ctx()
            };
            let mut y = m.initial_state();
            // The other shaft 10 % off the carrier, on the side of the slip.
            y[carrier] = w_r * (1.0 + share);
            y[OMEGA1 + OMEGA2 - carrier] = y[carrier] * (1.0 - 0.1 * up);
            m.reverses_at_release(&ctx, &y)
        };
        for share in [-1e-7, 0.0, 0.5e-4, 0.99e-4] {
            assert!(said(Mode::Shift(up), true, share), "{name}: {share}");
        }
        assert!(!said(Mode::Shift(up), true, 2e-4), "{name}: 2e-4 above");
        assert!(
            !said(Mode::Shift(-up), true, 0.0),
            "{name}: slowing the carrier"
        );
        assert!(!said(Mode::Shift(up), false, 0.0), "{name}: off the drum");
        for mode in [Mode::First, Mode::Second, Mode::Held, Mode::Rest] {
            assert!(!said(mode, true, 0.0), "{name}: {mode:?}");
        }
    }
}

/// The steps refused for a slip reversal hidden inside them, from a solver trace: (t, h, the
/// next try's h) for each attempt whose error passed but which was not taken (the next try
/// starts where it did: every attempt of one step is traced at the step's start).
fn refusals(records: &[SolverRecord]) -> Vec<(f64, f64, f64)> {
    let steps: Vec<(f64, f64, f64, bool)> = records
        .iter()
        .filter_map(|record| match record {
            SolverRecord::Step {
                t,
                h,
                error_norm,
                accepted,
                ..
            } => Some((*t, *h, *error_norm, *accepted)),
            SolverRecord::Root { .. } => None,
        })
        .collect();
    steps
        .windows(2)
        .filter(|w| !w[0].3 && w[0].2 <= 1.0)
        .map(|w| (w[0].0, w[0].1, w[1].1))
        .collect()
}

/// A step over which the slip heat falls with no guard crossing hid a slip reversal (the slip
/// through zero and back between its ends): it is refused and retried at half its length.
/// WMTC part 1 in A with k_i = 9.31 per m has one at 430.917 s, a 0.083 s step (random
/// overrides, 2026-12-25; before, no run was known to reach it). The retry is half the step,
/// the run's events are its reference's, and the heat never falls.
#[test]
fn a_step_that_hides_a_reversal_is_retried_at_half_its_length() {
    let sets = [
        "load.driver_ki_per_m=9.306920442589607",
        "sim.duration_s=432",
    ];
    let s = with_sets("wmtc_part1_config_a.toml", &sets);
    let mut traced = TraceSink::default();
    let r = simulate(&s.system, &s.sim, &mut traced).expect("runs");
    let refused = refusals(&traced.records);
    assert!(
        refused
            .iter()
            .any(|&(t, h, next)| (t - 430.917).abs() < 1e-3 && next == 0.5 * h),
        "{refused:?}"
    );
    for &(t, h, next) in &refused {
        assert!(
            next <= 0.5 * h,
            "a retry of {next} s after {h} s refused at {t} s"
        );
    }
    let kinds = [
        EventKind::LockUp,
        EventKind::BreakAway,
        EventKind::Downshift,
    ];
    events_as_the_reference(
        "wmtc_part1_config_a.toml",
        &sets,
        &kinds,
        (425.0, 432.0),
        1e-6,
    );
    assert!(r.energy.closes(), "{:?}", r.energy);
}

/// The guards read at a step's stages, by hand: the seven that read only the speeds (the
/// shoes, the motor's three, the lock-up, the downshift, the stop), the trace miss, the
/// upshift, the rider's five on its command and feedforward, and the break-away and the
/// unhold, each once, in that order; the groups name the guards they say.
#[test]
fn the_stage_guards_are_their_groups_each_once_in_order() {
    use super::drivetrain::DrivetrainGuard as D;
    use super::guards::{
        COMMAND_GUARDS, DYNAMICS_GUARDS, Guard, MISS, PRECEDENCE, SPEED_GUARDS, STAGE_GUARDS,
        UPSHIFT,
    };
    use super::motor::MotorGuard as M;
    use super::rider::RiderGuard as R;
    let named = |ks: &[usize]| ks.iter().map(|&k| PRECEDENCE[k]).collect::<Vec<_>>();
    let speeds = [
        Guard::Drivetrain(D::Shoe),
        Guard::Motor(M::Up),
        Guard::Motor(M::Down),
        Guard::Motor(M::Top),
        Guard::Drivetrain(D::LockUp),
        Guard::Drivetrain(D::Downshift),
        Guard::Drivetrain(D::Stop),
    ];
    assert_eq!(named(&SPEED_GUARDS), speeds);
    assert_eq!(
        named(&[MISS, UPSHIFT]),
        [Guard::Rider(R::Miss), Guard::Drivetrain(D::Upshift)]
    );
    let commands = [
        R::Pedal,
        R::SaturateHigh,
        R::SaturateLow,
        R::Unsaturate,
        R::Feedforward,
        R::WindupFeedforward,
        R::WindupFeedback,
    ];
    assert_eq!(named(&COMMAND_GUARDS), commands.map(Guard::Rider));
    let dynamics = [D::BreakAway, D::Unhold].map(Guard::Drivetrain);
    assert_eq!(named(&DYNAMICS_GUARDS), dynamics);
    let mut all = speeds.to_vec();
    all.extend([Guard::Rider(R::Miss), Guard::Drivetrain(D::Upshift)]);
    all.extend(commands.map(Guard::Rider));
    all.extend(dynamics);
    assert_eq!(named(&STAGE_GUARDS), all);
}

/// The rider's guards are read again where another guard cuts a step (`Model::cut_guards`).
/// WMTC part 1 in B under 15.3 m/s² with a 0.063 km/h trace tolerance comes back within it at
/// 588.0072 s, 2 ms before the vehicle stops, inside the step that the stop cuts; read only at
/// the step's ends and stages, the return was taken at the stop, 2 ms late (random overrides
/// against their references with the read at the cut switched off, 2026-12-25: 5 of 700 rides
/// lost or moved a miss's end this way).
#[test]
fn a_trace_miss_that_ends_just_before_a_stop_ends_where_its_reference_does() {
    let sets = [
        "load.gravity_m_s2=15.278662129687618",
        "load.trace_tolerance_km_h=0.06307619852511451",
        "sim.duration_s=589",
    ];
    let t = misses_as_the_reference("wmtc_part1_config_b.toml", &sets, (587.0, 589.0));
    assert_eq!(t.len(), 1, "{t:?}");
    assert!((t[0] - 588.0072).abs() < 1e-4, "{t:?}");
}

/// The reversal warning names the first time and how many more, in each of its three forms,
/// and leads the Markdown summary after the first lock-up; none without a reversal.
#[test]
fn the_reversal_warning_counts_the_reversals() {
    use crate::report::RunReport;
    let s = scene("paper_config_a.toml");
    let mut r = run(&s);
    assert_eq!(RunReport::new(&s, &r).reversal_warning(), None);
    let said = |r: &RunSummary| RunReport::new(&s, r).reversal_warning().unwrap_or_default();
    r.reversals_at_release = vec![1.25];
    assert!(
        said(&r).starts_with("the slip reversed at t = 1.2500 s with the shoes"),
        "{}",
        said(&r)
    );
    r.reversals_at_release = vec![1.25, 2.5];
    assert!(
        said(&r).starts_with("the slip reversed at t = 1.2500 s (and once more, at 2.5000 s) with")
    );
    r.reversals_at_release = vec![1.25, 2.5, 3.75];
    assert!(
        said(&r).contains("(and 2 times more, the last at 3.7500 s)"),
        "{}",
        said(&r)
    );
    let md = RunReport::new(&s, &r).markdown();
    let (lock, warn) = (
        md.find("First lock-up"),
        md.find("**Warning**: the slip reversed"),
    );
    assert!(lock < warn && warn < md.find("| # | event"), "{md}");
}
