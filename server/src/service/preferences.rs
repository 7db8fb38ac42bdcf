//! A user's preferences through the service: for now the clip view's key map (issue 26
//! item 5), validated by core's rules ([`causeway_core::keymap`]) before anything is written.
//!
//! Why it is shaped so: the rules (known actions, key names, one key per action) live in core
//! so the browser's settings panel refuses exactly what the server refuses; the service only
//! merges the request onto the defaults, checks, and stores the difference from the defaults.
//! A stored map that no longer validates (the defaults changed under it) is answered as the
//! defaults with a warning in the log, never as an error that would lock the user out of
//! their keys.

use causeway_core::keymap::{KeyBindings, KeyBindingsUpdate, KeyMap};

use super::{Error, Result, Service};
use crate::db;

impl Service {
    /// The key map in effect for `user`.
    pub async fn key_bindings(&self, user: &str) -> Result<KeyBindings> {
        let stored = db::preferences::key_overrides(self.db().pool(), user).await?;
        let map = match stored {
            None => KeyMap::defaults(),
            Some(overrides) => KeyMap::with_overrides(&overrides).unwrap_or_else(|e| {
                tracing::warn!(user, error = %e, "stored key bindings no longer valid; answering the defaults");
                KeyMap::defaults()
            }),
        };
        Ok(map.to_wire())
    }

    /// Applies `update` over the defaults (actions left out keep their defaults) and stores
    /// it; a bad map is refused naming the action or key, and nothing is written.
    pub async fn set_key_bindings(
        &self,
        user: &str,
        update: &KeyBindingsUpdate,
    ) -> Result<KeyBindings> {
        let map = KeyMap::with_overrides(&update.bindings)
            .map_err(|e| Error::bad("bindings", e.to_string()))?;
        db::preferences::put_key_overrides(self.db().pool(), user, &map.overrides()).await?;
        Ok(map.to_wire())
    }

    /// Back to the defaults.
    pub async fn reset_key_bindings(&self, user: &str) -> Result<KeyBindings> {
        db::preferences::delete_key_overrides(self.db().pool(), user).await?;
        Ok(KeyMap::defaults().to_wire())
    }
}
