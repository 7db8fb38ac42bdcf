//! Scoring a clip into the store, written once: `causeway infer` (a batch over many clips, its
//! own engine) and the server (one clip, the engine worker) both plan with
//! [`crate::engine::plan_removals`], ask [`missing_passes`] what is not yet stored and write
//! with [`store_passes`]. The store keeps the first result of a key, so a number shown once is
//! the number shown ever after.

use std::collections::HashMap;

use anyhow::Context as _;
use causeway_core::{Operator, RemovalSet, WindowRef};

use crate::db::{ClipKey, Db, clips::LoadedClip, results};
use crate::engine::ModelCard;
use crate::engine::{ENGINE_VERSION, WindowPasses};

/// Refuses to run a model on clips of another frame rate than it was trained on: its windows
/// would span another stretch of time, and its numbers would mean something else.
pub fn check_fps(card: &ModelCard, clip: &LoadedClip) -> anyhow::Result<()> {
    if let Some(fps) = card.window.fps
        && (fps - clip.fps).abs() > 1e-6
    {
        anyhow::bail!(
            "clip {}: the data set has {} fps, but {} was trained on windows at {fps} fps",
            clip.clip.id,
            clip.fps,
            card.name
        );
    }
    Ok(())
}

/// How much of a plan is already stored.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlanStatus {
    pub present: u64,
    pub missing: u64,
}

/// Counts the planned passes of one clip that are stored and missing.
pub async fn missing_passes(
    db: &Db,
    clip: ClipKey,
    model_sha256: &str,
    operator: Operator,
    plan: &[(WindowRef, Vec<RemovalSet>)],
) -> anyhow::Result<PlanStatus> {
    let stored = stored_by_window(db, clip, model_sha256, operator).await?;
    let mut status = PlanStatus::default();
    for (window, removals) in plan {
        let cached = stored.get(window);
        for removal in removals {
            if cached.is_some_and(|c| c.contains_key(removal)) {
                status.present += 1;
            } else {
                status.missing += 1;
            }
        }
    }
    Ok(status)
}

/// Every stored pass of one clip × model × operator, by window then removal set.
pub async fn stored_by_window(
    db: &Db,
    clip: ClipKey,
    model_sha256: &str,
    operator: Operator,
) -> anyhow::Result<HashMap<WindowRef, HashMap<RemovalSet, results::StoredResult>>> {
    let rows = results::clip_passes(db.pool(), clip, model_sha256, operator).await?;
    let mut by_window: HashMap<WindowRef, HashMap<RemovalSet, results::StoredResult>> =
        HashMap::new();
    for (window, removed, result) in rows {
        by_window.entry(window).or_default().insert(removed, result);
    }
    Ok(by_window)
}

/// One forward pass to store.
#[derive(Debug, Clone)]
pub struct Pass {
    pub window: WindowRef,
    pub removed: RemovalSet,
    pub logits: [f32; 2],
    pub attention: Option<Vec<(causeway_core::TrackId, f32)>>,
    pub elapsed_ms: f64,
}

/// The passes of engine windows, one per removal set (the factual one carries the attention
/// weights of an attention-variant model).
pub fn passes_of(windows: &[WindowPasses]) -> Vec<Pass> {
    let mut passes = Vec::new();
    for window in windows {
        let per_pass_ms =
            window.elapsed.as_secs_f64() * 1000.0 / window.removals.len().max(1) as f64;
        for (removal, logits) in window.removals.iter().zip(&window.logits) {
            passes.push(Pass {
                window: window.window,
                removed: removal.clone(),
                logits: *logits,
                attention: if removal.is_factual() {
                    window.attention.clone()
                } else {
                    None
                },
                elapsed_ms: per_pass_ms,
            });
        }
    }
    passes
}

/// Stores passes of one clip in one transaction; returns how many rows were new.
pub async fn store_passes(
    db: &Db,
    clip: ClipKey,
    model_sha256: &str,
    operator: Operator,
    passes: &[Pass],
    run_id: Option<i64>,
) -> anyhow::Result<u64> {
    let mut tx = db
        .pool()
        .begin()
        .await
        .context("cannot start a transaction")?;
    let mut inserted = 0u64;
    for pass in passes {
        let key = results::ResultKey {
            clip,
            window: pass.window,
            model_sha256: model_sha256.to_owned(),
            operator,
            removed: pass.removed.clone(),
        };
        let stored = results::StoredResult {
            p_go: crate::engine::p_go_of(&pass.logits),
            logits: pass.logits,
            attention: pass.attention.clone(),
            engine_version: ENGINE_VERSION.to_owned(),
            elapsed_ms: pass.elapsed_ms,
            run_id,
            created_at: None,
        };
        if results::put(&mut *tx, &key, &stored).await? {
            inserted += 1;
        }
    }
    tx.commit().await.context("cannot commit results")?;
    Ok(inserted)
}
