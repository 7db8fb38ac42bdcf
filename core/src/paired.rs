//! Two models on the same clips (issue 26): which clips model B fixed, broke or still gets
//! wrong against model A, and McNemar's test on those paired verdicts.
//!
//! Why it is shaped so:
//! * **The verdicts are the clip list's.** A clip's verdict is judged by the server at the
//!   window the evaluation table's sample rule picks (`metrics::is_ground_truth_sample`, read
//!   by `service::clips::judge_clip`); this module never judges a window itself, it only pairs
//!   two verdicts, so the diff cannot disagree with the grid or the clip view.
//! * **Right means [`Verdict::Correct`]**; wrong and abstained are both "not right", as Acc
//!   counts an abstention on a clip with an object to find as a miss. A clip without a verdict
//!   under either model (not scored, no ground truth, no ground-truth sample) is no pair and is
//!   in no count.
//! * **McNemar's test reads only the discordant pairs** (b: A right, B wrong; c: A wrong, B
//!   right). Under the null hypothesis that both models are equally accurate each discordant
//!   clip is a fair coin, so with few of them (b + c < 25) the p-value is the exact two-sided
//!   binomial one; from 25 on the chi-square approximation with Edwards' continuity correction
//!   is close enough and is what tables of McNemar's test quote. The statistic is always the
//!   corrected chi-square (defined once b + c > 0), so a reader sees one number whichever p
//!   was used; `method` says which p it is. `docs/metrics.md` (section "Two models on the same
//!   clips") says the same for readers of the API.
//! * Pure arithmetic on counts (wasm-safe): the frontend may recompute nothing, but the server
//!   and the tests share one definition. `erfc` comes from `libm` (a kept crate) rather than a
//!   hand-written series.

use serde::{Deserialize, Serialize};

use crate::api::Verdict;
use crate::ids::TrackId;

/// How B's verdict on a clip relates to A's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum PairedClass {
    /// A wrong (or abstained), B right.
    Fixed,
    /// A right, B wrong (or abstained).
    Broken,
    /// Neither is right.
    StillWrong,
    /// Both are right.
    BothRight,
}

impl PairedClass {
    pub const ALL: [PairedClass; 4] = [
        PairedClass::Fixed,
        PairedClass::Broken,
        PairedClass::StillWrong,
        PairedClass::BothRight,
    ];

    /// The class of a clip whose verdicts under A and B are `a` and `b`.
    pub fn of(a: Verdict, b: Verdict) -> Self {
        match (is_right(a), is_right(b)) {
            (false, true) => PairedClass::Fixed,
            (true, false) => PairedClass::Broken,
            (false, false) => PairedClass::StillWrong,
            (true, true) => PairedClass::BothRight,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            PairedClass::Fixed => "fixed",
            PairedClass::Broken => "broken",
            PairedClass::StillWrong => "still_wrong",
            PairedClass::BothRight => "both_right",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.as_str() == s)
    }
}

/// Is a verdict a right answer (the only one Acc counts as a hit)?
pub fn is_right(verdict: Verdict) -> bool {
    verdict == Verdict::Correct
}

/// Did B name a different risk object than A (whatever either verdict)? Naming none counts as
/// an answer: A blaming track 3 and B blaming nobody is a change.
pub fn changed_risk_object(a: Option<TrackId>, b: Option<TrackId>) -> bool {
    a != b
}

/// The facet value of a clip whose risk object changed (beside the [`PairedClass`] values).
pub const CHANGED_OBJECT: &str = "changed_object";

/// Which p-value [`McNemar`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum McNemarMethod {
    /// b + c < 25: the exact two-sided binomial p (b ~ Binomial(b + c, ½)).
    ExactBinomial,
    /// b + c ≥ 25: chi-square with one degree of freedom, continuity-corrected.
    ChiSquareCorrected,
}

/// Below this many discordant pairs the exact binomial p is used.
pub const EXACT_BELOW: u64 = 25;

/// McNemar's test on `b` (A right, B wrong) and `c` (A wrong, B right) discordant pairs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct McNemar {
    pub b: u64,
    pub c: u64,
    /// (|b − c| − 1)² / (b + c), floored at 0 (|b − c| = 0 gives 0, not 1/(b + c)); `None`
    /// when there is no discordant pair.
    pub statistic: Option<f64>,
    /// Two-sided p-value; 1 when there is no discordant pair (no evidence either way).
    pub p: f64,
    pub method: McNemarMethod,
}

impl McNemar {
    pub fn test(b: u64, c: u64) -> Self {
        let n = b + c;
        let statistic = (n > 0).then(|| {
            let gap = (b.abs_diff(c) as f64 - 1.0).max(0.0);
            gap * gap / n as f64
        });
        if n < EXACT_BELOW {
            McNemar {
                b,
                c,
                statistic,
                p: exact_two_sided(b.min(c), n),
                method: McNemarMethod::ExactBinomial,
            }
        } else {
            // The chi-square(1) survival function: P(X > x) = erfc(sqrt(x / 2)).
            let x = statistic.unwrap_or(0.0);
            McNemar {
                b,
                c,
                statistic,
                p: libm::erfc((x / 2.0).sqrt()).clamp(0.0, 1.0),
                method: McNemarMethod::ChiSquareCorrected,
            }
        }
    }
}

/// 2 · P(X ≤ k) for X ~ Binomial(n, ½), capped at 1 (k is the smaller discordant count). The
/// terms are summed as C(n, i) / 2ⁿ built by ratios, exact enough for n < 25 in f64.
fn exact_two_sided(k: u64, n: u64) -> f64 {
    if n == 0 {
        return 1.0;
    }
    let mut term = 0.5f64.powi(n as i32); // C(n, 0) / 2ⁿ
    let mut tail = term;
    for i in 1..=k {
        term *= (n - i + 1) as f64 / i as f64;
        tail += term;
    }
    (2.0 * tail).min(1.0)
}

/// The paired counts of one group of clips (a scenario, or all of them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PairedCounts {
    /// Clips with a verdict under both models.
    pub n: u64,
    pub both_right: u64,
    /// A wrong, B right (McNemar's c).
    pub fixed: u64,
    /// A right, B wrong (McNemar's b).
    pub broken: u64,
    pub both_wrong: u64,
}

impl PairedCounts {
    pub fn add(&mut self, class: PairedClass) {
        self.n += 1;
        match class {
            PairedClass::Fixed => self.fixed += 1,
            PairedClass::Broken => self.broken += 1,
            PairedClass::StillWrong => self.both_wrong += 1,
            PairedClass::BothRight => self.both_right += 1,
        }
    }

    /// Counts the classes of every pair.
    pub fn of(classes: impl IntoIterator<Item = PairedClass>) -> Self {
        let mut counts = Self::default();
        for class in classes {
            counts.add(class);
        }
        counts
    }

    /// McNemar's test on these pairs (b = broken, c = fixed).
    pub fn mcnemar(&self) -> McNemar {
        McNemar::test(self.broken, self.fixed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn the_class_follows_the_two_verdicts_and_abstaining_is_not_right() {
        use Verdict::*;
        assert_eq!(PairedClass::of(Wrong, Correct), PairedClass::Fixed);
        assert_eq!(PairedClass::of(Abstained, Correct), PairedClass::Fixed);
        assert_eq!(PairedClass::of(Correct, Abstained), PairedClass::Broken);
        assert_eq!(PairedClass::of(Wrong, Abstained), PairedClass::StillWrong);
        assert_eq!(PairedClass::of(Correct, Correct), PairedClass::BothRight);
        for class in PairedClass::ALL {
            assert_eq!(PairedClass::parse(class.as_str()), Some(class));
        }
        assert_eq!(PairedClass::parse("changed"), None);
    }

    #[test]
    fn naming_nobody_is_a_different_answer_from_naming_someone() {
        assert!(changed_risk_object(Some(TrackId(3)), None));
        assert!(changed_risk_object(Some(TrackId(3)), Some(TrackId(4))));
        assert!(!changed_risk_object(Some(TrackId(3)), Some(TrackId(3))));
        assert!(!changed_risk_object(None, None));
    }

    #[test]
    fn few_discordant_pairs_get_the_exact_binomial_p() {
        // b = 1, c = 5, n = 6: P(X ≤ 1) = (1 + 6) / 64, two-sided 14/64 = 0.21875.
        let t = McNemar::test(1, 5);
        assert_eq!(t.method, McNemarMethod::ExactBinomial);
        assert!(close(t.p, 14.0 / 64.0), "{}", t.p);
        // Corrected statistic (|1 − 5| − 1)² / 6 = 9 / 6.
        assert!(close(t.statistic.expect("pairs"), 1.5));
        // b = 0, c = 10: 2 / 1024.
        assert!(close(McNemar::test(0, 10).p, 2.0 / 1024.0));
        // Balanced: 2 · P(X ≤ 3 | n = 6) = 2 · 42/64 > 1, capped at 1; the statistic is 0.
        let even = McNemar::test(3, 3);
        assert!(close(even.p, 1.0));
        assert!(close(even.statistic.expect("pairs"), 0.0));
        // Symmetric in which model is which.
        assert!(close(McNemar::test(5, 1).p, t.p));
    }

    #[test]
    fn no_discordant_pair_is_no_evidence() {
        let t = McNemar::test(0, 0);
        assert_eq!(t.statistic, None);
        assert!(close(t.p, 1.0));
        assert_eq!(t.method, McNemarMethod::ExactBinomial);
    }

    #[test]
    fn many_discordant_pairs_get_the_corrected_chi_square() {
        // b = 10, c = 20, n = 30: (|10 − 20| − 1)² / 30 = 81 / 30 = 2.7;
        // P(χ²₁ > 2.7) = erfc(sqrt(1.35)) = 0.100348 (R: pchisq(2.7, 1, lower = FALSE)).
        let t = McNemar::test(10, 20);
        assert_eq!(t.method, McNemarMethod::ChiSquareCorrected);
        assert!(close(t.statistic.expect("pairs"), 2.7));
        assert!((t.p - 0.100_348).abs() < 1e-5, "{}", t.p);
        // The boundary: 24 pairs are exact, 25 are not.
        assert_eq!(McNemar::test(12, 12).method, McNemarMethod::ExactBinomial);
        assert_eq!(
            McNemar::test(12, 13).method,
            McNemarMethod::ChiSquareCorrected
        );
        // b = 12, c = 13: statistic 0, p 1.
        assert!(close(McNemar::test(12, 13).p, 1.0));
        // χ² = 3.841459 is the 5 % point: b = 5, c = 25 gives (20 − 1)² / 30 = 12.0333,
        // p = erfc(sqrt(6.01667)) = 0.000523 (R: pchisq(12.0333, 1, lower = FALSE)).
        assert!((McNemar::test(5, 25).p - 0.000_523).abs() < 2e-6);
    }

    #[test]
    fn counts_tally_each_class_and_feed_mcnemar_broken_as_b() {
        use PairedClass::*;
        let counts = PairedCounts::of([Fixed, Fixed, Broken, StillWrong, BothRight, BothRight]);
        assert_eq!(
            counts,
            PairedCounts {
                n: 6,
                both_right: 2,
                fixed: 2,
                broken: 1,
                both_wrong: 1
            }
        );
        let t = counts.mcnemar();
        assert_eq!((t.b, t.c), (1, 2));
        // 2 · P(X ≤ 1 | n = 3) = 2 · 4/8 = 1.
        assert!(close(t.p, 1.0));
    }
}
