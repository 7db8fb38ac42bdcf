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
//!   are cached against the store's fingerprint (newest result id, newest label change id),
//!   so they are rebuilt exactly when something changed — also when another process wrote.
//! * Errors are [`Error`]: a kind the caller can act on, or `Internal` with the cause.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use anyhow::Context as _;
use causeway_core::Operator;
use causeway_core::api::ModelRef;

use crate::db::{self, ClipKey, DatasetId, Db, clips::LoadedClip};
use crate::engine::{PreparedClip, WorkerHandle};

pub mod clips;
pub mod error;
pub mod labels;
pub mod metrics;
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

/// A decoded clip for one model: ((clip, model sha256), input).
type PreparedEntry = ((ClipKey, String), Arc<PreparedClip>);

/// How many decoded clips to keep (each ~12 frames of model input).
const PREPARED_CACHE: usize = 48;

#[derive(Debug)]
pub struct Service {
    db: Db,
    served: Vec<Served>,
    threshold: f32,
    datasets: Mutex<HashMap<DatasetId, Arc<DatasetClips>>>,
    /// Decoded inputs, most recently used last.
    prepared: Mutex<Vec<PreparedEntry>>,
    pub(crate) list_cache: Mutex<HashMap<clips::IndexKey, Arc<clips::ClipIndex>>>,
    pub(crate) detail_cache: Mutex<HashMap<clips::DetailKey, clips::CachedDetail>>,
    pub(crate) metrics_cache:
        Mutex<HashMap<metrics::MetricsKey, Arc<causeway_core::api::MetricsResponse>>>,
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
            datasets: Mutex::new(HashMap::new()),
            prepared: Mutex::new(Vec::new()),
            list_cache: Mutex::new(HashMap::new()),
            detail_cache: Mutex::new(HashMap::new()),
            metrics_cache: Mutex::new(HashMap::new()),
        })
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
        if let Some(cached) = self.lock_datasets().get(&id)
            && cached.content_hash == hash
        {
            return Ok(cached.clone());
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
        self.lock_datasets().insert(id, loaded.clone());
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
        {
            let mut cache = self.lock_prepared();
            if let Some(pos) = cache.iter().position(|(k, _)| *k == key) {
                let entry = cache.remove(pos);
                let clip = entry.1.clone();
                cache.push(entry);
                return Ok(clip);
            }
        }
        let root = loaded.root.clone();
        let clip = loaded.clip.clone();
        let image = loaded.image_size;
        let card = model.handle.model().card.clone();
        let prepared = tokio::task::spawn_blocking(move || {
            PreparedClip::from_dataset(&root, clip, image, &card)
        })
        .await
        .context("the frame decoder stopped")?
        .map_err(|e| Error::Internal(anyhow::Error::new(e)))?;
        let prepared = Arc::new(prepared);
        let mut cache = self.lock_prepared();
        cache.push((key, prepared.clone()));
        if cache.len() > PREPARED_CACHE {
            cache.remove(0);
        }
        Ok(prepared)
    }

    fn lock_datasets(&self) -> std::sync::MutexGuard<'_, HashMap<DatasetId, Arc<DatasetClips>>> {
        // A panic while holding the lock leaves a cache that is still valid data.
        self.datasets.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn lock_prepared(&self) -> std::sync::MutexGuard<'_, Vec<PreparedEntry>> {
        self.prepared.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The store's fingerprint (see the module doc).
    pub async fn fingerprint(&self) -> Result<(i64, i64)> {
        Ok(db::results::fingerprint(self.db.pool()).await?)
    }
}

/// Locks a cache mutex, recovering it after a panic elsewhere (the data is still consistent:
/// entries are inserted whole).
pub(crate) fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}
