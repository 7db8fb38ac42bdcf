-- Schema version 2: versioned review labels, and reviewer accounts with server-side sessions.
--
-- Why it is shaped so:
-- * A label carries a `version` (1 on the first save, +1 per change): an edit names the
--   version it was based on and a stale one is refused (409), never silently overwritten.
-- * A label says *why* the driver stopped (`cause`) and may be marked `ambiguous`; the old
--   `note` column is the reviewer's comment.
-- * Every change appends an audit row in the same transaction, with the whole state before
--   and after as JSON (`old_state`, `new_state`), the version it produced and whether it was a
--   save or an undo. Rows written before this migration keep their old columns; readers fall
--   back to them when the JSON columns are NULL.
-- * Accounts: argon2 PHC strings, never passwords. Sessions are random tokens stored hashed
--   (sha256), so a copy of the database does not hand out live sessions; logout deletes the row.
-- * Login attempts are recorded per account and per address so that guessing is rate-limited
--   across restarts too.

ALTER TABLE review_labels ADD COLUMN version INTEGER NOT NULL DEFAULT 1 CHECK (version >= 1);
ALTER TABLE review_labels ADD COLUMN cause TEXT NOT NULL DEFAULT 'object'
    CHECK (cause IN ('object', 'traffic_light', 'stop_sign', 'other', 'none'));
ALTER TABLE review_labels ADD COLUMN ambiguous INTEGER NOT NULL DEFAULT 0 CHECK (ambiguous IN (0, 1));

ALTER TABLE review_audit ADD COLUMN version INTEGER;
ALTER TABLE review_audit ADD COLUMN action TEXT NOT NULL DEFAULT 'set' CHECK (action IN ('set', 'undo'));
ALTER TABLE review_audit ADD COLUMN old_state TEXT;   -- JSON LabelState; NULL = no label before
ALTER TABLE review_audit ADD COLUMN new_state TEXT;   -- JSON LabelState

CREATE TABLE users (
    id            INTEGER PRIMARY KEY,
    name          TEXT NOT NULL UNIQUE,
    role          TEXT NOT NULL CHECK (role IN ('viewer', 'reviewer', 'admin')),
    password_hash TEXT NOT NULL,              -- argon2id PHC string
    created_at    TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE sessions (
    token_sha256 TEXT PRIMARY KEY,            -- sha256 (hex) of the cookie's token
    user_id      INTEGER NOT NULL REFERENCES users (id) ON DELETE CASCADE,
    csrf_token   TEXT NOT NULL,
    created_at   TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    expires_at   TEXT NOT NULL
);
CREATE INDEX sessions_by_user ON sessions (user_id);

CREATE TABLE login_attempts (
    id        INTEGER PRIMARY KEY,
    username  TEXT NOT NULL,
    address   TEXT NOT NULL,
    succeeded INTEGER NOT NULL CHECK (succeeded IN (0, 1)),
    at        TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE INDEX login_attempts_by_user ON login_attempts (username, at);
CREATE INDEX login_attempts_by_address ON login_attempts (address, at);
