//! [`DetectorConfig`]: every knob of the detector in one serde struct, so a tracking run can
//! record exactly how its detections were made (the data set's `tracking.config`) and a user
//! can change any of it from one TOML/JSON table. Unknown fields are refused (a misspelt
//! `score_treshold` must not silently fall back to the default); every field has a default,
//! documented on the field and in `docs/detector-contract.md`.
//!
//! The defaults follow Ultralytics' `predict` where one exists (score 0.25, IoU 0.7), so a user
//! sees about what `yolo predict` shows them; the class lists cover COCO's road users and the
//! shipped detector's own names (`vehicle`, `pedestrian`, `cyclist`).

use causeway_core::{Category, ImageSize};
use serde::{Deserialize, Serialize};

use super::decode::{ClassMap, Postprocess};

/// How the detector runs and how its output becomes detections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectorConfig {
    /// A box is kept when its best class score is strictly above this. Default 0.25
    /// (Ultralytics' `conf`).
    pub score_threshold: f32,
    /// NMS: a box is dropped when its IoU with a higher-scoring kept box of the same category
    /// is above this. Default 0.7 (Ultralytics' `iou`).
    pub iou_threshold: f32,
    /// Detections per image at most, highest scores kept. Default 100.
    pub max_detections: usize,
    /// Boxes entering NMS at most, highest scores first (bounds the work on a graph that
    /// scores everything high). Default 3000.
    pub max_candidates: usize,
    /// The input size when the graph's height or width is dynamic and its metadata has no
    /// `imgsz`. Default 320×192: our 320×180 frames fit with no resize and 6 rows of padding
    /// above and below, and both sides are multiples of 32 (YOLO's largest stride).
    pub default_input: ImageSize,
    /// Class names in class-index order, used instead of the graph's `names` metadata (needed
    /// when it has none). Default none.
    pub names: Option<Vec<String>>,
    /// Which class names become which category.
    pub categories: CategoryNames,
    /// The cyclist rule: riders merged into the mount under them.
    pub riders: RiderMerge,
    /// Run NMS on an end-to-end graph's output too (it was NMSed by the graph, but per graph
    /// class: this still joins a `car` and a `truck` on one vehicle). Default true.
    pub nms_end_to_end: bool,
    /// ONNX Runtime intra-op threads. Default 2 (the machines this runs on have two cores).
    pub intra_threads: usize,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self {
            score_threshold: 0.25,
            iou_threshold: 0.7,
            max_detections: 100,
            max_candidates: 3000,
            default_input: ImageSize {
                width: 320,
                height: 192,
            },
            names: None,
            categories: CategoryNames::default(),
            riders: RiderMerge::default(),
            nms_end_to_end: true,
            intra_threads: 2,
        }
    }
}

/// Class names per category, matched case-insensitively after trimming. A graph class whose
/// name is in none of the lists is dropped.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CategoryNames {
    /// Default `vehicle`, `car`, `truck`, `bus`, `motorcycle`.
    pub vehicle: Vec<String>,
    /// Default `pedestrian`, `person`.
    pub pedestrian: Vec<String>,
    /// Default `cyclist`, `bicycle` (a bicycle box absorbs its rider: [`RiderMerge`]).
    pub cyclist: Vec<String>,
}

impl Default for CategoryNames {
    fn default() -> Self {
        let v = |names: &[&str]| names.iter().map(|s| (*s).to_owned()).collect();
        Self {
            vehicle: v(&["vehicle", "car", "truck", "bus", "motorcycle"]),
            pedestrian: v(&["pedestrian", "person"]),
            cyclist: v(&["cyclist", "bicycle"]),
        }
    }
}

/// A rider-class box whose lower part overlaps a mount-class box is merged with it into one
/// box: their union, the mount's category, the higher score. The default turns COCO's
/// `person` on a `bicycle` into one cyclist. Add `motorcycle` to `mounts` to fold
/// motorcyclists into their vehicle box too (by default they stay pedestrians).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RiderMerge {
    /// Default `person`.
    pub riders: Vec<String>,
    /// Default `bicycle`.
    pub mounts: Vec<String>,
    /// The bottom share of a rider's box that must overlap the mount. Default 0.5.
    pub lower_fraction: f32,
    /// The share of that lower part the mount must cover to merge. Default 0.3.
    pub min_overlap: f32,
}

impl Default for RiderMerge {
    fn default() -> Self {
        Self {
            riders: vec!["person".into()],
            mounts: vec!["bicycle".into()],
            lower_fraction: 0.5,
            min_overlap: 0.3,
        }
    }
}

/// How a class name is compared with the lists.
pub(crate) fn normalise(name: &str) -> String {
    name.trim().to_lowercase()
}

impl DetectorConfig {
    /// Checks ranges and that no name is in two category lists.
    pub fn validate(&self) -> Result<(), String> {
        let unit = |name: &str, v: f32| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("{name} must be in [0, 1], found {v}"))
            }
        };
        unit("score_threshold", self.score_threshold)?;
        unit("iou_threshold", self.iou_threshold)?;
        unit("riders.min_overlap", self.riders.min_overlap)?;
        if !(self.riders.lower_fraction > 0.0 && self.riders.lower_fraction <= 1.0) {
            return Err(format!(
                "riders.lower_fraction must be in (0, 1], found {}",
                self.riders.lower_fraction
            ));
        }
        if self.max_detections == 0 || self.max_candidates == 0 {
            return Err("max_detections and max_candidates must be at least 1".into());
        }
        if self.default_input.width == 0 || self.default_input.height == 0 {
            return Err("default_input must have a positive width and height".into());
        }
        if self.intra_threads == 0 {
            return Err("intra_threads must be at least 1".into());
        }
        if let Some(names) = &self.names
            && names.is_empty()
        {
            return Err("names, when given, must list at least one class".into());
        }
        let lists = self.category_lists();
        for (i, (a, names_a)) in lists.iter().enumerate() {
            for (b, names_b) in &lists[i + 1..] {
                if let Some(both) = names_a
                    .iter()
                    .find(|n| names_b.iter().any(|m| normalise(m) == normalise(n)))
                {
                    return Err(format!(
                        "class name {both:?} is in both categories.{} and categories.{}",
                        category_key(*a),
                        category_key(*b)
                    ));
                }
            }
        }
        Ok(())
    }

    fn category_lists(&self) -> [(Category, &Vec<String>); 3] {
        [
            (Category::Vehicle, &self.categories.vehicle),
            (Category::Pedestrian, &self.categories.pedestrian),
            (Category::Cyclist, &self.categories.cyclist),
        ]
    }

    /// The category of one class name, if any.
    pub fn category_of(&self, name: &str) -> Option<Category> {
        let n = normalise(name);
        self.category_lists()
            .into_iter()
            .find(|(_, names)| names.iter().any(|m| normalise(m) == n))
            .map(|(c, _)| c)
    }

    /// What each of the graph's classes becomes, and the names of those dropped (in class
    /// order, each once). Refuses a list none of whose names maps to a category.
    pub fn class_map(&self, names: &[String]) -> Result<(ClassMap, Vec<String>), String> {
        let categories: Vec<Option<Category>> = names.iter().map(|n| self.category_of(n)).collect();
        if categories.iter().all(Option::is_none) {
            return Err(format!(
                "none of its class names maps to a category: it has {}; known names are vehicle: {}, pedestrian: {}, cyclist: {} (DetectorConfig.categories)",
                quoted(names),
                quoted(&self.categories.vehicle),
                quoted(&self.categories.pedestrian),
                quoted(&self.categories.cyclist),
            ));
        }
        let listed = |list: &[String], n: &str| list.iter().any(|m| normalise(m) == normalise(n));
        let riders = names
            .iter()
            .map(|n| listed(&self.riders.riders, n))
            .collect();
        let mounts = names
            .iter()
            .map(|n| listed(&self.riders.mounts, n))
            .collect();
        let mut dropped: Vec<String> = Vec::new();
        for (name, category) in names.iter().zip(&categories) {
            if category.is_none() && !dropped.contains(name) {
                dropped.push(name.clone());
            }
        }
        Ok((
            ClassMap {
                categories,
                riders,
                mounts,
            },
            dropped,
        ))
    }

    /// The post-processing settings for a graph of this layout.
    pub(crate) fn postprocess(&self, end_to_end: bool) -> Postprocess {
        Postprocess {
            iou_threshold: self.iou_threshold,
            nms: !end_to_end || self.nms_end_to_end,
            max_candidates: self.max_candidates,
            max_detections: self.max_detections,
            rider_lower_fraction: self.riders.lower_fraction,
            rider_min_overlap: self.riders.min_overlap,
        }
    }
}

fn category_key(c: Category) -> &'static str {
    match c {
        Category::Vehicle => "vehicle",
        Category::Pedestrian => "pedestrian",
        Category::Cyclist => "cyclist",
    }
}

pub(crate) fn quoted(names: &[String]) -> String {
    names
        .iter()
        .map(|n| format!("{n:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn defaults_round_trip_and_unknown_fields_are_refused() {
        let config = DetectorConfig::default();
        config.validate().expect("the defaults are valid");
        let json = serde_json::to_string(&config).expect("serialises");
        let back: DetectorConfig = serde_json::from_str(&json).expect("deserialises");
        assert_eq!(back, config);
        let partial: DetectorConfig = serde_json::from_str(
            r#"{"score_threshold": 0.1, "riders": {"mounts": ["bicycle", "motorcycle"]}}"#,
        )
        .expect("partial configs fill in defaults");
        assert_eq!(partial.score_threshold, 0.1);
        assert_eq!(partial.riders.riders, ["person"]);
        assert_eq!(partial.iou_threshold, 0.7);
        let err = serde_json::from_str::<DetectorConfig>(r#"{"score_treshold": 0.1}"#)
            .expect_err("misspelt");
        assert!(err.to_string().contains("score_treshold"), "{err}");
        assert!(serde_json::from_str::<DetectorConfig>(r#"{"riders": {"rider": []}}"#).is_err());
    }

    #[test]
    fn bad_values_are_refused() {
        let bad = |f: fn(&mut DetectorConfig)| {
            let mut c = DetectorConfig::default();
            f(&mut c);
            c.validate().expect_err("refused")
        };
        assert!(bad(|c| c.score_threshold = 1.5).contains("score_threshold"));
        assert!(bad(|c| c.iou_threshold = f32::NAN).contains("iou_threshold"));
        assert!(bad(|c| c.max_detections = 0).contains("max_detections"));
        assert!(bad(|c| c.intra_threads = 0).contains("intra_threads"));
        assert!(bad(|c| c.default_input.height = 0).contains("default_input"));
        assert!(bad(|c| c.riders.lower_fraction = 0.0).contains("lower_fraction"));
        assert!(bad(|c| c.names = Some(Vec::new())).contains("names"));
        let both = bad(|c| c.categories.cyclist.push("Car".into()));
        assert!(
            both.contains("vehicle") && both.contains("cyclist"),
            "{both}"
        );
    }

    #[test]
    fn coco_names_map_and_the_rest_are_dropped() {
        let config = DetectorConfig::default();
        let coco = names(&[
            "person",
            "bicycle",
            "car",
            "motorcycle",
            "airplane",
            "bus",
            "train",
            "truck",
            "dog",
            "dog",
        ]);
        let (map, dropped) = config.class_map(&coco).expect("maps");
        use Category::*;
        assert_eq!(
            map.categories,
            vec![
                Some(Pedestrian),
                Some(Cyclist),
                Some(Vehicle),
                Some(Vehicle),
                None,
                Some(Vehicle),
                None,
                Some(Vehicle),
                None,
                None
            ]
        );
        assert_eq!(dropped, ["airplane", "train", "dog"]);
        assert!(map.riders[0]);
        assert!(map.mounts[1]);
        assert_eq!(map.riders.iter().filter(|r| **r).count(), 1);
        // The shipped detector's names, in any case.
        let (map, dropped) = config
            .class_map(&names(&["Vehicle", " pedestrian", "CYCLIST"]))
            .expect("maps");
        assert_eq!(
            map.categories,
            vec![Some(Vehicle), Some(Pedestrian), Some(Cyclist)]
        );
        assert!(dropped.is_empty());
    }

    #[test]
    fn names_that_map_to_nothing_are_refused_by_name() {
        let err = DetectorConfig::default()
            .class_map(&names(&["foo", "bar"]))
            .expect_err("refused");
        assert!(err.contains("\"foo\", \"bar\""), "{err}");
    }
}
