//! Per-feature standardisation of the network inputs.

use serde::{Deserialize, Serialize};

/// Standardises each feature to zero mean and unit variance:
/// `z = (x - mean) / std`.
///
/// `mean` and `std` are in the feature's own unit (N, kg, dimensionless; see
/// [`FEATURE_NAMES`](super::FEATURE_NAMES)). Fitted on the training split
/// only.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StandardScaler {
    /// Per-feature mean of the fitted data.
    pub mean: [f64; 3],
    /// Per-feature population standard deviation of the fitted data; 1 for a
    /// constant feature (e.g. a single geometry scale), so it maps to 0
    /// instead of dividing by zero.
    pub std: [f64; 3],
}

impl StandardScaler {
    /// Fits mean and population standard deviation (divisor `n`) per
    /// feature. An empty slice gives the identity scaler.
    pub fn fit(rows: &[[f64; 3]]) -> Self {
        let mut scaler = Self {
            mean: [0.0; 3],
            std: [1.0; 3],
        };
        let Some(first) = rows.first() else {
            return scaler;
        };
        let n = rows.len() as f64;
        for f in 0..3 {
            if rows.iter().all(|row| row[f] == first[f]) {
                scaler.mean[f] = first[f];
                continue;
            }
            let mean = rows.iter().map(|row| row[f]).sum::<f64>() / n;
            let variance = rows.iter().map(|row| (row[f] - mean).powi(2)).sum::<f64>() / n;
            scaler.mean[f] = mean;
            scaler.std[f] = variance.sqrt();
        }
        scaler
    }

    /// Standardises one design given in [`FEATURE_NAMES`](super::FEATURE_NAMES) order.
    pub fn transform(&self, x: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|f| (x[f] - self.mean[f]) / self.std[f])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn population_statistics() {
        let s = StandardScaler::fit(&[[1.0, 10.0, 0.9], [3.0, 20.0, 1.1]]);
        assert_eq!(s.mean[0], 2.0);
        assert_eq!(s.std[0], 1.0);
        assert_eq!(s.mean[1], 15.0);
        assert_eq!(s.std[1], 5.0);
        let z = s.transform([3.0, 10.0, 1.0]);
        assert_eq!(z[0], 1.0);
        assert_eq!(z[1], -1.0);
        assert!(z[2].abs() < 1e-12);
    }

    #[test]
    fn constant_feature_gets_unit_std_and_maps_to_zero() {
        // 0.1 is not exactly representable, so a naive mean would not be
        // exactly 0.1 and the tiny residual would explode when divided by a
        // tiny standard deviation.
        let rows: Vec<[f64; 3]> = (0..7).map(|i| [f64::from(i), 0.1, 0.1]).collect();
        let s = StandardScaler::fit(&rows);
        assert_eq!(s.std[1], 1.0);
        assert_eq!(s.std[2], 1.0);
        assert_eq!(s.mean[2], 0.1);
        assert_eq!(s.transform([3.0, 0.1, 0.1])[1..], [0.0, 0.0]);
        assert!(s.std[0] > 1.0);
    }

    #[test]
    fn empty_fit_is_identity() {
        let s = StandardScaler::fit(&[]);
        assert_eq!(s.transform([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]);
    }
}
