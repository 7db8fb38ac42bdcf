//! Blind second labels, adjudications and the double-labelling share (issue 26 item 3,
//! migration 9).
//!
//! Why it is shaped so — the same promises as [`super::reviews`], for the second opinion:
//! * **A second label never touches the ground truth.** It lives in `second_labels`, one per
//!   clip, versioned (a save names the version it was based on; a stale one is a
//!   [`Saved::Conflict`]), with an audit row written in the same `BEGIN IMMEDIATE` transaction.
//! * **An adjudication is one transaction**: the ground truth is written through
//!   [`super::reviews::save_label_in_transaction`] (a new label version with its
//!   `review_audit` row, so the metrics' fingerprint moves) and the `adjudications` row with
//!   both labels and the previous ground truth is appended beside it. The first label must
//!   still be the version the admin saw, else nothing is written.
//! * **The share is one row**, each change audited; which clips it picks is computed, not
//!   stored (see the service).

use anyhow::Context as _;
use causeway_core::ClipId;
use causeway_core::agreement::{Adjudication, AdjudicationPick};
use causeway_core::api::{LabelState, ReviewLabel};
use sqlx::{Acquire, Executor, Sqlite};

use super::parse_json;
use super::reviews::{self, Saved};

/// The double-labelling setting as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct ShareRow {
    pub share: f64,
    pub updated_by: Option<String>,
    pub updated_at: Option<String>,
}

/// The share of clips to label twice.
pub async fn share(exec: impl Executor<'_, Database = Sqlite>) -> anyhow::Result<ShareRow> {
    let row: Option<(f64, Option<String>, Option<String>)> = sqlx::query_as(
        "SELECT double_label_share, updated_by, updated_at FROM review_settings WHERE id = 1",
    )
    .fetch_optional(exec)
    .await
    .context("cannot read the double-labelling share")?;
    let (share, updated_by, updated_at) = row.unwrap_or((0.0, None, None));
    Ok(ShareRow {
        share,
        updated_by,
        updated_at,
    })
}

/// Sets the share (0 ..= 1, checked by the caller and by the table) and audits the change.
pub async fn set_share<'a>(
    acq: impl Acquire<'a, Database = Sqlite>,
    share: f64,
    admin: &str,
) -> anyhow::Result<ShareRow> {
    let mut conn = acq.acquire().await.context("cannot reach the database")?;
    let mut tx = sqlx::Connection::begin_with(&mut *conn, "BEGIN IMMEDIATE")
        .await
        .context("cannot start a transaction")?;
    let old = self::share(&mut *tx).await?;
    sqlx::query(
        "INSERT INTO review_settings (id, double_label_share, updated_by, updated_at)
         VALUES (1, ?1, ?2, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
         ON CONFLICT (id) DO UPDATE SET double_label_share = excluded.double_label_share,
             updated_by = excluded.updated_by, updated_at = excluded.updated_at",
    )
    .bind(share)
    .bind(admin)
    .execute(&mut *tx)
    .await
    .context("cannot save the double-labelling share")?;
    sqlx::query("INSERT INTO review_settings_audit (admin, old_share, new_share) VALUES (?, ?, ?)")
        .bind(admin)
        .bind(old.share)
        .bind(share)
        .execute(&mut *tx)
        .await
        .context("cannot audit the double-labelling share")?;
    let new = self::share(&mut *tx).await?;
    tx.commit()
        .await
        .context("cannot save the double-labelling share")?;
    Ok(new)
}

#[derive(sqlx::FromRow)]
struct SecondRow {
    dataset: String,
    clip_id: String,
    reviewer: String,
    state: String,
    version: i64,
    updated_at: String,
}

fn to_second(row: SecondRow) -> anyhow::Result<(String, ClipId, ReviewLabel)> {
    let clip = ClipId::parse(row.clip_id).context("database column second_labels.clip_id")?;
    Ok((
        row.dataset,
        clip,
        ReviewLabel {
            state: parse_json(&row.state, "second_labels.state")?,
            version: super::to_u32(row.version, "second_labels.version")?,
            reviewer: row.reviewer,
            updated_at: row.updated_at,
        },
    ))
}

/// The blind second label of a clip, if any.
pub async fn second_label(
    exec: impl Executor<'_, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
) -> anyhow::Result<Option<ReviewLabel>> {
    let row: Option<SecondRow> = sqlx::query_as(
        "SELECT dataset, clip_id, reviewer, state, version, updated_at
         FROM second_labels WHERE dataset = ? AND clip_id = ?",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .fetch_optional(exec)
    .await
    .with_context(|| format!("cannot read the second label of {clip}"))?;
    Ok(row.map(to_second).transpose()?.map(|(_, _, label)| label))
}

/// Every second label of a data set (all with `None`).
pub async fn all_second_labels(
    exec: impl Executor<'_, Database = Sqlite>,
    dataset: Option<&str>,
) -> anyhow::Result<Vec<(String, ClipId, ReviewLabel)>> {
    let rows: Vec<SecondRow> = sqlx::query_as(
        "SELECT dataset, clip_id, reviewer, state, version, updated_at
         FROM second_labels WHERE (?1 IS NULL OR dataset = ?1) ORDER BY dataset, clip_id",
    )
    .bind(dataset)
    .fetch_all(exec)
    .await
    .context("cannot read second labels")?;
    rows.into_iter().map(to_second).collect()
}

/// Saves `state` (already checked and canonical) as the clip's second label if
/// `base_version` is its current version (0: none yet), with its audit row.
pub async fn save_second_label<'a>(
    acq: impl Acquire<'a, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
    state: &LabelState,
    base_version: u32,
    reviewer: &str,
) -> anyhow::Result<Saved> {
    let mut conn = acq.acquire().await.context("cannot reach the database")?;
    let mut tx = sqlx::Connection::begin_with(&mut *conn, "BEGIN IMMEDIATE")
        .await
        .context("cannot start a transaction")?;
    let current = second_label(&mut *tx, dataset, clip).await?;
    let current_version = current.as_ref().map_or(0, |l| l.version);
    if current_version != base_version {
        return Ok(Saved::Conflict(current));
    }
    if let Some(label) = &current
        && label.state == *state
    {
        return Ok(Saved::Saved(label.clone()));
    }
    let version = i64::from(current_version) + 1;
    let json = serde_json::to_string(state)?;
    sqlx::query(
        "INSERT INTO second_labels (dataset, clip_id, reviewer, state, version)
         VALUES (?, ?, ?, ?, ?)
         ON CONFLICT (dataset, clip_id) DO UPDATE SET reviewer = excluded.reviewer,
             state = excluded.state, version = excluded.version,
             updated_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now')",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .bind(reviewer)
    .bind(&json)
    .bind(version)
    .execute(&mut *tx)
    .await
    .with_context(|| format!("cannot save the second label of {clip}"))?;
    sqlx::query(
        "INSERT INTO second_label_audit (dataset, clip_id, reviewer, version, old_state, new_state)
         VALUES (?, ?, ?, ?, ?, ?)",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .bind(reviewer)
    .bind(version)
    .bind(
        current
            .as_ref()
            .map(|l| serde_json::to_string(&l.state))
            .transpose()?,
    )
    .bind(&json)
    .execute(&mut *tx)
    .await
    .with_context(|| format!("cannot audit the second label of {clip}"))?;
    let saved = second_label(&mut *tx, dataset, clip)
        .await?
        .context("the second label just written is missing")?;
    tx.commit()
        .await
        .with_context(|| format!("cannot save the second label of {clip}"))?;
    Ok(Saved::Saved(saved))
}

/// What an adjudication did.
#[derive(Debug, Clone, PartialEq)]
pub enum Adjudicated {
    Done(Box<Adjudication>),
    /// The first label is no longer the version the admin adjudicated: nothing was written.
    Stale(Option<ReviewLabel>),
}

/// Makes `ground_truth` the clip's label (a new version of `review_labels`, audited) and
/// appends the adjudication, in one transaction. `first` must be the clip's current label.
#[allow(clippy::too_many_arguments)] // one audited record: every field is part of it
pub async fn adjudicate<'a>(
    acq: impl Acquire<'a, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
    admin: &str,
    pick: AdjudicationPick,
    first: &ReviewLabel,
    second: &ReviewLabel,
    ground_truth: &LabelState,
) -> anyhow::Result<Adjudicated> {
    let mut conn = acq.acquire().await.context("cannot reach the database")?;
    let mut tx = sqlx::Connection::begin_with(&mut *conn, "BEGIN IMMEDIATE")
        .await
        .context("cannot start a transaction")?;
    let saved = reviews::save_label_in_transaction(
        &mut tx,
        dataset,
        clip,
        ground_truth,
        first.version,
        admin,
    )
    .await?;
    let label = match saved {
        Saved::Saved(label) => label,
        Saved::Conflict(current) => return Ok(Adjudicated::Stale(current)),
        Saved::NothingToUndo(label) => label,
    };
    let id: i64 = sqlx::query_scalar(
        "INSERT INTO adjudications (dataset, clip_id, admin, pick, first_reviewer, first_state,
                                    second_reviewer, second_state, previous_ground_truth,
                                    ground_truth, ground_truth_version)
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) RETURNING id",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .bind(admin)
    .bind(pick.as_str())
    .bind(&first.reviewer)
    .bind(serde_json::to_string(&first.state)?)
    .bind(&second.reviewer)
    .bind(serde_json::to_string(&second.state)?)
    .bind(serde_json::to_string(&first.state)?)
    .bind(serde_json::to_string(&label.state)?)
    .bind(i64::from(label.version))
    .fetch_one(&mut *tx)
    .await
    .with_context(|| format!("cannot record the adjudication of {clip}"))?;
    let done = adjudication(&mut *tx, id)
        .await?
        .context("the adjudication just written is missing")?;
    tx.commit()
        .await
        .with_context(|| format!("cannot save the adjudication of {clip}"))?;
    Ok(Adjudicated::Done(Box::new(done)))
}

#[derive(sqlx::FromRow)]
struct AdjudicationRow {
    id: i64,
    dataset: String,
    clip_id: String,
    admin: String,
    at: String,
    pick: String,
    first_reviewer: String,
    first_state: String,
    second_reviewer: String,
    second_state: String,
    previous_ground_truth: Option<String>,
    ground_truth: String,
    ground_truth_version: i64,
}

const ADJUDICATION_COLUMNS: &str = "id, dataset, clip_id, admin, at, pick, first_reviewer,
    first_state, second_reviewer, second_state, previous_ground_truth, ground_truth,
    ground_truth_version";

fn to_adjudication(r: AdjudicationRow) -> anyhow::Result<Adjudication> {
    Ok(Adjudication {
        id: r.id,
        clip: ClipId::parse(r.clip_id).context("database column adjudications.clip_id")?,
        dataset: r.dataset,
        admin: r.admin,
        at: r.at,
        pick: AdjudicationPick::parse(&r.pick)
            .with_context(|| format!("database column adjudications.pick holds {:?}", r.pick))?,
        first_reviewer: r.first_reviewer,
        first: parse_json(&r.first_state, "adjudications.first_state")?,
        second_reviewer: r.second_reviewer,
        second: parse_json(&r.second_state, "adjudications.second_state")?,
        previous_ground_truth: r
            .previous_ground_truth
            .as_deref()
            .map(|j| parse_json(j, "adjudications.previous_ground_truth"))
            .transpose()?,
        ground_truth: parse_json(&r.ground_truth, "adjudications.ground_truth")?,
        ground_truth_version: super::to_u32(
            r.ground_truth_version,
            "adjudications.ground_truth_version",
        )?,
    })
}

async fn adjudication(
    exec: impl Executor<'_, Database = Sqlite>,
    id: i64,
) -> anyhow::Result<Option<Adjudication>> {
    let row: Option<AdjudicationRow> = sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "SELECT {ADJUDICATION_COLUMNS} FROM adjudications WHERE id = ?"
    )))
    .bind(id)
    .fetch_optional(exec)
    .await
    .context("cannot read an adjudication")?;
    row.map(to_adjudication).transpose()
}

/// Every adjudication of a data set (all with `None`), oldest first.
pub async fn adjudications(
    exec: impl Executor<'_, Database = Sqlite>,
    dataset: Option<&str>,
) -> anyhow::Result<Vec<Adjudication>> {
    let rows: Vec<AdjudicationRow> = sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "SELECT {ADJUDICATION_COLUMNS} FROM adjudications
         WHERE (?1 IS NULL OR dataset = ?1) ORDER BY id"
    )))
    .bind(dataset)
    .fetch_all(exec)
    .await
    .context("cannot read adjudications")?;
    rows.into_iter().map(to_adjudication).collect()
}

/// Every adjudication of one clip, oldest first.
pub async fn clip_adjudications(
    exec: impl Executor<'_, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
) -> anyhow::Result<Vec<Adjudication>> {
    let rows: Vec<AdjudicationRow> = sqlx::query_as(sqlx::AssertSqlSafe(format!(
        "SELECT {ADJUDICATION_COLUMNS} FROM adjudications
         WHERE dataset = ? AND clip_id = ? ORDER BY id"
    )))
    .bind(dataset)
    .bind(clip.as_str())
    .fetch_all(exec)
    .await
    .with_context(|| format!("cannot read the adjudications of {clip}"))?;
    rows.into_iter().map(to_adjudication).collect()
}
