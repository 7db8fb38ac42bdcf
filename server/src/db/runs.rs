//! Registered models and the provenance of inference runs: which graph (by sha256) and which
//! engine produced the numbers in [`super::results`], when, and by what command.

use anyhow::Context as _;
use causeway_core::Operator;
use serde::Serialize;
use sqlx::{Executor, Sqlite};

/// Whether a card's `variant` is the object-attention selector (`models/`'s
/// `partial_cnn_object_attention`), whose scores are attention weights. An exact name, not a
/// substring: `pixel_attention` (Kim & Canny's causality test) scores P(go | object removed)
/// like the intervention models.
pub fn is_attention_selector(variant: &str) -> bool {
    variant == "partial_cnn_object_attention"
}

/// A model whose results may be stored.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelRow {
    /// sha256 (lower-case hex) of the ONNX graph file.
    pub sha256: String,
    pub name: String,
    /// The card's `variant`, e.g. `partial_cnn_object`, or an attention variant.
    pub variant: String,
    /// The model card, as read.
    pub card: serde_json::Value,
    /// Where the graph was loaded from (informative only: the sha256 is the identity).
    pub path: String,
}

/// Registers a model, or refreshes its name, card and path if already known.
pub async fn register_model(
    exec: impl Executor<'_, Database = Sqlite>,
    model: &ModelRow,
) -> anyhow::Result<()> {
    sqlx::query(
        "INSERT INTO models (sha256, name, variant, card, path) VALUES (?, ?, ?, ?, ?)
         ON CONFLICT (sha256) DO UPDATE SET name = excluded.name, variant = excluded.variant,
                                            card = excluded.card, path = excluded.path",
    )
    .bind(&model.sha256)
    .bind(&model.name)
    .bind(&model.variant)
    .bind(serde_json::to_string(&model.card)?)
    .bind(&model.path)
    .execute(exec)
    .await
    .with_context(|| format!("cannot register model {}", model.name))?;
    Ok(())
}

/// Every registered model, by name.
pub async fn list_models(
    exec: impl Executor<'_, Database = Sqlite>,
) -> anyhow::Result<Vec<ModelRow>> {
    let rows: Vec<(String, String, String, String, String)> = sqlx::query_as(
        "SELECT sha256, name, variant, card, path FROM models ORDER BY name, sha256",
    )
    .fetch_all(exec)
    .await
    .context("cannot list models")?;
    rows.into_iter()
        .map(|(sha256, name, variant, card, path)| {
            Ok(ModelRow {
                card: super::parse_json(&card, "models.card")?,
                sha256,
                name,
                variant,
                path,
            })
        })
        .collect()
}

/// What starts a run.
#[derive(Debug, Clone, PartialEq)]
pub struct NewRun {
    /// The command line, for humans.
    pub command: String,
    pub model_sha256: Option<String>,
    pub operator: Option<Operator>,
    pub engine_version: String,
}

/// Records the start of a run; returns its id (for [`super::results::StoredResult::run_id`]).
pub async fn start_run(
    exec: impl Executor<'_, Database = Sqlite>,
    run: &NewRun,
) -> anyhow::Result<i64> {
    sqlx::query_scalar(
        "INSERT INTO runs (command, model_sha256, operator, engine_version) VALUES (?, ?, ?, ?) RETURNING id",
    )
    .bind(&run.command)
    .bind(&run.model_sha256)
    .bind(run.operator.map(Operator::as_str))
    .bind(&run.engine_version)
    .fetch_one(exec)
    .await
    .context("cannot record the run")
}

/// Records the end of a run and how many forward passes it computed and found cached.
pub async fn finish_run(
    exec: impl Executor<'_, Database = Sqlite>,
    run_id: i64,
    computed: u64,
    cached: u64,
) -> anyhow::Result<()> {
    sqlx::query(
        "UPDATE runs SET finished_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), windows_computed = ?, windows_cached = ?
         WHERE id = ?",
    )
    .bind(i64::try_from(computed).unwrap_or(i64::MAX))
    .bind(i64::try_from(cached).unwrap_or(i64::MAX))
    .bind(run_id)
    .execute(exec)
    .await
    .context("cannot record the end of the run")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::is_attention_selector;

    #[test]
    fn only_the_object_attention_selector_counts_as_attention_not_the_pixel_baseline() {
        assert!(is_attention_selector("partial_cnn_object_attention"));
        // Its scores are P(go | removed): showing them as attention weights would be wrong.
        assert!(!is_attention_selector("pixel_attention"));
        assert!(!is_attention_selector("partial_cnn_object"));
    }
}
