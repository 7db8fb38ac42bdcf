//! Checks shared by `clip.json` and `detections.json`: pixel boxes and unit fractions.

use crate::dataset::ImageSize;

use super::Findings;

/// A box is `[x1, y1, x2, y2]`, finite, `x1 < x2`, `y1 < y2`, inside `[0, width] × [0, height]`.
pub(super) fn check_bbox(findings: &mut Findings, field: &str, bbox: [f32; 4], image: ImageSize) {
    let [x1, y1, x2, y2] = bbox;
    if bbox.iter().any(|v| !v.is_finite()) {
        findings.add(field, format!("{bbox:?} has a non-finite coordinate"));
        return;
    }
    if x1 >= x2 {
        findings.add(field, format!("x1 ({x1:?}) is not less than x2 ({x2:?})"));
    }
    if y1 >= y2 {
        findings.add(field, format!("y1 ({y1:?}) is not less than y2 ({y2:?})"));
    }
    let (w, h) = (image.width as f32, image.height as f32);
    for (name, v) in [("x1", x1), ("x2", x2)] {
        if !(0.0..=w).contains(&v) {
            findings.add(
                field,
                format!("{name} ({v:?}) is outside the image width {}", image.width),
            );
        }
    }
    for (name, v) in [("y1", y1), ("y2", y2)] {
        if !(0.0..=h).contains(&v) {
            findings.add(
                field,
                format!(
                    "{name} ({v:?}) is outside the image height {}",
                    image.height
                ),
            );
        }
    }
}

/// A value in `[0, 1]` (NaN is not).
pub(super) fn check_fraction(findings: &mut Findings, field: &str, v: f32) {
    if !(0.0..=1.0).contains(&v) {
        findings.add(field, format!("{v:?} is outside [0, 1]"));
    }
}

/// Box frames are frame indices of the clip, strictly increasing.
pub(super) fn check_frame_order(
    findings: &mut Findings,
    field: &str,
    frame: u32,
    previous: Option<u32>,
    frame_count: Option<usize>,
) {
    if let Some(n) = frame_count
        && frame as usize >= n
    {
        let reason = match n.checked_sub(1) {
            Some(last) => format!("{frame} is past the last frame {last}"),
            None => format!("{frame} names a frame, but the clip has none"),
        };
        findings.add(field, reason);
    }
    if let Some(prev) = previous
        && frame <= prev
    {
        findings.add(
            field,
            format!("{frame} does not come after the previous entry's frame {prev}"),
        );
    }
}
