//! `detections.json`: per-frame noisy boxes without identities.

use crate::dataset::{DatasetManifest, Detections};

use super::Findings;
use super::geometry::{check_bbox, check_fraction, check_frame_order};

/// `frame_count` is the clip's, when its `clip.json` parsed.
pub(super) fn check(
    dets: &Detections,
    manifest: &DatasetManifest,
    frame_count: Option<usize>,
    findings: &mut Findings,
) {
    let mut previous = None;
    for (i, frame) in dets.frames.iter().enumerate() {
        check_frame_order(
            findings,
            &format!("frames[{i}].frame"),
            frame.frame,
            previous,
            frame_count,
        );
        previous = Some(frame.frame);
        for (j, det) in frame.detections.iter().enumerate() {
            let at = format!("frames[{i}].detections[{j}]");
            check_bbox(findings, &format!("{at}.bbox"), det.bbox, manifest.image);
            check_fraction(findings, &format!("{at}.score"), det.score);
        }
    }
}
