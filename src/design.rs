//! A design point of the engagement study: one clutch configuration with one spring preload,
//! shoe mass and geometry scale. Sweeps, their CSV files, inverse design, the network's inputs and
//! the maps all speak of designs in this one shape.

use std::cmp::Ordering;

use crate::physics::{ClutchParams, Configuration};
use crate::units::fmt_num;

/// One design: what the study varies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignPoint {
    /// Where the clutch sits.
    pub config: Configuration,
    /// Nominal spring preload F_pre at geometry scale 1, N.
    pub preload: f64,
    /// Shoe mass, kg.
    pub mass: f64,
    /// Geometry scale.
    pub scale: f64,
}

impl DesignPoint {
    /// The design of a clutch in a configuration.
    pub fn of(params: &ClutchParams, config: Configuration) -> Self {
        DesignPoint {
            config,
            preload: params.spring_preload,
            mass: params.shoe_mass,
            scale: params.geo_scale,
        }
    }

    /// Writes the design's preload, mass and scale into clutch parameters. The spring rate
    /// follows the preload (k = F_pre/δ0) unless `keep_rate`.
    pub fn apply(&self, params: &mut ClutchParams, keep_rate: bool) {
        params.spring_preload = self.preload;
        params.shoe_mass = self.mass;
        params.geo_scale = self.scale;
        if !keep_rate {
            params.spring_rate = None;
        }
    }

    /// The network's inputs `[N, kg, -]`, in the order of `surrogate::FEATURE_NAMES`.
    pub fn features(&self) -> [f64; 3] {
        [self.preload, self.mass, self.scale]
    }

    /// The canonical order of sweep rows: configuration, then preload, mass and scale ascending.
    pub fn canonical_cmp(&self, other: &Self) -> Ordering {
        self.config
            .name()
            .cmp(other.config.name())
            .then(self.preload.total_cmp(&other.preload))
            .then(self.mass.total_cmp(&other.mass))
            .then(self.scale.total_cmp(&other.scale))
    }

    /// Whether the design lies on the (configuration, scale) slice that a 2D map shows.
    pub fn on_slice(&self, config: Configuration, scale: f64) -> bool {
        self.config == config && (self.scale - scale).abs() < 1e-12
    }
}

impl std::fmt::Display for DesignPoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "configuration {}, F_pre = {} N, m = {} kg, geo_scale {}",
            self.config,
            fmt_num(self.preload),
            fmt_num(self.mass),
            fmt_num(self.scale)
        )
    }
}
