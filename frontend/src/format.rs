//! Numbers and enum values in words: one place, so every screen writes "12.5 %" the same way.

use causeway_core::Category;
use serde::Serialize;

/// The Okabe–Ito palette (plus a grey for an eighth track). Its vermillion and bluish green
/// come last: they are nearest the ground-truth red and prediction green of the paper's
/// Fig. 3, which are told apart by outline style and tag as well, never by colour alone.
pub const TRACK_COLOURS: [&str; 8] = [
    "#E69F00", "#56B4E9", "#F0E442", "#0072B2", "#CC79A7", "#999999", "#009E73", "#D55E00",
];
/// Ground-truth risk object (solid outline, "GT" tag).
pub const GT_RED: &str = "#D62728";
/// The model's risk object (dashed outline, "pred" tag).
pub const PRED_GREEN: &str = "#1A9E3A";

/// A track's colour, from its position in the clip's track list (stable within a clip).
pub fn track_colour(position: usize) -> &'static str {
    TRACK_COLOURS[position % TRACK_COLOURS.len()]
}

/// A probability as a percentage with at most one decimal: `0.125` → `12.5 %`, `0.91` → `91 %`.
pub fn percent(p: f64) -> String {
    let v = (p * 1000.0).round() / 10.0;
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0} %")
    } else {
        format!("{v:.1} %")
    }
}

/// A metric in [0, 1] as a percentage, or an en dash when nothing was counted.
pub fn metric(v: Option<f64>) -> String {
    v.map(percent).unwrap_or_else(|| "–".into())
}

/// The wire name of a snake_case enum (`crossing_pedestrian`), as the API's query strings use.
pub fn wire<T: Serialize>(value: &T) -> String {
    serde_json::to_value(value)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_default()
}

/// A wire name in words: `crossing_pedestrian` → `crossing pedestrian`.
pub fn words(wire_name: &str) -> String {
    wire_name.replace(['_', '-'], " ")
}

pub fn category(c: Category) -> String {
    words(&wire(&c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentages_keep_at_most_one_decimal() {
        assert_eq!(percent(0.12), "12 %");
        assert_eq!(percent(0.125), "12.5 %");
        assert_eq!(percent(0.9134), "91.3 %");
        assert_eq!(metric(None), "–");
    }

    #[test]
    fn enum_values_read_as_their_wire_names_and_as_words() {
        assert_eq!(
            wire(&causeway_core::Scenario::CrossingPedestrian),
            "crossing_pedestrian"
        );
        assert_eq!(category(Category::Pedestrian), "pedestrian");
        assert_eq!(words("no_object_explains"), "no object explains");
    }
}
