//! The async service layer: everything a user can ask of Causeway's store and engine, once.
//! The HTTP API (`crate::api`) is a thin door onto it — parse, check the role, call, encode —
//! and so is the command line where it shares work (scoring a clip into the store is
//! [`scoring`], used by `causeway infer` and by the routes alike).
//!
//! Why it is shaped so:
//! * **The engine stays on its worker threads** ([`crate::engine::Worker`], one per served
//!   model); the service only submits, with `try_submit` where a client waits, so a flood is
//!   answered `Busy` instead of piling up.
//! * **Imported data sets are immutable**, so their clips are loaded once and kept in memory
//!   (keyed by content hash); decoded model inputs of recently used clips are kept too.
//! * **Views derived from results and labels** (the clip list's verdicts, the metrics table)
//!   are cached against the store's fingerprint (newest result id, newest label change id,
//!   the imported data sets: [`db::results::Fingerprint`]),
//!   so they are rebuilt exactly when something changed — also when another process wrote.
//! * **Every cache is bounded** in size and in time unused ([`cache_limits`]): each is a
//!   `moka` cache (a kept crate: concurrent, TinyLFU admission, evicts by weight), because a
//!   key a client chooses (a filter value, a model selector) must never grow memory without
//!   end. Keys are normalised before lookup, so one answer has one key.
//! * Errors are [`Error`]: a kind the caller can act on, or `Internal` with the cause.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::Context as _;
use causeway_core::Operator;
use causeway_core::api::ModelRef;

use crate::db::{self, ClipKey, DatasetId, Db, clips::LoadedClip};
use crate::engine::{PreparedClip, WorkerHandle};

pub mod clips;
/// Two models on the same clips (issue 26, H).
pub mod compare;
pub mod disagreements; // issue 26 item 3: disagreement queue, adjudication, κ
pub mod error;
pub mod jobs;
pub mod label_view; // issue 26 item 3: what a blind second reviewer may see
pub mod labels;
pub mod metrics;
/// The narrated GIF/MP4 export of a clip (issue 26, G).
pub mod narrate;
pub mod preferences; // issue 26 item 5: each user's key map
pub mod scoring;
pub mod whatif;

pub use error::{Error, Result};

/// A model the server runs.
#[derive(Debug, Clone)]
pub struct Served {
    pub handle: WorkerHandle,
    pub name: String,
    pub variant: String,
}

impl Served {
    pub fn sha256(&self) -> &str {
        self.handle.model_sha256()
    }
    pub fn attention(&self) -> bool {
        self.handle.model().attention
    }
}

/// The model a request is about: served (can compute) or only stored (results in the store).
#[derive(Debug, Clone)]
pub struct ModelChoice {
    pub model: ModelRef,
    pub served: Option<Served>,
    pub attention: bool,
    /// A newer graph with this name is served.
    pub stale: bool,
}

impl ModelChoice {
    /// Attention-variant models store their factual pass (with the weights) under conv-mask.
    pub fn operator(&self, asked: Option<Operator>) -> Operator {
        if self.attention {
            Operator::ConvMask
        } else {
            asked.unwrap_or(Operator::ConvMask)
        }
    }
}

/// Clips of one imported data set, loaded once.
#[derive(Debug)]
pub struct DatasetClips {
    pub id: DatasetId,
    pub name: String,
    pub content_hash: String,
    /// How its tracks were made, when a tracker made them (the manifest's `tracking`).
    pub tracking: Option<causeway_core::Tracking>,
    pub clips: Vec<LoadedClip>,
    pub by_key: HashMap<ClipKey, usize>,
}

impl DatasetClips {
    pub fn get(&self, key: ClipKey) -> Option<&LoadedClip> {
        self.by_key.get(&key).map(|&i| &self.clips[i])
    }
}

/// A decoded clip for one model is kept under (clip, model sha256), with its size in bytes.
type PreparedKey = (ClipKey, String);
type PreparedEntry = (u32, Arc<PreparedClip>);

/// The limits of the service's caches: a capacity in the unit each one's weigher counts, and
/// how long an entry may go unused before it is dropped. Every entry is rebuilt from the store
/// on demand, so the limits trade memory for speed and never change an answer. The numbers
/// are in `docs/security.md` too.
pub mod cache_limits {
    use std::time::Duration;

    /// Imported data sets' clips, weighed by frames: 500,000 frames is 24 times the 700-clip
    /// benchmark's 21,000. The clip list reads every data set, so a store bigger than this
    /// still works, reloading the least used data set when it is asked for.
    pub const DATASET_FRAMES: u64 = 500_000;
    pub const DATASET_IDLE: Duration = Duration::from_secs(60 * 60);
    /// Decoded model inputs, weighed in bytes (3 × H × W floats per frame): 256 MiB holds 48
    /// clips of 30 frames at the reference model's 160×96 (the count the cache held before it
    /// was weighed), the what-ifs of a reviewing session.
    pub const PREPARED_BYTES: u64 = 256 << 20;
    pub const PREPARED_IDLE: Duration = Duration::from_secs(10 * 60);
    /// Clip-list indexes (one per model × operator × IoU threshold), weighed by rows (~0.36 KB
    /// each: 700 rows measured ~250 KB): 100,000 rows is ~36 MB, 140 indexes of the 700-clip
    /// benchmark.
    pub const LIST_ROWS: u64 = 100_000;
    pub const LIST_IDLE: Duration = Duration::from_secs(10 * 60);
    /// Clip details, weighed by an estimate of their bytes ([`super::clips::detail_weight`]).
    pub const DETAIL_BYTES: u64 = 64 << 20;
    pub const DETAIL_IDLE: Duration = Duration::from_secs(10 * 60);
    /// Metrics tables (one per data set × split), counted.
    pub const METRICS_TABLES: u64 = 64;
    pub const METRICS_IDLE: Duration = Duration::from_secs(10 * 60);
}

/// A cache bounded by `capacity` (in the unit `weigher` counts) and by `idle` time unused.
fn bounded<K, V>(
    capacity: u64,
    idle: Duration,
    weigher: impl Fn(&K, &V) -> u32 + Send + Sync + 'static,
) -> moka::sync::Cache<K, V>
where
    K: std::hash::Hash + Eq + Send + Sync + 'static,
    V: Clone + Send + Sync + 'static,
{
    moka::sync::Cache::builder()
        .max_capacity(capacity)
        .time_to_idle(idle)
        .weigher(weigher)
        .build()
}

/// A weight for moka (a `u32`), saturating.
pub(crate) fn weight(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// How many entries each cache holds now and what they weigh (for tests and benchmarks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CacheSizes {
    pub datasets: (u64, u64),
    pub prepared: (u64, u64),
    pub list: (u64, u64),
    pub detail: (u64, u64),
    pub metrics: (u64, u64),
}

#[derive(Debug)]
pub struct Service {
    db: Db,
    served: Vec<Served>,
    threshold: f32,
    datasets: moka::sync::Cache<DatasetId, Arc<DatasetClips>>,
    /// Decoded inputs.
    prepared: moka::sync::Cache<PreparedKey, PreparedEntry>,
    pub(crate) list_cache: moka::sync::Cache<clips::IndexKey, Arc<clips::ClipIndex>>,
    pub(crate) detail_cache: moka::sync::Cache<clips::DetailKey, clips::CachedDetail>,
    pub(crate) metrics_cache: moka::sync::Cache<metrics::MetricsKey, metrics::CachedMetrics>,
    /// Two-model diffs, one per model pair (issue 26, H; [`compare`]).
    pub(crate) compare_cache: moka::sync::Cache<compare::CompareKey, compare::CachedDiffs>,
    /// Narrated exports (issue 26, G; [`narrate`]).
    pub(crate) export_cache: moka::sync::Cache<narrate::ExportKey, narrate::CachedExport>,
    /// One render at a time per export file ([`narrate::RenderGates`]).
    pub(crate) render_gates: narrate::RenderGates,
    /// The upload job queue, when the server runs one ([`Service::attach_jobs`]).
    jobs: std::sync::OnceLock<Arc<jobs::Jobs>>,
    /// What viewers may make the engine compute ([`whatif::ComputeBudget`]).
    viewer_budget: std::sync::OnceLock<whatif::ComputeBudget>,
}

impl Service {
    /// A service over `db` running `served` models (the first is the default), registering
    /// each in the store so its results carry a name.
    pub async fn new(db: Db, served: Vec<Served>, threshold: f32) -> anyhow::Result<Self> {
        for model in &served {
            let loaded = model.handle.model();
            let card: serde_json::Value = serde_json::from_slice(
                &std::fs::read(&loaded.card_path)
                    .with_context(|| format!("cannot read {}", loaded.card_path.display()))?,
            )
            .with_context(|| format!("{}: invalid JSON", loaded.card_path.display()))?;
            db::runs::register_model(
                db.pool(),
                &db::runs::ModelRow {
                    sha256: loaded.sha256.clone(),
                    name: model.name.clone(),
                    variant: model.variant.clone(),
                    card,
                    path: loaded.monolithic_path.display().to_string(),
                },
            )
            .await?;
        }
        Ok(Self {
            db,
            served,
            threshold,
            datasets: bounded(
                cache_limits::DATASET_FRAMES,
                cache_limits::DATASET_IDLE,
                |_, clips: &Arc<DatasetClips>| {
                    weight(
                        clips
                            .clips
                            .iter()
                            .map(|c| c.clip.frames.len())
                            .sum::<usize>()
                            + 1,
                    )
                },
            ),
            prepared: bounded(
                cache_limits::PREPARED_BYTES,
                cache_limits::PREPARED_IDLE,
                |_, (bytes, _): &PreparedEntry| *bytes,
            ),
            list_cache: bounded(
                cache_limits::LIST_ROWS,
                cache_limits::LIST_IDLE,
                |_, index: &Arc<clips::ClipIndex>| weight(index.rows() + 1),
            ),
            detail_cache: bounded(
                cache_limits::DETAIL_BYTES,
                cache_limits::DETAIL_IDLE,
                |_, (_, detail): &clips::CachedDetail| clips::detail_weight(detail),
            ),
            metrics_cache: bounded(
                cache_limits::METRICS_TABLES,
                cache_limits::METRICS_IDLE,
                |_, _| 1,
            ),
            compare_cache: bounded(compare::COMPARE_PAIRS, compare::COMPARE_IDLE, |_, _| 1),
            export_cache: narrate::export_cache(),
            render_gates: narrate::render_gates(),
            jobs: std::sync::OnceLock::new(),
            viewer_budget: std::sync::OnceLock::new(),
        })
    }

    /// Sets the viewers' compute budget (`causeway serve --viewer-compute-*`), before any
    /// request used it; the default is [`whatif::BudgetConfig::DEFAULT`].
    pub fn configure_viewer_budget(&self, config: whatif::BudgetConfig) -> anyhow::Result<()> {
        let config = config.validated()?;
        let budget = self
            .viewer_budget
            .get_or_init(|| whatif::ComputeBudget::new(config));
        anyhow::ensure!(
            budget.config() == config,
            "the viewers' compute budget is already set"
        );
        Ok(())
    }

    pub fn viewer_budget(&self) -> &whatif::ComputeBudget {
        self.viewer_budget
            .get_or_init(|| whatif::ComputeBudget::new(whatif::BudgetConfig::DEFAULT))
    }

    pub fn db(&self) -> &Db {
        &self.db
    }

    pub fn served(&self) -> &[Served] {
        &self.served
    }

    pub fn threshold(&self) -> f32 {
        self.threshold
    }

    /// Resolves a model selector (a name, or a sha256 prefix of at least 6) against the served
    /// models first, then the registered ones; `None` = the first served model (or, serving
    /// none, the first registered one with results).
    pub async fn choose_model(&self, selector: Option<&str>) -> Result<ModelChoice> {
        let registered = db::runs::list_models(self.db.pool()).await?;
        let lower = selector.map(str::to_ascii_lowercase);
        let matches = |name: &str, sha: &str| match &lower {
            None => true,
            Some(sel) => {
                name == sel.as_str()
                    || selector == Some(name)
                    || (sel.len() >= 6 && sha.starts_with(sel.as_str()))
            }
        };
        let stale_for = |name: &str, sha: &str| {
            self.served
                .iter()
                .any(|s| s.name == name && s.sha256() != sha)
        };
        if let Some(served) = self.served.iter().find(|s| matches(&s.name, s.sha256())) {
            return Ok(ModelChoice {
                model: ModelRef {
                    name: served.name.clone(),
                    sha256: served.sha256().to_owned(),
                },
                attention: served.attention(),
                served: Some(served.clone()),
                stale: false,
            });
        }
        let found: Vec<&db::runs::ModelRow> = registered
            .iter()
            .filter(|m| matches(&m.name, &m.sha256))
            .collect();
        match (selector, found.as_slice()) {
            (None, [one, ..]) | (Some(_), [one]) => Ok(ModelChoice {
                model: ModelRef {
                    name: one.name.clone(),
                    sha256: one.sha256.clone(),
                },
                served: None,
                attention: db::runs::is_attention_selector(&one.variant),
                stale: stale_for(&one.name, &one.sha256),
            }),
            (None, []) => Err(Error::Unavailable(
                "no model is served or registered: start `causeway serve --model FILE` or run `causeway infer`".into(),
            )),
            (Some(sel), []) => Err(Error::bad(
                "model",
                format!(
                    "no model is called {sel:?} or has that sha256 prefix (known: {})",
                    self.served
                        .iter()
                        .map(|s| s.name.as_str())
                        .chain(registered.iter().map(|m| m.name.as_str()))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
            (Some(sel), _) => Err(Error::bad(
                "model",
                format!("{sel:?} matches several models; give more of the sha256"),
            )),
        }
    }

    /// The clips of a data set, loaded once per content hash.
    pub async fn dataset_clips(&self, id: DatasetId) -> Result<Arc<DatasetClips>> {
        let hash: Option<String> =
            sqlx::query_scalar("SELECT content_hash FROM datasets WHERE id = ?")
                .bind(id.0)
                .fetch_optional(self.db.pool())
                .await
                .context("cannot look up a data set")?;
        let hash = hash.ok_or_else(|| Error::NotFound(format!("no data set with id {}", id.0)))?;
        if let Some(cached) = self.datasets.get(&id)
            && cached.content_hash == hash
        {
            return Ok(cached);
        }
        let row = db::datasets::list(self.db.pool())
            .await?
            .into_iter()
            .find(|d| d.id == id)
            .ok_or_else(|| Error::NotFound(format!("no data set with id {}", id.0)))?;
        let summaries = db::clips::list(self.db.pool(), Some(id), None).await?;
        let mut clips = Vec::with_capacity(summaries.len());
        for summary in &summaries {
            let loaded = db::clips::load_clip(self.db.pool(), summary.key)
                .await?
                .with_context(|| format!("clip {} vanished while loading", summary.id))?;
            clips.push(loaded);
        }
        let by_key = clips.iter().enumerate().map(|(i, c)| (c.key, i)).collect();
        let loaded = Arc::new(DatasetClips {
            id,
            name: row.name,
            content_hash: row.content_hash,
            tracking: row.manifest.tracking,
            clips,
            by_key,
        });
        self.datasets.insert(id, loaded.clone());
        Ok(loaded)
    }

    /// Every imported data set's clips.
    pub async fn all_datasets(&self) -> Result<Vec<Arc<DatasetClips>>> {
        let rows = db::datasets::list(self.db.pool()).await?;
        let mut all = Vec::with_capacity(rows.len());
        for row in rows {
            all.push(self.dataset_clips(row.id).await?);
        }
        Ok(all)
    }

    /// The clip behind an API id, with its data set.
    pub async fn clip(&self, key: ClipKey) -> Result<(Arc<DatasetClips>, usize)> {
        let dataset: Option<i64> = sqlx::query_scalar("SELECT dataset_id FROM clips WHERE id = ?")
            .bind(key.0)
            .fetch_optional(self.db.pool())
            .await
            .context("cannot look up a clip")?;
        let dataset = dataset.ok_or_else(|| Error::NotFound(format!("no clip with id {key}")))?;
        let clips = self.dataset_clips(DatasetId(dataset)).await?;
        let index = *clips
            .by_key
            .get(&key)
            .ok_or_else(|| Error::NotFound(format!("no clip with id {key}")))?;
        Ok((clips, index))
    }

    /// A clip decoded for a served model, from the cache or decoded now (off the async
    /// threads: JPEG decoding is CPU work).
    pub async fn prepared(&self, loaded: &LoadedClip, model: &Served) -> Result<Arc<PreparedClip>> {
        let key = (loaded.key, model.sha256().to_owned());
        if let Some((_, clip)) = self.prepared.get(&key) {
            return Ok(clip);
        }
        let root = loaded.root.clone();
        let clip = loaded.clip.clone();
        let image = loaded.image_size;
        let card = model.handle.model().card.clone();
        // The decoded input: 3 × H × W floats per frame.
        let bytes = weight(
            loaded.clip.frames.len()
                * 3
                * card.input.width as usize
                * card.input.height as usize
                * std::mem::size_of::<f32>(),
        );
        let prepared = tokio::task::spawn_blocking(move || {
            PreparedClip::from_dataset(&root, clip, image, &card)
        })
        .await
        .context("the frame decoder stopped")?
        .map_err(|e| Error::Internal(anyhow::Error::new(e)))?;
        let prepared = Arc::new(prepared);
        self.prepared.insert(key, (bytes, prepared.clone()));
        Ok(prepared)
    }

    /// Entries and weight of each cache, after moka's pending evictions have run.
    pub fn cache_sizes(&self) -> CacheSizes {
        fn size<K, V>(cache: &moka::sync::Cache<K, V>) -> (u64, u64)
        where
            K: std::hash::Hash + Eq + Send + Sync + 'static,
            V: Clone + Send + Sync + 'static,
        {
            cache.run_pending_tasks();
            (cache.entry_count(), cache.weighted_size())
        }
        CacheSizes {
            datasets: size(&self.datasets),
            prepared: size(&self.prepared),
            list: size(&self.list_cache),
            detail: size(&self.detail_cache),
            metrics: size(&self.metrics_cache),
        }
    }

    /// The store's fingerprint (see the module doc).
    pub async fn fingerprint(&self) -> Result<db::results::Fingerprint> {
        Ok(db::results::fingerprint(self.db.pool()).await?)
    }
}

/// Locks a cache mutex, recovering it after a panic elsewhere (the data is still consistent:
/// entries are inserted whole).
pub(crate) fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}
