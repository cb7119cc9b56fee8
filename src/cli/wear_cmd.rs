//! `clutchsim wear-study`: the scene run after run with its wear fed back; a table of how the
//! contact and lock-up speeds drift, and optionally every run as CSV.

use super::out::outln;
use super::{SetArgs, UsageError};
use crate::units::{fmt_num, j_to_kj, m_to_mm, m_to_um, m3_to_mm3, rad_s_to_rpm};
use crate::wear_study::{self, WearEnd, WearRun};
use std::path::PathBuf;

use clap::Args;

/// `clutchsim wear-study`.
#[derive(Debug, Args)]
pub struct WearStudyArgs {
    /// Scene file (`wear.feedback = false` runs the study as a control, without feeding back).
    #[arg(value_name = "SCENE.toml")]
    pub scene: PathBuf,
    /// Runs (launches, or rides of the scene's cycle).
    #[arg(long, default_value_t = 100)]
    pub runs: usize,
    /// Rows printed: about this many, evenly spaced, plus the first and the last.
    #[arg(long, default_value_t = 10)]
    pub rows: usize,
    /// Also write every run as CSV to FILE (complete or absent).
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Scene overrides.
    #[command(flatten)]
    pub set: SetArgs,
}

/// The CSV header of `--csv`: the gap each run starts with, the wear after it.
pub const CSV_HEADER: &str =
    "run,gap_mm,toe_wear_um,max_depth_um,contact_rpm,lock_up_rpm,heat_j,wear_mm3";

/// One run of the study in the table's units.
struct Shown {
    run: usize,
    gap_mm: f64,
    toe_wear_um: f64,
    max_depth_um: f64,
    contact_rpm: f64,
    lock_up_rpm: Option<f64>,
    heat_j: f64,
    wear_mm3: f64,
}

impl Shown {
    fn of(r: &WearRun) -> Self {
        Shown {
            run: r.run,
            gap_mm: m_to_mm(r.gap),
            toe_wear_um: m_to_um(r.toe_wear),
            max_depth_um: m_to_um(r.max_depth),
            contact_rpm: rad_s_to_rpm(r.contact_speed),
            lock_up_rpm: r.lock_up_speed.map(rad_s_to_rpm),
            heat_j: r.heat,
            wear_mm3: m3_to_mm3(r.volume),
        }
    }
}

fn csv_line(r: &WearRun) -> String {
    let r = Shown::of(r);
    format!(
        "{},{},{},{},{},{},{},{}",
        r.run,
        r.gap_mm,
        r.toe_wear_um,
        r.max_depth_um,
        r.contact_rpm,
        r.lock_up_rpm.map_or(String::new(), |v| v.to_string()),
        r.heat_j,
        r.wear_mm3
    )
}

fn row(r: &WearRun) -> String {
    let r = Shown::of(r);
    format!(
        "{:>7} {:>9.4} {:>10.2} {:>10.2} {:>11.1} {:>11} {:>9.1}",
        r.run,
        r.gap_mm,
        r.toe_wear_um,
        r.max_depth_um,
        r.contact_rpm,
        r.lock_up_rpm
            .map(|w| format!("{w:.1}"))
            .unwrap_or_else(|| "none".into()),
        j_to_kj(r.heat_j)
    )
}

pub fn run(args: &WearStudyArgs) -> anyhow::Result<()> {
    let scene = args.set.load_warn(&args.scene, args.quiet)?;
    let wear = scene
        .system
        .thermal
        .as_ref()
        .map(|t| t.wear)
        .ok_or_else(|| UsageError("the scene has no thermal nodes".into()))?;
    if args.runs == 0 {
        return Err(UsageError("--runs must be at least 1".into()).into());
    }
    let cancel = super::cancel::flag();
    let bar = super::out::progress_bar(
        args.quiet,
        args.runs as u64,
        "{bar:40} {pos}/{len} runs, {per_sec}, eta {eta}",
    );
    let study = wear_study::study(&scene, args.runs, &mut |_| {
        bar.inc(1);
        !cancel.load(std::sync::atomic::Ordering::Relaxed)
    });
    bar.finish_and_clear();
    let (runs, end) = study?;
    if matches!(end, WearEnd::Stopped(_)) {
        return Err(super::Interrupted.into());
    }
    if let Some(path) = &args.csv {
        let mut text = format!("{CSV_HEADER}\n");
        for r in &runs {
            text += &csv_line(r);
            text.push('\n');
        }
        crate::atomic::write(path, text.as_bytes())?;
    }
    if args.quiet {
        return Ok(());
    }
    outln!(
        "wear study: {}, {} {} (gap at each run's start, wear after it)",
        scene.title(),
        super::plural(runs.len() as u64, "run"),
        if wear.feedback {
            "with the wear fed back into the gap"
        } else {
            "without feeding the wear back (wear.feedback = false: a control)"
        }
    );
    outln!(
        "{:>7} {:>9} {:>10} {:>10} {:>11} {:>11} {:>9}",
        "run",
        "gap mm",
        "toe µm",
        "deepest µm",
        "contact rpm",
        "lock-up rpm",
        "heat kJ"
    );
    let n = runs.len();
    let every = (n / args.rows.max(1)).max(1);
    for (i, r) in runs.iter().enumerate() {
        if i == 0 || i + 1 == n || (i + 1) % every == 0 {
            outln!("{}", row(r));
        }
    }
    if let (Some(first), Some(last)) = (runs.first(), runs.last()) {
        let contact = rad_s_to_rpm(last.contact_speed - first.contact_speed);
        let lock = match (first.lock_up_speed, last.lock_up_speed) {
            (Some(a), Some(b)) => format!("lock-up speed {:+.1} rpm", rad_s_to_rpm(b - a)),
            (Some(_), None) => "the last run no longer locks up".into(),
            _ => "the first run does not lock up".into(),
        };
        outln!(
            "drift over {}: contact speed {contact:+.1} rpm, {lock}; toe wear {:.2} µm, deepest {:.2} µm of the {} mm limit",
            super::plural(n as u64, "run"),
            m_to_um(last.toe_wear),
            m_to_um(last.max_depth),
            fmt_num(m_to_mm(wear.wear_limit))
        );
    }
    match end {
        WearEnd::Completed | WearEnd::Stopped(_) => {}
        WearEnd::WornOut(k) => outln!("the lining reached its wear limit after run {k}"),
        WearEnd::NoFit(k) => {
            outln!("stopped before run {k}: the worn gap reaches the shoe body's clearance")
        }
    }
    if let Some(path) = &args.csv {
        outln!("wrote {}", path.display());
    }
    Ok(())
}
