//! Each user's remapped keys (`migrations/0010_key_bindings.sql`): the overrides of the
//! default key map, one JSON row per user name.
//!
//! Why it is shaped so: the store keeps only what the user changed, as
//! [`causeway_core::keymap::KeyMap::overrides`] gives it, and knows nothing of the rules —
//! the service validates a map before [`put_key_overrides`] and again after
//! [`key_overrides`] (a map valid under older defaults may conflict with newer ones).

use std::collections::BTreeMap;

use anyhow::Context as _;
use sqlx::{Executor, Sqlite};

/// Action name → keys, as stored.
pub type Overrides = BTreeMap<String, Vec<String>>;

/// The user's stored overrides; `None` when the user never remapped a key (or reset).
pub async fn key_overrides(
    exec: impl Executor<'_, Database = Sqlite>,
    user: &str,
) -> anyhow::Result<Option<Overrides>> {
    let row: Option<(String,)> =
        sqlx::query_as("SELECT overrides FROM key_bindings WHERE user_name = ?")
            .bind(user)
            .fetch_optional(exec)
            .await
            .with_context(|| format!("cannot read the key bindings of {user:?}"))?;
    row.map(|(json,)| super::parse_json(&json, "key_bindings.overrides"))
        .transpose()
}

/// Replaces the user's overrides (an empty map is stored as no row: the defaults).
pub async fn put_key_overrides(
    exec: impl Executor<'_, Database = Sqlite>,
    user: &str,
    overrides: &Overrides,
) -> anyhow::Result<()> {
    if overrides.is_empty() {
        return delete_key_overrides(exec, user).await.map(|_| ());
    }
    let json = serde_json::to_string(overrides).context("cannot encode key bindings")?;
    sqlx::query(
        "INSERT INTO key_bindings (user_name, overrides) VALUES (?, ?) \
         ON CONFLICT (user_name) DO UPDATE SET overrides = excluded.overrides, \
         updated_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now')",
    )
    .bind(user)
    .bind(json)
    .execute(exec)
    .await
    .with_context(|| format!("cannot save the key bindings of {user:?}"))?;
    Ok(())
}

/// Deletes the user's overrides (back to the defaults); whether there were any.
pub async fn delete_key_overrides(
    exec: impl Executor<'_, Database = Sqlite>,
    user: &str,
) -> anyhow::Result<bool> {
    let done = sqlx::query("DELETE FROM key_bindings WHERE user_name = ?")
        .bind(user)
        .execute(exec)
        .await
        .with_context(|| format!("cannot reset the key bindings of {user:?}"))?;
    Ok(done.rows_affected() > 0)
}
