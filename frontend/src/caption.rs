//! Plain-words captions drawn from the numbers, for presenter mode and the what-if panel.
//!
//! Why here and pure: a caption is a claim about the model ("the pedestrian is why the driver
//! stopped"), so it must follow the same decision rule as every verdict
//! (`causeway_core::decision::says_go`) and be testable without a browser.

use causeway_core::api::{ClipDetail, Verdict};
use causeway_core::decision::says_go;
use causeway_core::{Category, Cause, TrackId};

use crate::format::{category, percent};

/// What the ground truth in effect says (a reviewer's label, else the data set's), in the
/// shown tracks' ids.
#[derive(Debug, Clone, PartialEq)]
pub enum Truth {
    /// Nobody said why the driver stopped.
    Unlabelled,
    /// These objects made the driver stop (shown tracks; a risk object no shown track covers
    /// is left out of the ids and counted in `uncovered`).
    Objects {
        tracks: Vec<TrackId>,
        uncovered: usize,
    },
    /// No object: a light, a sign, something else, or no stop at all.
    NoObject(Cause),
}

/// The ground truth of a clip as loaded: the reviewer's label, else the data set's (its risk
/// objects as the shown tracks that stand for them, `risk_tracks`, on a tracked clip).
pub fn truth_of(d: &ClipDetail) -> Truth {
    let (cause, tracks, named) = match &d.label {
        Some(l) => (
            Some(l.state.cause),
            l.state.risk_objects.clone(),
            l.state.risk_objects.len(),
        ),
        None => (
            d.ground_truth.cause,
            d.ground_truth.risk_tracks.clone(),
            d.ground_truth.risk_objects.len(),
        ),
    };
    match cause {
        None => Truth::Unlabelled,
        Some(Cause::Object) if named > 0 => Truth::Objects {
            uncovered: named.saturating_sub(tracks.len()),
            tracks,
        },
        Some(Cause::Object) => Truth::NoObject(Cause::Other),
        Some(c) => Truth::NoObject(c),
    }
}

/// An object of the clip in a sentence: "the pedestrian" when it is the only one of its
/// category in the clip, else "pedestrian 3" ("pedestrian #3" for a tracker's id).
pub fn clip_object_name(d: &ClipDetail, t: TrackId) -> String {
    let hash = if d.ground_truth.tracks.is_some() {
        "#"
    } else {
        ""
    };
    match d.tracks.iter().find(|x| x.id == t).map(|x| x.category) {
        Some(c) => {
            let same = d
                .tracks
                .iter()
                .filter(|x| x.id != t && x.category == c)
                .count();
            if same == 0 {
                format!("the {}", category(c))
            } else {
                format!("{} {hash}{t}", category(c))
            }
        }
        None => format!("object {hash}{t}"),
    }
}

/// A list of names in words: "a", "a and b", "a, b and c".
fn and_list(names: &[String]) -> String {
    match names {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// What the label says, as the second half of a sentence: "the pedestrian", "a traffic
/// light made the driver stop, not an object".
pub fn label_says(d: &ClipDetail, truth: &Truth) -> String {
    match truth {
        Truth::Unlabelled => "there is no label".into(),
        Truth::Objects { tracks, uncovered } => {
            let mut names: Vec<String> = tracks.iter().map(|&t| clip_object_name(d, t)).collect();
            if *uncovered > 0 || names.is_empty() {
                names.push("an object no shown track covers".into());
            }
            and_list(&names)
        }
        Truth::NoObject(c) => no_object_words(*c).into(),
    }
}

/// A clip whose cause is not an object, in words.
pub fn no_object_words(c: Cause) -> &'static str {
    match c {
        Cause::TrafficLight => "a traffic light made the driver stop — there is no object to blame",
        Cause::StopSign => "a stop sign made the driver stop — there is no object to blame",
        Cause::None => "the driver does not stop here — there is nothing to blame",
        Cause::Other | Cause::Object => {
            "something other than an object made the driver stop — there is no object to blame"
        }
    }
}

/// The sentence that puts the model's answer beside the label (issue 25: a screen says what
/// the model *thinks*, and says plainly when the label disagrees): "The model blames vehicle
/// 11; the label says pedestrian 9." `predicted` is the abstaining rule's answer.
pub fn model_vs_label(d: &ClipDetail, predicted: Option<TrackId>, truth: &Truth) -> String {
    let model = predicted.map(|t| clip_object_name(d, t));
    match (truth, model) {
        (Truth::Unlabelled, Some(m)) => format!(
            "The model blames {m}. There is no label for this clip: nobody has said why the driver stopped, so this is only what the model thinks."
        ),
        (Truth::Unlabelled, None) => "The model names no object. There is no label for this clip: nobody has said why the driver stopped.".into(),
        (Truth::Objects { tracks, .. }, Some(m)) if predicted.is_some_and(|p| tracks.contains(&p)) => {
            format!("The model blames {m}, and the label agrees.")
        }
        (Truth::Objects { .. }, Some(m)) => {
            format!("The model blames {m}; the label says {}.", label_says(d, truth))
        }
        (Truth::Objects { .. }, None) => format!(
            "The model abstains (it names no object); the label says {}.",
            label_says(d, truth)
        ),
        (Truth::NoObject(c), Some(m)) => format!(
            "The model blames {m}; the label says {}.",
            no_object_words(*c)
        ),
        (Truth::NoObject(c), None) => format!(
            "The model names no object, and the label agrees: {}.",
            no_object_words(*c)
        ),
    }
}

/// The clip view's verdict in words, with its reason: `(data-verdict, sentence)`.
/// `verdict`, `predicted` and `frame` (0-based) are the server's judgement.
pub fn verdict_sentence(
    d: &ClipDetail,
    verdict: Option<Verdict>,
    labelled: bool,
    predicted: Option<TrackId>,
    frame: u32,
) -> (&'static str, String) {
    let truth = truth_of(d);
    let at = format!("at frame {}", frame + 1);
    if !labelled {
        return (
            "unlabelled",
            "No verdict: this clip has no label, so there is nothing to judge the model's answer against.".into(),
        );
    }
    let Some(v) = verdict else {
        return (
            "unjudged",
            "No verdict: the labelled cause is not visible in any scored window where the driver stops, so — as in the evaluation table — this clip is not judged.".into(),
        );
    };
    let kind = v.as_str();
    let why = model_vs_label(d, predicted, &truth);
    let text = match v {
        Verdict::Correct => format!("Correct {at}: {why}"),
        Verdict::Wrong => format!("Wrong {at}: {why}"),
        Verdict::Abstained => format!(
            "Abstained {at}: no single removal lets the model's driver go (or it already says go), so it names nothing; the label says {}.",
            label_says(d, &truth)
        ),
    };
    (kind, text)
}

/// The margin in words: what the number means, and whether it is a near tie.
pub fn margin_sentence(margin: Option<f32>, low: f32) -> String {
    match margin {
        None => "Margin: none — no object was scored in the judged window.".into(),
        Some(m) => {
            let tie = if m < low {
                format!(", a near tie (below {low:.2})")
            } else {
                String::new()
            };
            format!(
                "Margin {m:.2}{tie}: the gap between the two highest P(go | object removed) in the judged window — how far the model's pick stands above the next object."
            )
        }
    }
}

/// How an object is named in a sentence: "the pedestrian" when it is the only one of its
/// category in view, else "pedestrian 3".
pub fn object_name(track: TrackId, cat: Category, others_of_same_category: usize) -> String {
    if others_of_same_category == 0 {
        format!("the {}", category(cat))
    } else {
        format!("{} {track}", category(cat))
    }
}

/// The factual pass, before any removal.
pub fn factual_caption(factual: f32, threshold: f32) -> String {
    let p = percent(factual as f64);
    if says_go(factual, threshold) {
        format!(
            "The model is {p} confident that the driver would go: it does not predict a stop here, so no object needs explaining."
        )
    } else {
        format!(
            "The model's confidence that the driver would go is only {p}: it predicts a stop. Removing one object at a time shows which one the stop depends on."
        )
    }
}

/// One removal: what the model says without `name`.
pub fn removal_caption(name: &str, factual: f32, removed: f32, threshold: f32) -> String {
    let (from, to) = (percent(factual as f64), percent(removed as f64));
    if says_go(factual, threshold) {
        return format!(
            "Without {name}, the model's confidence that the driver would go changes from {from} to {to}; the model predicted go anyway."
        );
    }
    // Every conclusion is the model's ("to the model"): a caption is shown on clips nobody has
    // labelled too, where it is the only account of the stop there is.
    if says_go(removed, threshold) {
        format!(
            "Without {name}, the model's confidence that the driver would go rises from {from} to {to}: the model thinks {name} is why the driver stopped."
        )
    } else if removed > factual {
        format!(
            "Without {name}, the model's confidence that the driver would go rises from {from} to {to}, not enough to go: the model thinks {name} alone does not explain the stop."
        )
    } else {
        format!(
            "Without {name}, the model's confidence that the driver would go is {to} (was {from}): the model thinks {name} is not why the driver stopped."
        )
    }
}

/// The note under the risk chart when some objects of the window have no score: the
/// pixel-attention baseline puts only the objects its attention covers to the causality test,
/// so a missing bar means "not tested", never "no effect". `None` when every object is scored.
pub fn untested_note(untested: &[TrackId]) -> Option<String> {
    let names: Vec<String> = untested.iter().map(|t| t.to_string()).collect();
    match names.as_slice() {
        [] => None,
        [one] => Some(format!(
            "Object {one} has no bar: this method removes only the objects its attention covers, and it did not attend to this one."
        )),
        many => Some(format!(
            "Objects {} have no bar: this method removes only the objects its attention covers, and it did not attend to these.",
            many.join(", ")
        )),
    }
}

/// A sentence's first letter in upper case: "pedestrian 2 is…" → "Pedestrian 2 is…".
pub fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    use causeway_core::api::{ClipDetail, ClipKey, GroundTruth, TrackInfo};
    use causeway_core::{ClipId, Scenario, Split};

    fn detail(tracks: &[(u32, Category)], cause: Option<Cause>, risk: &[u32]) -> ClipDetail {
        ClipDetail {
            id: ClipKey(1),
            dataset: "d".into(),
            clip: ClipId::parse("clip-00001").expect("clip id"),
            scenario: Scenario::CrossingPedestrian,
            split: Split::Test,
            fps: 3.0,
            image_width: 640,
            image_height: 360,
            frames: Vec::new(),
            tracks: tracks
                .iter()
                .map(|&(id, category)| TrackInfo {
                    id: TrackId(id),
                    category,
                    boxes: Vec::new(),
                })
                .collect(),
            labelled_window: None,
            ground_truth: GroundTruth {
                risk_objects: risk.iter().map(|&t| TrackId(t)).collect(),
                cause,
                counterfactuals: Vec::new(),
                tracks: None,
                risk_tracks: risk.iter().map(|&t| TrackId(t)).collect(),
            },
            tracking: None,
            label: None,
            results: None,
            available: Vec::new(),
            window_len: 3,
        }
    }

    #[test]
    fn a_model_that_blames_another_object_is_said_to_disagree_with_the_label() {
        let d = detail(
            &[
                (9, Category::Pedestrian),
                (11, Category::Vehicle),
                (4, Category::Vehicle),
            ],
            Some(Cause::Object),
            &[9],
        );
        let truth = truth_of(&d);
        assert_eq!(
            model_vs_label(&d, Some(TrackId(11)), &truth),
            "The model blames vehicle 11; the label says the pedestrian."
        );
        assert_eq!(
            model_vs_label(&d, Some(TrackId(9)), &truth),
            "The model blames the pedestrian, and the label agrees."
        );
        assert!(model_vs_label(&d, None, &truth).starts_with("The model abstains"));
        let (kind, text) = verdict_sentence(&d, Some(Verdict::Wrong), true, Some(TrackId(11)), 26);
        assert_eq!(kind, "wrong");
        assert!(
            text.starts_with("Wrong at frame 27: The model blames vehicle 11; the label says"),
            "{text}"
        );
    }

    #[test]
    fn a_light_is_named_as_the_cause_and_no_object_is_blamed() {
        let d = detail(&[(3, Category::Vehicle)], Some(Cause::TrafficLight), &[]);
        let truth = truth_of(&d);
        assert_eq!(truth, Truth::NoObject(Cause::TrafficLight));
        let c = model_vs_label(&d, Some(TrackId(3)), &truth);
        assert!(
            c.contains(
                "the label says a traffic light made the driver stop — there is no object to blame"
            ),
            "{c}"
        );
    }

    #[test]
    fn an_unlabelled_clip_says_it_has_no_label() {
        let d = detail(&[(3, Category::Vehicle)], None, &[]);
        assert_eq!(truth_of(&d), Truth::Unlabelled);
        assert!(
            model_vs_label(&d, Some(TrackId(3)), &Truth::Unlabelled).contains("There is no label")
        );
        assert_eq!(verdict_sentence(&d, None, false, None, 0).0, "unlabelled");
    }

    #[test]
    fn the_margin_is_explained_and_a_near_tie_is_named() {
        assert!(margin_sentence(Some(0.04), 0.1).contains("near tie"));
        assert!(!margin_sentence(Some(0.4), 0.1).contains("near tie"));
        assert!(margin_sentence(Some(0.4), 0.1).contains("gap between the two highest"));
    }

    #[test]
    fn objects_the_causality_test_skipped_are_named_as_untested_not_as_harmless() {
        assert_eq!(untested_note(&[]), None);
        assert_eq!(
            untested_note(&[TrackId(4)]).as_deref(),
            Some(
                "Object 4 has no bar: this method removes only the objects its attention covers, and it did not attend to this one."
            )
        );
        assert!(
            untested_note(&[TrackId(4), TrackId(7)])
                .is_some_and(|n| n.starts_with("Objects 4, 7 have no bar"))
        );
    }

    #[test]
    fn an_object_whose_removal_lets_the_driver_go_is_named_as_the_cause() {
        let name = object_name(TrackId(3), Category::Pedestrian, 0);
        assert_eq!(
            removal_caption(&name, 0.12, 0.91, 0.5),
            "Without the pedestrian, the model's confidence that the driver would go rises from 12 % to 91 %: the model thinks the pedestrian is why the driver stopped."
        );
    }

    #[test]
    fn an_object_that_does_not_reach_go_is_not_called_the_cause() {
        let c = removal_caption("vehicle 2", 0.12, 0.3, 0.5);
        assert!(c.contains("not enough to go"), "{c}");
        let c = removal_caption("vehicle 2", 0.12, 0.05, 0.5);
        assert!(c.contains("the model thinks vehicle 2 is not why"), "{c}");
    }

    #[test]
    fn a_name_carries_the_track_number_only_when_the_category_repeats() {
        assert_eq!(object_name(TrackId(7), Category::Vehicle, 2), "vehicle 7");
        assert_eq!(object_name(TrackId(7), Category::Cyclist, 0), "the cyclist");
    }

    #[test]
    fn exactly_the_threshold_is_a_stop_as_in_the_decision_rule() {
        assert!(factual_caption(0.5, 0.5).contains("predicts a stop"));
        assert!(removal_caption("x", 0.1, 0.5, 0.5).contains("not enough"));
    }
}
