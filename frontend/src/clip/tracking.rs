//! A clip whose tracks a tracker made (`causeway track`): where the shown tracks came from, the
//! ground truth's own boxes over them, and which shown track stands for the labelled risk
//! object.
//!
//! Why it is shaped so: such a clip has two id spaces (docs/dataset-format.md, "Two id
//! spaces"). The shown tracks, the model's scores and reviewers' labels use the tracker's ids;
//! the data set's ground truth (`ground_truth.risk_objects`, `ground_truth.tracks`) uses the
//! labels' own. A shown track 3 has nothing to do with ground-truth track 3, so the two are
//! never written alike: a tracker's track is "#3", a ground-truth track "gt 3", and a
//! ground-truth box is drawn from the ground truth's own track, never looked up among the shown
//! ones. The pure parts are here so they can be tested natively.

use causeway_core::api::{ClipDetail, TrackInfo};
use causeway_core::dataset::{DetectionSource, Tracking};
use causeway_core::metrics::{TRACK_MATCH_IOU, iou};
use causeway_core::{Category, TrackId};

use crate::format::category;

/// A tracker's name as people write it: `bytetrack` → `ByteTrack`.
pub fn tracker_name(tracker: &str) -> String {
    match tracker.to_ascii_lowercase().as_str() {
        "bytetrack" => "ByteTrack".into(),
        "sort" => "SORT".into(),
        "deepsort" => "DeepSORT".into(),
        "ocsort" | "oc-sort" => "OC-SORT".into(),
        _ => tracker.to_owned(),
    }
}

/// What the tracker associated, for a sentence: "causeway-detector-v1 detections", "the data
/// set's detections".
pub fn detections_words(t: &Tracking) -> String {
    match (t.detections, &t.detector) {
        (DetectionSource::Detector, Some(name)) => format!("{name} detections"),
        (DetectionSource::Detector, None) => "a detector's detections".into(),
        (DetectionSource::Detections, _) => "the data set's detections".into(),
    }
}

/// The provenance line over the player.
pub fn provenance(t: &Tracking) -> String {
    format!(
        "Tracks: {} over {} (not ground truth)",
        tracker_name(&t.tracker),
        detections_words(t)
    )
}

/// A shown track's box label on a tracked clip: `#12 vehicle 0.87` (the score when the box
/// has one).
pub fn box_label(id: TrackId, cat: Category, score: Option<f32>) -> String {
    match score {
        Some(s) if s.is_finite() => format!("#{id} {} {s:.2}", category(cat)),
        _ => format!("#{id} {}", category(cat)),
    }
}

/// The longest of a box's labels that fits in `room` characters: `#12 vehicle 0.87`, else
/// `#12 0.87`, else `#12` (the tracker's id is always there; the full label is in the box's
/// tooltip and the hover line).
pub fn fitting_box_label(id: TrackId, cat: Category, score: Option<f32>, room: f32) -> String {
    let full = box_label(id, cat, score);
    let short = match score {
        Some(s) if s.is_finite() => format!("#{id} {s:.2}"),
        _ => format!("#{id}"),
    };
    [full, short]
        .into_iter()
        .find(|l| l.chars().count() as f32 <= room)
        .unwrap_or_else(|| format!("#{id}"))
}

/// Where a ground-truth risk object is among the shown tracks at the judged frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Cover {
    /// This shown track stands for it (IoU ≥ [`TRACK_MATCH_IOU`]).
    Track(TrackId),
    /// Its box is there, but no shown track covers it.
    NoTrack,
    /// It has no box at that frame; the frames (0-based, inclusive) where it has one.
    NotVisible(Option<(u32, u32)>),
    /// The ground truth names a track it does not list.
    Unknown,
}

/// For each of the data set's risk objects of a tracked clip, the shown track that stands for
/// it at `frame`, chosen among the server's `ground_truth.risk_tracks` (the server decides
/// which track stands for a risk object; this only says which risk object each one stands
/// for). Empty for a clip whose shown tracks are the labelled ones.
pub fn risk_cover(d: &ClipDetail, frame: u32) -> Vec<(TrackId, Cover)> {
    let Some(gt_tracks) = d.ground_truth.tracks.as_ref() else {
        return Vec::new();
    };
    let box_at = |t: &TrackInfo, f: u32| t.boxes.iter().find(|b| b.frame == f).map(|b| b.bbox);
    d.ground_truth
        .risk_objects
        .iter()
        .map(|&gt| {
            let Some(track) = gt_tracks.iter().find(|t| t.id == gt) else {
                return (gt, Cover::Unknown);
            };
            let Some(gt_box) = box_at(track, frame) else {
                let first = track.boxes.iter().map(|b| b.frame).min();
                let last = track.boxes.iter().map(|b| b.frame).max();
                return (gt, Cover::NotVisible(first.zip(last)));
            };
            let best = d
                .tracks
                .iter()
                .filter(|t| d.ground_truth.risk_tracks.contains(&t.id))
                .filter_map(|t| box_at(t, frame).map(|b| (t.id, iou(b, gt_box))))
                .filter(|(_, o)| *o >= TRACK_MATCH_IOU)
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
            match best {
                Some((id, _)) => (gt, Cover::Track(id)),
                None => (gt, Cover::NoTrack),
            }
        })
        .collect()
}

/// The panel's sentence on how the data set's risk objects map onto the shown tracks, or
/// `None` on a clip whose shown tracks are the labelled ones (or without risk objects).
pub fn cover_words(cover: &[(TrackId, Cover)], frame: u32) -> Option<String> {
    let at = format!("at the judged frame ({})", frame + 1);
    let clause = |gt: TrackId, c: &Cover| match c {
        Cover::Track(t) => format!("gt {gt} is track #{t}"),
        Cover::NoTrack => {
            format!("gt {gt} has no track here (no shown track covers its box)")
        }
        Cover::NotVisible(Some((a, b))) => format!(
            "gt {gt} has no track here (it is not in view; visible in frames {}–{})",
            a + 1,
            b + 1
        ),
        Cover::NotVisible(None) | Cover::Unknown => {
            format!("gt {gt} has no track here (it has no box)")
        }
    };
    match cover {
        [] => None,
        [(gt, c)] => Some(match c {
            Cover::Track(t) => {
                format!("The labelled risk object (gt {gt}) is track #{t} {at}.")
            }
            Cover::NoTrack => format!(
                "The labelled risk object (gt {gt}) has no track here: no shown track covers its box {at}."
            ),
            Cover::NotVisible(Some((a, b))) => format!(
                "The labelled risk object (gt {gt}) has no track here: it is not in view {at} (visible in frames {}–{}).",
                a + 1,
                b + 1
            ),
            Cover::NotVisible(None) | Cover::Unknown => {
                format!("The labelled risk object (gt {gt}) has no track here: it has no box.")
            }
        }),
        many => Some(format!(
            "The labelled risk objects {at}: {}.",
            many.iter()
                .map(|(gt, c)| clause(*gt, c))
                .collect::<Vec<_>>()
                .join("; ")
        )),
    }
}

/// Is any of the data set's risk objects left without a shown track?
pub fn any_uncovered(cover: &[(TrackId, Cover)]) -> bool {
    cover.iter().any(|(_, c)| !matches!(c, Cover::Track(_)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use causeway_core::api::{ClipKey, GroundTruth};
    use causeway_core::dataset::TrackBox;
    use causeway_core::{Cause, ClipId, Scenario, Split};

    fn track(id: u32, boxes: &[(u32, [f32; 4])]) -> TrackInfo {
        TrackInfo {
            id: TrackId(id),
            category: Category::Vehicle,
            boxes: boxes
                .iter()
                .map(|&(frame, bbox)| TrackBox {
                    frame,
                    bbox,
                    visibility: 1.0,
                    score: Some(0.9),
                })
                .collect(),
        }
    }

    fn detail(
        shown: Vec<TrackInfo>,
        gt: Vec<TrackInfo>,
        risk: &[u32],
        risk_tracks: &[u32],
    ) -> ClipDetail {
        ClipDetail {
            id: ClipKey(1),
            dataset: "d".into(),
            clip: ClipId::parse("clip_0001").expect("clip id"),
            scenario: Scenario::CrossingVehicle,
            split: Split::Test,
            fps: 10.0,
            image_width: 640,
            image_height: 360,
            frames: Vec::new(),
            tracks: shown,
            labelled_window: None,
            ground_truth: GroundTruth {
                risk_objects: risk.iter().map(|&t| TrackId(t)).collect(),
                cause: Some(Cause::Object),
                counterfactuals: Vec::new(),
                tracks: Some(gt),
                risk_tracks: risk_tracks.iter().map(|&t| TrackId(t)).collect(),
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
    fn the_provenance_line_names_the_tracker_and_what_it_tracked() {
        let mut t = Tracking {
            detections: DetectionSource::Detector,
            detector: Some("causeway-detector-v1".into()),
            detector_sha256: None,
            tracker: "bytetrack".into(),
            config: serde_json::Value::Null,
            source_dataset: "synth".into(),
        };
        assert_eq!(
            provenance(&t),
            "Tracks: ByteTrack over causeway-detector-v1 detections (not ground truth)"
        );
        t.detections = DetectionSource::Detections;
        t.detector = None;
        assert_eq!(
            provenance(&t),
            "Tracks: ByteTrack over the data set's detections (not ground truth)"
        );
    }

    #[test]
    fn a_box_label_carries_the_tracker_id_and_its_score() {
        assert_eq!(
            box_label(TrackId(12), Category::Vehicle, Some(0.873)),
            "#12 vehicle 0.87"
        );
        assert_eq!(
            box_label(TrackId(3), Category::Pedestrian, None),
            "#3 pedestrian"
        );
    }

    #[test]
    fn a_small_box_keeps_its_tracker_id_and_drops_the_rest() {
        let l = |room| fitting_box_label(TrackId(12), Category::Vehicle, Some(0.873), room);
        assert_eq!(l(40.0), "#12 vehicle 0.87");
        assert_eq!(l(10.0), "#12 0.87");
        assert_eq!(l(2.0), "#12");
    }

    #[test]
    fn a_risk_object_maps_to_the_shown_track_over_its_own_box_never_to_the_same_number() {
        // Ground-truth track 3 is the risk object; the tracker calls the object over it #12,
        // and has an unrelated track #3 elsewhere.
        let gt = vec![track(3, &[(5, [100.0, 100.0, 200.0, 200.0])])];
        let shown = vec![
            track(3, &[(5, [400.0, 100.0, 450.0, 150.0])]),
            track(12, &[(5, [102.0, 101.0, 201.0, 199.0])]),
        ];
        let d = detail(shown, gt, &[3], &[12]);
        let cover = risk_cover(&d, 5);
        assert_eq!(cover, [(TrackId(3), Cover::Track(TrackId(12)))]);
        assert!(!any_uncovered(&cover));
        assert_eq!(
            cover_words(&cover, 5).as_deref(),
            Some("The labelled risk object (gt 3) is track #12 at the judged frame (6).")
        );
    }

    #[test]
    fn a_risk_object_no_track_covers_is_said_so() {
        let gt = vec![track(
            3,
            &[(4, [0.0; 4]), (5, [100.0, 100.0, 200.0, 200.0])],
        )];
        let shown = vec![track(12, &[(5, [300.0, 300.0, 320.0, 320.0])])];
        let d = detail(shown, gt, &[3], &[]);
        let cover = risk_cover(&d, 5);
        assert_eq!(cover, [(TrackId(3), Cover::NoTrack)]);
        assert!(any_uncovered(&cover));
        assert!(
            cover_words(&cover, 5)
                .is_some_and(|w| w.starts_with("The labelled risk object (gt 3) has no track here"))
        );
        // Not in the judged frame at all: say where it is.
        let cover = risk_cover(&d, 9);
        assert_eq!(cover, [(TrackId(3), Cover::NotVisible(Some((4, 5))))]);
        assert!(cover_words(&cover, 9).is_some_and(|w| w.contains("visible in frames 5–6")));
    }

    #[test]
    fn several_risk_objects_are_listed_in_one_sentence() {
        let cover = [
            (TrackId(4), Cover::Track(TrackId(6))),
            (TrackId(10), Cover::NoTrack),
        ];
        assert_eq!(
            cover_words(&cover, 25).as_deref(),
            Some(
                "The labelled risk objects at the judged frame (26): gt 4 is track #6; gt 10 has no track here (no shown track covers its box)."
            )
        );
    }

    #[test]
    fn a_clip_with_the_labelled_tracks_has_no_cover_to_explain() {
        let mut d = detail(vec![track(3, &[])], Vec::new(), &[3], &[3]);
        d.ground_truth.tracks = None;
        assert!(risk_cover(&d, 0).is_empty());
        assert_eq!(cover_words(&[], 0), None);
    }
}
