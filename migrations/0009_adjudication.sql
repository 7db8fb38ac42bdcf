-- Schema version 9 (issue 26 item 3): blind second labels, adjudications, and the admin's
-- share of clips to label twice.
--
-- Why it is shaped so:
-- * `review_labels` holds one current label per clip: the ground truth the metrics read. A
--   second reviewer must not overwrite it (nor see it), so the blind second label lives in its
--   own table, one per clip, versioned like the first and audited row by row in
--   `second_label_audit` (the whole state before and after, as JSON LabelState).
-- * An adjudication writes the ground truth through `review_labels` (a new version, audited in
--   `review_audit` like every label, so the metrics' fingerprint changes and the table is
--   recomputed) and also appends an `adjudications` row in the same transaction: who, when,
--   which label was picked (first, second or a new one), both reviewers' labels as they were,
--   the previous ground truth and the version that now holds the new one. Nothing is updated
--   in place; a later adjudication appends another row.
-- * The share is one admin setting (a single row). Which clips it chooses is not stored: a
--   clip is chosen when sha256("causeway double label" | data set | clip id), read as a
--   number in [0, 1), is below the share (server/src/service/disagreements.rs). Deterministic,
--   seeded by the clip's key, the same on every server, and raising the share only adds clips.
--   Each change of the share is audited in `review_settings_audit`.

CREATE TABLE review_settings (
    id                 INTEGER PRIMARY KEY CHECK (id = 1),
    double_label_share REAL NOT NULL DEFAULT 0
        CHECK (double_label_share >= 0 AND double_label_share <= 1),
    updated_by         TEXT,
    updated_at         TEXT
);
INSERT INTO review_settings (id, double_label_share) VALUES (1, 0);

CREATE TABLE review_settings_audit (
    id        INTEGER PRIMARY KEY,
    admin     TEXT NOT NULL,
    at        TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    old_share REAL NOT NULL,
    new_share REAL NOT NULL
);

CREATE TABLE second_labels (
    dataset    TEXT NOT NULL,
    clip_id    TEXT NOT NULL,
    reviewer   TEXT NOT NULL,
    state      TEXT NOT NULL,              -- JSON LabelState
    version    INTEGER NOT NULL CHECK (version >= 1),
    updated_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    PRIMARY KEY (dataset, clip_id)
);

CREATE TABLE second_label_audit (
    id        INTEGER PRIMARY KEY,
    dataset   TEXT NOT NULL,
    clip_id   TEXT NOT NULL,
    reviewer  TEXT NOT NULL,
    at        TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    version   INTEGER NOT NULL,
    old_state TEXT,                        -- JSON LabelState; NULL = no second label before
    new_state TEXT NOT NULL
);
CREATE INDEX second_label_audit_by_clip ON second_label_audit (dataset, clip_id);

CREATE TABLE adjudications (
    id                    INTEGER PRIMARY KEY,
    dataset               TEXT NOT NULL,
    clip_id               TEXT NOT NULL,
    admin                 TEXT NOT NULL,
    at                    TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    pick                  TEXT NOT NULL CHECK (pick IN ('first', 'second', 'new')),
    first_reviewer        TEXT NOT NULL,
    first_state           TEXT NOT NULL,   -- JSON LabelState
    second_reviewer       TEXT NOT NULL,
    second_state          TEXT NOT NULL,   -- JSON LabelState
    previous_ground_truth TEXT,            -- JSON LabelState; NULL = the data set's own
    ground_truth          TEXT NOT NULL,   -- JSON LabelState
    ground_truth_version  INTEGER NOT NULL
);
CREATE INDEX adjudications_by_clip ON adjudications (dataset, clip_id);
