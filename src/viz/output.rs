//! Where a recording goes, and the promise that a saved file is complete or absent.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use rerun::RecordingStream;

use crate::atomic;

/// Recording destination chosen on the command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Output {
    /// No recording (headless run).
    None,
    /// Write an `.rrd` file: to a temporary name first, renamed when complete.
    Save(PathBuf),
    /// Spawn a Rerun viewer.
    Spawn,
    /// Stream to a running viewer (default `rerun+http://127.0.0.1:9876/proxy`).
    Connect(Option<String>),
    /// Write the recording to standard output.
    Stdout,
}

/// An open recording.
pub struct Recording {
    /// The stream to log to.
    pub rec: RecordingStream,
    file: Option<(PathBuf, PathBuf)>,
}

impl Recording {
    /// Opens the destination; `None` for [`Output::None`].
    pub fn open(
        app: &'static str,
        name: &str,
        output: &Output,
    ) -> anyhow::Result<Option<Recording>> {
        let builder = rerun::RecordingStreamBuilder::new(app).recording_name(name.to_owned());
        let (rec, file) = match output {
            Output::None => return Ok(None),
            Output::Save(path) => {
                atomic::ensure_folder(path)?;
                let tmp = atomic::partial_path(path);
                let rec = builder.save(&tmp).with_context(|| {
                    format!("cannot write a recording next to {}", path.display())
                })?;
                (rec, Some((tmp, path.clone())))
            }
            Output::Spawn => (
                builder
                    .spawn()
                    .context("cannot spawn a Rerun viewer (is `rerun` on PATH?)")?,
                None,
            ),
            Output::Connect(url) => {
                let url = url
                    .clone()
                    .unwrap_or_else(|| rerun::DEFAULT_CONNECT_URL.to_owned());
                // The SDK retries a missing viewer forever and blocks once its queue is full:
                // find out first, within seconds.
                probe_viewer(&url)?;
                let rec = builder
                    .connect_grpc_opts(url.as_str())
                    .context("cannot connect to a Rerun viewer")?;
                (rec, None)
            }
            Output::Stdout => (
                builder
                    .stdout()
                    .context("cannot write the recording to stdout")?,
                None,
            ),
        };
        Ok(Some(Recording { rec, file }))
    }

    /// Flushes everything and, for a file, renames it to its final name.
    pub fn commit(self) -> anyhow::Result<()> {
        self.rec
            .flush_blocking()
            .context("flushing the recording")?;
        self.rec.disconnect();
        drop(self.rec);
        if let Some((tmp, target)) = &self.file {
            atomic::commit(tmp, target)?;
        }
        Ok(())
    }

    /// Drops the recording; a file being written is deleted.
    pub fn abort(self) {
        self.rec.disconnect();
        drop(self.rec);
        if let Some((tmp, _)) = &self.file {
            atomic::discard(tmp);
        }
    }
}

/// No viewer listens at the address given to `--connect`.
#[derive(Debug, thiserror::Error)]
#[error(
    "no Rerun viewer is listening at {url}: start one with `rerun` (pip install rerun-sdk==0.36.3) and run again, use --spawn to start one, or --save FILE.rrd to write a file"
)]
pub struct NoViewer {
    /// The address.
    pub url: String,
}

/// Checks within 3 s per address that something accepts connections at the viewer's host and
/// port (`rerun+http://HOST:PORT/proxy`).
fn probe_viewer(url: &str) -> anyhow::Result<()> {
    use std::net::ToSocketAddrs as _;
    let rest = url.split_once("://").map_or(url, |(_, rest)| rest);
    let host_port = rest.split('/').next().unwrap_or(rest);
    let addrs: Vec<_> = host_port
        .to_socket_addrs()
        .with_context(|| format!("--connect {url}: cannot resolve {host_port}"))?
        .collect();
    let timeout = std::time::Duration::from_secs(3);
    if addrs
        .iter()
        .any(|a| std::net::TcpStream::connect_timeout(a, timeout).is_ok())
    {
        Ok(())
    } else {
        Err(NoViewer {
            url: url.to_string(),
        }
        .into())
    }
}

/// Writes a recording file with `log` (complete or absent): opens `path` under its temporary
/// name, runs `log`, and renames the file when `log` succeeds or deletes it when it fails.
pub fn save_recording(
    path: &Path,
    name: &str,
    log: impl FnOnce(&RecordingStream) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let recording = Recording::open("clutchsim", name, &Output::Save(path.to_owned()))?
        .context("a file output always opens a recording")?;
    match log(&recording.rec) {
        Ok(()) => recording.commit(),
        Err(e) => {
            recording.abort();
            Err(e)
        }
    }
}

/// Sends `blueprint` as the recording's active and default layout.
pub fn send_layout(
    rec: &RecordingStream,
    blueprint: rerun::blueprint::Blueprint,
) -> anyhow::Result<()> {
    blueprint
        .send(
            rec,
            rerun::blueprint::BlueprintActivation {
                make_active: true,
                make_default: true,
            },
        )
        .context("sending the blueprint")
}

/// What the layout sets on its time-series views beyond what Rerun's Rust blueprint builder
/// can: the time range every plot opens on, and each plot's value range (by its origin).
#[derive(Debug, Clone, Default)]
pub struct LayoutProps {
    /// The time axis of every plot, s.
    pub time_range: (f64, f64),
    /// Value ranges of plots by origin: the data's (min, max) and how many series the legend
    /// lists. The axis opens with room above the data for the legend, which sits at the top
    /// right, clear of every curve.
    pub y_ranges: Vec<PlotRange>,
    /// Plots (by origin) without a legend: their title says what each series is.
    pub no_legend: Vec<String>,
}

/// The data range of one plot.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotRange {
    /// The plot's origin (entity path, without a leading slash).
    pub origin: String,
    /// The smallest value of any of its series.
    pub min: f64,
    /// The largest.
    pub max: f64,
    /// How many series the plot's legend lists.
    pub series: usize,
}

impl PlotRange {
    /// The axis range: the data with 4 % below and, above, a band for the legend's rows
    /// (about 13 % of the data's span a row; 4 % without a legend).
    pub fn axis(&self) -> (f64, f64) {
        let span = (self.max - self.min).max(self.max.abs().max(1.0) * 1e-3);
        let above = match self.series {
            0 => 0.04,
            // A legend row is about a tenth of a short panel's height: room for the rows over
            // the data, so the legend never sits on a line.
            rows => (0.05 + 0.2 * rows as f64).min(1.5),
        };
        (self.min - 0.04 * span, self.max + above * span)
    }
}

/// Sends `blueprint` as the recording's layout with every time-series view's time axis opening
/// on `props.time_range` instead of Rerun's window around the time cursor, its legend at the
/// top right, and its value axis from `props.y_ranges`.
///
/// Rerun 0.36's Rust blueprint builder cannot set a view's properties (`TimeAxis`,
/// `PlotLegend`, `ScalarAxis`: `View::add_property` is crate-private), so the blueprint's
/// messages are captured in memory, the properties are logged for each time-series view into
/// the same blueprint store, and the whole set is sent with
/// [`RecordingStream::send_blueprint`].
pub fn send_layout_with(
    rec: &RecordingStream,
    blueprint: rerun::blueprint::Blueprint,
    props: &LayoutProps,
) -> anyhow::Result<()> {
    use rerun::blueprint::components::{Corner2D, ViewClass, ViewOrigin};
    use rerun::datatypes::{TimeInt, TimeRange, TimeRangeBoundary};
    use rerun::external::re_sdk_types::blueprint::archetypes::{
        PlotLegend, ScalarAxis, TimeAxis, ViewBlueprint,
    };
    use rerun::log::{Chunk, LogMsg};

    let (capture, storage) = rerun::RecordingStreamBuilder::new("clutchsim").memory()?;
    send_layout(&capture, blueprint)?;
    capture
        .flush_blocking()
        .context("capturing the blueprint")?;
    let class = ViewBlueprint::descriptor_class_identifier().component;
    let origin = ViewBlueprint::descriptor_space_origin().component;
    let mut messages = Vec::new();
    let mut activation = None;
    let mut blueprint_id = None;
    let mut series_views: Vec<(String, String)> = Vec::new();
    for msg in storage.take() {
        if !msg.store_id().is_blueprint() {
            continue;
        }
        match &msg {
            LogMsg::BlueprintActivationCommand(cmd) => {
                activation = Some(cmd.clone());
                continue;
            }
            LogMsg::SetStoreInfo(info) => blueprint_id = Some(info.info.store_id.clone()),
            LogMsg::ArrowMsg(_, arrow) => {
                let chunk = Chunk::from_arrow_msg(arrow).context("reading the blueprint")?;
                let is_series = chunk
                    .iter_component::<ViewClass>(class)
                    .any(|item| item.iter().any(|c| c.0.as_str() == "TimeSeries"));
                if is_series {
                    let space = chunk
                        .iter_component::<ViewOrigin>(origin)
                        .flat_map(|item| item.iter().map(|o| o.0.to_string()).collect::<Vec<_>>())
                        .next()
                        .unwrap_or_default();
                    series_views.push((chunk.entity_path().to_string(), space));
                }
            }
        }
        messages.push(msg);
    }
    let (Some(id), Some(activation)) = (blueprint_id, activation) else {
        anyhow::bail!("the blueprint was not captured");
    };
    let (extra, extra_storage) = rerun::RecordingStreamBuilder::new(id.application_id().clone())
        .recording_id(id.recording_id().clone())
        .blueprint()
        .memory()?;
    extra.set_time_sequence("blueprint", 0);
    let ns = |s: f64| TimeInt((s * 1e9).round() as i64);
    let (start, end) = props.time_range;
    let range = TimeRange {
        start: TimeRangeBoundary::Absolute(ns(start)),
        end: TimeRangeBoundary::Absolute(ns(end)),
    };
    for (view, space) in &series_views {
        extra.log(
            format!("{view}/TimeAxis").as_str(),
            &TimeAxis::new().with_view_range(range),
        )?;
        let space = space.trim_start_matches('/');
        let legend = !props.no_legend.iter().any(|o| o == space);
        extra.log(
            format!("{view}/PlotLegend").as_str(),
            &PlotLegend::new()
                .with_corner(Corner2D::RightTop)
                .with_visible(legend),
        )?;
        if let Some(r) = props.y_ranges.iter().find(|r| r.origin == space) {
            let mut r = r.clone();
            if !legend {
                r.series = 0;
            }
            let (lo, hi) = r.axis();
            if lo.is_finite() && hi.is_finite() && hi > lo {
                extra.log(
                    format!("{view}/ScalarAxis").as_str(),
                    &ScalarAxis::new().with_range([lo, hi]),
                )?;
            }
        }
    }
    extra
        .flush_blocking()
        .context("logging the plots' properties")?;
    messages.extend(
        extra_storage
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(..))),
    );
    rec.send_blueprint(messages, activation);
    Ok(())
}

/// Lines and labels of a 2D drawing's axes.
pub struct Axes2D {
    /// Axis and tick lines.
    pub lines: Vec<Vec<[f32; 2]>>,
    /// Where each label sits.
    pub pos: Vec<[f32; 2]>,
    /// Tick values and axis names.
    pub labels: Vec<String>,
}

impl Axes2D {
    /// Logs the lines under `{base}/axes` (`line` colour, `radius` wide) and the labels under
    /// `{base}/axes/labels`.
    pub fn log(
        self,
        rec: &RecordingStream,
        base: &str,
        (line, radius): (rerun::Color, f32),
        label: rerun::Color,
    ) -> anyhow::Result<()> {
        rec.log_static(
            format!("{base}/axes").as_str(),
            &rerun::LineStrips2D::new(self.lines)
                .with_colors([line])
                .with_radii([radius]),
        )?;
        rec.log_static(
            format!("{base}/axes/labels").as_str(),
            &rerun::Points2D::new(self.pos)
                .with_radii([0.01])
                .with_labels(self.labels)
                .with_colors([label]),
        )?;
        Ok(())
    }
}
