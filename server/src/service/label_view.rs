//! The labels one caller may see (issue 26 item 3: a second label is blind to the first).
//!
//! Why it is shaped so:
//! * **One overlay, applied wherever labels are read for a caller.** The store holds one
//!   ground truth per clip ([`db::reviews`]); a clip's blind second reviewer must not learn it
//!   from anything: not the clip view (done by [`Service::blind_view`]) and equally not the
//!   clip list's cause, risk objects, "reviewed" badge, verdict or facet counts, the two-model
//!   diff, the evaluation table, the CSV/JSON export or the narrated GIF. Each of those reads
//!   the labels through [`LabelView::apply`], so a new reader cannot forget one of the paths.
//! * **Same rule as the clip view.** A clip is hidden from `caller` exactly when
//!   [`super::disagreements::blind_second`] says they are its second reviewer (assigned by the
//!   share, a first label by someone else, not adjudicated, no second label or their own), the
//!   function the clip view's per-clip path calls too. In its place they see their own second
//!   label, or none (then the data set's own ground truth, as for any unreviewed clip). Here
//!   its inputs are read in bulk: four queries, not four per clip.
//! * **Cheap when nobody is blind.** For every caller who is no clip's second reviewer (every
//!   viewer, every admin-set share of 0) the view is [`LabelView::truth`], and the cached list
//!   index and evaluation table are the global ones. A blind reviewer gets their own cache
//!   entries, keyed by [`LabelView::digest`] (the hidden clips and their own label versions),
//!   so saving their second label re-keys them.

use std::collections::{BTreeMap, HashMap, HashSet};

use causeway_core::ClipId;
use causeway_core::api::ReviewLabel;

use super::disagreements::{blind_second, is_assigned};
use super::{Result, Service};
use crate::db;

/// The labels `caller` may see: the ground truth with some clips' labels replaced.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LabelView {
    /// (data set, clip) → the caller's own second label (`None`: not saved yet).
    blind: BTreeMap<(String, ClipId), Option<ReviewLabel>>,
}

impl LabelView {
    /// The ground truth as stored: what every caller who is no clip's second reviewer sees.
    pub fn truth() -> Self {
        Self::default()
    }

    /// Does the view show the stored ground truth unchanged?
    pub fn is_truth(&self) -> bool {
        self.blind.is_empty()
    }

    /// Is the clip's first label hidden from this caller?
    pub fn hides(&self, dataset: &str, clip: &ClipId) -> bool {
        self.blind.contains_key(&(dataset.to_owned(), clip.clone()))
    }

    /// Replaces, in a list of stored labels (as [`db::reviews::all_labels`] returns them),
    /// each hidden clip's label by the caller's own second label, or drops it. Clips of other
    /// data sets than those in `labels` are added only when `dataset` admits them.
    pub fn apply(
        &self,
        labels: Vec<(String, ClipId, ReviewLabel)>,
        dataset: Option<&str>,
    ) -> Vec<(String, ClipId, ReviewLabel)> {
        if self.is_truth() {
            return labels;
        }
        let mut out: Vec<_> = labels
            .into_iter()
            .filter(|(d, c, _)| !self.hides(d, c))
            .collect();
        for ((d, c), own) in &self.blind {
            if let Some(own) = own
                && dataset.is_none_or(|name| name == d)
            {
                out.push((d.clone(), c.clone(), own.clone()));
            }
        }
        out.sort_by(|a, b| (&a.0, a.1.as_str()).cmp(&(&b.0, b.1.as_str())));
        out
    }

    /// A short key for caches built from this view: `None` for the truth.
    pub fn digest(&self) -> Option<String> {
        if self.is_truth() {
            return None;
        }
        let mut key = Vec::new();
        for ((d, c), own) in &self.blind {
            key.extend_from_slice(d.as_bytes());
            key.push(0);
            key.extend_from_slice(c.as_str().as_bytes());
            key.push(0);
            key.extend_from_slice(&own.as_ref().map_or(0, |l| l.version).to_be_bytes());
        }
        let mut hex = crate::engine::card::sha256_hex(&key);
        hex.truncate(24);
        Some(hex)
    }
}

impl Service {
    /// The labels `caller` may see (`None`: a caller with no name, who reviews nothing).
    pub async fn label_view(&self, caller: Option<&str>) -> Result<LabelView> {
        let Some(caller) = caller.filter(|c| !c.is_empty()) else {
            return Ok(LabelView::truth());
        };
        let pool = self.db().pool();
        let share = db::adjudication::share(pool).await?.share;
        if share <= 0.0 {
            return Ok(LabelView::truth());
        }
        let firsts: HashMap<(String, ClipId), String> = db::reviews::all_labels(pool, None)
            .await?
            .into_iter()
            .map(|(d, c, l)| ((d, c), l.reviewer))
            .collect();
        let seconds: HashMap<(String, ClipId), ReviewLabel> =
            db::adjudication::all_second_labels(pool, None)
                .await?
                .into_iter()
                .map(|(d, c, l)| ((d, c), l))
                .collect();
        let adjudicated: HashSet<(String, ClipId)> = db::adjudication::adjudications(pool, None)
            .await?
            .into_iter()
            .map(|a| (a.dataset, a.clip))
            .collect();
        let mut blind = BTreeMap::new();
        for (key, first_reviewer) in firsts {
            if let Some(second) = blind_second(
                caller,
                is_assigned(&key.0, &key.1, share),
                Some(&first_reviewer),
                adjudicated.contains(&key),
                seconds.get(&key),
            ) {
                blind.insert(key, second.own);
            }
        }
        Ok(LabelView { blind })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use causeway_core::api::{LabelCause, LabelState};

    fn label(reviewer: &str, version: u32, objects: &[u32]) -> ReviewLabel {
        ReviewLabel {
            state: LabelState {
                risk_objects: objects.iter().map(|&t| causeway_core::TrackId(t)).collect(),
                cause: LabelCause::Object,
                window: None,
                ambiguous: false,
                comment: String::new(),
            },
            version,
            reviewer: reviewer.into(),
            updated_at: "2026-12-21T00:00:00Z".into(),
        }
    }

    fn id(s: &str) -> ClipId {
        ClipId::parse(s.to_owned()).expect("a clip id")
    }

    #[test]
    fn a_hidden_clip_shows_the_callers_own_label_or_none() {
        let mut blind = BTreeMap::new();
        blind.insert(("d".to_owned(), id("a")), None);
        blind.insert(("d".to_owned(), id("b")), Some(label("bea", 2, &[7])));
        let view = LabelView { blind };
        let stored = vec![
            ("d".to_owned(), id("a"), label("al", 1, &[1])),
            ("d".to_owned(), id("b"), label("al", 3, &[2])),
            ("d".to_owned(), id("c"), label("al", 1, &[3])),
        ];
        let seen = view.apply(stored.clone(), Some("d"));
        assert_eq!(seen.len(), 2, "{seen:?}");
        assert_eq!(seen[0].1, id("b"));
        assert_eq!(seen[0].2.reviewer, "bea");
        assert_eq!(seen[1].2, stored[2].2);
        assert!(view.hides("d", &id("a")) && !view.hides("d", &id("c")));
        // Another data set's filter admits none of the caller's own labels.
        assert!(view.apply(Vec::new(), Some("other")).is_empty());
    }

    #[test]
    fn blindness_is_the_one_rule_of_the_module_header() {
        let own = label("bea", 1, &[2]);
        let other = label("cy", 1, &[3]);
        let blind = |assigned, first, adjudicated, second| {
            blind_second("bea", assigned, first, adjudicated, second).map(|s| s.own)
        };
        assert_eq!(blind(true, Some("al"), false, None), Some(None));
        assert_eq!(
            blind(true, Some("al"), false, Some(&own)),
            Some(Some(own.clone()))
        );
        assert_eq!(blind(false, Some("al"), false, None), None, "not assigned");
        assert_eq!(
            blind(true, None, false, None),
            None,
            "nobody labelled it first"
        );
        assert_eq!(
            blind(true, Some("bea"), false, None),
            None,
            "the caller is the first"
        );
        assert_eq!(blind(true, Some("al"), true, None), None, "adjudicated");
        assert_eq!(
            blind(true, Some("al"), false, Some(&other)),
            None,
            "another's second"
        );
    }

    #[test]
    fn the_truth_changes_nothing_and_has_no_cache_key() {
        let stored = vec![("d".to_owned(), id("a"), label("al", 1, &[1]))];
        assert_eq!(LabelView::truth().apply(stored.clone(), None), stored);
        assert_eq!(LabelView::truth().digest(), None);
    }

    #[test]
    fn saving_the_second_label_changes_the_cache_key() {
        let mut before = BTreeMap::new();
        before.insert(("d".to_owned(), id("a")), None);
        let mut after = BTreeMap::new();
        after.insert(("d".to_owned(), id("a")), Some(label("bea", 1, &[1])));
        let (before, after) = (LabelView { blind: before }, LabelView { blind: after });
        assert!(before.digest().is_some());
        assert_ne!(before.digest(), after.digest());
    }
}
