//! The SQLite store (sqlx, runtime-checked queries).
//!
//! Why it is shaped so:
//! * **Runtime queries** (`sqlx::query(..).bind(..)`), not `query!`: building needs no
//!   `DATABASE_URL` and no offline query data; the schema lives in `migrations/` and is embedded
//!   with [`sqlx::migrate!`] (`server/build.rs` reruns the build when it changes).
//! * **Functions, not methods on [`Db`]**: a query function that runs one statement takes
//!   `impl sqlx::Executor<'_, Database = Sqlite>` (a `&SqlitePool`, a `&mut SqliteConnection`, or
//!   `&mut *tx` inside a transaction); one that runs several takes `impl sqlx::Acquire<'_,
//!   Database = Sqlite>` (the same three). So every function composes into a caller's
//!   transaction, and the caller decides what is atomic.
//! * **WAL, foreign keys, busy timeout**: `causeway serve` reads while `causeway infer`
//!   writes; foreign keys make `--replace` a cascade instead of hand-written deletes.
//!
//! Modules:
//! * [`datasets`] — imported data sets ([`import`] writes them, one transaction each).
//! * [`clips`] — `list` clips, `load_clip` back into a [`causeway_core::Clip`].
//! * [`results`] — the inference result cache the engine reads and writes, keyed by
//!   (clip, window, model sha256, operator, removal set); `window_results` assembles
//!   [`causeway_core::WindowResult`]s for evaluation and the API.
//! * [`runs`] — registered models and provenance of inference runs.
//! * [`reviews`] — reviewers' labels (separate from ground truth), versioned, with an audit
//!   trail.
//! * [`users`] — accounts, sessions and login attempts of `causeway serve`.
//! * [`jobs`] — background jobs of `causeway serve` (an uploaded video ingested and imported).
//! * [`motion`] — the ego-motion rule's per-frame motion, computed once per data set and
//!   algorithm and read thereafter.
//!
//! The store is async (sqlx) and the command line is not: [`block_on`] bridges the two.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context as _;
use serde::Serialize;
use serde::de::DeserializeOwned;
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};

pub mod adjudication; // issue 26 item 3: blind second labels, adjudications
pub mod clips;
pub mod datasets;
pub mod import;
pub mod jobs;
pub mod motion;
pub mod preferences; // issue 26 item 5: each user's remapped keys
pub mod results;
pub mod reviews;
pub mod runs;
pub mod users;

/// The schema, embedded at compile time from `migrations/`.
pub static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("../migrations");

/// Row id of an imported data set.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, serde::Deserialize,
)]
#[serde(transparent)]
pub struct DatasetId(pub i64);

/// Row id of an imported clip. A [`causeway_core::ClipId`] is unique only inside its data set;
/// this key is unique in the database (it changes when a data set is re-imported with
/// `--replace`). The same type is the API's opaque clip id.
pub use causeway_core::api::ClipKey;

/// An open database: a connection pool on one SQLite file.
#[derive(Debug, Clone)]
pub struct Db {
    pool: SqlitePool,
    path: PathBuf,
}

impl Db {
    /// Opens (creating the file and its directory if needed) and migrates the database.
    pub async fn open(path: &Path) -> anyhow::Result<Db> {
        Self::open_with(path, SqliteSynchronous::Normal).await
    }

    /// [`Db::open`] for the server: every commit is synced to disk before it returns
    /// (`synchronous = FULL`), so a label a reviewer was told is saved survives a power cut,
    /// not only a crash of the process.
    pub async fn open_durable(path: &Path) -> anyhow::Result<Db> {
        Self::open_with(path, SqliteSynchronous::Full).await
    }

    async fn open_with(path: &Path, synchronous: SqliteSynchronous) -> anyhow::Result<Db> {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).with_context(|| {
                format!("cannot create the directory of database {}", path.display())
            })?;
        }
        let options = SqliteConnectOptions::new()
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            // NORMAL is durable across application crashes in WAL mode and much faster on
            // bulk imports than FULL; the server asks for FULL (see `open_durable`).
            .synchronous(synchronous)
            .foreign_keys(true)
            .busy_timeout(Duration::from_secs(10));
        let pool = SqlitePoolOptions::new()
            .max_connections(4)
            .connect_with(options)
            .await
            .with_context(|| format!("cannot open database {}", path.display()))?;
        MIGRATOR
            .run(&pool)
            .await
            .with_context(|| format!("cannot migrate database {}", path.display()))?;
        Ok(Db {
            pool,
            path: path.to_owned(),
        })
    }

    pub fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Closes every connection (and so checkpoints the WAL into the main file).
    pub async fn close(self) {
        self.pool.close().await;
    }
}

/// Runs one future to completion on a fresh current-thread runtime: the command line is
/// synchronous, the store is not.
pub fn block_on<F: std::future::Future>(future: F) -> anyhow::Result<F::Output> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    Ok(runtime.block_on(future))
}

/// The text a serde unit enum serialises to (`Behaviour::Stop` → `"stop"`): the database
/// stores enums exactly as the dataset contract spells them.
pub(crate) fn enum_text<T: Serialize>(value: &T) -> anyhow::Result<String> {
    match serde_json::to_value(value)? {
        serde_json::Value::String(s) => Ok(s),
        other => anyhow::bail!("expected an enum that serialises to a string, got {other}"),
    }
}

/// The inverse of [`enum_text`], naming the column on failure.
pub(crate) fn parse_enum<T: DeserializeOwned>(text: &str, column: &str) -> anyhow::Result<T> {
    serde_json::from_value(serde_json::Value::String(text.to_owned()))
        .with_context(|| format!("database column {column} holds an unknown value {text:?}"))
}

/// Parses a JSON column, naming it on failure.
pub(crate) fn parse_json<T: DeserializeOwned>(text: &str, column: &str) -> anyhow::Result<T> {
    serde_json::from_str(text)
        .with_context(|| format!("database column {column} holds invalid JSON"))
}

/// Parses a column that holds a [`causeway_core::RemovalSet`] key.
pub(crate) fn parse_removal(text: &str, column: &str) -> anyhow::Result<causeway_core::RemovalSet> {
    causeway_core::RemovalSet::parse_key(text)
        .with_context(|| format!("database column {column} holds an invalid removal set {text:?}"))
}

/// Parses a `u32` column value stored as SQLite INTEGER.
pub(crate) fn to_u32(value: i64, column: &str) -> anyhow::Result<u32> {
    u32::try_from(value)
        .with_context(|| format!("database column {column} holds {value}, not a u32"))
}
