//! The logger: turns frames and events into a Rerun recording. It owns the `RecordingStream`'s
//! clock: only it sets time, from the `t` and `index` each frame carries.

//!
//! What it draws lives by kind: the time series ([`super::series`], one table), the 3D clutch
//! (`clutch3d.rs`), the gearbox schematic (`gearbox_view.rs`) and the solver trace
//! (`solver_view.rs`); this module holds the state lanes, events and documents.

use anyhow::Context as _;
use rerun::{
    Color, RecordingStream, Scalars, SeriesPoints, StateChange, StateConfiguration, TextDocument,
    TextLog,
};

use super::geometry::ClutchDrawing;
use super::palette;
use super::paths as p;
use super::series::{SeriesBuffer, SeriesContext, When};
use crate::physics::Configuration;
use crate::sim::{ClutchPhase, Event, EventKind, Frame, Gear, RiderState, SimMessage};
use crate::units::rad_s_to_rpm;

/// What the logger needs to know beyond the frames: plain data from the scenario.
#[derive(Debug, Clone)]
pub struct RecordingPlan {
    /// Scene title.
    pub title: String,
    /// The scene file text and any `--set` overrides, shown as a document.
    pub scene_text: String,
    /// Clutch drawing.
    pub drawing: ClutchDrawing,
    /// Configuration (where the shoes sit).
    pub config: Configuration,
    /// Swing exaggeration of the 3D view.
    pub swing_exaggeration: f64,
    /// Centrifugal force at contact speed, N: the reference length of force arrows.
    pub force_reference: f64,
    /// Peak pressure that maps to the top of the pressure colours, Pa.
    pub pressure_reference: f64,
    /// n1 and n2, for the schematic's labels.
    pub ratios: (f64, f64),
    /// Draw the clutch in the carrier's frame (true) or the ground frame.
    pub carrier_frame: bool,
    /// A drive cycle: also plot the trace, the rider and the speed error.
    pub cycle: bool,
    /// The thermal nodes' ambient and rated lining temperature, °C, when the run has them:
    /// plot the temperatures and colour the 3D drum and linings by them.
    pub thermal: Option<(f64, f64)>,
    /// Where this run's entities go: empty for a run alone, `runs/<label>` in a comparison.
    pub prefix: String,
    /// In a comparison: this run's label, colour and place in the overlay plots under
    /// `compare/`.
    pub compare: Option<(String, rerun::Rgba32, usize)>,
    /// The vehicle's speed per rad/s of the driven shaft, r_r/n2 (m), on a vehicle scene.
    pub speed_per_driven: Option<f64>,
}

/// The marker series of one kind of event on a plot: `<plot>/events/<kind>`.
fn event_path(plot: &str, kind: EventKind) -> String {
    format!("{plot}/events/{}", kind.name())
}

/// `path` under `prefix`: `runs/A/plots/...` for prefix `runs/A`, `path` itself for none.
pub fn prefixed(prefix: &str, path: &str) -> String {
    if prefix.is_empty() {
        path.to_string()
    } else {
        format!("{prefix}/{path}")
    }
}

/// Logs a run into a recording stream.
pub struct Logger {
    pub(super) rec: RecordingStream,
    pub(super) plan: RecordingPlan,
    series: SeriesBuffer,
    last_states: Option<(Gear, ClutchPhase, bool)>,
    last_rider: Option<RiderState>,
    /// The drum's and the linings' last logged colours.
    pub(super) last_heat_colors: Option<(Color, Color)>,
    /// The temperatures last written on the 3D labels, whole °C.
    pub(super) last_heat_labels: Option<(i64, i64)>,
    /// Entries of the solver trace logged so far (the `solver_step` timeline).
    pub(super) solver_steps: i64,
    /// The event kinds already marked on the lead plot (their styles logged).
    marked: Vec<EventKind>,
    /// The 3D clutch's rows not yet sent: plain frames, and the frames that show an event.
    pub(super) clutch_rows: super::clutch3d::ClutchRows,
    pub(super) event_rows: super::clutch3d::ClutchRows,
    /// When the oldest row not yet sent (plots and 3D) was buffered.
    pending_since: Option<std::time::Instant>,
}

/// Rows sent per flush of the plots and the 3D clutch.
const FLUSH_ROWS: usize = 2048;

/// The longest a buffered row waits before it is sent, so that a viewer watching a live run
/// sees each frame within a tenth of a second (a paced run also sends what it has before each
/// wait, so a slow-motion run shows each frame as it comes).
const FLUSH_AFTER: std::time::Duration = std::time::Duration::from_millis(100);

impl Logger {
    /// `path` under this run's prefix (`runs/<label>/` in a comparison, nothing alone).
    pub(super) fn at(&self, path: &str) -> String {
        prefixed(&self.plan.prefix, path)
    }

    /// Logs the static parts (geometry, series styles, state lanes, scene text).
    pub fn new(rec: RecordingStream, plan: RecordingPlan) -> anyhow::Result<Self> {
        let at = |x: &str| prefixed(&plan.prefix, x);
        let series = SeriesBuffer::new(
            &rec,
            &plan.prefix,
            |when| match when {
                When::Always => true,
                When::Cycle => plan.cycle,
                When::Thermal => plan.thermal.is_some(),
                When::Vehicle => plan.speed_per_driven.is_some(),
            },
            plan.compare.as_ref().map(|(l, c, k)| (l.as_str(), *c, *k)),
            SeriesContext {
                second_ratio: plan.ratios.1,
                lining_max_c: plan.thermal.map_or(f64::NAN, |(_, max)| max),
                speed_per_driven: plan.speed_per_driven.unwrap_or(f64::NAN),
            },
        )?;
        Self::log_state_lanes(&rec, &plan)?;
        rec.log_static(
            at(p::SCENE_DOC),
            &TextDocument::from_markdown(format!(
                "# Scene: {}\n\n```toml\n{}\n```\n",
                plan.title, plan.scene_text
            )),
        )?;
        let logger = Logger {
            rec,
            plan,
            series,
            last_states: None,
            last_rider: None,
            last_heat_colors: None,
            last_heat_labels: None,
            solver_steps: 0,
            marked: Vec::new(),
            clutch_rows: Default::default(),
            event_rows: Default::default(),
            pending_since: None,
        };
        logger.log_static_clutch()?;
        logger.log_gearbox(Gear::Rest, ClutchPhase::Open, true)?;
        Ok(logger)
    }

    /// The state lanes' values and colours.
    fn log_state_lanes(rec: &RecordingStream, plan: &RecordingPlan) -> anyhow::Result<()> {
        let at = |x: &str| prefixed(&plan.prefix, x);
        rec.log_static(
            at(p::STATE_GEAR),
            &StateConfiguration::new()
                .with_values(Gear::ALL.map(Gear::label))
                .with_colors([
                    palette::GREY,
                    palette::INPUT,
                    palette::SLIPPING,
                    palette::LOCKED,
                ]),
        )?;
        rec.log_static(
            at(p::STATE_CLUTCH),
            &StateConfiguration::new()
                .with_values(ClutchPhase::ALL.map(ClutchPhase::label))
                .with_colors([
                    palette::GREY,
                    palette::SWINGING,
                    palette::SLIPPING,
                    palette::LOCKED,
                ]),
        )?;
        rec.log_static(
            at(p::STATE_OWC),
            &StateConfiguration::new()
                .with_values([owc_label(true), owc_label(false)])
                .with_colors([palette::OWC, palette::GREY]),
        )?;
        if plan.cycle {
            rec.log_static(
                at(p::STATE_RIDER),
                &StateConfiguration::new()
                    .with_values(RiderState::ALL.map(RiderState::label))
                    .with_colors([
                        palette::INPUT,
                        palette::LOCKED,
                        palette::CLUTCH,
                        palette::GREY,
                    ]),
            )?;
        }
        Ok(())
    }

    fn set_time(&self, f: &Frame) {
        if self.solver_steps > 0 {
            self.rec.disable_timeline(p::TIMELINE_SOLVER);
        }
        self.rec.set_duration_secs(p::TIMELINE_TIME, f.t);
        self.rec.set_time_sequence(p::TIMELINE_STEP, f.index as i64);
        match f.event {
            Some(e) => self.rec.set_time_sequence(p::TIMELINE_EVENT, e as i64),
            None => self.rec.disable_timeline(p::TIMELINE_EVENT),
        }
    }

    /// Logs one frame.
    pub fn frame(&mut self, f: &Frame) -> anyhow::Result<()> {
        self.set_time(f);
        self.push_clutch(f);
        self.log_heat_colors(f)?;
        self.log_states(f)?;
        self.series.push(f);
        let since = *self
            .pending_since
            .get_or_insert_with(std::time::Instant::now);
        if self.series.pending() >= FLUSH_ROWS || since.elapsed() >= FLUSH_AFTER {
            self.flush_rows()?;
        }
        Ok(())
    }

    /// Sends the buffered rows of the plots and the 3D clutch.
    fn flush_rows(&mut self) -> anyhow::Result<()> {
        self.pending_since = None;
        self.series.flush(&self.rec)?;
        self.flush_clutch()
    }

    /// The state lanes and the gearbox schematic, when a state changes.
    fn log_states(&mut self, f: &Frame) -> anyhow::Result<()> {
        let states = (f.gear, f.clutch, f.owc_locked);
        if self.last_states != Some(states) {
            let rec = &self.rec;
            if self.last_states.map(|s| s.0) != Some(f.gear) {
                rec.log(self.at(p::STATE_GEAR), &StateChange::single(f.gear.label()))?;
            }
            if self.last_states.map(|s| s.1) != Some(f.clutch) {
                rec.log(
                    self.at(p::STATE_CLUTCH),
                    &StateChange::single(f.clutch.label()),
                )?;
            }
            if self.last_states.map(|s| s.2) != Some(f.owc_locked) {
                rec.log(
                    self.at(p::STATE_OWC),
                    &StateChange::single(owc_label(f.owc_locked)),
                )?;
            }
            self.log_gearbox(f.gear, f.clutch, f.owc_locked)?;
            self.last_states = Some(states);
        }
        if let Some(r) = f.rider
            && self.last_rider != Some(r.state)
        {
            self.rec.log(
                self.at(p::STATE_RIDER),
                &StateChange::single(r.state.label()),
            )?;
            self.last_rider = Some(r.state);
        }
        Ok(())
    }

    /// Logs one event: a text line with its numbers and a marker on the speed plot.
    pub fn event(&mut self, e: &Event) -> anyhow::Result<()> {
        if self.solver_steps > 0 {
            self.rec.disable_timeline(p::TIMELINE_SOLVER);
        }
        let rec = &self.rec;
        rec.set_duration_secs(p::TIMELINE_TIME, e.t);
        rec.disable_timeline(p::TIMELINE_STEP);
        rec.set_time_sequence(p::TIMELINE_EVENT, e.index as i64);
        let level = match e.kind {
            EventKind::BreakAway | EventKind::OperatingLimit => rerun::TextLogLevel::WARN,
            _ => rerun::TextLogLevel::INFO,
        };
        rec.log(
            self.at(p::EVENTS),
            &TextLog::new(crate::report::event_line(e)).with_level(level),
        )?;
        if let Some((label, _, _)) = &self.plan.compare {
            rec.log(
                format!("{}/{}", p::COMPARE_EVENTS, super::path_label(label)),
                &TextLog::new(format!("[{label}] {}", crate::report::event_line(e)))
                    .with_level(level),
            )?;
        }
        // A marker on the plot that leads the layout: the vehicle's speed on a drive cycle,
        // the input speed otherwise. Each kind's style is logged when it first happens, so the
        // plot's series are the kinds the run has.
        if let Some(&(kind, color, marker)) =
            palette::EVENT_MARKERS.iter().find(|(k, _, _)| *k == e.kind)
        {
            let (plot, value) = match (self.plan.cycle, self.plan.speed_per_driven) {
                (true, Some(k)) => (
                    p::PLOT_VEHICLE,
                    crate::units::m_s_to_km_h(k * e.driven_speed),
                ),
                _ => (p::PLOT_SPEED, rad_s_to_rpm(e.input_speed)),
            };
            let path = event_path(&self.at(plot), kind);
            if !self.marked.contains(&kind) {
                rec.log_static(
                    path.as_str(),
                    &SeriesPoints::new()
                        .with_names([kind.label()])
                        .with_colors([color])
                        .with_markers([marker])
                        .with_marker_sizes([5.0]),
                )?;
                self.marked.push(kind);
            }
            rec.log(path.as_str(), &Scalars::single(value))?;
        }
        Ok(())
    }

    /// Flushes the plots and logs the run summary.
    /// Returns the stream and each plot's data range (for the layout's value axes).
    pub fn finish(
        mut self,
        report: &crate::report::RunReport,
    ) -> anyhow::Result<(RecordingStream, Vec<super::output::PlotRange>)> {
        self.flush_rows()?;
        // Where the slip reversed at the shoes' release speed, a warning among the events at
        // its time (not an event: no event number), so that the moment is findable.
        for &t in &report.reversals_at_release_s {
            self.rec.set_duration_secs(p::TIMELINE_TIME, t);
            self.rec.disable_timeline(p::TIMELINE_STEP);
            self.rec.disable_timeline(p::TIMELINE_EVENT);
            self.rec.disable_timeline(p::TIMELINE_SOLVER);
            self.rec.log(
                self.at(p::EVENTS),
                &TextLog::new(format!(
                    "t = {t:.4} s: the slip reversed at the shoes' release speed; what follows may be set by rounding, not by the model (see the summary)"
                ))
                .with_level(rerun::TextLogLevel::WARN),
            )?;
        }
        self.rec.log_static(
            self.at(p::SUMMARY_DOC),
            &TextDocument::from_markdown(report.markdown()),
        )?;
        let ranges = self.series.ranges();
        Ok((self.rec, ranges))
    }
}

/// How often a paced logger shows what it has buffered: a 30 Hz display's frame.
const DISPLAY_FRAME: std::time::Duration = std::time::Duration::from_millis(33);

/// Runs the logger on the receiving end of the simulation channel until it closes.
///
/// With `realtime = Some(factor)` each frame waits until `factor` × the wall time since the
/// first frame reaches its simulated time: the bounded channel then holds the simulator back,
/// and what is logged is the same as without pacing, only later.
///
/// The pacing counts from the first frame (so a recording that starts later, `--around`, does
/// not wait first), and stops waiting when `cancel` is set: the logger then returns at once,
/// and the simulator finds the channel closed.
pub fn drain(
    mut logger: Logger,
    rx: crossbeam_channel::Receiver<SimMessage>,
    realtime: Option<f64>,
    cancel: &std::sync::atomic::AtomicBool,
) -> anyhow::Result<Logger> {
    let start = std::time::Instant::now();
    let mut first_t: Option<f64> = None;
    let mut flushed = start;
    for msg in rx {
        match msg {
            SimMessage::Frame(f) => {
                if let Some(factor) = realtime {
                    let t0 = *first_t.get_or_insert(f.t);
                    let due = std::time::Duration::from_secs_f64(((f.t - t0) / factor).max(0.0));
                    // Paced: what is buffered is shown before a wait, not after it, but at
                    // most a display frame's worth at a time. Sent frame by frame the rows
                    // cost about 0.8 ms each (2.3 s on the paper scene's 2850 frames, which
                    // `--realtime 8` should show in 2 s).
                    let wait = due.saturating_sub(start.elapsed());
                    if !wait.is_zero()
                        && (wait >= DISPLAY_FRAME || flushed.elapsed() >= DISPLAY_FRAME)
                    {
                        logger.flush_rows().context("logging a frame")?;
                        flushed = std::time::Instant::now();
                    }
                    while let Some(wait) = due.checked_sub(start.elapsed()) {
                        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
                            // A live viewer keeps what the run had shown before the cancel.
                            logger.flush_rows().context("logging a frame")?;
                            return Ok(logger);
                        }
                        std::thread::sleep(wait.min(std::time::Duration::from_millis(50)));
                    }
                }
                logger.frame(&f).context("logging a frame")?
            }
            SimMessage::Event(e) => logger.event(&e).context("logging an event")?,
            SimMessage::Solver(r) => logger.solver(&r).context("logging the solver trace")?,
        }
    }
    Ok(logger)
}

/// The one-way clutch's state, as its lane shows it.
pub(super) fn owc_label(locked: bool) -> &'static str {
    if locked {
        "locked (1st gear path)"
    } else {
        "free (overrunning)"
    }
}
