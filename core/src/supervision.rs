//! What a model's training labels were, named for what they are (issue 28, item 1).
//!
//! Why it exists: a learned model's number means little until one knows what it was taught
//! with. The paper's only supervision is go/stop ("weakly supervised"); the shipped
//! `counterfactual` scheme reads the simulator's counterfactual records, the very facts the risk
//! labels are made of and something real footage never has ("simulator-supervised", an upper
//! bound); a model trained from reviewers' risk labels is "reviewer-supervised" by so many
//! reviewed clips. Every screen and table that shows a model's number names it with these words.
//!
//! Why it is shaped so:
//! * one definition in core, so `causeway evaluate`, the API and the wasm explorer say the same
//!   words (the frontend depends only on this crate);
//! * read from the model card ([`Supervision::from_card`]): the card's `supervision` field when
//!   present (written by `models/src/causeway_train/export.py`, plus `reviewed_clips` for a
//!   reviewer-supervised model), else derived from `trained_with_intervention` and
//!   `training.scheme` by the same rule as export.py's `supervision()`. A card that names none
//!   and cannot be derived is [`Supervision::Unknown`] ("supervision not recorded"): never
//!   guessed;
//! * encoded in JSON as its words (one string), and read back from them, so `--json` files and
//!   API bodies stay readable and old files (without the field) still parse.

use std::fmt;

use serde::{Deserialize, Serialize};

/// A model's supervision (or a rule's lack of training).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub enum Supervision {
    /// Trained from go/stop labels only, the paper's setting. `detail` says how (e.g.
    /// "leak-free matched holes", "no intervention") where the card says.
    Weak { detail: Option<String> },
    /// Trained on the simulator's counterfactual records: an upper bound real footage cannot have.
    Simulator { detail: Option<String> },
    /// Counterfactual supervision from reviewers' risk labels on `clips` clips, go/stop on the rest.
    Reviewer { clips: u64 },
    /// A hand-written rule baseline: nothing was trained.
    Rule,
    /// The card names a supervision this build does not know: shown in the card's own words.
    Other(String),
    /// The card neither records its supervision nor says enough to derive it (and a body or
    /// table written before supervision was recorded).
    #[default]
    Unknown,
}

const WEAK: &str = "weakly supervised (go/stop only)";
const SIMULATOR: &str = "simulator-supervised (counterfactual records)";
const REVIEWER: &str = "reviewer-supervised";
const RULE: &str = "rule (no trained model)";
const UNKNOWN: &str = "supervision not recorded";

/// export.py's weak-scheme cards say "go/stop labels" where the issue's headline says
/// "go/stop only"; both are read.
const WEAK_CARD_PREFIXES: [&str; 2] = [
    "weakly supervised (go/stop only",
    "weakly supervised (go/stop labels",
];

impl Supervision {
    /// The words of a table, an API body and a model card: the issue's headline, then any
    /// detail after a semicolon (e.g. "weakly supervised (go/stop only); leak-free matched holes").
    pub fn words(&self) -> String {
        let with = |head: &str, detail: &Option<String>| match detail {
            Some(d) => format!("{head}; {d}"),
            None => head.to_owned(),
        };
        match self {
            Supervision::Weak { detail } => with(WEAK, detail),
            Supervision::Simulator { detail } => with(SIMULATOR, detail),
            Supervision::Reviewer { clips } => {
                format!(
                    "{REVIEWER} ({clips} reviewed clip{})",
                    if *clips == 1 { "" } else { "s" }
                )
            }
            Supervision::Rule => RULE.to_owned(),
            Supervision::Other(words) => words.clone(),
            Supervision::Unknown => UNKNOWN.to_owned(),
        }
    }

    /// The few words beside a model's name in a picker.
    pub fn short(&self) -> String {
        match self {
            Supervision::Weak { .. } => "weakly supervised".to_owned(),
            Supervision::Simulator { .. } => "simulator-supervised".to_owned(),
            Supervision::Reviewer { clips } => format!("reviewer-supervised, {clips} clips"),
            Supervision::Rule => "rule".to_owned(),
            Supervision::Other(words) => words.clone(),
            Supervision::Unknown => UNKNOWN.to_owned(),
        }
    }

    /// What the model was taught with, in plain words for people who do not read tables (the
    /// presenter), as the rest of a sentence whose subject is the model ("The model, NAME, …").
    pub fn predicate(&self) -> String {
        match self {
            Supervision::Weak { .. } => "was trained from go/stop labels only (weakly supervised), the paper's setting: nobody told it which object was the cause.".to_owned(),
            Supervision::Simulator { .. } => "was trained on the simulator's counterfactual records (simulator-supervised): an upper bound that real footage, which has no such records, cannot reach.".to_owned(),
            Supervision::Reviewer { clips } => format!(
                "was trained with reviewers' risk labels on {clips} clip{} and go/stop labels on the rest (reviewer-supervised).",
                if *clips == 1 { "" } else { "s" }
            ),
            Supervision::Rule => "is a hand-written rule: nothing was trained.".to_owned(),
            Supervision::Other(words) => format!("was trained so, its card says: {words}."),
            Supervision::Unknown => "has a card that does not record what it was trained with (supervision not recorded).".to_owned(),
        }
    }

    /// Whether a model was taught with facts real footage cannot supply.
    pub fn is_upper_bound(&self) -> bool {
        matches!(self, Supervision::Simulator { .. })
    }

    /// Reads the words back ([`Supervision::words`]' inverse; also export.py's card strings).
    /// Words it does not know become [`Supervision::Other`], kept verbatim.
    pub fn parse(words: &str) -> Supervision {
        let words = words.trim();
        if words.is_empty() || words == UNKNOWN {
            return Supervision::Unknown;
        }
        if words == RULE {
            return Supervision::Rule;
        }
        for prefix in WEAK_CARD_PREFIXES {
            if let Some(rest) = words.strip_prefix(prefix) {
                return Supervision::Weak {
                    detail: detail_after(rest),
                };
            }
        }
        if let Some(rest) = words.strip_prefix("simulator-supervised (counterfactual records") {
            return Supervision::Simulator {
                detail: detail_after(rest),
            };
        }
        if let Some(rest) = words.strip_prefix(REVIEWER) {
            // "reviewer-supervised (N reviewed clip[s])"
            let digits: String = rest
                .trim_start()
                .trim_start_matches('(')
                .chars()
                .take_while(char::is_ascii_digit)
                .collect();
            if let Ok(clips) = digits.parse() {
                return Supervision::Reviewer { clips };
            }
        }
        Supervision::Other(words.to_owned())
    }

    /// A model card's supervision (`docs/model-contract.md`, "Supervision"). The card's own
    /// `supervision` wins; a reviewer-supervised card's `reviewed_clips` gives the count (the
    /// structured field over the number in the words). Without the field it is derived as
    /// export.py's `supervision()` does: no intervention ⇒ weak; scheme `counterfactual` ⇒
    /// simulator; `matched`, `balanced`, `paper` or none ⇒ weak. Anything else (a detector's
    /// card, a card without `trained_with_intervention`, an unknown scheme) is
    /// [`Supervision::Unknown`].
    pub fn from_card(card: &serde_json::Value) -> Supervision {
        let reviewed_clips = card
            .get("reviewed_clips")
            .and_then(serde_json::Value::as_u64);
        if let Some(words) = card.get("supervision").and_then(serde_json::Value::as_str) {
            return match (Supervision::parse(words), reviewed_clips) {
                (Supervision::Reviewer { .. }, Some(clips)) => Supervision::Reviewer { clips },
                (Supervision::Other(w), Some(clips)) if w.starts_with(REVIEWER) => {
                    Supervision::Reviewer { clips }
                }
                (parsed, _) => parsed,
            };
        }
        let weak = |detail: &str| Supervision::Weak {
            detail: Some(detail.to_owned()),
        };
        match card
            .get("trained_with_intervention")
            .and_then(serde_json::Value::as_bool)
        {
            Some(false) => weak("no intervention"),
            Some(true) => {
                let Some(training) = card.get("training").and_then(serde_json::Value::as_object)
                else {
                    return Supervision::Unknown;
                };
                match training.get("scheme") {
                    None | Some(serde_json::Value::Null) => Supervision::Weak { detail: None },
                    Some(serde_json::Value::String(scheme)) => match scheme.as_str() {
                        "counterfactual" => Supervision::Simulator { detail: None },
                        "matched" => weak("leak-free matched holes"),
                        "balanced" => weak("balanced holes"),
                        "paper" => weak("the paper's Algorithm 1"),
                        "reviewed" => reviewed_clips.map_or(Supervision::Unknown, |clips| {
                            Supervision::Reviewer { clips }
                        }),
                        _ => Supervision::Unknown,
                    },
                    Some(_) => Supervision::Unknown,
                }
            }
            None => Supervision::Unknown,
        }
    }
}

/// The detail after a known headline: "; X)" or ", X)" (export.py's forms) or ")" + "; X"
/// (ours). `None` when there is none.
fn detail_after(rest: &str) -> Option<String> {
    let rest = rest.trim();
    let detail = if let Some(inner) = rest.strip_prefix(';').or_else(|| rest.strip_prefix(',')) {
        inner.trim().strip_suffix(')').unwrap_or(inner.trim())
    } else {
        let after = rest.strip_prefix(')').unwrap_or(rest).trim();
        after.strip_prefix(';').unwrap_or(after).trim()
    };
    (!detail.is_empty()).then(|| detail.to_owned())
}

impl fmt::Display for Supervision {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.words())
    }
}

impl Serialize for Supervision {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.words())
    }
}

impl<'de> Deserialize<'de> for Supervision {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let words = String::deserialize(deserializer)?;
        Ok(Supervision::parse(&words))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn shipped_card(name: &str) -> serde_json::Value {
        let path = format!("{}/../models/{name}.card.json", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
    }

    #[test]
    fn every_shipped_card_names_its_supervision() {
        let dir = format!("{}/../models", env!("CARGO_MANIFEST_DIR"));
        let mut seen = Vec::new();
        for entry in std::fs::read_dir(&dir).expect("models/ is readable") {
            let path = entry.expect("a directory entry").path();
            let Some(file) = path.file_name().and_then(|f| f.to_str()) else {
                continue;
            };
            let Some(name) = file.strip_suffix(".card.json") else {
                continue;
            };
            let expected = match name {
                "causeway-synth-v2"
                | "causeway-synth-v2-attention"
                | "causeway-synth-v2-boxes"
                | "causeway-synth-v3"
                | "causeway-synth-v3-boxes" => Supervision::Simulator { detail: None },
                "causeway-synth-v2-pixel" => Supervision::Weak {
                    detail: Some("no intervention".into()),
                },
                // Not a driving model: it has no go/stop supervision to name.
                "causeway-detector-v1" => Supervision::Unknown,
                other => panic!("a new shipped card {other}: say here what it was trained with"),
            };
            assert_eq!(
                Supervision::from_card(&shipped_card(name)),
                expected,
                "{name}"
            );
            seen.push(name.to_owned());
        }
        assert_eq!(seen.len(), 7, "{seen:?}");
    }

    #[test]
    fn the_reference_says_simulator_supervised_in_the_issues_words() {
        let s = Supervision::from_card(&shipped_card("causeway-synth-v2"));
        assert_eq!(s.words(), "simulator-supervised (counterfactual records)");
        assert!(s.is_upper_bound());
        assert!(
            s.predicate().contains("simulator-supervised"),
            "{}",
            s.predicate()
        );
        let pixel = Supervision::from_card(&shipped_card("causeway-synth-v2-pixel"));
        assert_eq!(
            pixel.words(),
            "weakly supervised (go/stop only); no intervention"
        );
        assert!(!pixel.is_upper_bound());
    }

    #[test]
    fn derived_from_the_scheme_when_the_card_names_none() {
        let card = |with: bool, scheme: serde_json::Value| json!({"trained_with_intervention": with, "training": {"scheme": scheme}});
        let weak = |d: &str| Supervision::Weak {
            detail: Some(d.into()),
        };
        assert_eq!(
            Supervision::from_card(&card(true, json!("counterfactual"))),
            Supervision::Simulator { detail: None }
        );
        assert_eq!(
            Supervision::from_card(&card(true, json!("matched"))),
            weak("leak-free matched holes")
        );
        assert_eq!(
            Supervision::from_card(&card(true, json!("balanced"))),
            weak("balanced holes")
        );
        assert_eq!(
            Supervision::from_card(&card(true, json!("paper"))),
            weak("the paper's Algorithm 1")
        );
        assert_eq!(
            Supervision::from_card(&card(true, json!(null))),
            Supervision::Weak { detail: None }
        );
        // No intervention is go/stop only, whatever the scheme says.
        assert_eq!(
            Supervision::from_card(&card(false, json!("counterfactual"))),
            weak("no intervention")
        );
    }

    #[test]
    fn never_guessed() {
        for card in [
            json!({}),
            json!({"training": {"scheme": "counterfactual"}}),
            json!({"trained_with_intervention": true}),
            json!({"trained_with_intervention": true, "training": {"scheme": "dreamt-up"}}),
            json!({"trained_with_intervention": true, "training": {"scheme": 3}}),
            json!({"trained_with_intervention": "yes", "training": {"scheme": "matched"}}),
            json!({"trained_with_intervention": true, "training": {"scheme": "reviewed"}}),
        ] {
            let s = Supervision::from_card(&card);
            assert_eq!(s, Supervision::Unknown, "{card}");
            assert_eq!(s.words(), "supervision not recorded");
        }
    }

    #[test]
    fn the_cards_own_words_win() {
        // export.py's strings, as its cards carry them.
        let cases = [
            (
                "simulator-supervised (counterfactual records)",
                Supervision::Simulator { detail: None },
            ),
            (
                "weakly supervised (go/stop labels; leak-free matched holes)",
                Supervision::Weak {
                    detail: Some("leak-free matched holes".into()),
                },
            ),
            (
                "weakly supervised (go/stop labels, no intervention)",
                Supervision::Weak {
                    detail: Some("no intervention".into()),
                },
            ),
            (
                "weakly supervised (go/stop labels; the paper's Algorithm 1)",
                Supervision::Weak {
                    detail: Some("the paper's Algorithm 1".into()),
                },
            ),
            (
                "reviewer-supervised (100 reviewed clips)",
                Supervision::Reviewer { clips: 100 },
            ),
            (
                "reviewer-supervised (1 reviewed clip)",
                Supervision::Reviewer { clips: 1 },
            ),
        ];
        for (words, expected) in cases {
            // Even where the scheme would say otherwise.
            let card = json!({"supervision": words, "trained_with_intervention": false});
            assert_eq!(Supervision::from_card(&card), expected, "{words}");
        }
        let other = json!({"supervision": "self-supervised (a future scheme)"});
        assert_eq!(
            Supervision::from_card(&other).words(),
            "self-supervised (a future scheme)"
        );
    }

    #[test]
    fn a_reviewer_card_counts_its_reviewed_clips() {
        let card = json!({
            "supervision": "reviewer-supervised (25 reviewed clips)",
            "reviewed_clips": 25,
            "trained_with_intervention": true,
            "training": {"scheme": "reviewed"},
        });
        let s = Supervision::from_card(&card);
        assert_eq!(s, Supervision::Reviewer { clips: 25 });
        assert_eq!(s.words(), "reviewer-supervised (25 reviewed clips)");
        assert_eq!(s.short(), "reviewer-supervised, 25 clips");
        // The structured count is the authority over the number in the words.
        let disagreeing =
            json!({"supervision": "reviewer-supervised (9 reviewed clips)", "reviewed_clips": 50});
        assert_eq!(
            Supervision::from_card(&disagreeing),
            Supervision::Reviewer { clips: 50 }
        );
        let words_without_count =
            json!({"supervision": "reviewer-supervised", "reviewed_clips": 0});
        assert_eq!(
            Supervision::from_card(&words_without_count),
            Supervision::Reviewer { clips: 0 }
        );
        // Without the field, a `reviewed` scheme takes the count from `reviewed_clips`.
        let derived = json!({"trained_with_intervention": true, "training": {"scheme": "reviewed"}, "reviewed_clips": 100});
        assert_eq!(
            Supervision::from_card(&derived),
            Supervision::Reviewer { clips: 100 }
        );
    }

    #[test]
    fn words_round_trip_through_json() {
        for s in [
            Supervision::Weak { detail: None },
            Supervision::Weak {
                detail: Some("balanced holes".into()),
            },
            Supervision::Simulator { detail: None },
            Supervision::Simulator {
                detail: Some("v3 round 2".into()),
            },
            Supervision::Reviewer { clips: 0 },
            Supervision::Reviewer { clips: 200 },
            Supervision::Rule,
            Supervision::Other("something else".into()),
            Supervision::Unknown,
        ] {
            let encoded = serde_json::to_string(&s).expect("encodes");
            assert_eq!(encoded, format!("\"{}\"", s.words()));
            assert_eq!(
                serde_json::from_str::<Supervision>(&encoded).expect("decodes"),
                s,
                "{encoded}"
            );
        }
        assert!(
            Supervision::Weak { detail: None }
                .words()
                .starts_with("weakly supervised (go/stop only)")
        );
        assert_eq!(Supervision::Rule.words(), "rule (no trained model)");
    }
}
