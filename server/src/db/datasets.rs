//! Imported data sets: one row per `dataset.json`, named by the manifest's `name`.

use std::path::PathBuf;

use anyhow::Context as _;
use causeway_core::DatasetManifest;
use sqlx::{Executor, Sqlite};

use super::{DatasetId, parse_json};

/// A data set as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetRow {
    pub id: DatasetId,
    pub name: String,
    /// Absolute path of the data set directory; frame paths are relative to it.
    pub root: PathBuf,
    pub manifest: DatasetManifest,
    /// sha256 (hex) of `dataset.json` and every `clip.json` (see [`super::import::content_hash`]).
    pub content_hash: String,
    pub imported_at: String,
}

type Raw = (i64, String, String, String, String, String);

fn from_raw(
    (id, name, root, manifest, content_hash, imported_at): Raw,
) -> anyhow::Result<DatasetRow> {
    Ok(DatasetRow {
        id: DatasetId(id),
        name,
        root: PathBuf::from(root),
        manifest: parse_json(&manifest, "datasets.manifest")?,
        content_hash,
        imported_at,
    })
}

/// Every imported data set, by name.
pub async fn list(exec: impl Executor<'_, Database = Sqlite>) -> anyhow::Result<Vec<DatasetRow>> {
    let rows: Vec<Raw> = sqlx::query_as(
        "SELECT id, name, root, manifest, content_hash, imported_at FROM datasets ORDER BY name",
    )
    .fetch_all(exec)
    .await
    .context("cannot list data sets")?;
    rows.into_iter().map(from_raw).collect()
}

/// The data set called `name`, if imported.
pub async fn find(
    exec: impl Executor<'_, Database = Sqlite>,
    name: &str,
) -> anyhow::Result<Option<DatasetRow>> {
    let row: Option<Raw> = sqlx::query_as(
        "SELECT id, name, root, manifest, content_hash, imported_at FROM datasets WHERE name = ?",
    )
    .bind(name)
    .fetch_optional(exec)
    .await
    .with_context(|| format!("cannot look up data set {name:?}"))?;
    row.map(from_raw).transpose()
}

/// The data set a command means: the one called `name`, or — when no name is given — the only
/// one imported. Errors name the choices.
pub async fn resolve(
    exec: impl Executor<'_, Database = Sqlite>,
    name: Option<&str>,
) -> anyhow::Result<DatasetRow> {
    let all = list(exec).await?;
    let names = || {
        all.iter()
            .map(|d| d.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match name {
        Some(name) => all
            .iter()
            .find(|d| d.name == name)
            .cloned()
            .with_context(|| {
                format!(
                    "no data set named {name:?} is imported (imported: {})",
                    names()
                )
            }),
        None => match all.len() {
            0 => anyhow::bail!("no data set is imported yet: run `causeway import DIR` first"),
            1 => Ok(all[0].clone()),
            _ => anyhow::bail!(
                "several data sets are imported ({}); choose one with --dataset",
                names()
            ),
        },
    }
}
