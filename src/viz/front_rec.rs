//! The recording of a design search (`optimize --save`): every evaluated design in objective
//! space and in parameter space (faint; infeasible ones in vermillion; the front in sky blue;
//! the knee in yellow, labelled), and the hypervolume over evaluations.

use std::path::Path;

use rerun::blueprint::{Horizontal, Spatial2DView, TextDocumentView, TimeSeriesView, Vertical};
use rerun::{Color, Points2D, RecordingStream, TextDocument};

use super::blueprint::static_layout;
use super::output::{save_recording, send_layout};
use super::palette;
use crate::units::fmt_num;

/// What a search recording shows.
#[derive(Debug, Clone)]
pub struct FrontData {
    /// The recording's name.
    pub title: String,
    /// The searched keys.
    pub param_names: Vec<String>,
    /// The objectives' summary paths.
    pub objective_names: Vec<String>,
    /// Every evaluated design's parameters.
    pub designs: Vec<Vec<f64>>,
    /// Every design's reported objectives (NaN where infeasible without a value).
    pub objectives: Vec<Vec<f64>>,
    /// Whether each design is feasible.
    pub feasible: Vec<bool>,
    /// The front's designs, by index.
    pub front: Vec<usize>,
    /// The knee design.
    pub knee: Option<usize>,
    /// (evaluations so far, hypervolume share) after each generation.
    pub hypervolume: Vec<(usize, f64)>,
}

/// The drawing of a scatter, width × height in its own units: the objectives and the
/// parameters fill a panel about as tall as wide.
const PLOT: [f32; 2] = [100.0, 70.0];
/// The convergence curve's drawing: its panel is three times as wide as tall, and a drawing of
/// that shape fills it, so the tick labels (a fixed size on screen) stay clear of each other.
const CURVE: [f32; 2] = [180.0, 55.0];

/// A scatter of (x, y) points into a `size` (width × height) drawing under `base`, with axes
/// and tick labels.
#[allow(clippy::too_many_arguments)]
fn scatter(
    rec: &RecordingStream,
    base: &str,
    points: &[[f64; 2]],
    names: [&str; 2],
    groups: &[(&str, Vec<usize>, Color, f32)],
    label: Option<(usize, String)>,
    clip: bool,
    [w, h]: [f32; 2],
) -> anyhow::Result<()> {
    let finite: Vec<&[f64; 2]> = points
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect();
    // The axes run from the lowest value to the 90th percentile (or the front's largest, if
    // more): a few far designs would otherwise squeeze the front into a corner. Designs
    // beyond are left out of the view (the document says so).
    let front_hi = |k: usize| {
        groups
            .iter()
            .filter(|g| g.0 == "front")
            .flat_map(|g| g.1.iter())
            .map(|&i| points[i][k])
            .filter(|v| v.is_finite())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let lo = [0, 1].map(|k| finite.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min));
    let hi = [0, 1].map(|k| {
        let v: Vec<f64> = finite.iter().map(|p| p[k]).collect();
        crate::optimize::quantile(&v, if clip { 0.9 } else { 1.0 }).max(front_hi(k))
    });
    let inside = |p: &[f64; 2]| {
        p[0].is_finite()
            && p[1].is_finite()
            && p[0] <= hi[0] + 1e-12 * hi[0].abs()
            && p[1] <= hi[1] + 1e-12 * hi[1].abs()
    };
    let span = [0, 1].map(|k| (hi[k] - lo[k]).max(hi[k].abs().max(1.0) * 1e-9));
    let at = |p: &[f64; 2]| {
        [
            ((p[0] - lo[0]) / span[0]) as f32 * w,
            (1.0 - (p[1] - lo[1]) / span[1]) as f32 * h,
        ]
    };
    for (name, idx, color, radius) in groups {
        let pts: Vec<[f32; 2]> = idx
            .iter()
            .map(|&i| points[i])
            .filter(|p| inside(p))
            .map(|p| at(&p))
            .collect();
        rec.log_static(
            format!("{base}/{name}").as_str(),
            &Points2D::new(pts)
                .with_radii([*radius])
                .with_colors([*color]),
        )?;
    }
    // The knee as a yellow dot; its values are in the document (a label here would sit on
    // the axes when the knee is at a corner).
    if let Some((i, _)) = label
        && inside(&points[i])
    {
        rec.log_static(
            format!("{base}/knee").as_str(),
            &Points2D::new([at(&points[i])])
                .with_radii([1.6])
                .with_colors([Color::from(palette::LOAD)]),
        )?;
    }
    let mut axes = vec![vec![[0.0, h], [w, h]], vec![[0.0, 0.0], [0.0, h]]];
    let (mut pos, mut labels) = (Vec::new(), Vec::new());
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let x = f as f32 * w;
        axes.push(vec![[x, h], [x, h + 1.5]]);
        pos.push([x, h + 4.0]);
        labels.push(fmt_num(round3(lo[0] + span[0] * f)));
        let y = (1.0 - f) as f32 * h;
        axes.push(vec![[0.0, y], [-1.5, y]]);
        pos.push([-9.0, y]);
        labels.push(fmt_num(round3(lo[1] + span[1] * f)));
    }
    pos.push([w / 2.0, h + 9.0]);
    labels.push(format!("{} →", names[0]));
    // The y axis's name well above its top tick, whose label sits level with the axis's end.
    pos.push([0.0, -8.0]);
    labels.push(format!("↑ {}", names[1]));
    super::output::Axes2D {
        lines: axes,
        pos,
        labels,
    }
    .log(
        rec,
        base,
        (Color::from(palette::GREY), 0.12),
        Color::from(palette::GREY),
    )
}

/// A value to three significant figures, for tick labels.
fn round3(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let e = 10f64.powi(2 - v.abs().log10().floor() as i32);
    (v * e).round() / e
}

/// Writes the search recording to `path` (complete or absent).
///
/// `knee_run`, when given, logs the knee design's own run under [`KNEE_PREFIX`] (its plots and
/// 3D clutch, as `run --save` draws them), and the layout shows it beside the front.
pub fn save(path: &Path, data: &FrontData, knee_run: Option<&LogKnee>) -> anyhow::Result<()> {
    save_recording(path, &data.title, |rec| {
        let knee = knee_run.map(|log| log(rec)).transpose()?;
        log_all(rec, data, knee)
    })
}

/// Logs the knee design's run into a recording and says what the layout needs of it.
pub type LogKnee<'a> = dyn Fn(&RecordingStream) -> anyhow::Result<KneeRun> + 'a;

/// What the layout needs of the knee's logged run: its length and its plots' value ranges.
#[derive(Debug, Clone)]
pub struct KneeRun {
    /// The run's end, s.
    pub end_time: f64,
    /// Its plots' data ranges (for the axes and the legends' room).
    pub y_ranges: Vec<super::output::PlotRange>,
}

/// Where the knee design's run lives in a search recording.
pub const KNEE_PREFIX: &str = "runs/knee";

fn log_all(rec: &RecordingStream, d: &FrontData, knee_run: Option<KneeRun>) -> anyhow::Result<()> {
    let n = d.designs.len();
    let on_front: Vec<bool> = (0..n).map(|i| d.front.contains(&i)).collect();
    let rest: Vec<usize> = (0..n).filter(|&i| d.feasible[i] && !on_front[i]).collect();
    let infeasible: Vec<usize> = (0..n).filter(|&i| !d.feasible[i]).collect();
    let faint = Color::from_unmultiplied_rgba(190, 190, 190, 110);
    let groups = [
        ("evaluated", rest, faint, 0.6),
        ("infeasible", infeasible, Color::from(palette::CLUTCH), 0.6),
        ("front", d.front.clone(), Color::from(palette::INPUT), 1.0),
    ];
    let (knee_label, knee_text) = knee_texts(d);
    let mut views = Vec::new();
    if d.objective_names.len() >= 2 {
        let pts: Vec<[f64; 2]> = d.objectives.iter().map(|o| [o[0], o[1]]).collect();
        scatter(
            rec,
            "search/objectives",
            &pts,
            [&d.objective_names[0], &d.objective_names[1]],
            &groups,
            knee_label.clone(),
            true,
            PLOT,
        )?;
        views.push(
            Spatial2DView::new("Objectives: front blue, knee yellow, others grey")
                .with_origin("search/objectives")
                .into(),
        );
    }
    if d.param_names.len() >= 2 {
        let pts: Vec<[f64; 2]> = d.designs.iter().map(|x| [x[0], x[1]]).collect();
        scatter(
            rec,
            "search/parameters",
            &pts,
            [&d.param_names[0], &d.param_names[1]],
            &groups,
            knee_label,
            true,
            PLOT,
        )?;
        views.push(
            Spatial2DView::new("Parameters: infeasible vermillion")
                .with_origin("search/parameters")
                .into(),
        );
    }
    // The convergence curve as a drawing (hypervolume over evaluations): on a timeline of its
    // own it would vanish whenever the knee's run owns the time panel.
    let curve: Vec<[f64; 2]> = d
        .hypervolume
        .iter()
        .map(|&(n, hv)| [n as f64, hv])
        .collect();
    if !curve.is_empty() {
        scatter(
            rec,
            "search/hypervolume",
            &curve,
            ["evaluations", "hypervolume (share of the box)"],
            &[(
                "front",
                (0..curve.len()).collect(),
                Color::from(palette::CLUTCH),
                0.8,
            )],
            None,
            false,
            CURVE,
        )?;
    }
    log_about(rec, d, &knee_text)?;
    let side = Vertical::new([
        TextDocumentView::new("The search")
            .with_origin("search/about")
            .into(),
        Spatial2DView::new("Hypervolume over evaluations (convergence)")
            .with_origin("search/hypervolume")
            .into(),
    ]);
    views.push(side.into());
    let Some(knee_run) = knee_run else {
        return send_layout(rec, static_layout(Horizontal::new(views)));
    };
    send_knee_layout(rec, d, views, knee_run)
}

/// The knee's label on the plots (its parameters, short) and its sentence in the text
/// (parameters → objectives).
fn knee_texts(d: &FrontData) -> (Option<(usize, String)>, String) {
    let knee_label = d.knee.map(|k| {
        let text = d
            .param_names
            .iter()
            .zip(&d.designs[k])
            .map(|(p, v)| {
                format!(
                    "{} {}",
                    p.rsplit('.').next().unwrap_or(p),
                    fmt_num(round3(*v))
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
        (k, format!("knee: {text}"))
    });
    let knee_text = d.knee.map_or("none (no feasible design)".to_string(), |k| {
        let show = |names: &[String], values: &[f64]| {
            names
                .iter()
                .zip(values)
                .map(|(p, v)| format!("{p} = {}", fmt_num(round3(*v))))
                .collect::<Vec<_>>()
                .join(", ")
        };
        format!(
            "{} → {}",
            show(&d.param_names, &d.designs[k]),
            show(&d.objective_names, &d.objectives[k])
        )
    });
    (knee_label, knee_text)
}

/// The text panel: what was searched, how many designs, the knee.
fn log_about(rec: &RecordingStream, d: &FrontData, knee_text: &str) -> anyhow::Result<()> {
    let n = d.designs.len();
    rec.log_static(
        "search/about",
        &TextDocument::from_markdown(format!(
            "## {}\n\n{} designs evaluated, {} infeasible; the front holds {}.\n\n**Knee** (yellow): {}\n\n\
             Objectives: {}. Parameters: {}. The plots show values up to the 90th percentile (or \
             the front's largest). The hypervolume is the share of the box from the best to 10 % \
             past the worst feasible objectives that the front dominates, all in the final box.\n",
            d.title,
            n,
            d.feasible.iter().filter(|f| !**f).count(),
            d.front.len(),
            knee_text,
            d.objective_names.join(", "),
            d.param_names.join(", ")
        )),
    )?;
    Ok(())
}

/// The layout with the knee's own ride below the search views.
fn send_knee_layout(
    rec: &RecordingStream,
    d: &FrontData,
    views: Vec<rerun::blueprint::ContainerLike>,
    knee_run: KneeRun,
) -> anyhow::Result<()> {
    // The knee's own ride below the search: its vehicle (or input) speed, temperatures, 3D.
    let at = |leaf: &str| format!("{KNEE_PREFIX}/{leaf}");
    let lead = if d.objective_names.iter().any(|p| p.starts_with("cycle.")) {
        super::paths::PLOT_VEHICLE
    } else {
        super::paths::PLOT_SPEED
    };
    let knee = Horizontal::new([
        rerun::blueprint::Spatial3DView::new("The knee design's clutch")
            .with_origin(at("world").as_str())
            .into(),
        TimeSeriesView::new("The knee design's run")
            .with_origin(at(lead).as_str())
            .into(),
        TimeSeriesView::new("Its temperatures (°C)")
            .with_origin(at(super::paths::PLOT_TEMPERATURE).as_str())
            .into(),
    ]);
    let bp = static_layout(
        Vertical::new([Horizontal::new(views).into(), knee.into()]).with_row_shares([1.4, 1.0]),
    )
    .with_time_panel(
        rerun::blueprint::TimePanel::new()
            .with_state(rerun::blueprint::components::PanelState::Collapsed)
            .with_timeline(super::paths::TIMELINE_TIME)
            .with_play_state(rerun::blueprint::components::PlayState::Paused),
    );
    super::output::send_layout_with(
        rec,
        bp,
        &super::output::LayoutProps {
            time_range: (0.0, knee_run.end_time),
            y_ranges: knee_run.y_ranges,
            // The markers' key is in the run layout's title; here the lead plot shows only
            // the trace and the vehicle, so no legend is needed on it.
            no_legend: vec![at(lead)],
        },
    )
}
