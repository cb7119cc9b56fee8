//! Classification metrics of the engagement classifier.

use serde::{Deserialize, Serialize};

/// Probability at or above which a design is predicted to engage.
pub(super) const THRESHOLD: f64 = 0.5;

/// Binary-classification metrics; "positive" means engaged.
///
/// Counts use the decision rule `probability >= 0.5`. All ratios are
/// dimensionless in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// (tp + tn) / n; 0 for no samples.
    pub accuracy: f64,
    /// tp / (tp + fp); 0 when nothing is predicted positive.
    pub precision: f64,
    /// tp / (tp + fn); 0 when there are no positives.
    pub recall: f64,
    /// 2·tp / (2·tp + fp + fn), the harmonic mean of precision and recall;
    /// 0 when that denominator is 0.
    pub f1: f64,
    /// Area under the ROC curve by the rank (Mann–Whitney U) formula with
    /// tied probabilities given their average rank; NaN when the labels
    /// hold only one class.
    pub roc_auc: f64,
    /// True positives.
    pub tp: usize,
    /// False positives.
    pub fp: usize,
    /// True negatives.
    pub tn: usize,
    /// False negatives.
    pub fn_: usize,
}

fn ratio(numerator: usize, denominator: usize) -> f64 {
    if denominator == 0 {
        0.0
    } else {
        numerator as f64 / denominator as f64
    }
}

/// Metrics of predicted engagement `probabilities` against the true
/// `labels` (`true` = engaged).
///
/// # Panics
/// If the two slices differ in length.
pub fn metrics(probabilities: &[f64], labels: &[bool]) -> Metrics {
    assert_eq!(
        probabilities.len(),
        labels.len(),
        "metrics: one label per probability"
    );
    let (mut tp, mut fp, mut tn, mut fn_) = (0, 0, 0, 0);
    for (&p, &engaged) in probabilities.iter().zip(labels) {
        match (p >= THRESHOLD, engaged) {
            (true, true) => tp += 1,
            (true, false) => fp += 1,
            (false, false) => tn += 1,
            (false, true) => fn_ += 1,
        }
    }
    Metrics {
        accuracy: ratio(tp + tn, labels.len()),
        precision: ratio(tp, tp + fp),
        recall: ratio(tp, tp + fn_),
        f1: ratio(2 * tp, 2 * tp + fp + fn_),
        roc_auc: roc_auc(probabilities, labels),
        tp,
        fp,
        tn,
        fn_,
    }
}

/// `AUC = (R⁺ - n⁺(n⁺+1)/2) / (n⁺·n⁻)`, with `R⁺` the sum of the
/// (1-based, tie-averaged) ranks of the positives.
fn roc_auc(probabilities: &[f64], labels: &[bool]) -> f64 {
    let n_pos = labels.iter().filter(|&&l| l).count();
    let n_neg = labels.len() - n_pos;
    if n_pos == 0 || n_neg == 0 {
        return f64::NAN;
    }
    let mut order: Vec<usize> = (0..probabilities.len()).collect();
    order.sort_by(|&a, &b| probabilities[a].total_cmp(&probabilities[b]));

    let mut positive_rank_sum = 0.0;
    let mut start = 0;
    while start < order.len() {
        let value = probabilities[order[start]];
        let end = order[start..]
            .iter()
            .position(|&i| probabilities[i] != value)
            .map_or(order.len(), |offset| start + offset);
        // Ranks start..end (0-based) share the average 1-based rank.
        let average_rank = (start + end + 1) as f64 / 2.0;
        let positives = order[start..end].iter().filter(|&&i| labels[i]).count();
        positive_rank_sum += average_rank * positives as f64;
        start = end;
    }
    let (n_pos, n_neg) = (n_pos as f64, n_neg as f64);
    (positive_rank_sum - n_pos * (n_pos + 1.0) / 2.0) / (n_pos * n_neg)
}

#[cfg(test)]
mod tests {
    use super::super::rng::{Rng, Stream};
    use super::*;

    #[test]
    fn hand_computed_example_with_ties() {
        let p = [0.2, 0.5, 0.5, 0.9, 0.5];
        let y = [false, true, false, true, true];
        let m = metrics(&p, &y);
        assert_eq!((m.tp, m.fp, m.tn, m.fn_), (3, 1, 1, 0));
        assert_eq!(m.accuracy, 0.8);
        assert_eq!(m.precision, 0.75);
        assert_eq!(m.recall, 1.0);
        assert!((m.f1 - 6.0 / 7.0).abs() < 1e-15);
        // Pairs (pos, neg): (.5,.2)=1 (.5,.5)=½ (.9,.2)=1 (.9,.5)=1 (.5,.2)=1 (.5,.5)=½.
        assert!((m.roc_auc - 5.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn classic_auc_example() {
        let m = metrics(&[0.1, 0.4, 0.35, 0.8], &[false, false, true, true]);
        assert!((m.roc_auc - 0.75).abs() < 1e-15);
        assert_eq!((m.tp, m.fp, m.tn, m.fn_), (1, 0, 2, 1));
        assert_eq!(m.precision, 1.0);
        assert_eq!(m.recall, 0.5);
    }

    #[test]
    fn zero_denominators_give_zero_and_single_class_auc_is_nan() {
        let m = metrics(&[0.1, 0.2], &[false, false]);
        assert_eq!((m.precision, m.recall, m.f1), (0.0, 0.0, 0.0));
        assert_eq!(m.accuracy, 1.0);
        assert!(m.roc_auc.is_nan());
        let empty = metrics(&[], &[]);
        assert_eq!(empty.accuracy, 0.0);
    }

    #[test]
    fn rank_auc_equals_pairwise_auc() {
        let mut rng = Rng::new(9, Stream::Split);
        // Coarse probabilities force many ties.
        let p: Vec<f64> = (0..200)
            .map(|_| (rng.next_f64() * 10.0).floor() / 10.0)
            .collect();
        let y: Vec<bool> = p.iter().map(|&x| rng.next_f64() < x).collect();
        let mut wins = 0.0;
        let mut pairs = 0.0;
        for (i, &pi) in p.iter().enumerate() {
            for (j, &pj) in p.iter().enumerate() {
                if y[i] && !y[j] {
                    pairs += 1.0;
                    wins += if pi > pj {
                        1.0
                    } else if pi == pj {
                        0.5
                    } else {
                        0.0
                    };
                }
            }
        }
        assert!((roc_auc(&p, &y) - wins / pairs).abs() < 1e-12);
    }

    #[test]
    fn serde_round_trip() {
        let m = metrics(&[0.1, 0.4, 0.35, 0.8], &[false, false, true, true]);
        let json = serde_json::to_string(&m).expect("serialise");
        let back: Metrics = serde_json::from_str(&json).expect("deserialise");
        assert_eq!(back, m);
    }
}
