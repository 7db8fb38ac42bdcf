//! Numbers and enum values in words: one place, so every screen writes "12.5 %" the same way.

use causeway_core::{Category, TrackId};
use serde::Serialize;

// The palette, the GT / pred colours and `percent` are the narrated export's too, so they live
// in core (`causeway_core::narration`, where the palette's reasons are written) and a slide
// and the screen cannot drift apart.
pub use causeway_core::narration::{GT_RED, PRED_GREEN, TRACK_COLOURS, percent};

/// A track's colour, from its position in the clip's track list (stable within a clip, one
/// colour per object whatever the frame). Past the palette a colour is made (the golden angle
/// around the hue circle at two lightnesses), never a repeat: the printed track number is then
/// the cue that tells such objects apart, but two objects of one view never share a colour.
pub fn track_colour(position: usize) -> String {
    match TRACK_COLOURS.get(position) {
        Some(c) => (*c).to_owned(),
        None => {
            let extra = position - TRACK_COLOURS.len();
            let hue = (extra as f64 * 137.508) % 360.0;
            let light = if extra.is_multiple_of(2) { 38 } else { 62 };
            format!("hsl({hue:.1} 70% {light}%)")
        }
    }
}

/// The colour of `track` among the objects of one clip, `ids` in the clip's track-list order
/// (the one order every panel of the clip view and the presenter colour by).
pub fn colour_in_clip(ids: impl IntoIterator<Item = TrackId>, track: TrackId) -> String {
    match ids.into_iter().position(|t| t == track) {
        Some(position) => track_colour(position),
        // Not an object of the clip (never drawn): a neutral that no object has.
        None => "#777777".to_owned(),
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
    fn past_the_palette_every_position_still_gets_its_own_colour() {
        let colours: std::collections::HashSet<String> = (0..500).map(track_colour).collect();
        assert_eq!(colours.len(), 500);
    }

    /// Issue 25: no two objects of one clip share a colour, over the whole test split of the
    /// embedded default data set (the default benchmark, `causeway demo`'s 700 clips of seed
    /// 7), read as `causeway simulate` writes it: its labels, without painting a pixel
    /// (`causeway_sim::clip::label_clip`). The palette alone must cover every clip: a made-up
    /// colour past it is only the fallback.
    #[test]
    fn no_two_objects_of_a_test_clip_of_the_default_benchmark_share_a_colour() {
        use causeway_sim::{SimConfig, clip, dataset};
        const DEFAULT_CLIPS: usize = 700;
        const DEFAULT_SEED: u64 = 7;
        let config = SimConfig::default();
        let scenarios = dataset::assign_scenarios(DEFAULT_CLIPS, DEFAULT_SEED, &config);
        let test = dataset::split(&scenarios).test;
        assert!(!test.is_empty(), "the default benchmark has no test split");
        let mut largest = 0;
        for id in &test {
            let index = (0..DEFAULT_CLIPS)
                .find(|&i| clip::clip_id(i) == *id)
                .unwrap_or_else(|| panic!("test clip {id} is not one of the benchmark's"));
            let (labelled, _, _) = clip::label_clip(&config, DEFAULT_SEED, index, scenarios[index])
                .unwrap_or_else(|e| panic!("clip {id}: {e:#}"));
            let ids: Vec<TrackId> = labelled.tracks.iter().map(|t| t.id).collect();
            let colours: std::collections::HashSet<String> = ids
                .iter()
                .map(|&t| colour_in_clip(ids.iter().copied(), t))
                .collect();
            assert_eq!(
                colours.len(),
                labelled.tracks.len(),
                "clip {id}: a colour repeats"
            );
            largest = largest.max(labelled.tracks.len());
        }
        eprintln!(
            "default benchmark test split: {} clips, at most {largest} objects in one",
            test.len()
        );
        assert!(
            largest <= TRACK_COLOURS.len(),
            "a test clip has {largest} objects, more than the {} colours of the palette",
            TRACK_COLOURS.len()
        );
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
