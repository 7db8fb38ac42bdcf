-- Schema version 10: each user's remapped keys of the clip view (issue 26 item 5).
--
-- Why it is shaped so:
-- * One row per user name, holding only the actions the user changed (JSON object: action
--   name → list of keys, as `causeway_core::keymap::KeyMap::overrides` writes it). An action
--   the user never touched follows the defaults, also when a later version changes them; a
--   reset deletes the row.
-- * Keyed by the user's name, not a foreign key to `users`: local mode's single user
--   (`local`) has no account row. A trigger drops an account's row when the account is
--   removed, so a new account of the same name starts from the defaults.
-- * The server validates the map (core's rules: known actions, key names, no key on two
--   actions) before it writes; the CHECK only keeps the column a JSON object.
CREATE TABLE key_bindings (
    user_name  TEXT PRIMARY KEY,
    overrides  TEXT NOT NULL CHECK (json_valid(overrides) AND json_type(overrides) = 'object'),
    updated_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TRIGGER key_bindings_follow_users AFTER DELETE ON users
BEGIN
    DELETE FROM key_bindings WHERE user_name = OLD.name;
END;
