use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};

use super::{clutchsim, scene, text};

/// Every chunk of an .rrd file, with whether it belongs to the recording (else the blueprint).
pub fn chunks(path: &Path) -> Vec<(bool, Chunk)> {
    let reader = std::io::BufReader::new(std::fs::File::open(path).expect("recording exists"));
    DecoderApp::decode_lazy(reader)
        .filter_map(|msg| match msg.expect("decodes") {
            LogMsg::ArrowMsg(store, arrow) => Some((
                store.is_recording(),
                Chunk::from_arrow_msg(&arrow).expect("chunk"),
            )),
            _ => None,
        })
        .collect()
}

/// Temporal rows per entity (every logged entity is listed) and timeline names of the recording
/// store in an .rrd file, plus whether a blueprint came with it.
pub fn read_back(path: &Path) -> (BTreeMap<String, usize>, BTreeSet<String>, bool) {
    let mut rows = BTreeMap::new();
    let mut timelines = BTreeSet::new();
    let mut blueprint = false;
    for (recording, chunk) in chunks(path) {
        if !recording {
            blueprint = true;
            continue;
        }
        // Static rows (styles, geometry, documents) mark presence; only temporal rows count.
        let n = if chunk.is_static() {
            0
        } else {
            chunk.num_rows()
        };
        *rows.entry(chunk.entity_path().to_string()).or_default() += n;
        timelines.extend(chunk.timelines().keys().map(|t| t.as_str().to_owned()));
    }
    (rows, timelines, blueprint)
}

/// The text of the text document logged at `entity` in an .rrd file (empty if none).
pub fn document_text(path: &Path, entity: &str) -> String {
    let component = rerun::TextDocument::descriptor_text().component;
    chunks(path)
        .into_iter()
        .filter(|(recording, chunk)| *recording && chunk.entity_path().to_string() == entity)
        .flat_map(|(_, chunk)| {
            chunk
                .iter_slices::<String>(component)
                .flatten()
                .map(|t| t.to_string())
                .collect::<Vec<_>>()
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The state a blueprint gives a side panel (`/selection_panel`, `/blueprint_panel`,
/// `/time_panel`): 1 hidden, 2 collapsed, 3 expanded; `None` when the blueprint leaves it.
pub fn panel_state(path: &Path, panel: &str) -> Option<u8> {
    chunks(path)
        .into_iter()
        .filter(|(recording, chunk)| !*recording && chunk.entity_path().to_string() == panel)
        .flat_map(|(_, chunk)| {
            let state: Vec<_> = chunk
                .component_descriptors()
                .filter(|d| d.component.to_string().ends_with("state"))
                .map(|d| d.component)
                .collect();
            state
                .into_iter()
                .flat_map(|c| {
                    chunk
                        .iter_slices::<u8>(c)
                        .flatten()
                        .copied()
                        .collect::<Vec<_>>()
                })
                .collect::<Vec<_>>()
        })
        .last()
}

/// Every text the blueprint of an .rrd file holds (view names, origins, container names).
pub fn blueprint_texts(path: &Path) -> Vec<String> {
    let mut out = Vec::new();
    for (_, chunk) in chunks(path)
        .into_iter()
        .filter(|(recording, _)| !*recording)
    {
        let strings: Vec<_> = chunk
            .component_descriptors()
            .filter(|d| {
                chunk
                    .raw_component_array(d.component)
                    .is_some_and(|a| format!("{:?}", a.data_type()).contains("Utf8"))
            })
            .map(|d| d.component)
            .collect();
        for c in strings {
            out.extend(
                chunk
                    .iter_slices::<String>(c)
                    .flatten()
                    .map(|t| t.to_string()),
            );
        }
    }
    out
}

/// The blueprint's entity paths of an .rrd file (views, containers and their properties).
pub fn blueprint_paths(path: &Path) -> Vec<String> {
    chunks(path)
        .into_iter()
        .filter(|(recording, _)| !recording)
        .map(|(_, chunk)| chunk.entity_path().to_string())
        .collect()
}

#[test]
fn the_plots_open_on_the_whole_run() {
    // Regression: every time plot opened on Rerun's ±30 s window around the cursor at 0, half
    // of it empty and the engagement off-screen. Each time-series view now carries a TimeAxis
    // property with the run's range.
    let dir = tempfile::tempdir().expect("tempdir");
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("paper_config_a.toml"),
            "--save",
            "a.rrd",
            "-q",
        ],
    );
    assert!(out.status.success(), "{:?}", text(&out));
    let paths = blueprint_paths(&dir.path().join("a.rrd"));
    let axes = paths.iter().filter(|p| p.ends_with("/TimeAxis")).count();
    // Speeds, torques, slip, heat, shoe and accelerations.
    assert!(axes >= 6, "{axes} time axes in {paths:?}");
}

#[test]
fn paper_recording_has_the_documented_entities_timelines_and_rows() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("paper_config_a.toml"),
            "--save",
            "a.rrd",
            "--summary-json",
            "s.json",
        ],
    );
    assert!(out.status.success(), "{:?}", text(&out));
    // Nothing but the finished files is left behind.
    let names: BTreeSet<String> = std::fs::read_dir(dir.path())
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        BTreeSet::from(["a.rrd".to_string(), "s.json".to_string()])
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("s.json")).expect("json"))
            .expect("valid");
    let frames = summary["frames_logged"].as_u64().expect("frames") as usize;
    let events = summary["events"].as_array().expect("events").len();

    let (rows, timelines, blueprint) = read_back(&dir.path().join("a.rrd"));
    assert!(blueprint, "a default blueprint is stored");
    for t in ["sim_time", "step", "event"] {
        assert!(timelines.contains(t), "timeline {t} in {timelines:?}");
    }
    // Every frame is a row of every plot and of the 3D shoe transforms; every event a text line.
    for entity in [
        "/plots/speed_rpm/input",
        "/plots/torque_nm/clutch",
        "/plots/slip_rpm/slip",
        "/world/clutch/shoe_0",
        "/world/clutch/springs",
    ] {
        assert_eq!(
            rows.get(entity).copied(),
            Some(frames),
            "{entity}: {:?}",
            rows.get(entity)
        );
    }
    assert_eq!(rows.get("/events").copied(), Some(events));
    for entity in [
        "/states/gear",
        "/states/centrifugal_clutch",
        "/states/one_way_clutch",
        "/docs/scene",
        "/docs/summary",
        "/world/gearbox/clutch",
        "/world/clutch/drum",
    ] {
        assert!(
            rows.contains_key(entity),
            "{entity} missing from {:?}",
            rows.keys().collect::<Vec<_>>()
        );
    }
}

#[test]
fn a_failed_run_leaves_no_recording() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("bad.toml"), "[clutch]\nshoe_mass_kg = 0\n").expect("write");
    let out = clutchsim(dir.path(), &["run", "bad.toml", "--save", "x.rrd"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        std::fs::read_dir(dir.path()).expect("dir").count(),
        1,
        "only the scene is there"
    );
}

/// Ctrl-C during a recording exits 130 and deletes the partial file.
///
/// The run cannot finish on its own (10^5 simulated seconds at 10 kHz frames), so the signal
/// always lands mid-run: the test first waits until the partial file exists and is being
/// written, then interrupts, then checks that nothing is left.
#[test]
fn ctrl_c_leaves_no_recording_and_exits_130() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_clutchsim"))
        .args([
            "run",
            &scene("paper_config_a.toml"),
            "--save",
            "x.rrd",
            "--set",
            "sim.duration_s=100000",
            "--set",
            "record.rate_hz=10000",
            "--set",
            "record.event_rate_hz=10000",
            "-q",
        ])
        .current_dir(dir.path())
        .spawn()
        .expect("starts");
    let partial = || {
        std::fs::read_dir(dir.path())
            .expect("dir")
            .filter_map(|e| e.ok())
            .find(|e| {
                e.file_name()
                    .to_string_lossy()
                    .starts_with(".x.rrd.partial-")
            })
            .and_then(|e| e.metadata().ok())
            .map(|m| m.len())
    };
    let t0 = std::time::Instant::now();
    while partial().is_none_or(|len| len == 0) {
        assert!(t0.elapsed().as_secs() < 60, "no partial recording appeared");
        assert!(
            child.try_wait().expect("polls").is_none(),
            "the run ended by itself"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(
        !dir.path().join("x.rrd").exists(),
        "the final name appears only when complete"
    );
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(killed.success());
    let t_signal = std::time::Instant::now();
    let status = child.wait().expect("exits");
    assert_eq!(status.code(), Some(130));
    assert!(
        t_signal.elapsed().as_secs() < 30,
        "took {:?} to stop",
        t_signal.elapsed()
    );
    let left: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn stdout_streams_a_decodable_recording() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = clutchsim(
        dir.path(),
        &["run", &scene("paper_config_b.toml"), "--stdout", "-q"],
    );
    assert!(out.status.success(), "{:?}", text(&out));
    let path = dir.path().join("stdout.rrd");
    std::fs::write(&path, &out.stdout).expect("write");
    let (rows, timelines, _) = read_back(&path);
    assert!(timelines.contains("event"));
    assert!(rows.get("/plots/speed_rpm/input").copied().unwrap_or(0) > 1000);
    // Both on standard output is refused.
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("paper_config_b.toml"),
            "--stdout",
            "--summary-json",
            "-",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
}

/// The rows of one component of an entity, by `step` (frame number), in order.
fn component_rows<C: rerun::Component>(
    path: &Path,
    entity: &str,
    component: rerun::ComponentIdentifier,
) -> Vec<(i64, Vec<C>)> {
    let step = rerun::external::re_log_types::TimelineName::from("step");
    let mut out = Vec::new();
    for (recording, chunk) in chunks(path) {
        if !recording || chunk.is_static() || chunk.entity_path().to_string() != entity {
            continue;
        }
        let steps: Vec<i64> = chunk.iter_indices(&step).map(|(t, _)| t.as_i64()).collect();
        let rows = chunk
            .iter_component::<C>(component)
            .map(|r| r.as_slice().to_vec());
        out.extend(steps.into_iter().zip(rows));
    }
    out.sort_by_key(|(s, _)| *s);
    out
}

/// One scalar series of a recording, by its `step` (frame number): (step, value) in order.
pub fn scalar_series(path: &Path, entity: &str) -> Vec<(i64, f64)> {
    let component = rerun::Scalars::descriptor_scalars().component;
    component_rows::<rerun::components::Scalar>(path, entity, component)
        .into_iter()
        .map(|(s, v)| (s, v.first().map_or(f64::NAN, |x| x.0.0)))
        .collect()
}

/// The frame numbers at which each event's state is shown (the frame right after it), read off
/// the 3D springs, which are logged frame by frame with the `event` timeline set on event frames.
fn event_steps(path: &Path) -> Vec<(i64, i64)> {
    let event = rerun::external::re_log_types::TimelineName::from("event");
    let step = rerun::external::re_log_types::TimelineName::from("step");
    let mut out = Vec::new();
    for (recording, chunk) in chunks(path) {
        if !recording || chunk.entity_path().to_string() != "/world/clutch/springs" {
            continue;
        }
        if let (Some(e), Some(s)) = (chunk.timelines().get(&event), chunk.timelines().get(&step)) {
            out.extend(
                e.times()
                    .zip(s.times())
                    .map(|(e, s)| (e.as_i64(), s.as_i64())),
            );
        }
    }
    out.sort();
    out
}

/// The recording's values are the simulator's: at each event's frame the plotted speeds are the
/// event's own (from --summary-json, which never goes through the logger), the slip plot is
/// their difference at every frame, and the last temperatures are the summary's final ones.
/// A series filled from the wrong field, or one row out of place, fails here.
#[test]
fn recorded_values_are_the_simulators_at_each_frame() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("paper_config_b.toml"),
            "--save",
            "b.rrd",
            "--summary-json",
            "b.json",
            "-q",
        ],
    );
    assert!(out.status.success(), "{:?}", text(&out));
    let rrd = dir.path().join("b.rrd");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("b.json")).expect("json"))
            .expect("valid");
    let input = scalar_series(&rrd, "/plots/speed_rpm/input");
    let driven = scalar_series(&rrd, "/plots/speed_rpm/driven");
    let slip = scalar_series(&rrd, "/plots/slip_rpm/slip");
    let frames = summary["frames_logged"].as_u64().expect("frames") as usize;
    assert_eq!(
        (input.len(), driven.len(), slip.len()),
        (frames, frames, frames)
    );
    let at = |series: &[(i64, f64)], step: i64| {
        series
            .iter()
            .find(|(s, _)| *s == step)
            .map(|&(_, v)| v)
            .expect("a row at that frame")
    };
    let events = summary["events"].as_array().expect("events");
    let steps = event_steps(&rrd);
    assert_eq!(steps.len(), events.len(), "one event frame per event");
    for (e, &(k, step)) in events.iter().zip(&steps) {
        assert_eq!(
            k,
            steps.iter().position(|s| s.1 == step).expect("found") as i64
        );
        for (series, key) in [(&input, "input_rpm"), (&driven, "driven_rpm")] {
            let want = e[key].as_f64().expect("rpm");
            let got = at(series, step);
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                "event {k} {}: {key} {got} vs {want}",
                e["kind"]
            );
        }
    }
    for (&(s, i), (&(_, d), &(_, sl))) in input.iter().zip(driven.iter().zip(&slip)) {
        assert!((i - d - sl).abs() <= 1e-9 * i.abs().max(1.0), "frame {s}");
    }
    let last = input.last().expect("rows").0;
    for (entity, key) in [
        ("/plots/temperature_c/drum", "drum_final_c"),
        ("/plots/temperature_c/shoe", "shoe_final_c"),
    ] {
        let want = summary["thermal"][key].as_f64().expect("°C");
        let got = at(&scalar_series(&rrd, entity), last);
        assert!((got - want).abs() < 1e-9, "{entity}: {got} vs {want}");
    }
}

/// The 3D clutch draws the simulated state at every frame (its rows are sent as columns, the
/// frames at events apart): each shoe turns about its pin by the plotted swing times the
/// exaggeration, the contact arcs are there exactly while the shoes press on the drum, and the
/// pressure label reads the plotted peak pressure.
#[test]
fn the_3d_clutch_draws_the_simulated_swing_and_contact_at_every_frame() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("paper_config_b.toml"),
            "--save",
            "b.rrd",
            "--set",
            "record.swing_exaggeration=20",
            "-q",
        ],
    );
    assert!(out.status.success(), "{:?}", text(&out));
    let rrd = dir.path().join("b.rrd");
    let swing = scalar_series(&rrd, "/plots/shoe/swing_deg");
    let pressure = scalar_series(&rrd, "/plots/shoe/peak_pressure_mpa");
    let shoes: Vec<_> = (0..3)
        .map(|i| {
            component_rows::<rerun::components::RotationAxisAngle>(
                &rrd,
                &format!("/world/clutch/shoe_{i}"),
                rerun::Transform3D::descriptor_rotation_axis_angle().component,
            )
        })
        .collect();
    let arcs = component_rows::<rerun::components::LineStrip3D>(
        &rrd,
        "/world/clutch/contact",
        rerun::LineStrips3D::descriptor_strips().component,
    );
    let labels = component_rows::<rerun::components::Text>(
        &rrd,
        "/world/clutch/contact",
        rerun::LineStrips3D::descriptor_labels().component,
    );
    assert!(swing.len() > 100, "{} frames", swing.len());
    for rows in shoes.iter().chain([&shoes[0]]) {
        assert_eq!(rows.len(), swing.len());
    }
    assert_eq!((arcs.len(), labels.len()), (swing.len(), swing.len()));
    // Shoe i's pin sits at 120°·i; its drawn angle is the pin's less 20 × the swing.
    let mut pressed = 0;
    for (k, &(step, swing_deg)) in swing.iter().enumerate() {
        for (i, rows) in shoes.iter().enumerate() {
            let (s, rotation) = &rows[k];
            assert_eq!(*s, step);
            let want = (120.0 * i as f64 - 20.0 * swing_deg).to_radians();
            let got = f64::from(rotation[0].0.angle.radians());
            assert!(
                (got - want).abs() < 1e-5,
                "frame {step}, shoe {i}: {got} vs {want} rad"
            );
        }
        let (s, strips) = &arcs[k];
        let (_, p_mpa) = pressure[k];
        assert_eq!((*s, pressure[k].0), (step, step));
        if p_mpa > 0.0 {
            pressed += 1;
            assert_eq!(strips.len(), 48, "frame {step}: 3 shoes × 16 segments");
            let label = labels[k].1[7].as_str();
            assert_eq!(label, format!("p_a = {p_mpa:.2} MPa"), "frame {step}");
        } else {
            assert!(strips.is_empty() || strips.len() == 48, "frame {step}");
        }
    }
    assert!(pressed > swing.len() / 2, "{pressed} of {}", swing.len());
}

/// A ride whose slip reverses at the shoes' release speed says so in its recording: a
/// warning among the events at the reversal's time (a row more than the events) and at the
/// top of the run summary, as on the terminal.
#[test]
fn a_reversal_at_the_release_speed_is_in_the_recording() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = clutchsim(
        dir.path(),
        &[
            "run",
            &scene("wmtc_part1_config_a.toml"),
            "--set",
            "load.gravity_m_s2=8.595989905342632",
            "--set",
            "load.grade_deg=-5.394983443110782",
            "--set",
            "sim.duration_s=90",
            "--save",
            "d.rrd",
            "--summary-json",
            "s.json",
            "-q",
        ],
    );
    assert!(out.status.success(), "{:?}", text(&out));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("s.json")).expect("json"))
            .expect("valid");
    let events = summary["events"].as_array().expect("events").len();
    let reversals = summary["reversals_at_release_s"].as_array().expect("times");
    assert_eq!(reversals.len(), 1, "{reversals:?}");
    let path = dir.path().join("d.rrd");
    let (rows, _, _) = read_back(&path);
    assert_eq!(rows.get("/events").copied(), Some(events + 1));
    let doc = document_text(&path, "/docs/summary");
    assert!(
        doc.contains("**Warning**: the slip reversed at t = 88.06"),
        "{doc}"
    );
}
