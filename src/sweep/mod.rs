//! Design-space sweeps: contact and full-engagement speed over spring preload × shoe mass
//! (× geometry scale) for configurations A and B, on all cores, and the inverse question: which
//! preload (or mass) engages at a target speed.
//!
//! Each design runs the scene's drive headless. Points are expanded in a canonical order
//! (configuration, then preload, mass and scale ascending), so the output does not depend on
//! the thread count or on how the work was sharded. The parts: [`mod@grid`] (the designs and
//! shards), [`csv`] (the CSV and merging shards), [`shards`] (what a shard says it is),
//! [`search`] (the engagement edge and inverse design).

pub mod csv;
pub mod grid;
pub mod search;
pub mod shards;

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

pub use self::csv::{
    CSV_HEADER, CYCLE_COLUMNS, CsvError, CsvLine, Layout, THERMAL_COLUMNS, merge, parse_csv,
    swept_keys, to_csv,
};
pub use crate::design::DesignPoint;
pub use grid::{grid, shard, unique};
pub use search::{Boundary, DesignError, DesignResult, Edge, Unknown, design, engagement_edges};
pub use shards::{SHARD_FORMAT, ShardMeta, check_shards, grid_text, meta_path};

use crate::report::RunReport;
use crate::scene::Scenario;
use crate::sim::{self, NullSink, SimError};

/// What a sweep varies besides the design point, and what it reports besides its own columns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Extras {
    /// Scene keys swept (`load.vehicle_mass_kg`), in the order given.
    pub keys: Vec<String>,
    /// Numbers of the run summary written as columns, by their dotted paths (`cycle.lock_ups`).
    pub columns: Vec<String>,
}

/// One scene of a sweep over [`Extras::keys`]: the keys' values, and the scene they make.
#[derive(Debug, Clone)]
pub struct Variant {
    /// The swept keys' values, in [`Extras::keys`] order.
    pub values: Vec<f64>,
    /// The scene with those values set.
    pub scene: Scenario,
}

/// One simulation of a sweep: a design point in one variant's scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Job {
    /// Index into the sweep's variants.
    pub variant: usize,
    /// The design.
    pub point: DesignPoint,
}

/// Every design point in every variant, in canonical order: the points' order, and within a
/// point the variants' (which [`variants`] gives in ascending order of the keys' values).
pub fn jobs(points: &[DesignPoint], variants: usize) -> Vec<Job> {
    points
        .iter()
        .flat_map(|&point| (0..variants).map(move |variant| Job { variant, point }))
        .collect()
}

/// The variants of a scene over swept keys: every combination of the axes' values (each axis
/// sorted ascending, duplicates removed), the first key varying slowest. `make` builds the
/// scene of one combination and says why it cannot.
pub fn variants<E>(
    axes: &[Vec<f64>],
    mut make: impl FnMut(&[f64]) -> Result<Scenario, E>,
) -> Result<Vec<Variant>, E> {
    let axes: Vec<Vec<f64>> = axes.iter().map(|a| grid::unique(a)).collect();
    let mut combos: Vec<Vec<f64>> = vec![Vec::new()];
    for axis in &axes {
        combos = combos
            .iter()
            .flat_map(|c| {
                axis.iter().map(move |&v| {
                    let mut c = c.clone();
                    c.push(v);
                    c
                })
            })
            .collect();
    }
    combos
        .into_iter()
        .map(|values| {
            let scene = make(&values)?;
            Ok(Variant { values, scene })
        })
        .collect()
}

/// What a design does.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The design.
    pub point: DesignPoint,
    /// The swept scene keys' values ([`Extras::keys`]); empty without them.
    pub values: Vec<f64>,
    /// The requested summary numbers ([`Extras::columns`]); `None` where the run has none.
    pub columns: Vec<Option<f64>>,
    /// Contact speed ω_e, rad/s.
    pub contact_speed: f64,
    /// First lock-up within the operating range: (time in s, input speed in rad/s).
    pub full_engagement: Option<(f64, f64)>,
    /// Over a drive cycle: what the whole ride did.
    pub cycle: Option<CycleColumns>,
    /// The clutch's peak temperatures and wear ([`THERMAL_COLUMNS`]).
    pub thermal: Option<ThermalColumns>,
    /// The run's energy balance's residual over its largest flow; above
    /// [`sim::ENERGY_TOLERANCE`] the balance does not close.
    pub energy_residual: f64,
}

/// What a sweep says of its designs whose energy balance does not close: how many, and the
/// worst.
pub fn open_balances(rows: &[SweepRow]) -> Option<String> {
    let open: Vec<&SweepRow> = rows
        .iter()
        .filter(|r| r.energy_residual > sim::ENERGY_TOLERANCE)
        .collect();
    let worst = open
        .iter()
        .max_by(|a, b| a.energy_residual.total_cmp(&b.energy_residual))?;
    Some(format!(
        "{} of {} designs do not close their energy balance to {:.0e} of its largest flow (worst: {:.1e}, {}): their figures are suspect",
        open.len(),
        rows.len(),
        sim::ENERGY_TOLERANCE,
        worst.energy_residual,
        worst.point
    ))
}

/// The thermal figures of one design over its whole run ([`THERMAL_COLUMNS`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermalColumns {
    /// Highest drum temperature, °C.
    pub drum_peak_c: f64,
    /// Highest shoe temperature, °C.
    pub shoe_peak_c: f64,
    /// Highest friction-interface temperature, °C.
    pub interface_peak_c: f64,
    /// Wear volume of all linings, mm³.
    pub wear_mm3: f64,
    /// Km of the cycle to the wear limit (drive cycles; `None` also where the lining does not
    /// wear).
    pub life_km: Option<f64>,
}

/// The drive-cycle figures of one design ([`CYCLE_COLUMNS`]). SI except where named.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleColumns {
    /// Upshift starts.
    pub upshifts: usize,
    /// Downshifts.
    pub downshifts: usize,
    /// Lock-ups (an upshift that completes).
    pub lock_ups: usize,
    /// Time more than the trace's tolerance off the trace, s.
    pub time_missed_s: f64,
    /// Time slipping with the shoes on the drum, s.
    pub slip_time_s: f64,
    /// Clutch heat, J.
    pub clutch_heat_j: f64,
    /// RMS speed error, km/h.
    pub speed_error_rms_km_h: f64,
}

/// Why a sweep failed.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A design point is not a valid clutch.
    #[error("design {point}: {source}")]
    Design {
        /// The design.
        point: DesignPoint,
        /// Why.
        source: crate::physics::ClutchError,
    },
    /// A simulation failed.
    #[error("design {point}: {source}")]
    Simulation {
        /// The design.
        point: DesignPoint,
        /// Why.
        source: SimError,
    },
    /// The worker threads could not be started.
    #[error("cannot start the worker threads: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// Stopped by the user.
    #[error("interrupted")]
    Interrupted,
}

/// Simulates one design.
pub fn evaluate(scene: &Scenario, point: &DesignPoint) -> Result<SweepRow, SweepError> {
    evaluate_with(scene, &[], &[], point)
}

/// Runs one design of `scene` headless, as far as a sweep judges it.
fn simulate_design(
    scene: &Scenario,
    point: &DesignPoint,
) -> Result<(sim::System, sim::RunSummary), SweepError> {
    let sys = scene
        .with_design(point)
        .map_err(|source| SweepError::Design {
            point: *point,
            source,
        })?;
    let mut opts = scene.sim;
    // A drive cycle is judged over the whole ride, and so is a launch with thermal nodes: the
    // lining still warms from the drum after lock-up. Without them nothing after the first
    // lock-up matters.
    let cycle = matches!(sys.drive, crate::physics::Drive::Cycle(_));
    opts.stop_at_full_engagement = !cycle && sys.thermal.is_none();
    let summary =
        sim::simulate(&sys, &opts, &mut NullSink).map_err(|source| SweepError::Simulation {
            point: *point,
            source,
        })?;
    Ok((sys, summary))
}

/// Simulates one design in a variant's scene (`values` are its swept keys' values), with the
/// summary numbers at `columns`.
pub fn evaluate_with(
    scene: &Scenario,
    values: &[f64],
    columns: &[String],
    point: &DesignPoint,
) -> Result<SweepRow, SweepError> {
    let (sys, summary) = simulate_design(scene, point)?;
    // The columns are the run report's figures, as `run --summary-json` gives them.
    let report = RunReport::of(scene, &sys, &summary);
    let cycle = report.cycle.as_ref().map(|c| CycleColumns {
        upshifts: c.upshifts,
        downshifts: c.downshifts,
        lock_ups: c.lock_ups,
        time_missed_s: c.time_missed_s,
        slip_time_s: c.slip_time_s,
        clutch_heat_j: c.clutch_heat_j,
        speed_error_rms_km_h: c.speed_error_rms_km_h,
    });
    let thermal = match (&report.thermal, &report.wear) {
        (Some(t), Some(w)) => Some(ThermalColumns {
            drum_peak_c: t.drum_peak_c,
            shoe_peak_c: t.shoe_peak_c,
            interface_peak_c: t.interface_peak_c,
            wear_mm3: w.volume_mm3,
            life_km: w.life_km,
        }),
        _ => None,
    };
    let columns = if columns.is_empty() {
        Vec::new()
    } else {
        let json = serde_json::to_value(&report).unwrap_or_default();
        columns
            .iter()
            .map(|p| crate::summary_paths::at_path(&json, p))
            .collect()
    };
    Ok(SweepRow {
        point: *point,
        values: values.to_vec(),
        columns,
        contact_speed: sys.clutch.contact_speed(),
        full_engagement: summary.full_engagement,
        cycle,
        thermal,
        energy_residual: summary.energy.residual.abs() / summary.energy.scale().max(1e-300),
    })
}

/// The summary paths a design of `scene` reports (what `--column` may name), from one run.
pub fn known_columns(
    scene: &Scenario,
    point: &DesignPoint,
) -> Result<std::collections::BTreeSet<String>, SweepError> {
    let (sys, summary) = simulate_design(scene, point)?;
    let json = serde_json::to_value(RunReport::of(scene, &sys, &summary)).unwrap_or_default();
    Ok(crate::summary_paths::known_paths(&json))
}

/// Simulates all points on `threads` threads (0: all cores), in order. `progress` is called
/// once per finished point (from worker threads); `cancel` stops the sweep early.
pub fn run(
    scene: &Scenario,
    points: &[DesignPoint],
    threads: usize,
    progress: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<SweepRow>, SweepError> {
    let variants = [Variant {
        values: Vec::new(),
        scene: scene.clone(),
    }];
    run_jobs(&variants, &[], &jobs(points, 1), threads, progress, cancel)
}

/// Simulates every job in its variant's scene, with the summary numbers at `columns`, on
/// `threads` threads (0: all cores), in order; `progress` and `cancel` as in [`run`].
pub fn run_jobs(
    variants: &[Variant],
    columns: &[String],
    jobs: &[Job],
    threads: usize,
    progress: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<SweepRow>, SweepError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| {
        jobs.par_iter()
            .map(|j| {
                if cancel.load(Ordering::Relaxed) {
                    return Err(SweepError::Interrupted);
                }
                let v = &variants[j.variant];
                let row = evaluate_with(&v.scene, &v.values, columns, &j.point);
                progress();
                row
            })
            .collect()
    })
}

#[cfg(test)]
mod tests;
