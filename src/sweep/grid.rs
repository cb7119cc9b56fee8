//! The design grid in canonical order, and its shards.

use crate::design::DesignPoint;
use crate::physics::Configuration;

/// An axis as the grid takes it: ascending, duplicates removed.
pub fn unique(v: &[f64]) -> Vec<f64> {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Expands the grid in canonical order: configurations as given (A before B), each axis sorted
/// ascending with duplicates removed.
pub fn grid(
    configs: &[Configuration],
    preloads: &[f64],
    masses: &[f64],
    scales: &[f64],
) -> Vec<DesignPoint> {
    let mut configs = configs.to_vec();
    configs.sort_by_key(|c| c.name());
    configs.dedup();
    let (preloads, masses, scales) = (unique(preloads), unique(masses), unique(scales));
    let mut out = Vec::with_capacity(configs.len() * preloads.len() * masses.len() * scales.len());
    for &config in &configs {
        for &preload in &preloads {
            for &mass in &masses {
                for &scale in &scales {
                    out.push(DesignPoint {
                        config,
                        preload,
                        mass,
                        scale,
                    });
                }
            }
        }
    }
    out
}

/// The points of shard `k` of `n` (1-based): every n-th point starting at k − 1, which spreads
/// cheap and expensive designs evenly.
pub fn shard<T: Clone>(points: &[T], k: usize, n: usize) -> Vec<T> {
    points.iter().skip(k - 1).step_by(n).cloned().collect()
}
