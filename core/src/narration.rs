//! The plain words of presenter mode: the captions drawn from a clip's numbers, the truth line,
//! the order of the intervention steps and the colours boxes and bars are drawn in.
//!
//! Why here: the explorer's presenter (wasm) and the server's narrated GIF/MP4 export
//! (`server/src/narrate`) must say the same words about the same numbers, so the wording lives
//! once, in the crate both depend on. It is pure (no I/O, no clock) and follows the one
//! decision rule of every verdict ([`crate::decision::says_go`]). A caption is a claim about
//! the model, so every conclusion is worded as the model's ("the model thinks …"), beside what
//! the label says.

use crate::api::{ClipDetail, WindowScores};
use crate::decision::says_go;
use crate::{Category, Cause, TrackId};

/// A probability as a percentage with at most one decimal: `0.125` → `12.5 %`, `0.91` → `91 %`
/// (the explorer's `format::percent` is this one).
pub fn percent(p: f64) -> String {
    let v = (p * 1000.0).round() / 10.0;
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0} %")
    } else {
        format!("{v:.1} %")
    }
}

/// A category in words: `pedestrian`, `vehicle`, `cyclist`.
pub fn category_words(c: Category) -> &'static str {
    match c {
        Category::Vehicle => "vehicle",
        Category::Pedestrian => "pedestrian",
        Category::Cyclist => "cyclist",
    }
}

/// Track colours, the explorer's and the narrated export's: the Okabe–Ito palette first
/// (colour-blind safe), then Kelly's colours of maximum contrast that are not near them, the
/// ground-truth red or the prediction green — 22 in all, more than the objects of any clip of
/// the default benchmark's test split (the explorer's `format` tests check it), so that no two
/// objects of a clip share a colour. The vermillion and bluish green of Okabe–Ito come late:
/// they are nearest the ground-truth red and prediction green of the paper's Fig. 3, which are
/// told apart by outline style and tag as well, never by colour alone.
pub const TRACK_COLOURS: [&str; 22] = [
    "#E69F00", "#56B4E9", "#F0E442", "#0072B2", "#CC79A7", "#999999", "#009E73", "#D55E00",
    "#875692", "#A1CAF1", "#C2B280", "#882D17", "#8DB600", "#E68FAC", "#604E97", "#F99379",
    "#654522", "#DCD300", "#2B3D26", "#B3446C", "#00A5A5", "#000000",
];
/// Ground-truth risk object (solid outline, "GT" tag).
pub const GT_RED: &str = "#D62728";
/// The model's risk object (dashed outline, "pred" tag).
pub const PRED_GREEN: &str = "#1A9E3A";

/// A `#RRGGBB` colour as bytes (`None` for anything else).
pub fn hex_rgb(hex: &str) -> Option<[u8; 3]> {
    let h = hex.strip_prefix('#')?;
    if h.len() != 6 {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(h.get(i..i + 2)?, 16).ok();
    Some([byte(0)?, byte(2)?, byte(4)?])
}

/// The colour of the track at `position` in the clip's track list, as bytes: the palette, then
/// (as the explorer does past it) the golden angle around the hue circle at two lightnesses.
pub fn track_rgb(position: usize) -> [u8; 3] {
    if let Some(rgb) = TRACK_COLOURS.get(position).and_then(|c| hex_rgb(c)) {
        return rgb;
    }
    let extra = position.saturating_sub(TRACK_COLOURS.len());
    let hue = (extra as f64 * 137.508) % 360.0;
    let light = if extra.is_multiple_of(2) { 0.38 } else { 0.62 };
    hsl_rgb(hue, 0.70, light)
}

/// CSS `hsl()` to bytes (the standard conversion).
fn hsl_rgb(hue: f64, s: f64, l: f64) -> [u8; 3] {
    let a = s * l.min(1.0 - l);
    let f = |n: f64| {
        let k = (n + hue / 30.0) % 12.0;
        let v = l - a * (k - 3.0).min(9.0 - k).clamp(-1.0, 1.0);
        (v * 255.0).round().clamp(0.0, 255.0) as u8
    };
    [f(0.0), f(8.0), f(4.0)]
}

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
                format!("the {}", category_words(c))
            } else {
                format!("{} {hash}{t}", category_words(c))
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

/// How an object is named in a sentence: "the pedestrian" when it is the only one of its
/// category in view, else "pedestrian 3".
pub fn object_name(track: TrackId, cat: Category, others_of_same_category: usize) -> String {
    if others_of_same_category == 0 {
        format!("the {}", category_words(cat))
    } else {
        format!("{} {track}", category_words(cat))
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

/// A sentence's first letter in upper case: "pedestrian 2 is…" → "Pedestrian 2 is…".
pub fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// The presenter's steps through one window: no removal (`None`) first, then each scored
/// object removed, most decisive (highest P(go | removed)) first, ties by track id.
pub fn steps(w: &WindowScores) -> Vec<Option<TrackId>> {
    let mut scores = w.scores.clone();
    scores.sort_by(|a, b| {
        b.p_go_removed
            .total_cmp(&a.p_go_removed)
            .then(a.track.cmp(&b.track))
    });
    std::iter::once(None)
        .chain(scores.into_iter().map(|s| Some(s.track)))
        .collect()
}

/// An object of a window in a sentence: "the pedestrian" when no other scored object of the
/// window shares its category, else "pedestrian 3".
pub fn window_object_name(d: &ClipDetail, w: &WindowScores, t: TrackId) -> String {
    let cat = d.tracks.iter().find(|x| x.id == t).map(|x| x.category);
    match cat {
        Some(c) => {
            let same = w
                .scores
                .iter()
                .filter(|s| {
                    s.track != t && d.tracks.iter().any(|x| x.id == s.track && x.category == c)
                })
                .count();
            object_name(t, c, same)
        }
        None => format!("object {t}"),
    }
}

/// The caption of a step: what the model thinks at this step, then the model's answer beside
/// the label's.
pub fn step_caption(
    d: &ClipDetail,
    w: &WindowScores,
    threshold: f32,
    step: Option<TrackId>,
    truth: &Truth,
) -> String {
    let model = match step {
        None => factual_caption(w.factual_p_go, threshold),
        Some(t) => {
            let p = w
                .scores
                .iter()
                .find(|s| s.track == t)
                .map(|s| s.p_go_removed)
                .unwrap_or(f32::NAN);
            removal_caption(&window_object_name(d, w, t), w.factual_p_go, p, threshold)
        }
    };
    format!(
        "{model} {}",
        model_vs_label(d, w.abstaining_risk_object, truth)
    )
}

/// The truth line above the picture: what the label says, and whose label it is.
pub fn truth_headline(d: &ClipDetail, truth: &Truth) -> String {
    let source = match &d.label {
        Some(l) => format!("a reviewer's label, by {}", l.reviewer),
        None => "the data set".into(),
    };
    match truth {
        Truth::Unlabelled => "No label: nobody has said why the driver stopped. Everything below is the model's reading, not a fact.".into(),
        Truth::Objects { .. } => format!(
            "Ground truth ({source}): {} made the driver stop.",
            capitalised(&label_says(d, truth))
        ),
        Truth::NoObject(c) => format!("Ground truth ({source}): {}.", no_object_words(*c)),
    }
}

/// A box of one frame as the presenter draws it: the track's own outline in its colour with
/// its number, and its roles — the ground truth's risk object (red, solid, "GT") and the
/// model's answer (green, dashed, "pred") — and whether the step removes it.
#[derive(Debug, Clone, PartialEq)]
pub struct FramedBox {
    pub track: TrackId,
    pub bbox: [f32; 4],
    /// The track's position in the clip's track list (its colour); `None` for a ground-truth
    /// track of a tracked clip, which is drawn only as a "GT" outline.
    pub colour_position: Option<usize>,
    pub gt: bool,
    pub pred: bool,
    pub removed: bool,
    /// Printed on its tag: "9", "#9" (a tracker's id), or "gt 3" (a ground-truth track of a
    /// tracked clip, in the labels' own id space).
    pub tag: String,
}

impl FramedBox {
    /// A ground-truth track of a tracked clip (no own outline, only the "GT" one).
    pub fn own_gt(&self) -> bool {
        self.colour_position.is_none()
    }
}

/// The boxes of `frame`: every shown track with a box there, then — on a tracked clip whose
/// label is the data set's — the ground truth's own risk tracks. `predicted` is the model's
/// answer (outlined "pred"), `removed` the object the step removes.
pub fn boxes_at(
    d: &ClipDetail,
    frame: u32,
    predicted: Option<TrackId>,
    removed: Option<TrackId>,
) -> Vec<FramedBox> {
    let hash = if d.ground_truth.tracks.is_some() {
        "#"
    } else {
        ""
    };
    // A reviewer's label names shown tracks; the data set's names its own tracks when a
    // tracker made the shown ones (then they are drawn from the ground truth's tracks).
    let (gt_ids, gt_space): (Vec<TrackId>, Option<&[crate::api::TrackInfo]>) =
        match (&d.label, &d.ground_truth.tracks) {
            (Some(l), _) => (l.state.risk_objects.clone(), None),
            (None, Some(gt)) => (d.ground_truth.risk_objects.clone(), Some(gt.as_slice())),
            (None, None) => (d.ground_truth.risk_objects.clone(), None),
        };
    let mut boxes: Vec<FramedBox> = d
        .tracks
        .iter()
        .enumerate()
        .filter_map(|(position, t)| {
            let b = t.boxes.iter().find(|b| b.frame == frame)?;
            Some(FramedBox {
                track: t.id,
                bbox: b.bbox,
                colour_position: Some(position),
                gt: gt_space.is_none() && gt_ids.contains(&t.id),
                pred: predicted == Some(t.id),
                removed: removed == Some(t.id),
                tag: format!("{hash}{}", t.id),
            })
        })
        .collect();
    if let Some(gt_tracks) = gt_space {
        for id in &gt_ids {
            let Some(t) = gt_tracks.iter().find(|t| t.id == *id) else {
                continue;
            };
            if let Some(b) = t.boxes.iter().find(|b| b.frame == frame) {
                boxes.push(FramedBox {
                    track: *id,
                    bbox: b.bbox,
                    colour_position: None,
                    gt: true,
                    pred: false,
                    removed: false,
                    tag: format!("gt {id}"),
                });
            }
        }
    }
    boxes
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::api::{ClipKey, GroundTruth, TrackInfo};
    use crate::{ClipId, Scenario, Split, TrackScore, WindowRef};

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

    fn window(factual: f32, scores: &[(u32, f32)], predicted: Option<u32>) -> WindowScores {
        WindowScores {
            window: WindowRef {
                end_frame: 5,
                len: 3,
            },
            factual_p_go: factual,
            scores: scores
                .iter()
                .map(|&(t, p)| TrackScore {
                    track: TrackId(t),
                    p_go_removed: p,
                })
                .collect(),
            risk_object: predicted.map(TrackId),
            abstaining_risk_object: predicted.map(TrackId),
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
        assert!(truth_headline(&d, &Truth::Unlabelled).starts_with("No label"));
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

    #[test]
    fn steps_start_with_no_removal_then_the_most_decisive_object() {
        let w = window(0.1, &[(1, 0.2), (2, 0.9), (3, 0.2)], Some(2));
        assert_eq!(
            steps(&w),
            [None, Some(TrackId(2)), Some(TrackId(1)), Some(TrackId(3))]
        );
    }

    #[test]
    fn a_step_caption_says_what_the_model_thinks_then_what_the_label_says() {
        let d = detail(
            &[(1, Category::Pedestrian), (2, Category::Vehicle)],
            Some(Cause::Object),
            &[1],
        );
        let w = window(0.1, &[(1, 0.9), (2, 0.2)], Some(1));
        let truth = truth_of(&d);
        let c = step_caption(&d, &w, 0.5, Some(TrackId(1)), &truth);
        assert!(
            c.starts_with("Without the pedestrian, the model's confidence"),
            "{c}"
        );
        assert!(
            c.ends_with("The model blames the pedestrian, and the label agrees."),
            "{c}"
        );
        assert_eq!(
            truth_headline(&d, &truth),
            "Ground truth (the data set): The pedestrian made the driver stop."
        );
    }

    #[test]
    fn the_frame_boxes_mark_the_ground_truth_and_the_models_answer() {
        let mut d = detail(
            &[(1, Category::Pedestrian), (2, Category::Vehicle)],
            Some(Cause::Object),
            &[1],
        );
        for t in &mut d.tracks {
            t.boxes.push(crate::TrackBox {
                frame: 4,
                bbox: [10.0, 10.0, 20.0, 30.0],
                visibility: 1.0,
                score: None,
            });
        }
        let boxes = boxes_at(&d, 4, Some(TrackId(2)), Some(TrackId(1)));
        assert_eq!(boxes.len(), 2);
        assert!(boxes[0].gt && !boxes[0].pred && boxes[0].removed);
        assert!(!boxes[1].gt && boxes[1].pred && !boxes[1].removed);
        assert_eq!(boxes[1].colour_position, Some(1));
        assert!(boxes_at(&d, 5, None, None).is_empty());
    }

    #[test]
    fn colours_are_the_palette_then_distinct_made_up_ones() {
        assert_eq!(track_rgb(0), [0xE6, 0x9F, 0x00]);
        assert_eq!(hex_rgb(GT_RED), Some([0xD6, 0x27, 0x28]));
        assert_eq!(hex_rgb("red"), None);
        let made: std::collections::HashSet<[u8; 3]> = (22..60).map(track_rgb).collect();
        assert!(made.len() > 30, "{}", made.len());
        assert_eq!(percent(0.125), "12.5 %");
        assert_eq!(percent(0.91), "91 %");
    }
}
