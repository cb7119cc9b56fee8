//! The source's engagement study (physics.md §5): its design ranges and grid, its scene (the
//! scooter drive), the networks trained on it and their training data, all shipped inside the
//! binary so an installed `clutchsim` needs no build tree.

use crate::design::DesignPoint;
use crate::physics::Configuration;
use crate::scene::{Scenario, SceneError};
use crate::sim::System;
use crate::surrogate::{Model, SurrogateError};
use crate::sweep::{CsvError, CsvLine};

/// Nominal spring preloads of the study, N: 4.5·k for k = 5…150 N/mm.
pub const PRELOAD_RANGE_N: (f64, f64) = (22.5, 675.0);
/// The preload grid, as a sweep range.
pub const PRELOAD_GRID: &str = "22.5:675:22.5";
/// Shoe masses of the study, kg.
pub const MASS_RANGE_KG: (f64, f64) = (0.01, 0.15);
/// The mass grid, as a sweep range.
pub const MASS_GRID: &str = "0.01:0.15:0.005";
/// Geometry scales of the study.
pub const SCALES: [f64; 3] = [0.95, 0.975, 1.0];

const SCENE: &str = include_str!("../scenes/scooter_config_a.toml");
const GRID: &str = include_str!("../assets/source_grid.csv");
const MODEL_A: &[u8] = include_bytes!("../assets/model_config_a.safetensors");
const MODEL_B: &[u8] = include_bytes!("../assets/model_config_b.safetensors");

/// The study's scene: the source's clutch on the scooter drive, Configuration A.
pub fn scene() -> Result<Scenario, SceneError> {
    Scenario::parse(std::path::Path::new("scooter_config_a.toml"), SCENE, &[])
}

/// Whether `sys` is the study's system with only what the study varies changed (preload,
/// shoe mass, geometry scale and configuration): the systems the shipped networks know.
pub fn contains(sys: &System) -> Result<bool, SceneError> {
    let reference = scene()?.system;
    let mut p = sys.clutch.params().clone();
    DesignPoint::of(reference.clutch.params(), reference.config).apply(&mut p, false);
    Ok(&p == reference.clutch.params()
        && sys.gearbox == reference.gearbox
        && sys.drive == reference.drive)
}

/// The shipped network of a configuration, trained on [`source_grid`].
pub fn shipped_model(config: Configuration) -> Result<Model, SurrogateError> {
    let (name, bytes) = match config {
        Configuration::A => ("model_config_a.safetensors", MODEL_A),
        Configuration::B => ("model_config_b.safetensors", MODEL_B),
    };
    Model::from_bytes(bytes, std::path::Path::new(name))
}

/// The study's simulated grid (`assets/source_grid.csv`).
pub fn source_grid() -> Result<Vec<CsvLine>, CsvError> {
    crate::sweep::parse_csv("source_grid.csv", GRID)
}

/// `n` designs drawn uniformly from the study's ranges (seeded, reproducible).
pub fn random_designs(n: usize, seed: u64, config: Configuration) -> Vec<DesignPoint> {
    let mut state = seed;
    let mut next = move || crate::surrogate::unit_f64(&mut state);
    let span = |(lo, hi): (f64, f64), u: f64| lo + (hi - lo) * u;
    (0..n)
        .map(|_| DesignPoint {
            config,
            preload: span(PRELOAD_RANGE_N, next()),
            mass: span(MASS_RANGE_KG, next()),
            scale: span((SCALES[0], SCALES[2]), next()),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_study_loads_and_contains_its_own_scene() {
        let s = scene().expect("valid");
        assert!(contains(&s.system).expect("valid"));
        let mut other = s.system.clone();
        other.gearbox.first_ratio = 8.0;
        assert!(!contains(&other).expect("valid"));
        for c in Configuration::ALL {
            let m = shipped_model(c).expect("loads");
            assert_eq!(m.metadata.configuration, Some(c));
            // Trained on the grid shipped beside it (README, "Shipped models", says how to
            // regenerate both).
            assert_eq!(
                m.metadata.data_sha256,
                crate::surrogate::sha256_hex(GRID.as_bytes()),
                "the shipped {c:?} model was trained on another grid than assets/source_grid.csv"
            );
        }
        assert_eq!(source_grid().expect("parses").len(), 30 * 29 * 3 * 2);
    }
}
