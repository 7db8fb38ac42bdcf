//! Thresholds fitted on the train split: where a rule baseline's top score is high enough to
//! name an object (its flag rule), and the ego-motion rule's go/stop threshold.
//!
//! Why fitted, and only on train: a hand-picked threshold would be tuned, knowingly or not, on
//! the numbers it is then judged by. The fit is a sweep over the midpoints between consecutive
//! distinct values (and one below them all), keeping the threshold with the best objective; a
//! tie keeps the lowest. Hand-written: a sorted sweep of a few thousand values.

/// What a fitted threshold maximises, over `(value, positive)` pairs with "positive" predicted
/// as `value > threshold`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// The share of pairs predicted right (the go/stop rule: go/stop accuracy is its metric).
    Accuracy,
    /// The mean of the true-positive and true-negative rates (naming: positives are the few
    /// ground-truth samples, so plain accuracy would favour never naming).
    BalancedAccuracy,
}

/// The best threshold, or `None` without pairs (or, for balanced accuracy, without both kinds).
pub fn fit_threshold(pairs: &[(f64, bool)], objective: Objective) -> Option<f64> {
    let mut pairs: Vec<(f64, bool)> = pairs
        .iter()
        .copied()
        .filter(|(v, _)| v.is_finite())
        .collect();
    if pairs.is_empty() {
        return None;
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let positives = pairs.iter().filter(|(_, p)| *p).count();
    let negatives = pairs.len() - positives;
    if objective == Objective::BalancedAccuracy && (positives == 0 || negatives == 0) {
        return None;
    }
    let score = |true_positives: usize, true_negatives: usize| match objective {
        Objective::Accuracy => (true_positives + true_negatives) as f64 / pairs.len() as f64,
        Objective::BalancedAccuracy => {
            (true_positives as f64 / positives as f64 + true_negatives as f64 / negatives as f64)
                / 2.0
        }
    };
    // Below every value: everything predicted positive.
    let mut best = (score(positives, 0), pairs[0].0 - 1.0);
    let (mut negatives_below, mut positives_below) = (0, 0);
    let mut i = 0;
    while i < pairs.len() {
        let value = pairs[i].0;
        while i < pairs.len() && pairs[i].0 == value {
            if pairs[i].1 {
                positives_below += 1;
            } else {
                negatives_below += 1;
            }
            i += 1;
        }
        let threshold = match pairs.get(i) {
            Some((next, _)) => (value + next) / 2.0,
            None => value,
        };
        let candidate = score(positives - positives_below, negatives_below);
        if candidate > best.0 {
            best = (candidate, threshold);
        }
    }
    Some(best.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_separable_set_is_cut_between_its_classes() {
        let pairs = [(1.0, false), (2.0, false), (3.0, true), (5.0, true)];
        assert_eq!(fit_threshold(&pairs, Objective::Accuracy), Some(2.5));
        assert_eq!(
            fit_threshold(&pairs, Objective::BalancedAccuracy),
            Some(2.5)
        );
    }

    #[test]
    fn balanced_accuracy_does_not_give_up_on_a_rare_class() {
        // Twenty negatives at 1..=20, positives at 15 and 25. Plain accuracy cuts at 22.5
        // (21/22 right, one positive missed); balanced accuracy at 14.5 (both positives, 14/20
        // negatives: 0.85 against 0.75).
        let mut pairs: Vec<(f64, bool)> = (1..=20).map(|v| (f64::from(v), false)).collect();
        pairs.extend([(15.0, true), (25.0, true)]);
        assert_eq!(fit_threshold(&pairs, Objective::Accuracy), Some(22.5));
        assert_eq!(
            fit_threshold(&pairs, Objective::BalancedAccuracy),
            Some(14.5)
        );
        // Only negatives: nothing to balance.
        assert_eq!(
            fit_threshold(&pairs[..20], Objective::BalancedAccuracy),
            None
        );
        assert_eq!(fit_threshold(&[], Objective::Accuracy), None);
    }

    #[test]
    fn everything_positive_fits_below_every_value() {
        let pairs = [(1.0, true), (2.0, true)];
        assert_eq!(fit_threshold(&pairs, Objective::Accuracy), Some(0.0));
    }
}
