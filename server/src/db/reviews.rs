//! Reviewers' labels, kept apart from the data set's ground truth: a reviewer's opinion of a
//! clip's risk object set never overwrites `clip.json`'s, and every change is kept in an audit
//! trail (who, when, old → new). Keyed by (data set name, clip id), not by [`super::ClipKey`],
//! so labels survive re-importing a data set with `--replace`.

use anyhow::Context as _;
use causeway_core::{ClipId, RemovalSet};
use serde::Serialize;
use sqlx::{Acquire, Executor, Sqlite};

use super::parse_removal;

/// A reviewer's current label of a clip.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReviewLabel {
    pub dataset: String,
    pub clip: ClipId,
    /// The tracks the reviewer says made the driver stop; empty = no object did.
    pub risk_objects: RemovalSet,
    pub note: String,
    pub reviewer: String,
    pub updated_at: String,
}

/// One change of a label.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AuditEntry {
    pub reviewer: String,
    pub at: String,
    /// `None` when this change created the label.
    pub old_risk_objects: Option<RemovalSet>,
    pub old_note: Option<String>,
    pub new_risk_objects: RemovalSet,
    pub new_note: String,
}

/// The current label of a clip, if any.
pub async fn get_label(
    exec: impl Executor<'_, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
) -> anyhow::Result<Option<ReviewLabel>> {
    let row: Option<(String, String, String, String)> = sqlx::query_as(
        "SELECT risk_objects, note, reviewer, updated_at FROM review_labels WHERE dataset = ? AND clip_id = ?",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .fetch_optional(exec)
    .await
    .with_context(|| format!("cannot read the review label of {clip}"))?;
    row.map(|(risk, note, reviewer, updated_at)| {
        Ok(ReviewLabel {
            dataset: dataset.to_owned(),
            clip: clip.clone(),
            risk_objects: parse_removal(&risk, "review_labels.risk_objects")?,
            note,
            reviewer,
            updated_at,
        })
    })
    .transpose()
}

/// Sets a clip's label and appends the change to the audit trail, atomically. Setting the
/// same label again changes nothing and records nothing.
pub async fn set_label<'a>(
    acq: impl Acquire<'a, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
    risk_objects: &RemovalSet,
    note: &str,
    reviewer: &str,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        !reviewer.trim().is_empty(),
        "a review label needs a reviewer name"
    );
    let mut tx = acq.begin().await.context("cannot start a transaction")?;
    let old: Option<(String, String)> = sqlx::query_as(
        "SELECT risk_objects, note FROM review_labels WHERE dataset = ? AND clip_id = ?",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .fetch_optional(&mut *tx)
    .await?;
    let new_key = risk_objects.key();
    if old
        .as_ref()
        .is_some_and(|(risk, old_note)| *risk == new_key && old_note == note)
    {
        return Ok(());
    }
    sqlx::query(
        "INSERT INTO review_labels (dataset, clip_id, risk_objects, note, reviewer) VALUES (?, ?, ?, ?, ?)
         ON CONFLICT (dataset, clip_id) DO UPDATE SET risk_objects = excluded.risk_objects, note = excluded.note,
             reviewer = excluded.reviewer, updated_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now')",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .bind(&new_key)
    .bind(note)
    .bind(reviewer)
    .execute(&mut *tx)
    .await?;
    let (old_risk, old_note) = old.unzip();
    sqlx::query(
        "INSERT INTO review_audit (dataset, clip_id, reviewer, old_risk_objects, old_note, new_risk_objects, new_note)
         VALUES (?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .bind(reviewer)
    .bind(old_risk)
    .bind(old_note)
    .bind(&new_key)
    .bind(note)
    .execute(&mut *tx)
    .await?;
    tx.commit()
        .await
        .with_context(|| format!("cannot save the review label of {clip}"))?;
    Ok(())
}

/// Every change of a clip's label, oldest first.
pub async fn history(
    exec: impl Executor<'_, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
) -> anyhow::Result<Vec<AuditEntry>> {
    type Row = (
        String,
        String,
        Option<String>,
        Option<String>,
        String,
        String,
    );
    let rows: Vec<Row> = sqlx::query_as(
        "SELECT reviewer, at, old_risk_objects, old_note, new_risk_objects, new_note
         FROM review_audit WHERE dataset = ? AND clip_id = ? ORDER BY id",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .fetch_all(exec)
    .await
    .with_context(|| format!("cannot read the review history of {clip}"))?;
    rows.into_iter()
        .map(|(reviewer, at, old_risk, old_note, new_risk, new_note)| {
            Ok(AuditEntry {
                reviewer,
                at,
                old_risk_objects: old_risk
                    .map(|r| parse_removal(&r, "review_audit.old_risk_objects"))
                    .transpose()?,
                old_note,
                new_risk_objects: parse_removal(&new_risk, "review_audit.new_risk_objects")?,
                new_note,
            })
        })
        .collect()
}
