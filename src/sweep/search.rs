//! Searches on the simulator: where designs stop locking up, and which preload (or mass) locks
//! up at a target speed.

use rayon::prelude::*;

use super::{SweepError, SweepRow, evaluate};
use crate::design::DesignPoint;
use crate::physics::Configuration;
use crate::scene::Scenario;
use crate::units::{fmt_num, rad_s_to_rpm};

/// Where designs stop locking up, at one shoe mass, along the preload axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Edge {
    /// Designs below this preload (N) lock up within the operating range, those above do not.
    At(f64),
    /// Every preload in the range locks up.
    AllLockUp,
    /// No preload in the range locks up.
    NoneLockUp,
}

impl Edge {
    /// Whether a design with preload `f` at this mass locks up, by the edge.
    pub fn locks_up(&self, f: f64) -> bool {
        match *self {
            Edge::At(edge) => f < edge,
            Edge::AllLockUp => true,
            Edge::NoneLockUp => false,
        }
    }
}

/// The simulated engagement boundary: for each mass, where designs stop locking up along the
/// preload range, found by bisection on the simulator to `tol` N (lock-up needs a weaker
/// spring as the shoes get lighter, so at one mass the locked designs are the low preloads).
/// Masses run in parallel on the current rayon pool.
pub fn engagement_edges(
    scene: &Scenario,
    config: Configuration,
    scale: f64,
    masses: &[f64],
    range: (f64, f64),
    tol: f64,
) -> Result<Vec<Edge>, SweepError> {
    let locks = |preload: f64, mass: f64| -> Result<bool, SweepError> {
        let row = evaluate(
            scene,
            &DesignPoint {
                config,
                preload,
                mass,
                scale,
            },
        )?;
        Ok(row.full_engagement.is_some())
    };
    masses
        .par_iter()
        .map(|&m| {
            let (mut lo, mut hi) = range;
            match (locks(lo, m)?, locks(hi, m)?) {
                (true, true) => return Ok(Edge::AllLockUp),
                (false, _) => return Ok(Edge::NoneLockUp),
                (true, false) => {}
            }
            while hi - lo > tol {
                let mid = 0.5 * (lo + hi);
                if locks(mid, m)? {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Ok(Edge::At(0.5 * (lo + hi)))
        })
        .collect()
}

/// The simulated engagement boundary over a range of shoe masses: the edge at each of them,
/// linear in mass between them.
pub struct Boundary {
    /// Shoe masses, kg, ascending.
    pub masses: Vec<f64>,
    /// Where designs stop locking up at each mass.
    pub edges: Vec<Edge>,
}

impl Boundary {
    /// The edges at `n` masses evenly over `masses` (kg), each bisected over `preloads` (N) to
    /// `tol` N.
    pub fn compute(
        scene: &Scenario,
        config: Configuration,
        scale: f64,
        (masses, n): ((f64, f64), usize),
        preloads: (f64, f64),
        tol: f64,
    ) -> Result<Self, SweepError> {
        let n = n.max(2);
        let masses: Vec<f64> = (0..n)
            .map(|k| masses.0 + (masses.1 - masses.0) * k as f64 / (n - 1) as f64)
            .collect();
        let edges = engagement_edges(scene, config, scale, &masses, preloads, tol)?;
        Ok(Boundary { masses, edges })
    }

    /// Whether simulation says the design locks up (the edge interpolated in mass).
    pub fn locks_up(&self, preload: f64, mass: f64) -> bool {
        let k = self
            .masses
            .partition_point(|&m| m <= mass)
            .clamp(1, self.masses.len() - 1);
        let (m0, m1) = (self.masses[k - 1], self.masses[k]);
        let near = if (mass - m0).abs() <= (m1 - mass).abs() {
            k - 1
        } else {
            k
        };
        match (self.edges[k - 1], self.edges[k]) {
            (Edge::At(a), Edge::At(b)) => preload < a + (b - a) * (mass - m0) / (m1 - m0),
            _ => self.edges[near].locks_up(preload),
        }
    }
}

/// What the inverse design solves for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unknown {
    /// The preload (N) at a fixed shoe mass (kg).
    Preload {
        /// Fixed shoe mass, kg.
        mass: f64,
    },
    /// The shoe mass (kg) at a fixed preload (N).
    Mass {
        /// Fixed preload, N.
        preload: f64,
    },
}

/// The answer of [`design`].
#[derive(Debug, Clone, PartialEq)]
pub struct DesignResult {
    /// The design found: the first root along the range.
    pub row: SweepRow,
    /// Further designs in the range that lock up at the target too (the lock-up speed is not
    /// monotone in the unknown, e.g. over a drive cycle), in range order.
    pub others: Vec<SweepRow>,
    /// Simulations spent.
    pub evaluations: usize,
}

/// Why no design was found.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// No value in the search range gives the target.
    #[error("{0}")]
    Unreachable(String),
    /// A simulation failed.
    #[error(transparent)]
    Sweep(#[from] SweepError),
}

/// Scan points of [`design`] over its range.
const DESIGN_SCAN: usize = 48;

/// Finds the preloads (or masses) at which the first lock-up happens at `target_rpm` input
/// speed. The range is scanned at 49 points, and every interval over which
/// the simulated lock-up speed crosses the target (in either direction: it need not be
/// monotone, and over a drive cycle it is not) is refined by bisection to 1e-7 of the range.
/// A crossing where the lock-up speed jumps past the target (to "never", or from one lock-up
/// of a cycle to another) is no root; if there is no root, the answer says where the closest
/// design was.
pub fn design(
    scene: &Scenario,
    config: Configuration,
    unknown: Unknown,
    target_rpm: f64,
    range: (f64, f64),
) -> Result<DesignResult, DesignError> {
    let evaluations = std::cell::Cell::new(0usize);
    let eval = |x: f64| -> Result<SweepRow, SweepError> {
        evaluations.set(evaluations.get() + 1);
        let scale = scene.system.clutch.params().geo_scale;
        let point = match unknown {
            Unknown::Preload { mass } => DesignPoint {
                config,
                preload: x,
                mass,
                scale,
            },
            Unknown::Mass { preload } => DesignPoint {
                config,
                preload,
                mass: x,
                scale,
            },
        };
        evaluate(scene, &point)
    };
    // f(x) = full-engagement rpm − target, +∞ where the design does not engage in range.
    let f = |row: &SweepRow| match row.full_engagement {
        Some((_, w)) => rad_s_to_rpm(w) - target_rpm,
        None => f64::INFINITY,
    };
    let xs: Vec<f64> = (0..=DESIGN_SCAN)
        .map(|i| range.0 + (range.1 - range.0) * i as f64 / DESIGN_SCAN as f64)
        .collect();
    let scan: Vec<SweepRow> = xs.iter().map(|&x| eval(x)).collect::<Result<_, _>>()?;
    let best = scan
        .iter()
        .filter(|r| f(r).is_finite())
        .min_by(|a, b| f(a).abs().total_cmp(&f(b).abs()))
        .cloned();
    let tol = 1e-7 * (range.1 - range.0);
    let mut roots: Vec<SweepRow> = Vec::new();
    let mut edge: Option<SweepRow> = None;
    for k in 0..DESIGN_SCAN {
        let (mut lo, mut hi) = (xs[k], xs[k + 1]);
        let (mut lo_row, mut hi_row) = (scan[k].clone(), scan[k + 1].clone());
        let below = |r: &SweepRow| f(r) < 0.0;
        if f(&lo_row) == 0.0 {
            roots.push(lo_row);
            continue;
        }
        if below(&lo_row) == below(&hi_row) {
            continue;
        }
        // Bisect keeping the two ends on their own sides, whichever way the crossing goes.
        let lo_below = below(&lo_row);
        while hi - lo > tol {
            let mid = 0.5 * (lo + hi);
            let row = eval(mid)?;
            if below(&row) == lo_below {
                lo = mid;
                lo_row = row;
            } else {
                hi = mid;
                hi_row = row;
            }
        }
        let near = [lo_row, hi_row]
            .into_iter()
            .filter(|r| r.full_engagement.is_some())
            .min_by(|a, b| f(a).abs().total_cmp(&f(b).abs()));
        match near {
            // A root: the lock-up speed passes through the target.
            Some(row) if f(&row).abs() <= 1e-4 * target_rpm => roots.push(row),
            // A jump past the target: the edge of the engagement region, or a change of which
            // lock-up comes first.
            Some(row) => edge = edge.or(Some(row)),
            None => {}
        }
    }
    if f(&scan[DESIGN_SCAN]) == 0.0 {
        roots.push(scan[DESIGN_SCAN].clone());
    }
    let evaluations = evaluations.get();
    if let Some((row, others)) = roots.split_first() {
        return Ok(DesignResult {
            row: row.clone(),
            others: others.to_vec(),
            evaluations,
        });
    }
    Err(unreachable(unknown, range, target_rpm, edge, best))
}

/// Why no design reaches the target: where designs stop locking up (`edge`), or the closest
/// one of the scan (`best`).
fn unreachable(
    unknown: Unknown,
    range: (f64, f64),
    target_rpm: f64,
    edge: Option<SweepRow>,
    best: Option<SweepRow>,
) -> DesignError {
    let what = match unknown {
        Unknown::Preload { mass } => format!(
            "no preload from {} to {} N locks up at {} rpm with m = {} kg",
            fmt_num(range.0),
            fmt_num(range.1),
            fmt_num(target_rpm),
            fmt_num(mass)
        ),
        Unknown::Mass { preload } => format!(
            "no shoe mass from {} to {} kg locks up at {} rpm with F_pre = {} N",
            fmt_num(range.0),
            fmt_num(range.1),
            fmt_num(target_rpm),
            fmt_num(preload)
        ),
    };
    if let Some(row) = edge {
        let (_, w) = row.full_engagement.unwrap_or_default();
        return DesignError::Unreachable(format!(
            "{what}; designs stop locking up near F_pre = {} N, m = {} kg, where the lock-up speed is {:.0} rpm",
            fmt_num((row.point.preload * 100.0).round() / 100.0),
            fmt_num((row.point.mass * 1e4).round() / 1e4),
            rad_s_to_rpm(w)
        ));
    }
    let hint = match best {
        Some(row) => format!(
            "; the closest is {:.1} rpm at F_pre = {} N, m = {} kg",
            row.full_engagement
                .map_or(f64::NAN, |(_, w)| rad_s_to_rpm(w)),
            fmt_num(row.point.preload),
            fmt_num(row.point.mass)
        ),
        None => "; none of them locks up within the operating range".into(),
    };
    DesignError::Unreachable(what + &hint)
}
