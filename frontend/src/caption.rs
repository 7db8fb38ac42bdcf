//! Plain-words captions drawn from the numbers, for presenter mode and the what-if panel.
//!
//! Why here and pure: a caption is a claim about the model ("the pedestrian is why the driver
//! stopped"), so it must follow the same decision rule as every verdict
//! (`causeway_core::decision::says_go`) and be testable without a browser. The presenter's
//! wording itself lives in `causeway_core::narration` (issue 26): the server's narrated GIF/MP4
//! export says the same words, so they are written once and re-exported here; what only the
//! explorer says (the verdict, the margin, untested objects) stays in this module.

use causeway_core::TrackId;
use causeway_core::api::{ClipDetail, Verdict};
pub use causeway_core::narration::{
    Truth, capitalised, label_says, model_vs_label, step_caption, steps, truth_headline, truth_of,
};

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

#[cfg(test)]
mod tests {
    use super::*;

    use causeway_core::api::{ClipDetail, ClipKey, GroundTruth, TrackInfo};
    use causeway_core::{Category, Cause};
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
            frames_missing: None,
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

    /// The category words the server's narrated export uses are the explorer's own (the
    /// percentages and colours are one definition, re-exported by `format`).
    #[test]
    fn the_shared_wording_names_categories_as_the_explorer_does() {
        for c in [Category::Vehicle, Category::Pedestrian, Category::Cyclist] {
            assert_eq!(
                causeway_core::narration::category_words(c),
                crate::format::category(c)
            );
        }
    }
}
