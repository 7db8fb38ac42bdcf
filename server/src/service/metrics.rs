//! The evaluation table for the browser: the same [`crate::evaluation`] the command line
//! prints, with reviewers' labels overriding the data set's ground truth where they exist, and
//! the review progress beside it. Cached against the store's fingerprint: it is recomputed only
//! when a result or a label changed. The cache is keyed by the resolved data set (an omitted
//! name and the default's name share a table; an unknown name is refused before it
//! could become a key) and bounded ([`super::cache_limits`]).

use std::collections::HashMap;
use std::sync::Arc;

use causeway_core::Split;
use causeway_core::api::MetricsResponse;

use super::label_view::LabelView;
use super::{Error, Result, Service};
use crate::db;
use crate::evaluation::{self, Options};

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct MetricsKey {
    dataset: db::DatasetId,
    split: Split,
    /// [`LabelView::digest`]: `None` for the stored ground truth, else one blind reviewer's view.
    view: Option<String>,
}

/// A table with the store fingerprint it was computed at.
pub type CachedMetrics = (db::results::Fingerprint, Arc<MetricsResponse>);

impl Service {
    /// The table scored against the stored ground truth.
    pub async fn metrics(
        &self,
        dataset: Option<&str>,
        split: Split,
    ) -> Result<Arc<MetricsResponse>> {
        self.metrics_as(dataset, split, &LabelView::truth()).await
    }

    /// `GET /api/metrics`: the table as one caller may see it. A blind second reviewer's table
    /// is scored against their own labels where the first is hidden from them, so it cannot be
    /// differenced against another table to recover the first ([`super::label_view`]).
    pub async fn metrics_as(
        &self,
        dataset: Option<&str>,
        split: Split,
        view: &LabelView,
    ) -> Result<Arc<MetricsResponse>> {
        let fingerprint = self.fingerprint().await?;
        let resolved = db::datasets::resolve(self.db().pool(), dataset)
            .await
            .map_err(|e| Error::bad("dataset", format!("{e:#}")))?;
        let key = MetricsKey {
            dataset: resolved.id,
            split,
            view: view.digest(),
        };
        if let Some((at, cached)) = self.metrics_cache.get(&key)
            && at == fingerprint
        {
            return Ok(cached);
        }
        let clips = self.dataset_clips(resolved.id).await?;
        let labels = view.apply(
            db::reviews::all_labels(self.db().pool(), Some(&resolved.name)).await?,
            Some(&resolved.name),
        );
        let in_split: HashMap<_, _> = clips
            .clips
            .iter()
            .filter(|c| c.split == split)
            .map(|c| (c.clip.id.clone(), &c.clip))
            .collect();
        let mut overrides = HashMap::new();
        let mut disagreeing = 0;
        for (_, clip_id, label) in &labels {
            if let Some(clip) = in_split.get(clip_id) {
                if super::clips::disagrees(clip, label) {
                    disagreeing += 1;
                }
                overrides.insert(clip_id.clone(), label.state.clone());
            }
        }
        // Clips without ground truth count in no metric until someone labels them.
        let unlabelled = in_split
            .iter()
            .filter(|(id, clip)| !clip.is_labelled() && !overrides.contains_key(*id))
            .count() as u64;
        let options = Options {
            dataset: Some(resolved.name.clone()),
            split,
            threshold: self.threshold(),
            ..Options::default()
        };
        let table = if unlabelled == in_split.len() as u64 {
            // Nothing to score yet: an empty table, not an error, so the overview can say so.
            evaluation::Table {
                dataset: resolved.name.clone(),
                split,
                window_len: evaluation::DEFAULT_WINDOW_LEN,
                threshold: self.threshold(),
                scenarios: Vec::new(),
                clips: Default::default(),
                methods: Vec::new(),
                tracking: None,
                notes: vec![format!(
                    "no clip of the {split} split has ground truth yet: label clips to score them"
                )],
            }
        } else {
            evaluation::evaluate_with(self.db(), &options, &overrides)
                .await
                .map_err(|e| Error::bad("split", format!("{e:#}")))?
        };
        let response = Arc::new(MetricsResponse {
            table,
            overridden_clips: overrides.len() as u64,
            reviewed_clips: overrides.len() as u64,
            disagreeing_clips: disagreeing,
            total_clips: in_split.len() as u64,
            unlabelled_clips: unlabelled,
        });
        self.metrics_cache
            .insert(key, (fingerprint, response.clone()));
        Ok(response)
    }
}
