//! Reviewers' labels, kept apart from the data set's ground truth: a reviewer's opinion of a
//! clip never overwrites `clip.json`'s, and every change is kept in an audit trail (who, when,
//! the whole state before and after). Keyed by (data set name, clip id), not by
//! [`super::ClipKey`], so labels survive re-importing a data set with `--replace`.
//!
//! Why it is shaped so — a label a reviewer saved must never be lost or silently overwritten:
//! * **Optimistic versions.** A save names the version it was based on (0 = never labelled);
//!   the check and the write happen in one transaction, so two reviewers editing at once get
//!   one success and one [`Saved::Conflict`] carrying the label as it now is.
//! * **The audit row is written in the same transaction** as the label: there is no label
//!   state without its history row, whatever kills the process.
//! * **Undo is a new version** that restores the state before the current one; history is
//!   only ever appended to.

use anyhow::Context as _;
use causeway_core::api::{LabelCause, LabelChange, LabelState, ReviewLabel};
use causeway_core::{ClipId, FrameRange, RemovalSet, TrackId};
use sqlx::{Acquire, Executor, Sqlite, SqliteConnection};

use super::{parse_json, parse_removal};

/// What a save or an undo did.
#[derive(Debug, Clone, PartialEq)]
pub enum Saved {
    /// Written (or already exactly so: then nothing new was recorded).
    Saved(ReviewLabel),
    /// The edit was based on another version than the current one; nothing was written.
    Conflict(Option<ReviewLabel>),
    /// Undo asked for on a label with nothing before it to restore.
    NothingToUndo(ReviewLabel),
}

#[derive(Debug, sqlx::FromRow)]
struct LabelRow {
    risk_objects: String,
    note: String,
    reviewer: String,
    updated_at: String,
    version: i64,
    cause: String,
    ambiguous: bool,
    window_start: Option<i64>,
    window_end: Option<i64>,
}

fn to_label(row: LabelRow) -> anyhow::Result<ReviewLabel> {
    Ok(ReviewLabel {
        state: LabelState {
            risk_objects: parse_removal(&row.risk_objects, "review_labels.risk_objects")?.into(),
            cause: LabelCause::parse(&row.cause).with_context(|| {
                format!("database column review_labels.cause holds {:?}", row.cause)
            })?,
            window: match (row.window_start, row.window_end) {
                (Some(start), Some(end)) => Some(FrameRange {
                    start: super::to_u32(start, "review_labels.window_start")?,
                    end: super::to_u32(end, "review_labels.window_end")?,
                }),
                _ => None,
            },
            ambiguous: row.ambiguous,
            comment: row.note,
        },
        version: super::to_u32(row.version, "review_labels.version")?,
        reviewer: row.reviewer,
        updated_at: row.updated_at,
    })
}

/// The current label of a clip, if any.
pub async fn get_label(
    exec: impl Executor<'_, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
) -> anyhow::Result<Option<ReviewLabel>> {
    let row: Option<LabelRow> = sqlx::query_as(
        "SELECT risk_objects, note, reviewer, updated_at, version, cause, ambiguous,
                window_start, window_end
         FROM review_labels WHERE dataset = ? AND clip_id = ?",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .fetch_optional(exec)
    .await
    .with_context(|| format!("cannot read the review label of {clip}"))?;
    row.map(to_label).transpose()
}

/// Every label of a data set (all data sets with `None`), by (data set, clip id).
pub async fn all_labels(
    exec: impl Executor<'_, Database = Sqlite>,
    dataset: Option<&str>,
) -> anyhow::Result<Vec<(String, ClipId, ReviewLabel)>> {
    #[derive(sqlx::FromRow)]
    struct Row {
        dataset: String,
        clip_id: String,
        #[sqlx(flatten)]
        label: LabelRow,
    }
    let rows: Vec<Row> = sqlx::query_as(
        "SELECT dataset, clip_id, risk_objects, note, reviewer, updated_at, version, cause, ambiguous,
                window_start, window_end
         FROM review_labels WHERE (?1 IS NULL OR dataset = ?1) ORDER BY dataset, clip_id",
    )
    .bind(dataset)
    .fetch_all(exec)
    .await
    .context("cannot read review labels")?;
    rows.into_iter()
        .map(|r| {
            let clip = ClipId::parse(r.clip_id).context("database column review_labels.clip_id")?;
            Ok((r.dataset, clip, to_label(r.label)?))
        })
        .collect()
}

/// Puts a state into canonical form: risk objects sorted and deduplicated, comment trimmed.
pub fn canonical(state: &LabelState) -> LabelState {
    LabelState {
        risk_objects: RemovalSet::from(state.risk_objects.clone()).into(),
        cause: state.cause,
        window: state.window,
        ambiguous: state.ambiguous,
        comment: state.comment.trim().to_owned(),
    }
}

/// Saves `state` as the clip's label if `base_version` is the current version (0 when the
/// clip has no label), appending the change to the audit trail in the same transaction.
pub async fn save_label<'a>(
    acq: impl Acquire<'a, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
    state: &LabelState,
    base_version: u32,
    reviewer: &str,
) -> anyhow::Result<Saved> {
    anyhow::ensure!(
        !reviewer.trim().is_empty(),
        "a review label needs a reviewer name"
    );
    transact(
        acq,
        dataset,
        clip,
        Change::Set(state),
        base_version,
        reviewer,
    )
    .await
}

/// Restores the state before `version` (which must be the current version) as a new version.
pub async fn undo<'a>(
    acq: impl Acquire<'a, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
    version: u32,
    reviewer: &str,
) -> anyhow::Result<Saved> {
    transact(acq, dataset, clip, Change::Undo, version, reviewer).await
}

/// Runs one change in its own transaction. BEGIN IMMEDIATE takes the write lock before the
/// version is read, so no other writer can slip in between the check and the write; a
/// transaction dropped unfinished (an error, a cancelled request) rolls back.
async fn transact<'a>(
    acq: impl Acquire<'a, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
    change: Change<'_>,
    base_version: u32,
    reviewer: &str,
) -> anyhow::Result<Saved> {
    let mut conn = acq.acquire().await.context("cannot reach the database")?;
    let mut tx = sqlx::Connection::begin_with(&mut *conn, "BEGIN IMMEDIATE")
        .await
        .context("cannot start a transaction")?;
    let (saved, wrote) =
        write_change(&mut tx, dataset, clip, change, base_version, reviewer).await?;
    if wrote {
        tx.commit()
            .await
            .with_context(|| format!("cannot save the review label of {clip}"))?;
    }
    Ok(saved)
}

/// [`save_label`] inside a transaction the caller holds (issue 26: an adjudication writes the
/// ground truth and its own audit row atomically; a nested BEGIN is not possible in SQLite).
/// The caller commits; on [`Saved::Conflict`] nothing was written.
pub async fn save_label_in_transaction(
    conn: &mut SqliteConnection,
    dataset: &str,
    clip: &ClipId,
    state: &LabelState,
    base_version: u32,
    reviewer: &str,
) -> anyhow::Result<Saved> {
    let (saved, _) = write_change(
        conn,
        dataset,
        clip,
        Change::Set(state),
        base_version,
        reviewer,
    )
    .await?;
    Ok(saved)
}

enum Change<'s> {
    Set(&'s LabelState),
    Undo,
}

/// The body of a save or undo inside an open transaction; returns the outcome and whether
/// anything was written (else the caller rolls back).
async fn write_change(
    conn: &mut SqliteConnection,
    dataset: &str,
    clip: &ClipId,
    change: Change<'_>,
    base_version: u32,
    reviewer: &str,
) -> anyhow::Result<(Saved, bool)> {
    let current = get_label(&mut *conn, dataset, clip).await?;
    let current_version = current.as_ref().map_or(0, |l| l.version);
    if current_version != base_version {
        return Ok((Saved::Conflict(current), false));
    }
    let (new_state, action) = match change {
        Change::Set(state) => (canonical(state), "set"),
        Change::Undo => {
            let Some(label) = current.clone() else {
                return Ok((Saved::Conflict(None), false));
            };
            // The state before the current version, from the audit row that produced it.
            let before: Option<Option<String>> = sqlx::query_scalar(
                "SELECT old_state FROM review_audit
                 WHERE dataset = ? AND clip_id = ? AND version = ? ORDER BY id DESC LIMIT 1",
            )
            .bind(dataset)
            .bind(clip.as_str())
            .bind(i64::from(label.version))
            .fetch_optional(&mut *conn)
            .await?;
            match before.flatten() {
                Some(json) => (
                    parse_json::<LabelState>(&json, "review_audit.old_state")?,
                    "undo",
                ),
                None => return Ok((Saved::NothingToUndo(label), false)),
            }
        }
    };
    if let Some(label) = &current
        && label.state == new_state
    {
        return Ok((Saved::Saved(label.clone()), false));
    }
    let version = i64::from(current_version) + 1;
    let key = RemovalSet::from(new_state.risk_objects.clone()).key();
    sqlx::query(
        "INSERT INTO review_labels (dataset, clip_id, risk_objects, note, reviewer, version, cause,
                                    ambiguous, window_start, window_end)
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)
         ON CONFLICT (dataset, clip_id) DO UPDATE SET risk_objects = excluded.risk_objects,
             note = excluded.note, reviewer = excluded.reviewer, version = excluded.version,
             cause = excluded.cause, ambiguous = excluded.ambiguous,
             window_start = excluded.window_start, window_end = excluded.window_end,
             updated_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now')",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .bind(&key)
    .bind(&new_state.comment)
    .bind(reviewer)
    .bind(version)
    .bind(new_state.cause.as_str())
    .bind(new_state.ambiguous)
    .bind(new_state.window.map(|w| i64::from(w.start)))
    .bind(new_state.window.map(|w| i64::from(w.end)))
    .execute(&mut *conn)
    .await?;
    let old_state = current
        .as_ref()
        .map(|l| serde_json::to_string(&l.state))
        .transpose()?;
    sqlx::query(
        "INSERT INTO review_audit (dataset, clip_id, reviewer, old_risk_objects, old_note,
                                   new_risk_objects, new_note, version, action, old_state, new_state)
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .bind(reviewer)
    .bind(current.as_ref().map(|l| RemovalSet::from(l.state.risk_objects.clone()).key()))
    .bind(current.as_ref().map(|l| l.state.comment.clone()))
    .bind(&key)
    .bind(&new_state.comment)
    .bind(version)
    .bind(action)
    .bind(old_state)
    .bind(serde_json::to_string(&new_state)?)
    .execute(&mut *conn)
    .await?;
    let saved = get_label(&mut *conn, dataset, clip)
        .await?
        .context("the label just written is missing")?;
    Ok((Saved::Saved(saved), true))
}

/// Every change of a clip's label, oldest first.
pub async fn history(
    exec: impl Executor<'_, Database = Sqlite>,
    dataset: &str,
    clip: &ClipId,
) -> anyhow::Result<Vec<LabelChange>> {
    #[derive(sqlx::FromRow)]
    struct Row {
        reviewer: String,
        at: String,
        old_risk_objects: Option<String>,
        old_note: Option<String>,
        new_risk_objects: String,
        new_note: String,
        version: Option<i64>,
        action: String,
        old_state: Option<String>,
        new_state: Option<String>,
    }
    let rows: Vec<Row> = sqlx::query_as(
        "SELECT reviewer, at, old_risk_objects, old_note, new_risk_objects, new_note, version,
                action, old_state, new_state
         FROM review_audit WHERE dataset = ? AND clip_id = ? ORDER BY id",
    )
    .bind(dataset)
    .bind(clip.as_str())
    .fetch_all(exec)
    .await
    .with_context(|| format!("cannot read the review history of {clip}"))?;
    // Rows from before schema version 2 have no JSON state: rebuild it from the old columns.
    let legacy = |risk: &str, note: &str| -> anyhow::Result<LabelState> {
        let risk_objects: Vec<TrackId> = parse_removal(risk, "review_audit.risk_objects")?.into();
        Ok(LabelState {
            cause: if risk_objects.is_empty() {
                LabelCause::None
            } else {
                LabelCause::Object
            },
            risk_objects,
            window: None,
            ambiguous: false,
            comment: note.to_owned(),
        })
    };
    rows.into_iter()
        .enumerate()
        .map(|(i, r)| {
            let before = match (&r.old_state, &r.old_risk_objects) {
                (Some(json), _) => Some(parse_json(json, "review_audit.old_state")?),
                (None, Some(risk)) => Some(legacy(risk, r.old_note.as_deref().unwrap_or(""))?),
                (None, None) => None,
            };
            let after = match &r.new_state {
                Some(json) => parse_json(json, "review_audit.new_state")?,
                None => legacy(&r.new_risk_objects, &r.new_note)?,
            };
            Ok(LabelChange {
                version: match r.version {
                    Some(v) => super::to_u32(v, "review_audit.version")?,
                    None => u32::try_from(i + 1).unwrap_or(u32::MAX),
                },
                reviewer: r.reviewer,
                at: r.at,
                action: r.action,
                before,
                after,
            })
        })
        .collect()
}
