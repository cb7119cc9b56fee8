//! `clutchsim run`: simulation thread → bounded channel → logger thread → recording.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Args;

use super::out::outln;
use super::{Interrupted, SetArgs};
use crate::report::{RunReport, plural};
use crate::scene::Scenario;
use crate::sim::EventKind;
use crate::sim::{
    self, Event, FrameSink, NullSink, RunSummary, SimMessage, SinkClosed, StopReason,
};
use crate::units::fmt_num;
use crate::viz::logger::{self, Logger};
use crate::viz::output::{Output, Recording};
use anyhow::Context as _;

/// `clutchsim run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scene file; several go into one recording side by side (each under `runs/<stem>`).
    #[arg(value_name = "SCENE.toml", required = true)]
    pub scenes: Vec<PathBuf>,
    /// Run one scene once per value of a key, all in one recording:
    /// --vary clutch.shoe_mass_kg=0.08,0.1,0.12 or --vary gearbox.configuration=A,B.
    #[arg(long, value_name = "KEY=V1,V2,...")]
    pub vary: Option<String>,
    /// Pace the logger so simulated time runs at FACTOR × wall-clock time (default 1); a
    /// saved file is the same as without pacing.
    #[arg(long, value_name = "FACTOR", num_args = 0..=1, default_missing_value = "1")]
    pub realtime: Option<f64>,
    /// Add the integrator's own steps (accepted and rejected) and each event's root finding
    /// on a `solver_step` timeline, under `solver/`.
    #[arg(long)]
    pub solver_trace: bool,
    /// Record only ±--window seconds around the K-th event of a kind (from 1), at the dense
    /// event rate: --around lock_up:1 or --around "lock-up:2". EVENT is a name or its words:
    /// shoe_contact, upshift_start, lock_up, break_away, downshift, shoe_release,
    /// operating_limit ("end of the operating range"), vehicle_stop, vehicle_start, roll_back,
    /// trace_miss_start ("off the trace"), trace_miss_end ("back on the trace"),
    /// lining_over_temperature, lining_cooled.
    #[arg(long, value_name = "EVENT[:K]")]
    pub around: Option<String>,
    /// Half-width of the --around window, s.
    #[arg(long, value_name = "S", default_value_t = 0.2, requires = "around")]
    pub window: f64,
    /// Write the recording to FILE.rrd (complete or absent).
    #[arg(long, value_name = "FILE.rrd", group = "output")]
    pub save: Option<PathBuf>,
    /// Spawn a Rerun viewer and stream to it.
    #[arg(long, group = "output")]
    pub spawn: bool,
    /// Stream to a running viewer [default: rerun+http://127.0.0.1:9876/proxy].
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "", group = "output")]
    pub connect: Option<String>,
    /// Write the recording to standard output.
    #[arg(long, group = "output")]
    pub stdout: bool,
    /// Write the run summary as JSON to FILE, or `-` for standard output [default: none].
    #[arg(long, value_name = "FILE|-")]
    pub summary_json: Option<PathBuf>,
    /// List every event after the summary (by default a run lists them when there are at most
    /// 20, else their counts).
    #[arg(long)]
    pub events: bool,
    /// Write the run's time series as CSV to FILE (one column per series, display units).
    #[arg(long, value_name = "FILE.csv")]
    pub series_csv: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Scene overrides.
    #[command(flatten)]
    pub set: SetArgs,
}

/// Frames in flight between the threads: enough to ride out a slow log call, small enough that
/// the simulator waits when the logger falls behind (lossless backpressure).
const CHANNEL_CAPACITY: usize = 1024;

/// The channel sink, which also stops the run on Ctrl-C and keeps only what falls inside
/// `--around`'s window.
struct ChannelSink {
    tx: crossbeam_channel::Sender<SimMessage>,
    cancel: Arc<AtomicBool>,
    window: Option<(f64, f64)>,
    /// Frames sent on to the logger.
    kept: u64,
    /// Whether the solver trace is wanted.
    trace: bool,
}

impl ChannelSink {
    fn keeps(&self, t: f64) -> bool {
        self.window.is_none_or(|(a, b)| t >= a && t <= b)
    }
}

impl FrameSink for ChannelSink {
    fn frame(&mut self, frame: &sim::Frame) -> Result<(), SinkClosed> {
        if self.cancel.load(Ordering::Relaxed) {
            return Err(SinkClosed);
        }
        if !self.keeps(frame.t) {
            return Ok(());
        }
        self.kept += 1;
        self.tx.frame(frame)
    }
    fn event(&mut self, event: &Event) -> Result<(), SinkClosed> {
        if !self.keeps(event.t) {
            return Ok(());
        }
        self.tx.event(event)
    }
    fn wants_solver_trace(&self) -> bool {
        self.trace
    }
    fn solver(&mut self, record: &sim::SolverRecord) -> Result<(), SinkClosed> {
        let t = match record {
            sim::SolverRecord::Step { t, .. } | sim::SolverRecord::Root { t, .. } => *t,
        };
        if !self.keeps(t) {
            return Ok(());
        }
        self.tx.solver(record)
    }
}

/// How a recording is made beyond the scene: pacing and the `--around` window.
#[derive(Debug, Clone, Copy, Default)]
pub struct RecordOptions {
    /// Simulated seconds per wall-clock second, if paced.
    pub realtime: Option<f64>,
    /// Only frames and events inside (t0, t1), s.
    pub window: Option<(f64, f64)>,
    /// Log the solver's own steps and root findings.
    pub solver_trace: bool,
}

/// `--around EVENT[:K]`: the window of ±`half` s around the K-th event of that kind (from 1)
/// of a headless run of `scenario`, and the scene with frames at the dense event rate.
fn around(spec: &str, half: f64, scenario: &Scenario) -> anyhow::Result<(Scenario, (f64, f64))> {
    let usage = |m: String| anyhow::Error::from(super::UsageError(m));
    let (name, k) = match spec.split_once(':') {
        Some((n, k)) => (
            n.trim(),
            k.trim()
                .parse::<usize>()
                .ok()
                .filter(|&k| k >= 1)
                .ok_or_else(|| {
                    usage(format!("--around {spec}: K must be a whole number from 1"))
                })?,
        ),
        None => (spec.trim(), 1),
    };
    let kind = EventKind::parse(name).ok_or_else(|| {
        usage(format!(
            "--around {spec}: {name:?} is not an event; allowed {}",
            event_names()
        ))
    })?;
    if !(half.is_finite() && half > 0.0) {
        return Err(usage(format!(
            "--window {}: allowed a half-width above 0 s",
            fmt_num(half)
        )));
    }
    let summary = sim::simulate(&scenario.system, &scenario.sim, &mut NullSink)?;
    let times: Vec<f64> = summary
        .events
        .iter()
        .filter(|e| e.kind == kind)
        .map(|e| e.t)
        .collect();
    let t = *times.get(k - 1).ok_or_else(|| {
        usage(format!(
            "--around {spec}: the run has {} of kind {name}",
            plural(times.len() as u64, "event")
        ))
    })?;
    let mut s = scenario.clone();
    let dense = s.sim.frames.event_rate_hz;
    s.sim.frames.rate_hz = dense;
    s.record.frames.rate_hz = dense;
    Ok((s, ((t - half).max(0.0), t + half)))
}

/// Runs `scenario` headless at its recording's frame rate and writes its time series as CSV
/// (complete or absent).
fn write_series_csv(scenario: &Scenario, path: &std::path::Path) -> anyhow::Result<u64> {
    use crate::viz::series::{SeriesContext, When, series_csv};
    let mut sink = sim::VecSink::default();
    let mut opts = scenario.sim;
    opts.frames = scenario.record.frames;
    sim::simulate(&scenario.system, &opts, &mut sink)?;
    let sys = &scenario.system;
    let ctx = SeriesContext {
        second_ratio: sys.gearbox.second_ratio,
        lining_max_c: sys
            .thermal
            .as_ref()
            .map_or(f64::NAN, |t| crate::physics::k_to_c(t.heat.lining_max)),
        speed_per_driven: sys
            .drive
            .speed_per_driven(sys.gearbox.second_ratio)
            .unwrap_or(f64::NAN),
    };
    let cycle = matches!(sys.drive, crate::physics::Drive::Cycle(_));
    let text = series_csv(&sink.frames, &ctx, |w| match w {
        When::Always => true,
        When::Cycle => cycle,
        When::Thermal => sys.thermal.is_some(),
        When::Vehicle => sys.drive.has_vehicle(),
    });
    crate::atomic::write(path, text.as_bytes())?;
    Ok(sink.frames.len() as u64)
}

/// Every event kind as `name` ("label"), for messages and `--help`.
fn event_names() -> String {
    EventKind::ALL
        .map(|k| format!("{} (\"{}\")", k.name(), k.label()))
        .join(", ")
}

/// The summary JSON of a run.
pub fn summary_json(scenario: &Scenario, s: &RunSummary) -> serde_json::Result<String> {
    RunReport::new(scenario, s).json()
}

fn output_of(args: &RunArgs) -> Output {
    if let Some(p) = &args.save {
        Output::Save(p.clone())
    } else if args.spawn {
        Output::Spawn
    } else if let Some(url) = &args.connect {
        Output::Connect((!url.is_empty()).then(|| url.clone()))
    } else if args.stdout {
        Output::Stdout
    } else {
        Output::None
    }
}

/// One run of a `run` command: its label (the scene's stem, or `key=value` of `--vary`) and
/// its validated scene.
pub struct RunSpec {
    /// How the run is named in legends, logs and entity paths.
    pub label: String,
    /// The scene.
    pub scenario: Scenario,
}

/// The runs a command line asks for: each scene, or one scene once per `--vary` value.
pub fn runs_of(args: &RunArgs) -> anyhow::Result<Vec<RunSpec>> {
    let usage = |m: String| anyhow::Error::from(super::UsageError(m));
    let Some(vary) = &args.vary else {
        let mut runs: Vec<RunSpec> = Vec::new();
        for path in &args.scenes {
            let scenario = args.set.load_warn(path, args.quiet)?;
            let stem = path
                .file_stem()
                .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
            // The same file twice (or two files of one name) get distinct labels.
            // Distinct as entity paths too (`a b` and `a_b` are both `a_b` there).
            let taken = |l: &str, runs: &[RunSpec]| {
                runs.iter()
                    .any(|r| crate::viz::path_label(&r.label) == crate::viz::path_label(l))
            };
            let mut label = stem.clone();
            let mut k = 2;
            while taken(&label, &runs) {
                label = format!("{stem}-{k}");
                k += 1;
            }
            runs.push(RunSpec { label, scenario });
        }
        return Ok(runs);
    };
    if args.scenes.len() != 1 {
        return Err(usage(format!(
            "--vary runs one scene once per value; {} scene files were given",
            args.scenes.len()
        )));
    }
    let (key, values) = vary
        .split_once('=')
        .ok_or_else(|| usage(format!("--vary {vary:?}: expected KEY=V1,V2,...")))?;
    let key = key.trim();
    let values: Vec<&str> = values.split(',').map(str::trim).collect();
    if key.is_empty() || values.iter().any(|v| v.is_empty()) {
        return Err(usage(format!(
            "--vary {vary:?}: expected KEY=V1,V2,... with no empty value"
        )));
    }
    let short = key.rsplit('.').next().unwrap_or(key);
    let mut runs = Vec::new();
    for v in values {
        let mut set = args.set.clone();
        set.set.push(format!("{key}={v}"));
        let scenario = set.load_warn(&args.scenes[0], args.quiet)?;
        let label = format!("{short}={v}");
        if runs
            .iter()
            .any(|r: &RunSpec| crate::viz::path_label(&r.label) == crate::viz::path_label(&label))
        {
            return Err(usage(format!("--vary {vary:?}: {v} is given twice")));
        }
        runs.push(RunSpec { label, scenario });
    }
    Ok(runs)
}

/// The report of each run.
fn reports_of(runs: &[RunSpec], summaries: &[RunSummary]) -> Vec<RunReport> {
    runs.iter()
        .zip(summaries)
        .map(|(r, s)| RunReport::new(&r.scenario, s))
        .collect()
}

/// Each run's report under its label, for the side-by-side table.
fn labelled<'a>(runs: &'a [RunSpec], reports: &'a [RunReport]) -> Vec<(&'a str, &'a RunReport)> {
    runs.iter().map(|r| r.label.as_str()).zip(reports).collect()
}

/// Refuses flag combinations that cannot be what the user meant, before anything runs.
fn refuse_unusable(args: &RunArgs) -> anyhow::Result<()> {
    let json_to_stdout = args
        .summary_json
        .as_ref()
        .is_some_and(|p| p.as_os_str() == "-");
    if args.stdout && json_to_stdout {
        return Err(super::UsageError(
            "--stdout and --summary-json - both want standard output: write the summary to a file"
                .into(),
        )
        .into());
    }
    if let Some(f) = args.realtime
        && !(f.is_finite() && f > 0.0 && f <= 1e6)
    {
        return Err(super::UsageError(format!(
            "--realtime {}: allowed a factor above 0 and at most 1000000",
            fmt_num(f)
        ))
        .into());
    }
    if let Some(p) = &args.save
        && p.extension().is_none_or(|e| !e.eq_ignore_ascii_case("rrd"))
    {
        let csv = p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"));
        return Err(super::UsageError(format!(
            "--save {}: writes a Rerun recording, FILE.rrd{}",
            p.display(),
            if csv {
                format!(
                    "; for the time series as CSV use --series-csv {}",
                    p.display()
                )
            } else {
                String::new()
            }
        ))
        .into());
    }
    if matches!(output_of(args), Output::None) {
        // These shape a recording; without one they would do nothing.
        let shaping = [
            (args.around.is_some(), "--around"),
            (args.realtime.is_some(), "--realtime"),
            (args.solver_trace, "--solver-trace"),
        ];
        if let Some((_, flag)) = shaping.iter().find(|(on, _)| *on) {
            return Err(super::UsageError(format!(
                "{flag} shapes a recording, and none is asked for: add --save FILE.rrd, --spawn, --connect or --stdout"
            ))
            .into());
        }
    }
    Ok(())
}

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    refuse_unusable(args)?;
    let output = output_of(args);
    let mut runs = runs_of(args)?;
    if args.series_csv.is_some() && runs.len() > 1 {
        return Err(super::UsageError(
            "--series-csv writes one run's series: give one scene and no --vary".into(),
        )
        .into());
    }
    let mut opts = RecordOptions {
        realtime: args.realtime,
        window: None,
        solver_trace: args.solver_trace,
    };
    if let Some(spec) = &args.around {
        let [one] = runs.as_mut_slice() else {
            return Err(super::UsageError(
                "--around records one run: give one scene and no --vary".into(),
            )
            .into());
        };
        let (scenario, window) = around(spec, args.window, &one.scenario)?;
        one.scenario = scenario;
        opts.window = Some(window);
    }
    let title = match runs.as_slice() {
        [one] => one.scenario.title(),
        many => format!(
            "compare {}",
            many.iter()
                .map(|r| r.label.as_str())
                .collect::<Vec<_>>()
                .join(" vs ")
        ),
    };
    let summaries: Vec<RunSummary> = match Recording::open("clutchsim", &title, &output)? {
        None => runs
            .iter()
            .map(|r| sim::simulate(&r.scenario.system, &r.scenario.sim, &mut NullSink))
            .collect::<Result<_, _>>()?,
        Some(recording) => match runs.as_slice() {
            [one] => vec![record(
                &one.scenario,
                recording,
                opts,
                &super::cancel::flag(),
            )?],
            many => record_compare(many, recording, opts)?,
        },
    };
    for (r, s) in runs.iter().zip(&summaries) {
        for w in RunReport::new(&r.scenario, s).warnings() {
            eprintln!("warning: {}: {w}", r.label);
        }
    }
    if let Some(path) = &args.series_csv {
        let [one] = runs.as_slice() else {
            unreachable!("checked before the runs")
        };
        let rows = write_series_csv(&one.scenario, path)?;
        if !args.quiet {
            eprintln!("wrote {} ({})", path.display(), plural(rows, "frame"));
        }
    }
    if let Some(path) = &args.summary_json {
        let text = match runs.as_slice() {
            [one] => summary_json(&one.scenario, &summaries[0]),
            many => compare_json(many, &summaries),
        }
        .context("encoding the summary")?;
        if path.as_os_str() == "-" {
            outln!("{text}");
        } else {
            crate::atomic::write(path, format!("{text}\n").as_bytes())?;
        }
    }
    if !args.quiet {
        // The summary is the result: standard output, unless that carries the recording or
        // the JSON.
        let json_to_stdout = args
            .summary_json
            .as_ref()
            .is_some_and(|p| p.as_os_str() == "-");
        let machine_stdout = args.stdout || json_to_stdout;
        let mut text = String::new();
        if let [one] = runs.as_slice() {
            text += &human_summary(&one.scenario, &summaries[0], &output, args.events);
        } else {
            let reports = reports_of(&runs, &summaries);
            let pairs = labelled(&runs, &reports);
            text += &format!(
                "{}\n{}",
                title,
                crate::report::Comparison::of(&pairs).text()
            );
            if args.events {
                for (label, r) in &pairs {
                    text += &format!("\n\n{label}: {}", r.event_lines(true));
                }
            }
            if let Output::Save(path) = &output {
                let frames: u64 = summaries.iter().map(|s| s.frames).sum();
                text += &format!(
                    "\nwrote {} ({} runs, {})",
                    path.display(),
                    runs.len(),
                    plural(frames, "frame")
                );
            }
        }
        if machine_stdout {
            eprintln!("{text}");
        } else {
            outln!("{text}");
        }
    }
    Ok(())
}

/// The summaries of several runs as one JSON array, each object led by its run's label and
/// otherwise in the order of a single run's summary.
fn compare_json(runs: &[RunSpec], summaries: &[RunSummary]) -> serde_json::Result<String> {
    #[derive(serde::Serialize)]
    struct Labelled<'a> {
        label: &'a str,
        #[serde(flatten)]
        report: RunReport,
    }
    let all: Vec<Labelled> = runs
        .iter()
        .zip(summaries)
        .map(|(r, s)| Labelled {
            label: &r.label,
            report: RunReport::new(&r.scenario, s),
        })
        .collect();
    serde_json::to_string_pretty(&all)
}

/// The run's summary for people ([`RunReport::text`]) and the file it wrote.
fn human_summary(
    scenario: &Scenario,
    summary: &RunSummary,
    output: &Output,
    all_events: bool,
) -> String {
    let mut t = RunReport::new(scenario, summary).text(all_events);
    if let Output::Save(path) = output {
        t += &format!(
            "\nwrote {} ({})",
            path.display(),
            plural(summary.frames, "frame")
        );
    }
    t
}

/// Runs the simulation and logger threads for one scene into `rec`, with the logger paced to
/// `realtime` × wall-clock time if given; returns the run's summary and its plots' data ranges
/// once everything is logged.
/// Streams a run of `scenario` into `rec` under `prefix` (its plots, 3D clutch and events, as
/// `run --save` draws them), without a layout: for a recording that shows it among other
/// things (`optimize --save`'s knee).
pub(super) fn stream_under(
    rec: &rerun::RecordingStream,
    scenario: &Scenario,
    prefix: &str,
) -> anyhow::Result<(RunSummary, Vec<crate::viz::output::PlotRange>)> {
    let mut plan = crate::viz::plan_for(scenario);
    plan.prefix = prefix.to_string();
    let cancel = super::cancel::flag();
    stream_run(rec, scenario, plan, &cancel, RecordOptions::default())
}

fn stream_run(
    rec: &rerun::RecordingStream,
    scenario: &Scenario,
    plan: crate::viz::logger::RecordingPlan,
    cancel: &Arc<AtomicBool>,
    opts: RecordOptions,
) -> anyhow::Result<(RunSummary, Vec<crate::viz::output::PlotRange>)> {
    let logger = Logger::new(rec.clone(), plan)?;
    let (tx, rx) = crossbeam_channel::bounded(CHANNEL_CAPACITY);
    let (sim_result, log_result) = std::thread::scope(|s| {
        let log_thread = s.spawn(move || logger::drain(logger, rx, opts.realtime, cancel));
        let mut sink = ChannelSink {
            tx,
            cancel: cancel.clone(),
            window: opts.window,
            kept: 0,
            trace: opts.solver_trace,
        };
        let sim_thread = s.spawn(move || {
            let r = sim::simulate(&scenario.system, &scenario.sim, &mut sink);
            // The frames logged, which --around's window makes fewer than those sampled.
            r.map(|mut summary| {
                summary.frames = sink.kept;
                summary
            })
        });
        let sim_result = sim_thread
            .join()
            .map_err(|_| anyhow::anyhow!("the simulation thread panicked"));
        let log_result = log_thread
            .join()
            .map_err(|_| anyhow::anyhow!("the logger thread panicked"));
        (sim_result, log_result)
    });
    let logger = log_result??;
    let summary = sim_result?.context("simulation failed")?;
    if summary.stop == StopReason::Cancelled {
        return Err(if cancel.load(Ordering::Relaxed) {
            Interrupted.into()
        } else {
            anyhow::anyhow!("the logger stopped before the run ended")
        });
    }
    let (_, ranges) = logger.finish(&RunReport::new(scenario, &summary))?;
    Ok((summary, ranges))
}

/// The end of the time range a comparison opens on, s: the whole of the longest run, or on a
/// launch whose events end early (the scooter engages by 36 s of 100), the last shift event
/// and a fifth more.
fn compare_window(summaries: &[RunSummary]) -> f64 {
    let end = summaries.iter().map(|s| s.end_time).fold(0.0, f64::max);
    if summaries.iter().any(|s| s.cycle.is_some()) {
        return end;
    }
    let last = summaries
        .iter()
        .flat_map(|s| &s.events)
        .filter(|e| !matches!(e.kind, EventKind::OperatingLimit))
        .map(|e| e.t)
        .fold(0.0, f64::max);
    if last > 0.0 {
        (last * 1.2).min(end)
    } else {
        end
    }
}

/// Commits `recording` if `outcome` is a result and Ctrl-C did not come; else deletes it.
fn complete<T>(
    recording: Recording,
    cancel: &AtomicBool,
    outcome: anyhow::Result<T>,
) -> anyhow::Result<T> {
    match outcome {
        Ok(v) => {
            if cancel.load(Ordering::Relaxed) {
                recording.abort();
                return Err(Interrupted.into());
            }
            recording.commit()?;
            Ok(v)
        }
        Err(e) => {
            recording.abort();
            Err(e)
        }
    }
}

/// Runs the simulation and logger threads and completes the recording.
///
/// `cancel` is the Ctrl-C flag ([`super::cancel::flag`], taken once by the caller, so a Ctrl-C
/// that comes before the run starts is not lost).
pub(super) fn record(
    scenario: &Scenario,
    recording: Recording,
    opts: RecordOptions,
    cancel: &Arc<AtomicBool>,
) -> anyhow::Result<RunSummary> {
    let plan = crate::viz::plan_for(scenario);
    let plan_thermal = plan.thermal;
    let outcome = (|| -> anyhow::Result<RunSummary> {
        let rec = &recording.rec;
        let (summary, y_ranges) = stream_run(rec, scenario, plan, cancel, opts)?;
        crate::viz::log_wear_profile(rec, "", scenario, &summary)?;
        let heatmap = crate::viz::heatmap::log_engagement_map(rec, scenario)?;
        let selection = opts
            .window
            .or_else(|| crate::viz::default_selection(&summary));
        let range = opts.window.unwrap_or((0.0, summary.end_time));
        // Every plot opens on the whole run (not Rerun's window around the cursor at 0).
        crate::viz::output::send_layout_with(
            rec,
            crate::viz::blueprint::run_blueprint(
                selection,
                heatmap,
                scenario.record.swing_exaggeration,
                scenario.record.carrier_frame,
                summary.cycle.is_some(),
                plan_thermal,
                opts.solver_trace,
            ),
            &crate::viz::output::LayoutProps {
                time_range: range,
                y_ranges,
                // The lead plot's events are keyed in its title.
                no_legend: vec![
                    if summary.cycle.is_some() {
                        crate::viz::paths::PLOT_VEHICLE
                    } else {
                        crate::viz::paths::PLOT_SPEED
                    }
                    .to_string(),
                ],
            },
        )?;
        Ok(summary)
    })();
    complete(recording, cancel, outcome)
}

/// Colours of the runs in a comparison (Tableau 10, in order).
const RUN_COLORS: [rerun::Rgba32; 8] = [
    rerun::Rgba32::from_rgb(31, 119, 180),
    rerun::Rgba32::from_rgb(255, 127, 14),
    rerun::Rgba32::from_rgb(44, 160, 44),
    rerun::Rgba32::from_rgb(214, 39, 40),
    rerun::Rgba32::from_rgb(148, 103, 189),
    rerun::Rgba32::from_rgb(140, 86, 75),
    rerun::Rgba32::from_rgb(227, 119, 194),
    rerun::Rgba32::from_rgb(188, 189, 34),
];

/// Several runs into one recording, one after another: each under `runs/<label>/`, with the
/// overlays under `compare/`, and the comparison's layout.
fn record_compare(
    runs: &[RunSpec],
    recording: Recording,
    opts: RecordOptions,
) -> anyhow::Result<Vec<RunSummary>> {
    let cancel = super::cancel::flag();
    let outcome = (|| -> anyhow::Result<Vec<RunSummary>> {
        let rec = &recording.rec;
        let mut summaries = Vec::new();
        let mut y_ranges: Vec<crate::viz::output::PlotRange> = Vec::new();
        for (k, r) in runs.iter().enumerate() {
            let mut plan = crate::viz::plan_for(&r.scenario);
            plan.prefix = format!(
                "{}/{}",
                crate::viz::paths::RUNS,
                crate::viz::path_label(&r.label)
            );
            plan.compare = Some((r.label.clone(), RUN_COLORS[k % RUN_COLORS.len()], k));
            let prefix = plan.prefix.clone();
            let (summary, ranges) = stream_run(rec, &r.scenario, plan, &cancel, opts)
                .with_context(|| format!("run {}", r.label))?;
            crate::viz::log_wear_profile(rec, &prefix, &r.scenario, &summary)?;
            summaries.push(summary);
            for r in ranges {
                match y_ranges
                    .iter_mut()
                    .find(|x: &&mut crate::viz::output::PlotRange| x.origin == r.origin)
                {
                    // Only the overlays are shared between runs: their legends list every
                    // run's series.
                    Some(x) => {
                        x.min = x.min.min(r.min);
                        x.max = x.max.max(r.max);
                        x.series += r.series;
                    }
                    None => y_ranges.push(r),
                }
            }
        }
        let reports = reports_of(runs, &summaries);
        let pairs = labelled(runs, &reports);
        rec.log_static(
            crate::viz::paths::COMPARE_SUMMARY,
            &rerun::TextDocument::from_markdown(format!(
                "# {}\n\n{}",
                pairs
                    .iter()
                    .map(|(l, _)| *l)
                    .collect::<Vec<_>>()
                    .join(" vs "),
                crate::report::Comparison::of(&pairs).markdown()
            )),
        )?;
        let labels: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
        let vehicle = runs.iter().any(|r| r.scenario.system.drive.has_vehicle());
        let thermal = runs.iter().any(|r| r.scenario.system.thermal.is_some());
        crate::viz::output::send_layout_with(
            rec,
            crate::viz::blueprint::compare_blueprint(&labels, vehicle, thermal),
            &crate::viz::output::LayoutProps {
                time_range: (0.0, compare_window(&summaries)),
                y_ranges,
                no_legend: Vec::new(),
            },
        )?;
        Ok(summaries)
    })();
    complete(recording, &cancel, outcome)
}
