//! The narrated export of a clip as a service call (issue 26, item 1): the clip's detail for
//! the selected model × operator (scored now if it must be, paid as `GET /api/clips/{id}` is),
//! rendered and encoded by [`crate::narrate`] off the async threads, and cached.
//!
//! Why it is shaped so:
//! * **Rendering is CPU work** (decode, paint, quantise or x264), so it runs under
//!   `tokio::task::spawn_blocking`, never on a request's async thread.
//! * **Cached like every computed result**: a bounded `moka` cache weighed in bytes
//!   ([`EXPORT_BYTES`]), keyed by clip, model sha256, operator and format, each entry carrying
//!   the SHA-256 of the clip detail it was drawn from (its results, label and tracks: exactly
//!   what the pictures show). A request whose detail hashes differently (new results, a new
//!   label) renders again and replaces the entry. In memory rather than on disk under the
//!   store's home: an export is a few hundred KB to a few MB and rebuilt in seconds, so it
//!   needs no space management or clean-up of its own, and it goes with the process as the
//!   other caches do.

use std::sync::Arc;

use anyhow::Context as _;
use causeway_core::Operator;
use causeway_core::api::ClipDetail;

use super::{Error, Result, Service, whatif::Payer};
use crate::db::{self, ClipKey};
use crate::narrate::{self, Format, NarrateError};

/// The export cache's bound in bytes: 256 MiB holds ~100 GIFs or ~500 MP4s of 10 s clips.
pub const EXPORT_BYTES: u64 = 256 << 20;
/// How long an export may go unused before it is dropped.
pub const EXPORT_IDLE: std::time::Duration = std::time::Duration::from_secs(30 * 60);

/// (clip, model sha256, operator, format).
pub type ExportKey = (ClipKey, String, Operator, Format);
/// (the detail's digest, the encoded file).
pub type CachedExport = (String, Arc<Vec<u8>>);

/// The export cache (a field of [`Service`]).
pub fn export_cache() -> moka::sync::Cache<ExportKey, CachedExport> {
    super::bounded(EXPORT_BYTES, EXPORT_IDLE, |_, (_, bytes): &CachedExport| {
        super::weight(bytes.len())
    })
}

/// One gate per file being rendered, so that identical requests that arrive together render
/// it once: the first holds the gate while it renders, the others wait on it and then find the
/// file in [`export_cache`]. (A field of [`Service`]; entries are dropped when idle.)
pub type RenderGates = moka::sync::Cache<ExportKey, Arc<tokio::sync::Mutex<()>>>;

/// The render gates (a field of [`Service`]).
pub fn render_gates() -> RenderGates {
    moka::sync::Cache::builder()
        .max_capacity(4096)
        .time_to_idle(EXPORT_IDLE)
        .build()
}

/// An encoded narration.
#[derive(Debug, Clone)]
pub struct Export {
    pub bytes: Arc<Vec<u8>>,
    pub format: Format,
    /// Served from the cache, not rendered now.
    pub cached: bool,
    /// `causeway-<clip>-<model>.<ext>`.
    pub file_name: String,
}

fn digest(detail: &ClipDetail) -> Result<String> {
    let json = serde_json::to_vec(detail).context("cannot encode a clip detail")?;
    Ok(crate::engine::card::sha256_hex(&json))
}

/// A file name of safe characters only.
fn file_name(clip: &str, model: &str, format: Format) -> String {
    let safe = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    format!(
        "causeway-{}-{}.{}",
        safe(clip),
        safe(model),
        format.extension()
    )
}

impl From<NarrateError> for Error {
    fn from(e: NarrateError) -> Self {
        match e {
            NarrateError::NoResults { .. }
            | NarrateError::NoWindows(_)
            | NarrateError::NoFrames(_) => Error::NotFound(e.to_string()),
            NarrateError::FfmpegMissing => Error::ToolMissing(e.to_string()),
            other => Error::Internal(anyhow::Error::new(other)),
        }
    }
}

impl Service {
    /// `GET /api/clips/{id}/export.{gif,mp4}?model=&operator=`: the clip narrated for the
    /// selected model × operator.
    pub async fn narrated_export(
        &self,
        key: ClipKey,
        model: Option<&str>,
        operator: Option<Operator>,
        format: Format,
        payer: Payer<'_>,
        reviewer: Option<&str>,
    ) -> Result<Export> {
        let mut detail = self.clip_detail(key, model, operator, payer).await?;
        // Issue 26: a blind second reviewer's file shows their own label, never the first
        // (the cache's digest of the detail then tells the two files apart).
        if let Some(name) = reviewer
            && let Some(blind) = self.blind_view(&detail, name).await?
        {
            detail = Arc::new(blind);
        }
        let Some(results) = detail.results.as_ref() else {
            return Err(Error::NotFound(format!(
                "clip {key} has no results for {}: nothing to narrate (run `causeway infer`, or serve the model)",
                model.map_or_else(
                    || "the default model".to_owned(),
                    |m| format!("model {m:?}")
                )
            )));
        };
        let model_ref = results.provenance.model.clone();
        let operator = results.provenance.operator;
        let cache_key: ExportKey = (key, model_ref.sha256.clone(), operator, format);
        let digest = digest(&detail)?;
        let name = file_name(detail.clip.as_str(), &model_ref.name, format);
        // `get_with` makes one gate per key even under a race (moka initialises once).
        let gate = self
            .render_gates
            .get_with(cache_key.clone(), || Arc::new(tokio::sync::Mutex::new(())));
        let _rendering = gate.lock().await;
        if let Some((cached_digest, bytes)) = self.export_cache.get(&cache_key)
            && cached_digest == digest
        {
            return Ok(Export {
                bytes,
                format,
                cached: true,
                file_name: name,
            });
        }
        let (dataset, index) = self.clip(key).await?;
        let loaded = &dataset.clips[index];
        let mut frames = Vec::with_capacity(loaded.clip.frames.len());
        for (i, frame) in loaded.clip.frames.iter().enumerate() {
            let path = crate::api::files::resolve_under(
                &loaded.root,
                &loaded.clip.id,
                &frame.image,
            )
            .ok_or_else(|| {
                Error::NotFound(format!(
                    "frame {i} of clip {key} ({}) is missing under its data set's folder {}",
                    frame.image,
                    loaded.root.display()
                ))
            })?;
            frames.push(path);
        }
        // The file names what the model was trained with, as every screen does (issue 28).
        let supervision = db::runs::list_models(self.db().pool())
            .await?
            .into_iter()
            .find(|m| m.sha256 == model_ref.sha256)
            .map_or(causeway_core::supervision::Supervision::Unknown, |m| {
                causeway_core::supervision::Supervision::from_card(&m.card)
            });
        let source = narrate::Source {
            frames,
            model_line: format!(
                "{} · {} · {}",
                model_ref.name,
                supervision.short(),
                operator.as_str()
            ),
        };
        let detail_for_render = detail.clone();
        let bytes = tokio::task::spawn_blocking(move || {
            narrate::export(&detail_for_render, &source, format)
        })
        .await
        .context("the export renderer stopped")??;
        let bytes = Arc::new(bytes);
        self.export_cache.insert(cache_key, (digest, bytes.clone()));
        Ok(Export {
            bytes,
            format,
            cached: false,
            file_name: name,
        })
    }

    /// Entries and bytes in the export cache, after moka's pending evictions ran.
    pub fn export_cache_size(&self) -> (u64, u64) {
        self.export_cache.run_pending_tasks();
        (
            self.export_cache.entry_count(),
            self.export_cache.weighted_size(),
        )
    }
}
