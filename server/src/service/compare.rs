//! Two models on the same clips (issue 26 item 2): the per-clip diff of model A against
//! model B, the clip list of A with that diff and a `changed` facet, and the per-scenario
//! paired table with McNemar's test.
//!
//! Why it is shaped so:
//! * **The verdicts are the clip list's own.** Each model's rows come from
//!   [`Service::list_clips`] (the cached list index: the sample rule, the judged window, the
//!   IoU threshold), so a clip "fixed" here is wrong in A's grid and right in B's, never by a
//!   second judgement that could drift. [`causeway_core::paired`] only pairs the verdicts.
//! * **One cached diff per model pair** (A's sha256 × operator, B's sha256 × operator), over
//!   every imported clip, checked against the store's fingerprint like every derived view
//!   ([`super`]): a new result or label rebuilds it; the table and the list filter it.
//! * The list of A is read in pages of the list route's largest page (1,000) so a store of any
//!   size works; its facets are the list route's, counted before the `changed` choice.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use causeway_core::api::{
    ClipDiff, ClipKey, ClipList, ClipListItem, ComparedClips, ModelComparison, ModelRef, PairedRow,
};
use causeway_core::paired::{self, CHANGED_OBJECT, PairedClass, PairedCounts};
use causeway_core::{Operator, Scenario, Split};

use super::clips::{ClipQuery, parse_operator};
use super::label_view::LabelView;
use super::{Error, Result, Service};
use crate::db;

/// Cached diffs (model pairs), counted; each is a few hundred bytes per clip.
pub const COMPARE_PAIRS: u64 = 32;
pub const COMPARE_IDLE: std::time::Duration = std::time::Duration::from_secs(10 * 60);

/// A model pair as resolved: (A's sha256, A's operator, B's sha256, B's operator).
/// (A, A's operator, B, B's operator, [`LabelView::digest`] of the caller's labels).
pub type CompareKey = (String, Operator, String, Operator, Option<String>);
/// Every clip's diff, keyed by clip, with the fingerprint it was built at.
pub type CachedDiffs = (
    db::results::Fingerprint,
    Arc<HashMap<ClipKey, ClipDiff>>,
    Arc<Vec<ClipKey>>,
);

/// The list route's largest page.
const PAGE: u64 = 1000;

/// The query of both compare routes beyond the list's: model B, and the `changed` facet.
#[derive(Debug, Clone, Default, serde::Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct CompareQuery {
    /// Model B: a name or sha256 prefix (≥ 6). Required.
    pub model_b: Option<String>,
    /// `fixed`, `broken`, `still_wrong`, `both_right` or `changed_object` (list only).
    pub changed: Option<String>,
}

/// Two resolved models with their operators.
struct Pair {
    a: ModelRef,
    operator_a: Operator,
    b: ModelRef,
    operator_b: Operator,
}

/// Does a diff fall under a `changed` facet value?
fn in_changed(diff: &ClipDiff, value: &str) -> bool {
    if value == CHANGED_OBJECT {
        diff.changed_object
    } else {
        diff.class.map(PairedClass::as_str) == Some(value)
    }
}

/// Parses `?changed=`.
fn parse_changed(value: Option<&str>) -> Result<Option<String>> {
    match value.filter(|v| !v.is_empty()) {
        None => Ok(None),
        Some(v) if v == CHANGED_OBJECT || PairedClass::parse(v).is_some() => Ok(Some(v.to_owned())),
        Some(v) => Err(Error::bad(
            "changed",
            format!("{v:?} is not one of fixed, broken, still_wrong, both_right, {CHANGED_OBJECT}"),
        )),
    }
}

/// The diff of one clip from its row under A and (when B has one) under B.
pub fn diff_of(a: &ClipListItem, b: Option<&ClipListItem>) -> ClipDiff {
    let verdict_b = b.and_then(|b| b.verdict);
    let p_go_b = b.and_then(|b| b.factual_p_go);
    let predicted_b = b.and_then(|b| b.predicted);
    let both_scored = a.factual_p_go.is_some() && p_go_b.is_some();
    ClipDiff {
        id: a.id,
        dataset: a.dataset.clone(),
        clip: a.clip.clone(),
        scenario: a.scenario,
        split: a.split,
        verdict_a: a.verdict,
        verdict_b,
        class: a.verdict.zip(verdict_b).map(|(x, y)| PairedClass::of(x, y)),
        changed_object: both_scored && paired::changed_risk_object(a.predicted, predicted_b),
        predicted_a: a.predicted,
        predicted_b,
        p_go_a: a.factual_p_go,
        p_go_b,
        delta_p_go: a.factual_p_go.zip(p_go_b).map(|(x, y)| (y - x).abs()),
    }
}

/// The paired table of `diffs`: one row per scenario, then all of them.
pub fn paired_rows<'d>(
    diffs: impl IntoIterator<Item = &'d ClipDiff>,
) -> (Vec<PairedRow>, PairedRow) {
    let mut by_scenario: BTreeMap<Scenario, PairedCounts> = BTreeMap::new();
    let mut all = PairedCounts::default();
    for diff in diffs {
        let counts = by_scenario.entry(diff.scenario).or_default();
        if let Some(class) = diff.class {
            counts.add(class);
            all.add(class);
        }
    }
    let row = |scenario, counts: PairedCounts| PairedRow {
        scenario,
        mcnemar: counts.mcnemar(),
        counts,
    };
    (
        by_scenario
            .into_iter()
            .map(|(s, counts)| row(Some(s), counts))
            .collect(),
        row(None, all),
    )
}

impl Service {
    /// Resolves A (`model`, default the first served) and B (`model_b`, required, another).
    async fn model_pair(
        &self,
        model: Option<&str>,
        model_b: Option<&str>,
        operator: Option<Operator>,
    ) -> Result<Pair> {
        let a = self.choose_model(model.filter(|m| !m.is_empty())).await?;
        let Some(selector_b) = model_b.filter(|m| !m.is_empty()) else {
            return Err(Error::bad(
                "model_b",
                "name model B to compare with (a model name or sha256 prefix of ≥ 6; see /api/models)",
            ));
        };
        let b = self
            .choose_model(Some(selector_b))
            .await
            .map_err(|e| match e {
                Error::BadRequest { message, .. } => Error::bad("model_b", message),
                other => other,
            })?;
        if a.model.sha256 == b.model.sha256 {
            return Err(Error::bad(
                "model_b",
                format!(
                    "{selector_b:?} is model A itself ({}); pick another model to compare with",
                    a.model.name
                ),
            ));
        }
        Ok(Pair {
            operator_a: a.operator(operator),
            operator_b: b.operator(operator),
            a: a.model,
            b: b.model,
        })
    }

    /// Every row of the clip list of one model × operator under `base`'s filters, read page by
    /// page.
    async fn all_rows(
        &self,
        base: &ClipQuery,
        model: &ModelRef,
        operator: Operator,
        view: &LabelView,
    ) -> Result<(Vec<ClipListItem>, ClipList)> {
        let mut rows = Vec::new();
        let mut first: Option<ClipList> = None;
        loop {
            let q = ClipQuery {
                model: Some(model.sha256.clone()),
                operator: Some(operator.as_str().to_owned()),
                limit: Some(PAGE.to_string()),
                offset: Some(rows.len().to_string()),
                ..base.clone()
            };
            let mut page = self.list_clips_as(&q, view).await?;
            let got = page.items.len();
            rows.append(&mut page.items);
            let total = page.total;
            first.get_or_insert(page);
            if got == 0 || rows.len() as u64 >= total {
                break;
            }
        }
        let list = first.ok_or_else(|| Error::Internal(anyhow::anyhow!("no page was read")))?;
        Ok((rows, list))
    }

    /// Every imported clip's diff of the pair, cached against the store's fingerprint.
    async fn diffs(
        &self,
        pair: &Pair,
        view: &LabelView,
    ) -> Result<(Arc<HashMap<ClipKey, ClipDiff>>, Arc<Vec<ClipKey>>)> {
        let key: CompareKey = (
            pair.a.sha256.clone(),
            pair.operator_a,
            pair.b.sha256.clone(),
            pair.operator_b,
            view.digest(),
        );
        let before = self.fingerprint().await?;
        if let Some((fingerprint, diffs, order)) = self.compare_cache.get(&key)
            && fingerprint == before
        {
            return Ok((diffs, order));
        }
        let everything = ClipQuery::default();
        let (rows_a, _) = self
            .all_rows(&everything, &pair.a, pair.operator_a, view)
            .await?;
        let (rows_b, _) = self
            .all_rows(&everything, &pair.b, pair.operator_b, view)
            .await?;
        let by_key_b: HashMap<ClipKey, &ClipListItem> = rows_b.iter().map(|r| (r.id, r)).collect();
        let order: Vec<ClipKey> = rows_a.iter().map(|r| r.id).collect();
        let diffs: HashMap<ClipKey, ClipDiff> = rows_a
            .iter()
            .map(|a| (a.id, diff_of(a, by_key_b.get(&a.id).copied())))
            .collect();
        let (diffs, order) = (Arc::new(diffs), Arc::new(order));
        if self.fingerprint().await? == before {
            self.compare_cache
                .insert(key, (before, diffs.clone(), order.clone()));
        }
        Ok((diffs, order))
    }

    /// `GET /api/compare`: A against B on the clips of one split (default test) of one data
    /// set (default all), per clip and per scenario.
    pub async fn compare(
        &self,
        model: Option<&str>,
        model_b: Option<&str>,
        operator: Option<&str>,
        dataset: Option<&str>,
        split: Option<&str>,
        view: &LabelView,
    ) -> Result<ModelComparison> {
        let operator = parse_operator("operator", operator)?;
        let split = match split.filter(|s| !s.is_empty()) {
            None => Split::Test,
            Some(s) => {
                serde_json::from_value(serde_json::Value::String(s.to_owned())).map_err(|_| {
                    Error::bad("split", format!("{s:?} is not one of train, val, test"))
                })?
            }
        };
        let dataset = dataset.filter(|d| !d.is_empty());
        if let Some(name) = dataset
            && db::datasets::find(self.db().pool(), name).await?.is_none()
        {
            return Err(Error::bad(
                "dataset",
                format!("no data set is called {name:?}"),
            ));
        }
        let pair = self.model_pair(model, model_b, operator).await?;
        let (diffs, order) = self.diffs(&pair, view).await?;
        let clips: Vec<ClipDiff> = order
            .iter()
            .filter_map(|k| diffs.get(k))
            .filter(|d| d.split == split && dataset.is_none_or(|name| d.dataset == name))
            .cloned()
            .collect();
        let (scenarios, all) = paired_rows(&clips);
        Ok(ModelComparison {
            a: pair.a,
            b: pair.b,
            operator_a: pair.operator_a,
            operator_b: pair.operator_b,
            dataset: dataset.map(str::to_owned),
            split,
            clips,
            scenarios,
            all,
        })
    }

    /// `GET /api/compare/clips`: A's clip list (every list filter, A's verdicts) with each
    /// clip's diff against B, the `changed` facet and filter, and the sorts `delta_p_go` /
    /// `-delta_p_go` (|ΔP(go)|, clips either model has not scored last) beside the list's own.
    pub async fn compare_clips(
        &self,
        list_query: &ClipQuery,
        compare: &CompareQuery,
        view: &LabelView,
    ) -> Result<ComparedClips> {
        let changed = parse_changed(compare.changed.as_deref())?;
        let operator = parse_operator("operator", list_query.operator.as_deref())?;
        let pair = self
            .model_pair(
                list_query.model.as_deref(),
                compare.model_b.as_deref(),
                operator,
            )
            .await?;
        let limit = parse_count("limit", list_query.limit.as_deref(), PAGE)?.unwrap_or(100);
        let offset =
            parse_count("offset", list_query.offset.as_deref(), u64::MAX >> 1)?.unwrap_or(0);
        let sort = list_query.sort.as_deref().unwrap_or("");
        let by_delta = match sort {
            "delta_p_go" => Some(false),
            "-delta_p_go" => Some(true),
            _ => None,
        };
        let base = ClipQuery {
            sort: if by_delta.is_some() {
                None
            } else {
                list_query.sort.clone()
            },
            ..list_query.clone()
        };
        let (diffs, _) = self.diffs(&pair, view).await?;
        let (rows, mut list) = self.all_rows(&base, &pair.a, pair.operator_a, view).await?;
        let diff_for = |row: &ClipListItem| {
            diffs
                .get(&row.id)
                .cloned()
                .unwrap_or_else(|| diff_of(row, None))
        };
        let mut changed_counts: BTreeMap<&str, u64> = [
            PairedClass::Fixed.as_str(),
            PairedClass::Broken.as_str(),
            PairedClass::StillWrong.as_str(),
            CHANGED_OBJECT,
        ]
        .into_iter()
        .map(|v| (v, 0))
        .collect();
        let mut kept: Vec<(ClipListItem, ClipDiff)> = Vec::new();
        for row in rows {
            let diff = diff_for(&row);
            for (value, n) in changed_counts.iter_mut() {
                if in_changed(&diff, value) {
                    *n += 1;
                }
            }
            if changed.as_deref().is_none_or(|v| in_changed(&diff, v)) {
                kept.push((row, diff));
            }
        }
        if let Some(descending) = by_delta {
            // Largest change first when descending; unscored pairs last either way.
            kept.sort_by(|(_, x), (_, y)| match (x.delta_p_go, y.delta_p_go) {
                (Some(p), Some(q)) if descending => q.total_cmp(&p),
                (Some(p), Some(q)) => p.total_cmp(&q),
                (Some(_), None) => std::cmp::Ordering::Less,
                (None, Some(_)) => std::cmp::Ordering::Greater,
                (None, None) => std::cmp::Ordering::Equal,
            });
        }
        list.total = kept.len() as u64;
        let page: Vec<(ClipListItem, ClipDiff)> = kept
            .into_iter()
            .skip(usize::try_from(offset).unwrap_or(usize::MAX))
            .take(usize::try_from(limit).unwrap_or(usize::MAX))
            .collect();
        let (items, page_diffs): (Vec<_>, Vec<_>) = page.into_iter().unzip();
        list.items = items;
        Ok(ComparedClips {
            list,
            diffs: page_diffs,
            changed: [
                PairedClass::Fixed.as_str(),
                PairedClass::Broken.as_str(),
                PairedClass::StillWrong.as_str(),
                CHANGED_OBJECT,
            ]
            .into_iter()
            .map(|v| (v.to_owned(), changed_counts[v]))
            .collect(),
            b: pair.b,
            operator_b: pair.operator_b,
        })
    }
}

/// `limit` / `offset` as the list route reads them.
fn parse_count(field: &str, value: Option<&str>, max: u64) -> Result<Option<u64>> {
    match value.filter(|v| !v.is_empty()) {
        None => Ok(None),
        Some(v) => match v.parse::<u64>() {
            Ok(x) if x <= max => Ok(Some(x)),
            _ => Err(Error::bad(
                field,
                format!("{v:?} is not a whole number up to {max}"),
            )),
        },
    }
}

#[cfg(test)]
mod tests {
    use causeway_core::api::Verdict;
    use causeway_core::{ClipId, TrackId};

    use super::*;

    fn row(
        id: i64,
        scenario: Scenario,
        verdict: Option<Verdict>,
        p: f32,
        pick: u32,
    ) -> ClipListItem {
        ClipListItem {
            id: ClipKey(id),
            dataset: "d".into(),
            clip: ClipId::parse(format!("clip-{id}")).expect("clip id"),
            scenario,
            split: Split::Test,
            cause: None,
            labelled: true,
            verdict,
            margin: None,
            factual_p_go: Some(p),
            predicted: Some(TrackId(pick)),
            risk_objects: vec![TrackId(1)],
            reviewed: false,
            buckets: Vec::new(),
            thumbnail: String::new(),
        }
    }

    #[test]
    fn a_diff_pairs_the_two_rows_and_the_table_counts_only_pairs() {
        use Verdict::*;
        let s = Scenario::CrossingVehicle;
        let a = [
            row(1, s, Some(Wrong), 0.2, 2),
            row(2, s, Some(Correct), 0.3, 1),
            row(3, s, Some(Abstained), 0.4, 1),
            row(4, s, None, 0.5, 1),
        ];
        let b = [
            row(1, s, Some(Correct), 0.7, 1),
            row(2, s, Some(Wrong), 0.3, 2),
            row(3, s, Some(Wrong), 0.1, 1),
            row(4, s, Some(Correct), 0.5, 1),
        ];
        let diffs: Vec<ClipDiff> = a.iter().zip(&b).map(|(x, y)| diff_of(x, Some(y))).collect();
        assert_eq!(diffs[0].class, Some(PairedClass::Fixed));
        assert!(diffs[0].changed_object);
        assert!((diffs[0].delta_p_go.expect("both") - 0.5).abs() < 1e-6);
        assert_eq!(diffs[1].class, Some(PairedClass::Broken));
        assert_eq!(diffs[2].class, Some(PairedClass::StillWrong));
        assert!(!diffs[2].changed_object);
        assert_eq!(diffs[3].class, None, "A has no verdict: no pair");
        let (rows, all) = paired_rows(&diffs);
        assert_eq!(rows.len(), 1);
        assert_eq!(
            (
                all.counts.n,
                all.counts.fixed,
                all.counts.broken,
                all.counts.both_wrong
            ),
            (3, 1, 1, 1)
        );
        assert!((all.mcnemar.p - 1.0).abs() < 1e-12);
        assert!(in_changed(&diffs[0], "fixed") && in_changed(&diffs[0], CHANGED_OBJECT));
        assert!(parse_changed(Some("improved")).is_err());
        // B never scored the clip: no class, no change, no delta.
        let lone = diff_of(&a[0], None);
        assert_eq!(
            (lone.class, lone.changed_object, lone.delta_p_go),
            (None, false, None)
        );
    }
}
