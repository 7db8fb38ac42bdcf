//! Stored ego-motion profiles (`migrations/0008_frame_motion.sql`): per clip, each frame's
//! expansion from the previous one ([`crate::baselines::ego_motion::motion_profile`]), under
//! the data set's content hash and the algorithm that computed it.
//!
//! Why it is shaped so:
//! * **Read all, write together**: the evaluation reads every stored profile of a data set in
//!   one query ([`profiles`]) and writes every profile it had to compute in one transaction
//!   ([`store`]), so a killed process leaves whole clips or none, and two processes computing
//!   the same clips at once only overwrite equal numbers (`INSERT OR REPLACE`).
//! * **The caller checks the length**: a profile is only as good as its frame count matching
//!   the clip's; [`profiles`] returns what is stored, gaps refused, and the evaluation
//!   recomputes a clip whose stored profile does not fit.
//! * `f32` values are stored as SQLite REAL (an `f64`), which gives back the same `f32`.

use std::collections::HashMap;

use anyhow::Context as _;
use causeway_core::ClipId;
use sqlx::{Acquire, Executor, Sqlite};

/// One clip's motion profile: per frame, in order, its expansion (`None` for the first).
pub type Profile = Vec<Option<f32>>;

/// Every profile stored for the data set with this content hash by this algorithm, by clip.
/// A clip whose stored positions are not `0, 1, …` (which [`store`] never writes) is left out,
/// so the caller recomputes it.
pub async fn profiles(
    exec: impl Executor<'_, Database = Sqlite>,
    content_hash: &str,
    algorithm: &str,
) -> anyhow::Result<HashMap<ClipId, Profile>> {
    let rows: Vec<(String, i64, Option<f64>)> = sqlx::query_as(
        "SELECT clip_id, frame_position, expansion FROM frame_motion \
         WHERE content_hash = ? AND algorithm = ? ORDER BY clip_id, frame_position",
    )
    .bind(content_hash)
    .bind(algorithm)
    .fetch_all(exec)
    .await
    .context("cannot read stored ego-motion profiles")?;
    let mut by_clip: HashMap<ClipId, Profile> = HashMap::new();
    let mut broken: Vec<ClipId> = Vec::new();
    for (clip, position, expansion) in rows {
        let clip = ClipId::parse(clip.as_str()).with_context(|| {
            format!("database column frame_motion.clip_id holds an invalid clip id {clip:?}")
        })?;
        let profile = by_clip.entry(clip.clone()).or_default();
        if usize::try_from(position).ok() != Some(profile.len()) {
            broken.push(clip);
            continue;
        }
        profile.push(expansion.map(|e| e as f32));
    }
    for clip in broken {
        by_clip.remove(&clip);
    }
    Ok(by_clip)
}

/// Stores these clips' profiles for the data set with this content hash, computed by this
/// algorithm, in one transaction: each clip's earlier rows (of any algorithm) are replaced,
/// and rows of content hashes no imported data set has any more are deleted.
pub async fn store(
    conn: impl Acquire<'_, Database = Sqlite>,
    content_hash: &str,
    algorithm: &str,
    computed: &[(ClipId, Profile)],
) -> anyhow::Result<()> {
    let mut tx = conn
        .begin()
        .await
        .context("cannot start storing ego-motion profiles")?;
    sqlx::query(
        "DELETE FROM frame_motion WHERE content_hash NOT IN (SELECT content_hash FROM datasets)",
    )
    .execute(&mut *tx)
    .await
    .context("cannot delete the ego-motion profiles of removed data sets")?;
    for (clip, profile) in computed {
        sqlx::query("DELETE FROM frame_motion WHERE content_hash = ? AND clip_id = ?")
            .bind(content_hash)
            .bind(clip.as_str())
            .execute(&mut *tx)
            .await
            .with_context(|| format!("cannot replace the ego-motion profile of clip {clip}"))?;
        for (position, expansion) in profile.iter().enumerate() {
            let position = i64::try_from(position).context("a clip with over 2^63 frames")?;
            sqlx::query(
                "INSERT OR REPLACE INTO frame_motion \
                 (content_hash, clip_id, algorithm, frame_position, expansion) \
                 VALUES (?, ?, ?, ?, ?)",
            )
            .bind(content_hash)
            .bind(clip.as_str())
            .bind(algorithm)
            .bind(position)
            .bind(expansion.map(f64::from))
            .execute(&mut *tx)
            .await
            .with_context(|| format!("cannot store the ego-motion profile of clip {clip}"))?;
        }
    }
    tx.commit()
        .await
        .context("cannot commit the ego-motion profiles")?;
    Ok(())
}
