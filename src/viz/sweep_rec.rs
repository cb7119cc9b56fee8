//! The recording of a sweep: for each configuration a 3D surface of full-engagement speed over
//! (preload, mass), 2D maps of contact and full-engagement speed, engaged and failed designs
//! marked, and the raw numbers as columns.

use std::path::Path;

use crate::design::DesignPoint;
use rerun::blueprint::{Horizontal, Spatial2DView, Spatial3DView, TextDocumentView, Vertical};
use rerun::{
    Color, Image, LineStrips3D, Mesh3D, Points2D, Points3D, RecordingStream, TextDocument,
};

use super::blueprint::static_layout;
use super::output::{save_recording, send_layout};
use crate::physics::Configuration;
use crate::sweep::SweepRow;
use crate::units::fmt_num;
use crate::units::rad_s_to_rpm;

/// A perceptually uniform colour ramp that colour-blind readers can follow (viridis: dark
/// violet → blue → green → yellow), t in [0, 1].
pub fn ramp(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 6] = [
        [68.0, 1.0, 84.0],
        [65.0, 68.0, 135.0],
        [42.0, 120.0, 142.0],
        [34.0, 168.0, 132.0],
        [122.0, 209.0, 81.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    } * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    std::array::from_fn(|k| (STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f).round() as u8)
}

/// The (preload, mass) grid of one configuration at one geometry scale.
struct Surface {
    preloads: Vec<f64>,
    masses: Vec<f64>,
    /// Full-engagement rpm per (preload i, mass j), NaN where the design does not engage.
    full: Vec<f64>,
    contact: Vec<f64>,
    /// The drum's peak temperature, °C, NaN without thermal nodes.
    drum_peak: Vec<f64>,
}

fn unique(v: Vec<f64>) -> Vec<f64> {
    crate::sweep::unique(&v)
}

/// A design on a map with its speeds, rpm (NaN where unknown or never reached).
struct GridCell {
    point: DesignPoint,
    full_rpm: f64,
    contact_rpm: f64,
    drum_peak_c: f64,
}

fn surface_of(cells: &[GridCell]) -> Option<Surface> {
    if cells.is_empty() {
        return None;
    }
    let preloads = unique(cells.iter().map(|c| c.point.preload).collect());
    let masses = unique(cells.iter().map(|c| c.point.mass).collect());
    let (np, nm) = (preloads.len(), masses.len());
    let mut full = vec![f64::NAN; np * nm];
    let mut contact = vec![f64::NAN; np * nm];
    let mut drum_peak = vec![f64::NAN; np * nm];
    for c in cells {
        let i = preloads.iter().position(|p| *p == c.point.preload)?;
        let j = masses.iter().position(|x| *x == c.point.mass)?;
        full[i * nm + j] = c.full_rpm;
        contact[i * nm + j] = c.contact_rpm;
        drum_peak[i * nm + j] = c.drum_peak_c;
    }
    Some(Surface {
        preloads,
        masses,
        full,
        contact,
        drum_peak,
    })
}

fn surface(rows: &[SweepRow], config: Configuration, scale: f64) -> Option<Surface> {
    let cells: Vec<GridCell> = rows
        .iter()
        .filter(|r| r.point.on_slice(config, scale))
        .map(|r| GridCell {
            point: r.point,
            full_rpm: r.full_engagement.map_or(f64::NAN, |(_, w)| rad_s_to_rpm(w)),
            contact_rpm: rad_s_to_rpm(r.contact_speed),
            drum_peak_c: r.thermal.map_or(f64::NAN, |t| t.drum_peak_c),
        })
        .collect();
    surface_of(&cells)
}

/// The full-engagement speed map of one configuration and scale of a sweep CSV, as in a sweep
/// recording (black where the design does not engage).
pub fn log_csv_speed_map(
    rec: &RecordingStream,
    path: &str,
    lines: &[crate::sweep::CsvLine],
    config: Configuration,
    scale: f64,
) -> anyhow::Result<()> {
    let cells: Vec<GridCell> = lines
        .iter()
        .filter(|l| l.point.on_slice(config, scale))
        .map(|l| GridCell {
            point: l.point,
            full_rpm: l.full_engagement_rpm.unwrap_or(f64::NAN),
            contact_rpm: f64::NAN,
            drum_peak_c: f64::NAN,
        })
        .collect();
    let Some(s) = surface_of(&cells) else {
        return Ok(());
    };
    let speeds = s.full.iter().copied().filter(|v| !v.is_nan());
    let range = speeds.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    log_map(
        rec,
        path,
        &s,
        &s.full,
        if range.0.is_finite() {
            range
        } else {
            (0.0, 1.0)
        },
        "rpm",
    )
}

const SIDE: f64 = 100.0;
const HEIGHT: f64 = 60.0;

fn log_surface(
    rec: &RecordingStream,
    base: &str,
    s: &Surface,
    range: (f64, f64),
) -> anyhow::Result<()> {
    let (np, nm) = (s.preloads.len(), s.masses.len());
    let x = |i: usize| {
        if np > 1 {
            SIDE * i as f64 / (np - 1) as f64
        } else {
            0.0
        }
    };
    let y = |j: usize| {
        if nm > 1 {
            SIDE * j as f64 / (nm - 1) as f64
        } else {
            0.0
        }
    };
    // Height spans the engaged speed range, so the surface's shape is visible; the floor (z = 0)
    // is the lowest full-engagement speed and holds the designs that never engage.
    let z = |rpm: f64| HEIGHT * (rpm - range.0) / (range.1 - range.0).max(1e-9);
    let norm = |rpm: f64| (rpm - range.0) / (range.1 - range.0).max(1e-9);
    let mut pos = Vec::new();
    let mut colors = Vec::new();
    for i in 0..np {
        for j in 0..nm {
            let v = s.full[i * nm + j];
            pos.push([
                x(i) as f32,
                y(j) as f32,
                if v.is_nan() { 0.0 } else { z(v) as f32 },
            ]);
            colors.push(if v.is_nan() {
                Color::from_rgb(90, 90, 90)
            } else {
                Color::from(ramp(norm(v)))
            });
        }
    }
    let idx = |i: usize, j: usize| (i * nm + j) as u32;
    let mut tri = Vec::new();
    for i in 0..np.saturating_sub(1) {
        for j in 0..nm.saturating_sub(1) {
            let ok = [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]
                .iter()
                .all(|&(a, b)| !s.full[a * nm + b].is_nan());
            if ok {
                tri.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
                tri.push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
            }
        }
    }
    rec.log_static(
        format!("{base}/surface").as_str(),
        &Mesh3D::new(pos.clone())
            .with_triangle_indices(tri)
            .with_vertex_colors(colors),
    )?;
    let (eng, fail): (Vec<usize>, Vec<usize>) = (0..np * nm).partition(|&k| !s.full[k].is_nan());
    rec.log_static(
        format!("{base}/engaged").as_str(),
        &Points3D::new(eng.iter().map(|&k| pos[k]))
            .with_radii([0.5])
            .with_colors([Color::from_rgb(10, 10, 10)]),
    )?;
    rec.log_static(
        format!("{base}/not_engaged").as_str(),
        &Points3D::new(fail.iter().map(|&k| pos[k]))
            .with_radii([0.7])
            .with_colors([Color::from_rgb(255, 255, 255)]),
    )?;
    // Axes with tick labels.
    let axes = vec![
        vec![[0.0f32, 0.0, 0.0], [SIDE as f32, 0.0, 0.0]],
        vec![[0.0f32, 0.0, 0.0], [0.0, SIDE as f32, 0.0]],
        vec![[0.0f32, 0.0, 0.0], [0.0, 0.0, HEIGHT as f32]],
    ];
    rec.log_static(
        format!("{base}/axes").as_str(),
        &LineStrips3D::new(axes)
            .with_radii([0.3])
            .with_colors([Color::from_rgb(200, 200, 200)]),
    )?;
    let mut tick_pos = Vec::new();
    let mut tick_lab = Vec::new();
    for &i in &[0, np / 2, np - 1] {
        tick_pos.push([x(i) as f32, -8.0, 0.0]);
        tick_lab.push(format!("{:.1} N", s.preloads[i]));
    }
    for &j in &[0, nm / 2, nm - 1] {
        tick_pos.push([-10.0, y(j) as f32, 0.0]);
        tick_lab.push(format!("{:.3} kg", s.masses[j]));
    }
    for k in 0..=4 {
        let rpm = range.0 + (range.1 - range.0) * k as f64 / 4.0;
        tick_pos.push([-6.0, -6.0, z(rpm) as f32]);
        tick_lab.push(format!("{rpm:.0} rpm"));
    }
    tick_pos.push([SIDE as f32 / 2.0, -18.0, 0.0]);
    tick_lab.push("spring preload F_pre".into());
    tick_pos.push([-22.0, SIDE as f32 / 2.0, 0.0]);
    tick_lab.push("shoe mass m".into());
    rec.log_static(
        format!("{base}/ticks").as_str(),
        &Points3D::new(tick_pos)
            .with_radii([0.2])
            .with_labels(tick_lab)
            .with_colors([Color::from_rgb(220, 220, 220)]),
    )?;
    Ok(())
}

/// An image of values over the grid: preload to the right, mass upward; NaN cells black.
fn log_map(
    rec: &RecordingStream,
    path: &str,
    s: &Surface,
    values: &[f64],
    range: (f64, f64),
    unit: &str,
) -> anyhow::Result<()> {
    let (np, nm) = (s.preloads.len(), s.masses.len());
    let mut rgb = Vec::with_capacity(np * nm * 3);
    for row in 0..nm {
        let j = nm - 1 - row;
        for i in 0..np {
            let v = values[i * nm + j];
            let c = if v.is_nan() {
                [0, 0, 0]
            } else {
                ramp((v - range.0) / (range.1 - range.0).max(1e-9))
            };
            rgb.extend_from_slice(&c);
        }
    }
    rec.log_static(
        format!("{path}/image").as_str(),
        &Image::from_rgb24(rgb, [np as u32, nm as u32]),
    )?;
    let fail: Vec<usize> = (0..np * nm).filter(|&k| s.full[k].is_nan()).collect();
    let center = |k: usize| [(k / nm) as f32 + 0.5, (nm - 1 - k % nm) as f32 + 0.5];
    // The colour marks an engaged design; a white dot on a black cell one that never locks up.
    rec.log_static(
        format!("{path}/not_engaged").as_str(),
        &Points2D::new(fail.iter().map(|&k| center(k)))
            .with_radii([0.18])
            .with_colors([Color::from_rgb(255, 255, 255)]),
    )?;
    // Offsets in fractions of the map's size, so that labels clear each other whatever the
    // grid (the view scales the map to fit).
    let (w, h) = (np as f32, nm as f32);
    let mut pos = Vec::new();
    let mut lab = Vec::new();
    for &i in &[0, np / 2, np - 1] {
        pos.push([i as f32 + 0.5, h * 1.07]);
        lab.push(format!("{:.1} N", s.preloads[i]));
    }
    for &j in &[0, nm / 2, nm - 1] {
        pos.push([-0.09 * w, (nm - 1 - j) as f32 + 0.5]);
        lab.push(format!("{:.3} kg", s.masses[j]));
    }
    pos.push([w / 2.0, h * 1.2]);
    lab.push("spring preload F_pre (nominal, N) →".into());
    rec.log_static(
        format!("{path}/axes").as_str(),
        &Points2D::new(pos).with_radii([0.05]).with_labels(lab),
    )?;
    // A colour bar under the map, as wide as the map, with its scale.
    colour_bar(
        rec,
        &format!("{path}/colour_bar"),
        [0.0, h * 1.32],
        [w, 0.06 * h],
        range,
        unit,
    )
}

/// A horizontal colour bar of [`ramp`] at `origin` (its top-left corner), `width` × `height`,
/// with the low, middle and high values of `range` under it.
pub fn colour_bar(
    rec: &RecordingStream,
    path: &str,
    origin: [f32; 2],
    [width, height]: [f32; 2],
    (lo, hi): (f64, f64),
    unit: &str,
) -> anyhow::Result<()> {
    const PIXELS: usize = 64;
    const ROWS: usize = 4;
    let mut rgb = Vec::with_capacity(PIXELS * ROWS * 3);
    for _ in 0..ROWS {
        for col in 0..PIXELS {
            rgb.extend_from_slice(&ramp(col as f64 / (PIXELS - 1) as f64));
        }
    }
    // Image pixels are drawing units: scale the 64 × 4 pixel bar to width × height.
    let sx = width / PIXELS as f32;
    let sy = height / ROWS as f32;
    rec.log_static(
        path,
        &rerun::Transform3D::from_translation([origin[0], origin[1], 0.0])
            .with_scale([sx, sy, 1.0]),
    )?;
    rec.log_static(
        format!("{path}/bar").as_str(),
        &Image::from_rgb24(rgb, [PIXELS as u32, ROWS as u32]),
    )?;
    // The value labels a bar's height and a half under it.
    let below = 2.5 * ROWS as f32;
    let (mid, pw) = (0.5 * (lo + hi), PIXELS as f32);
    rec.log_static(
        format!("{path}/labels").as_str(),
        &Points2D::new([[0.0, below], [pw / 2.0, below], [pw, below]])
            .with_radii([0.01])
            .with_labels([
                format!("{lo:.0} {unit}"),
                format!("{mid:.0} {unit}"),
                format!("{hi:.0} {unit}"),
            ]),
    )?;
    Ok(())
}

/// An axis as a person reads it: `22.5…675 N (30 values)`, or its one value.
fn span(v: &[f64], unit: &str) -> String {
    match v {
        [] => String::new(),
        [one] => format!("{}{unit}", fmt_num(*one)),
        [lo, .., hi] => format!(
            "{}…{}{unit} ({} values)",
            fmt_num(*lo),
            fmt_num(*hi),
            v.len()
        ),
    }
}

/// Writes the sweep recording to `path` (complete or absent). With swept scene `keys`, the
/// maps show the designs at the keys' first values, and the heading says so.
pub fn save(path: &Path, title: &str, keys: &[String], rows: &[SweepRow]) -> anyhow::Result<()> {
    let (rows, note) = match rows.first() {
        Some(first) if !keys.is_empty() => {
            let on: Vec<SweepRow> = rows
                .iter()
                .filter(|r| r.values == first.values)
                .cloned()
                .collect();
            let at: Vec<String> = keys
                .iter()
                .enumerate()
                .map(|(i, k)| {
                    let all = unique(rows.iter().map(|r| r.values[i]).collect());
                    match all.as_slice() {
                        [lo, .., hi] => format!(
                            "{k} = {} (the first of {} values, {}…{})",
                            fmt_num(first.values[i]),
                            all.len(),
                            fmt_num(*lo),
                            fmt_num(*hi)
                        ),
                        _ => format!("{k} = {}", fmt_num(first.values[i])),
                    }
                })
                .collect();
            (
                on,
                format!(
                    " The maps are at {}; the CSV holds every value.",
                    at.join(", ")
                ),
            )
        }
        _ => (rows.to_vec(), String::new()),
    };
    save_recording(path, &format!("sweep: {title}"), |rec| {
        log_all(rec, title, &rows, &note)
    })
}

fn log_all(
    rec: &RecordingStream,
    title: &str,
    rows: &[SweepRow],
    note: &str,
) -> anyhow::Result<()> {
    let full: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.full_engagement.map(|(_, w)| rad_s_to_rpm(w)))
        .collect();
    let lo = full.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = full.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let range = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let contact: Vec<f64> = rows.iter().map(|r| rad_s_to_rpm(r.contact_speed)).collect();
    let crange = (
        contact.iter().copied().fold(f64::INFINITY, f64::min),
        contact.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let peaks: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.thermal.map(|t| t.drum_peak_c))
        .collect();
    let temperature_range = (!peaks.is_empty()).then(|| {
        (
            peaks.iter().copied().fold(f64::INFINITY, f64::min),
            peaks.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    });
    let scales = unique(rows.iter().map(|r| r.point.scale).collect());
    let scale = scales
        .iter()
        .copied()
        .min_by(|a, b| (a - 1.0).abs().total_cmp(&(b - 1.0).abs()))
        .unwrap_or(1.0);
    let configs: Vec<Configuration> = Configuration::ALL
        .into_iter()
        .filter(|c| rows.iter().any(|r| r.point.config == *c))
        .collect();
    let mut columns = Vec::new();
    for &config in &configs {
        let Some(s) = surface(rows, config, scale) else {
            continue;
        };
        columns.push(config_tabs(
            rec,
            config,
            &s,
            range,
            crange,
            temperature_range,
        )?);
    }
    let engaged = full.len();
    let preloads = unique(rows.iter().map(|r| r.point.preload).collect());
    let masses = unique(rows.iter().map(|r| r.point.mass).collect());
    let names: Vec<String> = configs.iter().map(|c| c.to_string()).collect();
    // The scene's title names its own configuration; the heading names the swept ones.
    let title = Configuration::ALL.iter().fold(title.to_string(), |t, c| {
        t.replace(&format!(", Configuration {c}"), "")
    });
    rec.log_static(
        "sweep/about",
        &TextDocument::from_markdown(format!(
            "## Sweep of {title}: configuration{} {}, preload {} × shoe mass {}{}\n\n\
             {} designs, {engaged} lock up within the operating range. One tab set per configuration: \
             full-engagement speed, the source's Figures 6 and 7 as lines, the same in 3D, contact speed{}. \
             Maps at geometry scale {}; the speed colours span {:.0}…{:.0} rpm, shared by the configurations.{note} \
             Black cells: no lock-up before the end of the operating range.\n",
            if names.len() > 1 { "s" } else { "" },
            names.join(" and "),
            span(&preloads, " N"),
            span(&masses, " kg"),
            if scales.len() > 1 {
                format!(", geo_scale {}", span(&scales, ""))
            } else {
                String::new()
            },
            rows.len(),
            if temperature_range.is_some() {
                ", drum peak temperature"
            } else {
                ""
            },
            fmt_num(scale),
            range.0,
            range.1,
        )),
    )?;
    send_layout(
        rec,
        static_layout(
            Vertical::new([
                TextDocumentView::new("What was swept")
                    .with_origin("sweep/about")
                    .into(),
                Horizontal::new(columns).into(),
            ])
            .with_row_shares([1.3, 6.0]),
        ),
    )
}

/// One configuration's tab set, the full-engagement map in front: the source's Figures 6 and
/// 7 as lines, the map in 3D, the contact speed and (with thermal nodes) the drum peak
/// temperature. The colour ranges are shared by the configurations.
fn config_tabs(
    rec: &RecordingStream,
    config: Configuration,
    s: &Surface,
    range: (f64, f64),
    crange: (f64, f64),
    temperature_range: Option<(f64, f64)>,
) -> anyhow::Result<rerun::blueprint::ContainerLike> {
    let mut tabs: Vec<rerun::blueprint::ContainerLike> = Vec::new();
    let fmap = format!("sweep/{config}/full_engagement_map");
    log_map(rec, &fmap, s, &s.full, range, "rpm")?;
    tabs.push(
        Spatial2DView::new(format!("{config}: full-engagement speed (rpm)"))
            .with_origin(fmap.as_str())
            .into(),
    );
    // The source's Figures 6 and 7 as lines: lock-up speed over preload, one line per mass.
    let lines = format!("sweep/{config}/lockup_lines");
    log_lockup_lines(rec, &lines, s, range)?;
    tabs.push(
        Spatial2DView::new(format!(
            "{config}: lock-up speed over preload, a line per shoe mass ({} to {} kg, blue to yellow)",
            s.masses.first().copied().unwrap_or_default(),
            s.masses.last().copied().unwrap_or_default()
        ))
        .with_origin(lines.as_str())
        .into(),
    );
    let base = format!("sweep/{config}/surface3d");
    rec.log_static(base.as_str(), &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    log_surface(rec, &base, s, range)?;
    tabs.push(
        Spatial3DView::new(format!("{config}: full-engagement speed in 3D"))
            .with_origin(base.as_str())
            .into(),
    );
    let cmap = format!("sweep/{config}/contact_speed_map");
    log_map(rec, &cmap, s, &s.contact, crange, "rpm")?;
    tabs.push(
        Spatial2DView::new(format!("{config}: contact speed (rpm)"))
            .with_origin(cmap.as_str())
            .into(),
    );
    if let Some(trange) = temperature_range {
        let tmap = format!("sweep/{config}/drum_peak_temperature_map");
        log_map(rec, &tmap, s, &s.drum_peak, trange, "°C")?;
        tabs.push(
            Spatial2DView::new(format!("{config}: drum peak temperature (°C)"))
                .with_origin(tmap.as_str())
                .into(),
        );
    }
    Ok(rerun::blueprint::Tabs::new(tabs).into())
}

/// Lock-up speed over preload, one line per shoe mass (a gap where a design does not lock up),
/// with axes, in a 200 × 100 drawing.
fn log_lockup_lines(
    rec: &RecordingStream,
    base: &str,
    s: &Surface,
    (lo, hi): (f64, f64),
) -> anyhow::Result<()> {
    // The x axis spans the preloads at which some design locks up (the whole sweep when none
    // does), so a sweep in which few designs lock up still fills the view.
    let nm = s.masses.len();
    let locking: Vec<f64> = s
        .preloads
        .iter()
        .enumerate()
        .filter(|(i, _)| (0..nm).any(|j| !s.full[i * nm + j].is_nan()))
        .map(|(_, &p)| p)
        .collect();
    let span = if locking.len() > 1 {
        &locking
    } else {
        &s.preloads
    };
    let (p0, p1) = (
        span.first().copied().unwrap_or(0.0),
        span.last().copied().unwrap_or(1.0),
    );
    let (w, h) = (200.0f32, 100.0f32);
    let x = |p: f64| ((p - p0) / (p1 - p0).max(1e-12)) as f32 * w;
    let y = |rpm: f64| (1.0 - (rpm - lo) / (hi - lo).max(1e-12)) as f32 * h;
    let mut strips = Vec::new();
    let mut colors = Vec::new();
    for (j, _) in s.masses.iter().enumerate() {
        let shade = if nm > 1 {
            j as f64 / (nm - 1) as f64
        } else {
            1.0
        };
        // The ramp's blue-to-yellow part: every line stands out on the viewer's dark ground.
        let color = rerun::Color::from(ramp(0.3 + 0.7 * shade));
        // Split the line where designs stop locking up.
        let mut current = Vec::new();
        for (i, &p) in s.preloads.iter().enumerate() {
            let rpm = s.full[i * nm + j];
            if rpm.is_nan() {
                if current.len() > 1 {
                    strips.push(std::mem::take(&mut current));
                    colors.push(color);
                }
                current.clear();
            } else {
                current.push([x(p), y(rpm)]);
            }
        }
        if current.len() > 1 {
            strips.push(current);
            colors.push(color);
        }
    }
    rec.log_static(
        format!("{base}/lines").as_str(),
        &rerun::LineStrips2D::new(strips)
            .with_colors(colors)
            .with_radii([0.7]),
    )?;
    let tick = 2.0f32;
    let mut axes = vec![vec![[0.0, h], [w, h]], vec![[0.0, 0.0], [0.0, h]]];
    let mut pos = Vec::new();
    let mut labels = Vec::new();
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let xp = f as f32 * w;
        axes.push(vec![[xp, h], [xp, h + tick]]);
        pos.push([xp, h + 4.0 * tick]);
        labels.push(format!("{:.0} N", p0 + (p1 - p0) * f));
        let yp = (1.0 - f) as f32 * h;
        axes.push(vec![[0.0, yp], [-tick, yp]]);
        pos.push([-9.0 * tick, yp]);
        labels.push(format!("{:.0} rpm", lo + (hi - lo) * f));
    }
    pos.push([w / 2.0, h + 10.0 * tick]);
    labels.push("spring preload F_pre (nominal, N)".into());
    rec.log_static(
        format!("{base}/axes").as_str(),
        &rerun::LineStrips2D::new(axes)
            .with_colors([rerun::Color::from_rgb(200, 200, 200)])
            .with_radii([0.15]),
    )?;
    rec.log_static(
        format!("{base}/axes/labels").as_str(),
        &rerun::Points2D::new(pos)
            .with_radii([0.01])
            .with_labels(labels)
            .with_colors([rerun::Color::from_rgb(220, 220, 220)]),
    )?;
    Ok(())
}
