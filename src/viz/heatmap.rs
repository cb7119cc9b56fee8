//! The engagement-probability heatmap of a trained network over (preload, mass), with its
//! decision boundary, labelled axes, a colour legend and the simulated designs as dots.

use rerun::{Color, Image, LineStrips2D, Points2D, RecordingStream, Transform3D};

use super::palette;
use crate::design::DesignPoint;
use crate::physics::Configuration;
use crate::scene::Scenario;
use crate::study;
use crate::surrogate::Model;
use crate::sweep::{Boundary, CsvLine, Edge};
use crate::units::fmt_num;

/// A probability grid: `res_p` preloads × `res_m` masses, row-major by mass (lowest first).
#[derive(Debug, Clone)]
pub struct ProbabilityGrid {
    /// Preload range, N.
    pub preload: (f64, f64),
    /// Mass range, kg.
    pub mass: (f64, f64),
    /// Geometry scale of the grid.
    pub geo_scale: f64,
    /// Cells along preload.
    pub res_p: usize,
    /// Cells along mass.
    pub res_m: usize,
    /// Probabilities, `p[j * res_p + i]` at preload cell i and mass cell j.
    pub p: Vec<f64>,
}

impl ProbabilityGrid {
    /// Cell-centre preload of column i, N.
    pub fn preload_at(&self, i: usize) -> f64 {
        self.preload.0 + (self.preload.1 - self.preload.0) * (i as f64 + 0.5) / self.res_p as f64
    }

    /// Cell-centre mass of row j, kg.
    pub fn mass_at(&self, j: usize) -> f64 {
        self.mass.0 + (self.mass.1 - self.mass.0) * (j as f64 + 0.5) / self.res_m as f64
    }

    /// Predicts the whole grid in one batch.
    pub fn predict(
        model: &Model,
        preload: (f64, f64),
        mass: (f64, f64),
        geo_scale: f64,
        res: usize,
    ) -> Self {
        let mut g = ProbabilityGrid {
            preload,
            mass,
            geo_scale,
            res_p: res,
            res_m: res,
            p: Vec::new(),
        };
        let designs: Vec<[f64; 3]> = (0..res)
            .flat_map(|j| (0..res).map(move |i| (i, j)))
            .map(|(i, j)| [g.preload_at(i), g.mass_at(j), geo_scale])
            .collect();
        g.p = model.predict_many(&designs);
        g
    }

    /// Image x (right) and y (down) of a design, in cells.
    pub fn to_image(&self, preload: f64, mass: f64) -> [f32; 2] {
        let x = (preload - self.preload.0) / (self.preload.1 - self.preload.0) * self.res_p as f64;
        let y = (1.0 - (mass - self.mass.0) / (self.mass.1 - self.mass.0)) * self.res_m as f64;
        [x as f32, y as f32]
    }

    /// Segments of the p = 0.5 contour (marching squares on cell centres), image coordinates.
    pub fn boundary(&self) -> Vec<[[f32; 2]; 2]> {
        let (w, h) = (self.res_p, self.res_m);
        let v = |i: usize, j: usize| self.p[j * w + i] - 0.5;
        let pt = |i: f64, j: f64| [(i + 0.5) as f32, (h as f64 - j - 0.5) as f32];
        let mut segs = Vec::new();
        for j in 0..h.saturating_sub(1) {
            for i in 0..w.saturating_sub(1) {
                let c = [v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)];
                let corners = [
                    (i as f64, j as f64),
                    ((i + 1) as f64, j as f64),
                    ((i + 1) as f64, (j + 1) as f64),
                    (i as f64, (j + 1) as f64),
                ];
                let mut cross = Vec::new();
                for e in 0..4 {
                    let (a, b) = (c[e], c[(e + 1) % 4]);
                    if (a < 0.0) != (b < 0.0) {
                        let t = a / (a - b);
                        let (pa, pb) = (corners[e], corners[(e + 1) % 4]);
                        cross.push(pt(pa.0 + (pb.0 - pa.0) * t, pa.1 + (pb.1 - pa.1) * t));
                    }
                }
                if cross.len() >= 2 {
                    segs.push([cross[0], cross[1]]);
                }
                if cross.len() == 4 {
                    segs.push([cross[2], cross[3]]);
                }
            }
        }
        segs
    }
}

/// Probability colours: white (0) through light blue to dark blue (1), the paper's shading of
/// the predicted engagement region.
pub fn probability_color(p: f64) -> [u8; 3] {
    let p = p.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64, t: f64| (a + (b - a) * t).round() as u8;
    if p < 0.5 {
        let t = p / 0.5;
        [
            lerp(245.0, 150.0, t),
            lerp(245.0, 190.0, t),
            lerp(245.0, 230.0, t),
        ]
    } else {
        let t = (p - 0.5) / 0.5;
        [
            lerp(150.0, 20.0, t),
            lerp(190.0, 60.0, t),
            lerp(230.0, 140.0, t),
        ]
    }
}

/// A simulated design to show on the map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dot {
    /// The design.
    pub point: DesignPoint,
    /// Whether simulation says it engages.
    pub engaged: bool,
    /// The network's probability for it.
    pub probability: f64,
}

/// Logs the heatmap under `base`: image, boundary, axes, legend, dots and an optional marked
/// design (the scene's own).
pub fn log_heatmap(
    rec: &RecordingStream,
    base: &str,
    grid: &ProbabilityGrid,
    dots: &[Dot],
    marked: Option<(f64, f64, String)>,
) -> anyhow::Result<()> {
    let (w, h) = (grid.res_p, grid.res_m);
    let mut rgb = Vec::with_capacity(w * h * 3);
    for row in 0..h {
        let j = h - 1 - row;
        for i in 0..w {
            rgb.extend_from_slice(&probability_color(grid.p[j * w + i]));
        }
    }
    rec.log_static(
        format!("{base}/probability").as_str(),
        &Image::from_rgb24(rgb, [w as u32, h as u32]),
    )?;
    let segs: Vec<Vec<[f32; 2]>> = grid.boundary().into_iter().map(|s| s.to_vec()).collect();
    rec.log_static(
        format!("{base}/decision_boundary").as_str(),
        &LineStrips2D::new(segs)
            .with_colors([palette::NETWORK_BOUNDARY])
            .with_radii([0.9 * w as f32 / 200.0]),
    )?;
    log_axes(rec, base, grid)?;
    log_legend(rec, base, w as f32, h as f32)?;
    log_dots(rec, base, grid, dots)?;
    let r = 0.6 * w as f32 / 200.0;
    if let Some((pre, m, label)) = marked {
        rec.log_static(
            format!("{base}/this_design").as_str(),
            &Points2D::new([grid.to_image(pre, m)])
                .with_radii([3.0 * r])
                .with_colors([Color::from_rgb(255, 200, 0)])
                .with_labels([label]),
        )?;
    }
    Ok(())
}

/// The map's axes: ticks as line strips, values and names as labels.
fn log_axes(rec: &RecordingStream, base: &str, grid: &ProbabilityGrid) -> anyhow::Result<()> {
    let (w, h) = (grid.res_p, grid.res_m);
    let (wf, hf) = (w as f32, h as f32);
    let tick = 0.02 * wf;
    let mut lines = vec![vec![[0.0, hf], [wf, hf]], vec![[0.0, 0.0], [0.0, hf]]];
    let mut pos = Vec::new();
    let mut labels = Vec::new();
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let pre = grid.preload.0 + (grid.preload.1 - grid.preload.0) * f;
        let x = (f * w as f64) as f32;
        lines.push(vec![[x, hf], [x, hf + tick]]);
        pos.push([x, hf + 3.0 * tick]);
        labels.push(format!("{pre:.0} N"));
        let m = grid.mass.0 + (grid.mass.1 - grid.mass.0) * f;
        let y = ((1.0 - f) * h as f64) as f32;
        lines.push(vec![[0.0, y], [-tick, y]]);
        pos.push([-5.0 * tick, y]);
        labels.push(format!("{m:.3} kg"));
    }
    // Axis titles clear of the tick labels: below the preload ticks, above the mass ticks.
    pos.push([wf / 2.0, hf + 8.0 * tick]);
    labels.push(format!(
        "spring preload F_pre (nominal, N) at geometry scale {}",
        fmt_num(grid.geo_scale)
    ));
    pos.push([-5.0 * tick, -6.0 * tick]);
    labels.push("shoe mass m (kg)".into());
    super::output::Axes2D { lines, pos, labels }.log(
        rec,
        base,
        (Color::from_rgb(200, 200, 200), 0.15 * wf / 200.0),
        Color::from_rgb(220, 220, 220),
    )
}

/// The colour legend: a horizontal bar under the axis title, 0 at the left, 1 at the right.
fn log_legend(rec: &RecordingStream, base: &str, wf: f32, hf: f32) -> anyhow::Result<()> {
    let tick = 0.02 * wf;
    let bar_w = 64usize;
    let bar_rows = 8usize;
    let mut bar = Vec::with_capacity(bar_w * 3 * bar_rows);
    for _ in 0..bar_rows {
        for col in 0..bar_w {
            bar.extend_from_slice(&probability_color(col as f64 / (bar_w - 1) as f64));
        }
    }
    let legend = format!("{base}/legend");
    let scale = 0.5 * wf / bar_w as f32;
    let (lx, ly) = (0.25 * wf, hf + 14.0 * tick);
    rec.log_static(
        legend.as_str(),
        &Transform3D::from_translation([lx, ly, 0.0]).with_scale(scale),
    )?;
    rec.log_static(
        format!("{legend}/bar").as_str(),
        &Image::from_rgb24(bar, [bar_w as u32, bar_rows as u32]),
    )?;
    let bw = bar_w as f32;
    rec.log_static(
        format!("{legend}/labels").as_str(),
        // Three labels under the bar, one bar-width apart; the view's title is the caption.
        &Points2D::new([
            [0.0f32, bar_rows as f32 + 6.0],
            [bw / 2.0, bar_rows as f32 + 6.0],
            [bw, bar_rows as f32 + 6.0],
        ])
        .with_radii([0.01])
        .with_labels(["p = 0", "p = 0.5", "p = 1"]),
    )?;
    Ok(())
}

/// The simulated designs: black engaged, white failed, red rings where the network is wrong.
/// A kind of simulated design on the map: its entity, which dots, their radius and colour.
type DotGroup = (&'static str, fn(&Dot) -> bool, f32, Color);

fn log_dots(
    rec: &RecordingStream,
    base: &str,
    grid: &ProbabilityGrid,
    dots: &[Dot],
) -> anyhow::Result<()> {
    let wf = grid.res_p as f32;
    let r = 0.6 * wf / 200.0;
    let wrong = |d: &Dot| (d.probability >= 0.5) != d.engaged;
    let groups: [DotGroup; 3] = [
        ("engaged", |d| d.engaged, r, Color::from_rgb(0, 0, 0)),
        (
            "not_engaged",
            |d| !d.engaged,
            r,
            Color::from_rgb(255, 255, 255),
        ),
        (
            "misclassified",
            wrong,
            2.5 * r,
            Color::from_unmultiplied_rgba(255, 0, 0, 160),
        ),
    ];
    for (leaf, keep, radius, colour) in groups {
        rec.log_static(
            format!("{base}/simulated/{leaf}").as_str(),
            &Points2D::new(
                dots.iter()
                    .filter(|d| keep(d))
                    .map(|d| grid.to_image(d.point.preload, d.point.mass)),
            )
            .with_radii([radius])
            .with_colors([colour]),
        )?;
    }
    Ok(())
}

/// The simulated boundary over the map's mass range (40 masses, to a quarter of a cell).
pub fn simulated_boundary(
    scene: &Scenario,
    config: Configuration,
    grid: &ProbabilityGrid,
) -> anyhow::Result<Boundary> {
    let tol = 0.25 * (grid.preload.1 - grid.preload.0) / grid.res_p as f64;
    Ok(Boundary::compute(
        scene,
        config,
        grid.geo_scale,
        (grid.mass, 40),
        grid.preload,
        tol,
    )?)
}

/// How the simulated boundary is drawn on a map.
pub trait BoundaryOnMap {
    /// For each cell of the map, laid out like `grid.p`, whether the network's class
    /// (p ≥ 0.5) differs from simulation's.
    fn disagreeing_cells(&self, grid: &ProbabilityGrid) -> Vec<bool>;
    /// Logs the boundary as a line and the disagreeing cells shaded, under `base`.
    fn log(
        &self,
        rec: &RecordingStream,
        base: &str,
        grid: &ProbabilityGrid,
        disagreeing: &[bool],
    ) -> anyhow::Result<()>;
}

impl BoundaryOnMap for Boundary {
    fn disagreeing_cells(&self, grid: &ProbabilityGrid) -> Vec<bool> {
        (0..grid.res_m)
            .flat_map(|j| (0..grid.res_p).map(move |i| (i, j)))
            .map(|(i, j)| {
                let net = grid.p[j * grid.res_p + i] >= 0.5;
                net != self.locks_up(grid.preload_at(i), grid.mass_at(j))
            })
            .collect()
    }

    fn log(
        &self,
        rec: &RecordingStream,
        base: &str,
        grid: &ProbabilityGrid,
        disagreeing: &[bool],
    ) -> anyhow::Result<()> {
        let line: Vec<[f32; 2]> = self
            .masses
            .iter()
            .zip(&self.edges)
            .filter_map(|(&m, e)| match e {
                Edge::At(f) => Some(grid.to_image(*f, m)),
                _ => None,
            })
            .collect();
        // Dashed, so it reads apart from the network's solid line by shape, not only by colour.
        let dash = 4.0 * grid.res_p as f32 / 200.0;
        rec.log_static(
            format!("{base}/simulated_boundary").as_str(),
            &LineStrips2D::new(dashes(&line, dash))
                .with_colors([palette::SIMULATED_BOUNDARY])
                .with_radii([0.9 * grid.res_p as f32 / 200.0]),
        )?;
        let (w, h) = (grid.res_p, grid.res_m);
        let mut rgba = Vec::with_capacity(w * h * 4);
        for row in 0..h {
            let j = h - 1 - row;
            for i in 0..w {
                rgba.extend_from_slice(if disagreeing[j * w + i] {
                    &[230, 0, 200, 150]
                } else {
                    &[0, 0, 0, 0]
                });
            }
        }
        rec.log_static(
            format!("{base}/disagreement").as_str(),
            &Image::from_rgba32(rgba, [w as u32, h as u32]).with_draw_order(1.0),
        )?;
        Ok(())
    }
}

/// A polyline cut into dashes `len` long with gaps as long, measured along the line.
pub fn dashes(line: &[[f32; 2]], len: f32) -> Vec<Vec<[f32; 2]>> {
    let mut out = Vec::new();
    let mut current: Vec<[f32; 2]> = Vec::new();
    // Distance along the line, modulo one dash and one gap.
    let mut phase = 0.0f32;
    for w in line.windows(2) {
        let (a, b) = (w[0], w[1]);
        let seg = (b[0] - a[0]).hypot(b[1] - a[1]);
        let mut t = 0.0f32;
        while t < seg {
            let on = phase < len;
            let step = if on { len - phase } else { 2.0 * len - phase }.min(seg - t);
            let at = |u: f32| {
                [
                    a[0] + (b[0] - a[0]) * u / seg,
                    a[1] + (b[1] - a[1]) * u / seg,
                ]
            };
            if on {
                if current.is_empty() {
                    current.push(at(t));
                }
                current.push(at(t + step));
            }
            t += step;
            phase += step;
            if phase >= len && on {
                out.push(std::mem::take(&mut current));
            }
            if phase >= 2.0 * len {
                phase = 0.0;
            }
        }
    }
    if current.len() > 1 {
        out.push(current);
    }
    out.retain(|d| d.len() > 1);
    out
}

/// The share of the map's cells that are set in `cells`.
pub fn share(cells: &[bool]) -> f64 {
    cells.iter().filter(|&&c| c).count() as f64 / cells.len() as f64
}

/// The designs of one configuration at one scale of a sweep, with the network's probabilities.
pub fn sweep_dots(model: &Model, lines: &[CsvLine], config: Configuration, scale: f64) -> Vec<Dot> {
    let rows: Vec<&CsvLine> = lines
        .iter()
        .filter(|l| l.point.on_slice(config, scale))
        .collect();
    let points: Vec<DesignPoint> = rows.iter().map(|l| l.point).collect();
    let p = model.predict_designs(&points);
    rows.iter()
        .zip(p)
        .map(|(l, p)| Dot {
            point: l.point,
            engaged: l.engaged,
            probability: p,
        })
        .collect()
}

/// The shipped network's engagement map for the scene's configuration, with the scene's design
/// marked, when the scene belongs to the source's study (the networks know nothing else).
/// Returns, when it was logged, the share of the map where the network disagrees with
/// simulation.
pub fn log_engagement_map(
    rec: &RecordingStream,
    scenario: &Scenario,
) -> anyhow::Result<Option<f64>> {
    if !study::contains(&scenario.system)? {
        return Ok(None);
    }
    let design = scenario.design();
    let model = study::shipped_model(design.config)?;
    let grid = ProbabilityGrid::predict(
        &model,
        study::PRELOAD_RANGE_N,
        study::MASS_RANGE_KG,
        design.scale,
        200,
    );
    let dots = sweep_dots(&model, &study::source_grid()?, design.config, design.scale);
    let prob = model.predict_designs(&[design])[0];
    // A short label that does not cover the map; the numbers are in the run summary.
    let label = format!("this scene (p = {prob:.2})");
    log_heatmap(
        rec,
        super::paths::HEATMAP,
        &grid,
        &dots,
        Some((design.preload, design.mass, label)),
    )?;
    let boundary = simulated_boundary(scenario, design.config, &grid)?;
    let disagreeing = boundary.disagreeing_cells(&grid);
    boundary.log(rec, super::paths::HEATMAP, &grid, &disagreeing)?;
    Ok(Some(share(&disagreeing)))
}
