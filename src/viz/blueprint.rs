//! The default layout of a run recording.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    BarChartView, Blueprint, BlueprintPanel, Horizontal, SelectionPanel, Spatial2DView,
    Spatial3DView, StateTimelineView, Tabs, TextDocumentView, TextLogView, TimePanel,
    TimeSeriesView, Vertical,
};
use rerun::time::TimeInt;

use super::paths as p;

/// The run layout, at 1600 × 900: clutch and gearbox on the left; in the middle the plots that
/// tell the story (on a drive cycle the vehicle against the trace, then the speeds, both with
/// the shifts marked, each kind in its own colour and shape) over tall state lanes; on the right
/// the event log, the temperatures and the other plots in tabs, each tall enough for its tick
/// labels. The time panel is a bar (its stream tree closed); `selection` (s) is its time
/// selection if given, and `heatmap` the engagement map's disagreement with simulation when
/// that map is logged.
pub fn run_blueprint(
    selection: Option<(f64, f64)>,
    heatmap: Option<f64>,
    swing_exaggeration: f64,
    carrier_frame: bool,
    cycle: bool,
    thermal: Option<(f64, f64)>,
    solver_trace: bool,
) -> Blueprint {
    let left = left_column(swing_exaggeration, carrier_frame);
    let middle = middle_column(cycle);
    let tabs = right_tabs(cycle, thermal.is_some(), heatmap, solver_trace);
    let events = TextLogView::new("Events").with_origin(p::EVENTS).into();
    let right = match thermal {
        Some((_, max)) => Vertical::new([
            events,
            series(
                &format!("Temperatures (°C), lining rated {max:.0} °C"),
                p::PLOT_TEMPERATURE,
            ),
            Tabs::new(tabs).into(),
        ])
        .with_row_shares([0.8, 1.0, 1.2]),
        None => Vertical::new([events, Tabs::new(tabs).into()]).with_row_shares([1.0, 1.4]),
    };
    let mut time_panel = compact_time_panel();
    if let Some((a, b)) = selection {
        time_panel = time_panel.with_time_selection(TimeInt::from_secs(a)..=TimeInt::from_secs(b));
    }
    Blueprint::new(
        Horizontal::new([left.into(), middle.into(), right.into()])
            .with_column_shares([0.95, 1.6, 1.15]),
    )
    .with_auto_views(false)
    .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
    .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
    .with_time_panel(time_panel)
}

/// A time-series view of `origin`.
fn series(name: &str, origin: &str) -> rerun::blueprint::ContainerLike {
    TimeSeriesView::new(name).with_origin(origin).into()
}

/// The clutch in 3D over the gearbox schematic.
fn left_column(swing_exaggeration: f64, carrier_frame: bool) -> Vertical {
    let frame = if carrier_frame {
        "shoe-carrier frame"
    } else {
        "ground frame"
    };
    Vertical::new([
        Spatial3DView::new(format!(
            "Clutch (mm, {frame}, shoe swing ×{swing_exaggeration:.0})"
        ))
        .with_origin(p::CLUTCH)
        .into(),
        Spatial2DView::new("Gearbox: the torque path lit")
            .with_origin(p::GEARBOX)
            .into(),
    ])
    .with_row_shares([2.0, 0.9])
}

/// The plots that tell the story (on a drive cycle the vehicle against the trace) over the
/// state lanes.
fn middle_column(cycle: bool) -> Vertical {
    let states = StateTimelineView::new("States: gear, centrifugal clutch, one-way clutch")
        .with_origin(p::STATES)
        .into();
    if cycle {
        Vertical::new([
            series(
                &format!("Vehicle, trace (wide) km/h · {EVENT_KEY}"),
                p::PLOT_VEHICLE,
            ),
            series("Speeds (rpm)", p::PLOT_SPEED),
            states,
        ])
        .with_row_shares([1.3, 1.0, 0.8])
    } else {
        Vertical::new([
            series(
                &format!("Input, driven, output rpm · {EVENT_KEY}"),
                p::PLOT_SPEED,
            ),
            series("Torques on shaft 2 and input (N·m)", p::PLOT_TORQUE),
            states,
        ])
        .with_row_shares([1.2, 1.2, 0.8])
    }
}

/// The right column's tabs: the other plots, the documents, the wear profile; the engagement
/// map and the solver trace first when logged.
fn right_tabs(
    cycle: bool,
    thermal: bool,
    heatmap: Option<f64>,
    solver_trace: bool,
) -> Vec<rerun::blueprint::ContainerLike> {
    let mut tabs: Vec<rerun::blueprint::ContainerLike> = Vec::new();
    if cycle {
        tabs.push(series("Torques (N·m)", p::PLOT_TORQUE));
    }
    tabs.extend([
        series("Slip ω1 − ω2 (rpm)", p::PLOT_SLIP),
        series("Clutch heat power (kW)", p::PLOT_HEAT),
    ]);
    if cycle {
        tabs.extend([
            series("Throttle and brake (0–1)", p::PLOT_RIDER),
            series("Speed error v − v_trace (km/h)", p::PLOT_ERROR),
        ]);
    }
    tabs.extend([
        TextDocumentView::new("Run summary")
            .with_origin(p::SUMMARY_DOC)
            .into(),
        TextDocumentView::new("Scene file")
            .with_origin(p::SCENE_DOC)
            .into(),
        series("Shoe: swing (deg), peak pressure (MPa)", p::PLOT_SHOE),
        series("Accelerations (rad/s²)", p::PLOT_ACCEL),
    ]);
    if thermal {
        tabs.push(
            BarChartView::new("Lining wear: depth (µm) over the lining angle (deg)")
                .with_origin(p::WEAR_PROFILE)
                .into(),
        );
    }
    if let Some(wrong) = heatmap {
        tabs.insert(
            0,
            Spatial2DView::new(format!(
                "Engagement map: network vs simulation disagree on {:.1} %",
                100.0 * wrong
            ))
            .with_origin(p::HEATMAP)
            .into(),
        );
    }
    if solver_trace {
        // The trace first: scrub the solver_step timeline through it step by step.
        tabs.insert(
            0,
            TextLogView::new("Solver steps and root finding (timeline solver_step)")
                .with_origin(p::SOLVER_LOG)
                .into(),
        );
        tabs.insert(
            1,
            series("Solver: step size (s), error norm, root |g|", p::SOLVER),
        );
    }
    tabs
}

/// A layout of static views (a sweep, a map): the side panels and the time panel collapsed, so
/// the views get the whole window.
pub fn static_layout(root: impl Into<rerun::blueprint::ContainerLike>) -> Blueprint {
    Blueprint::new(root)
        .with_auto_views(false)
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_time_panel(TimePanel::new().with_state(PanelState::Collapsed))
}

/// The key to the event markers of the lead plot, whose legend is off ([`super::palette::EVENT_MARKERS`]).
const EVENT_KEY: &str = "●contact ▲up ◆lock-up ×break-away ▼down ■stop";

/// The time panel as a bar with its play controls (the stream tree closed), on the simulated
/// time, paused.
fn compact_time_panel() -> TimePanel {
    TimePanel::new()
        .with_state(PanelState::Collapsed)
        .with_timeline(p::TIMELINE_TIME)
        .with_play_state(rerun::blueprint::components::PlayState::Paused)
}

/// A run's label as a short title: the value of a `--vary` label (`shoe_mass_kg=0.08` → `0.08`
/// with its key's unit), the label itself otherwise.
pub fn short_label(label: &str) -> String {
    match label.split_once('=') {
        Some((key, value)) => {
            let unit = key
                .rsplit('_')
                .next()
                .filter(|u| matches!(*u, "kg" | "n" | "mm" | "deg" | "rpm" | "s" | "c" | "m2"));
            match unit {
                Some("n") => format!("{value} N"),
                Some("c") => format!("{value} °C"),
                Some(u) => format!("{value} {u}"),
                None => format!("{key} {value}"),
            }
        }
        None => label.to_string(),
    }
}

/// The layout of several runs in one recording: the runs' figures side by side (a table) and
/// their state lanes on the right; in the middle the overlays where runs differ (the vehicle's
/// speed on vehicle scenes, the clutch heat so far, the drum and interface temperatures, the
/// speeds, the clutch torque against its capacity); small 3D clutches on the left (the first
/// four), each titled by its run.
pub fn compare_blueprint(labels: &[String], vehicle: bool, thermal: bool) -> Blueprint {
    let runs: Vec<String> = labels
        .iter()
        .map(|l| format!("{}/{}", p::RUNS, super::path_label(l)))
        .collect();
    let clutches: Vec<rerun::blueprint::ContainerLike> = labels
        .iter()
        .zip(&runs)
        .take(4)
        .map(|(label, base)| {
            Spatial3DView::new(short_label(label))
                .with_origin(format!("{base}/{}", p::CLUTCH))
                .into()
        })
        .collect();
    let left = rerun::blueprint::Grid::new(clutches).with_grid_columns(if labels.len() > 2 {
        2
    } else {
        1
    });
    let series = |name: &str, origin: &str| -> rerun::blueprint::ContainerLike {
        TimeSeriesView::new(name).with_origin(origin).into()
    };
    let lead = if vehicle {
        series("Vehicle speed (km/h)", p::COMPARE_VEHICLE)
    } else {
        series("Input speed ω1 (rpm)", p::COMPARE_INPUT)
    };
    let second = if thermal {
        series(
            "Interface and drum (pale) temperature (°C)",
            p::COMPARE_TEMPERATURE,
        )
    } else {
        series("Slip ω1 − ω2 (rpm)", p::COMPARE_SLIP)
    };
    let mut tabs = vec![
        series(
            "Clutch torque τ_c, capacity T_s pale (N·m)",
            p::COMPARE_TORQUE,
        ),
        series("Driven speed ω2 (rpm)", p::COMPARE_DRIVEN),
    ];
    if vehicle {
        tabs.insert(0, series("Input speed ω1 (rpm)", p::COMPARE_INPUT));
    }
    if thermal {
        tabs.push(series("Slip ω1 − ω2 (rpm)", p::COMPARE_SLIP));
    }
    let middle = Vertical::new([
        lead,
        Horizontal::new([series("Clutch heat so far (kJ)", p::COMPARE_HEAT), second]).into(),
        Tabs::new(tabs).into(),
    ])
    .with_row_shares([1.1, 1.0, 1.0]);
    let lanes: Vec<rerun::blueprint::ContainerLike> = labels
        .iter()
        .zip(&runs)
        .map(|(label, base)| {
            StateTimelineView::new(format!("{}: states", short_label(label)))
                .with_origin(format!("{base}/{}", p::STATES))
                .into()
        })
        .collect();
    let right = Vertical::new([
        TextDocumentView::new("The runs side by side")
            .with_origin(p::COMPARE_SUMMARY)
            .into(),
        Tabs::new([
            Vertical::new(lanes).with_name("State lanes").into(),
            TextLogView::new("Events of every run")
                .with_origin(p::COMPARE_EVENTS)
                .into(),
        ])
        .into(),
    ])
    .with_row_shares([1.8, 1.0]);
    Blueprint::new(
        Horizontal::new([left.into(), middle.into(), right.into()])
            .with_column_shares([0.8, 1.7, 1.2]),
    )
    .with_auto_views(false)
    .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
    .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
    .with_time_panel(compact_time_panel())
}
