//! Inter-reviewer agreement: Cohen's kappa over the doubly-labelled clips (issue 26).
//!
//! Why it is shaped so: κ corrects the share of clips two reviewers agree on for the share
//! they would agree on by chance, given how often each of them uses each category. It is
//! computed here, in core, so the server's answer and anything that re-checks it (the browser,
//! a script) read one definition; the categories are plain strings so the same function scores
//! the risk object and go/stop.
//!
//! The categories, per clip (a clip's label has one window, so a clip-window is a clip):
//! * **risk object**: the label's risk-object ids, sorted and joined with `+` (`"3"`, `"2+5"`),
//!   or `"none"` when the label names no object (cause `none`, a light, a sign, other). A label
//!   naming two objects is one category of its own: agreeing on one of them is not agreeing.
//! * **go/stop**: `"go"` when the label's cause is `none` (nothing made the driver stop: the
//!   driver went), else `"stop"`.
//!
//! With p_o the share of clips both reviewers put in the same category and p_e = Σ_c p_A(c)
//! p_B(c) (each reviewer's own share of category c), κ = (p_o − p_e) / (1 − p_e). When p_e = 1
//! (both reviewers used one and the same category for every clip) κ is undefined: `kappa` is
//! `None` and the screen says so rather than print a number. See docs/metrics.md.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::api::{LabelCause, LabelState};

/// Cohen's kappa of one pair of raters, with what it was computed from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Kappa {
    /// Clips rated by both.
    pub n: u64,
    /// p_o: the share of clips both put in the same category.
    pub observed: f64,
    /// p_e: the agreement expected by chance from each rater's own category shares.
    pub expected: f64,
    /// (p_o − p_e) / (1 − p_e); `None` when p_e = 1 (or n = 0): undefined.
    pub kappa: Option<f64>,
}

/// Cohen's kappa of paired ratings `(rater A's category, rater B's category)`.
pub fn cohen_kappa<S: AsRef<str>>(pairs: &[(S, S)]) -> Kappa {
    let n = pairs.len();
    if n == 0 {
        return Kappa {
            n: 0,
            observed: 0.0,
            expected: 0.0,
            kappa: None,
        };
    }
    let mut first: BTreeMap<&str, usize> = BTreeMap::new();
    let mut second: BTreeMap<&str, usize> = BTreeMap::new();
    let mut agree = 0usize;
    for (a, b) in pairs {
        let (a, b) = (a.as_ref(), b.as_ref());
        *first.entry(a).or_default() += 1;
        *second.entry(b).or_default() += 1;
        if a == b {
            agree += 1;
        }
    }
    let total = n as f64;
    let observed = agree as f64 / total;
    let expected: f64 = first
        .iter()
        .map(|(category, &count_a)| {
            let count_b = second.get(category).copied().unwrap_or(0);
            (count_a as f64 / total) * (count_b as f64 / total)
        })
        .sum();
    // p_e = 1 exactly when both raters used one single, shared category; floating sums of
    // products of shares can land a hair below 1, hence the tolerance.
    let kappa = if (1.0 - expected).abs() < 1e-12 {
        None
    } else {
        Some((observed - expected) / (1.0 - expected))
    };
    Kappa {
        n: n as u64,
        observed,
        expected,
        kappa,
    }
}

/// A label's risk-object category (see the module header).
pub fn risk_category(label: &LabelState) -> String {
    let mut ids: Vec<u32> = label.risk_objects.iter().map(|t| t.0).collect();
    ids.sort_unstable();
    ids.dedup();
    if ids.is_empty() {
        "none".to_owned()
    } else {
        ids.iter().map(u32::to_string).collect::<Vec<_>>().join("+")
    }
}

/// A label's go/stop category (see the module header).
pub fn go_stop_category(label: &LabelState) -> &'static str {
    if label.cause == LabelCause::None {
        "go"
    } else {
        "stop"
    }
}

/// κ on the risk object and on go/stop over pairs of labels of the same clips.
pub fn label_agreement(pairs: &[(&LabelState, &LabelState)]) -> (Kappa, Kappa) {
    let risk: Vec<(String, String)> = pairs
        .iter()
        .map(|(a, b)| (risk_category(a), risk_category(b)))
        .collect();
    let go_stop: Vec<(&str, &str)> = pairs
        .iter()
        .map(|(a, b)| (go_stop_category(a), go_stop_category(b)))
        .collect();
    (cohen_kappa(&risk), cohen_kappa(&go_stop))
}

// ---------------------------------------------------------------------------------------------
// The API bodies of the disagreement queue, adjudication and double labelling. They live here,
// beside the κ they feed, rather than in `api.rs`, so this feature's vocabulary is in one file.

/// The admin setting "share of clips to label twice" (`GET`/`PUT /api/settings/double-labelling`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct DoubleLabelSettings {
    /// 0 ..= 1: the share of clips that get a second, blind label. A clip is chosen when the
    /// hash of its key falls below the share, so raising it only ever adds clips.
    pub share: f64,
    pub updated_by: Option<String>,
    pub updated_at: Option<String>,
    /// Clips of every data set chosen at this share.
    #[serde(default)]
    pub assigned_clips: u64,
}

/// `PUT /api/settings/double-labelling`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct DoubleLabelUpdate {
    pub share: f64,
}

/// `GET /api/clips/{id}/double-label`: what the caller is asked for on this clip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct DoubleLabelStatus {
    /// The clip is one of the share chosen for two labels.
    pub assigned: bool,
    /// The caller is the clip's second reviewer: the first label is hidden from them until
    /// theirs is saved, and what they save is the second label, not the ground truth.
    pub blind_second_label: bool,
    /// The caller's second label is saved (the first is then shown in the queue).
    pub second_saved: bool,
    /// An admin has adjudicated this clip.
    pub adjudicated: bool,
}

/// What kind of disagreement between the model and a reviewer's label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum ModelDisagreementKind {
    /// The label says the driver stopped and names risk objects; the model's pick is another
    /// object (or none). Ranked by the model's margin: its top risk score minus the next one.
    RiskObject,
    /// The label and the model differ on go/stop (the label says the driver went and the model
    /// P(go) < 0.5, or the label says stop and P(go) ≥ 0.5). Ranked by |P(go) − 0.5|.
    GoStop,
}

/// One row of the model-against-reviewer list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ModelDisagreement {
    pub id: crate::api::ClipKey,
    pub dataset: String,
    pub clip: crate::ClipId,
    pub scenario: crate::Scenario,
    pub kind: ModelDisagreementKind,
    /// The reviewer's label (the clip's ground truth).
    pub label: crate::api::ReviewLabel,
    /// The model's pick at the judged window (the abstaining rule's answer).
    pub model_pick: Option<crate::TrackId>,
    pub model_p_go: Option<f32>,
    /// How sure the model is of what contradicts the label: the score gap for
    /// [`ModelDisagreementKind::RiskObject`], |P(go) − 0.5| for [`ModelDisagreementKind::GoStop`].
    /// The list is sorted by it, largest first.
    pub rank_value: f32,
}

/// One row of the reviewer-against-reviewer list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ReviewerDisagreement {
    pub id: crate::api::ClipKey,
    pub dataset: String,
    pub clip: crate::ClipId,
    pub scenario: crate::Scenario,
    /// The first label (the clip's current ground truth).
    pub first: crate::api::ReviewLabel,
    /// The blind second label.
    pub second: crate::api::ReviewLabel,
    /// They differ on the risk object ([`risk_category`]) and/or on go/stop.
    pub risk_object_differs: bool,
    pub go_stop_differs: bool,
}

/// `GET /api/disagreements`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct DisagreementQueue {
    /// The model the first list is of.
    pub model: Option<crate::api::ModelRef>,
    pub model_disagreements: Vec<ModelDisagreement>,
    pub reviewer_disagreements: Vec<ReviewerDisagreement>,
    /// Clips the caller is asked to label blind (assigned, labelled once by someone else).
    pub blind_for_you: Vec<crate::api::ClipRef>,
    pub settings: DoubleLabelSettings,
}

/// Which label an adjudication makes the ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum AdjudicationPick {
    /// The first reviewer's label.
    First,
    /// The second (blind) reviewer's label.
    Second,
    /// A label the admin writes (`label`).
    New,
}

impl AdjudicationPick {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::First => "first",
            Self::Second => "second",
            Self::New => "new",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        [Self::First, Self::Second, Self::New]
            .into_iter()
            .find(|p| p.as_str() == s)
    }
}

/// `POST /api/clips/{id}/adjudication`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct AdjudicateRequest {
    pub pick: AdjudicationPick,
    /// The admin's own label, with `pick: new` only (its `version` is ignored).
    #[serde(default)]
    pub label: Option<crate::api::LabelUpdate>,
}

/// One adjudication, as audited.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Adjudication {
    pub id: i64,
    pub dataset: String,
    pub clip: crate::ClipId,
    pub admin: String,
    pub at: String,
    pub pick: AdjudicationPick,
    pub first_reviewer: String,
    pub first: LabelState,
    pub second_reviewer: String,
    pub second: LabelState,
    /// The ground truth before (the first label as it then was).
    pub previous_ground_truth: Option<LabelState>,
    /// The ground truth it wrote, and the label version that holds it.
    pub ground_truth: LabelState,
    pub ground_truth_version: u32,
}

/// `GET /api/agreement`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct AgreementResponse {
    pub dataset: String,
    /// Clips with two reviewers' labels (first and blind second), adjudicated or not.
    pub doubly_labelled: u64,
    pub risk_object: Kappa,
    pub go_stop: Kappa,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TrackId;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn the_textbook_two_by_two_table() {
        // A: yes/no table with 20 both-yes, 5 A-yes-B-no, 10 A-no-B-yes, 15 both-no (n = 50):
        // p_o = 35/50 = 0.7; A says yes 25/50, B says yes 30/50;
        // p_e = 0.5·0.6 + 0.5·0.4 = 0.5; κ = (0.7 − 0.5) / 0.5 = 0.4.
        let mut pairs = Vec::new();
        pairs.extend(std::iter::repeat_n(("yes", "yes"), 20));
        pairs.extend(std::iter::repeat_n(("yes", "no"), 5));
        pairs.extend(std::iter::repeat_n(("no", "yes"), 10));
        pairs.extend(std::iter::repeat_n(("no", "no"), 15));
        let k = cohen_kappa(&pairs);
        assert_eq!(k.n, 50);
        assert!(close(k.observed, 0.7));
        assert!(close(k.expected, 0.5));
        assert!(close(k.kappa.expect("defined"), 0.4));
    }

    #[test]
    fn three_categories_by_hand() {
        // Pairs: (1,1) (1,2) (2,2) (none,none): p_o = 3/4.
        // A: 1 → 2/4, 2 → 1/4, none → 1/4; B: 1 → 1/4, 2 → 2/4, none → 1/4.
        // p_e = 2/16 + 2/16 + 1/16 = 5/16; κ = (12/16 − 5/16) / (11/16) = 7/11.
        let pairs = [("1", "1"), ("1", "2"), ("2", "2"), ("none", "none")];
        let k = cohen_kappa(&pairs);
        assert!(close(k.expected, 5.0 / 16.0));
        assert!(close(k.kappa.expect("defined"), 7.0 / 11.0));
    }

    #[test]
    fn perfect_disagreement_on_two_balanced_categories_is_minus_one() {
        let k = cohen_kappa(&[("go", "stop"), ("stop", "go")]);
        assert!(close(k.observed, 0.0));
        assert!(close(k.expected, 0.5));
        assert!(close(k.kappa.expect("defined"), -1.0));
    }

    #[test]
    fn one_shared_category_everywhere_leaves_kappa_undefined() {
        let k = cohen_kappa(&[("stop", "stop"), ("stop", "stop")]);
        assert!(close(k.observed, 1.0));
        assert_eq!(k.kappa, None);
        assert_eq!(cohen_kappa::<&str>(&[]).kappa, None);
    }

    #[test]
    fn label_categories_follow_the_documented_rule() {
        let label = |ids: &[u32], cause| LabelState {
            risk_objects: ids.iter().map(|&i| TrackId(i)).collect(),
            cause,
            window: None,
            ambiguous: false,
            comment: String::new(),
        };
        assert_eq!(risk_category(&label(&[5, 2], LabelCause::Object)), "2+5");
        assert_eq!(risk_category(&label(&[], LabelCause::TrafficLight)), "none");
        assert_eq!(go_stop_category(&label(&[], LabelCause::None)), "go");
        assert_eq!(go_stop_category(&label(&[], LabelCause::StopSign)), "stop");
        // Two clips: the reviewers agree on the first's object, not the second's; both stop.
        let (a1, b1) = (
            label(&[1], LabelCause::Object),
            label(&[1], LabelCause::Object),
        );
        let (a2, b2) = (
            label(&[1], LabelCause::Object),
            label(&[2], LabelCause::Object),
        );
        let (risk, go_stop) = label_agreement(&[(&a1, &b1), (&a2, &b2)]);
        // p_o = 1/2; A: 1 → 1; B: 1 → 1/2, 2 → 1/2; p_e = 1/2: κ = 0.
        assert!(close(risk.kappa.expect("defined"), 0.0));
        assert_eq!(go_stop.kappa, None);
        assert_eq!(go_stop.n, 2);
    }
}
