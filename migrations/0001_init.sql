-- Causeway's store, schema version 1.
--
-- Shape, and why:
-- * A dataset's ground truth (datasets … counterfactuals) is imported once and never edited:
--   reviewers' labels live in their own tables, keyed by (dataset name, clip id) text so they
--   survive a `--replace` re-import that renumbers clips.
-- * Clips get an integer key (`clips.id`); a clip id is unique only inside its dataset.
-- * Frames carry the ego state as columns (the TTC/range baselines read them per frame) and the
--   bird's-eye agents as one JSON array per frame: a BEV view and the baselines always want all
--   agents of a frame at once, never one agent across frames.
-- * Inference results are a cache: UNIQUE on everything that determines the number, so a
--   result is computed once and looked up ever after.
-- Timestamps are ISO-8601 UTC text.

CREATE TABLE datasets (
    id           INTEGER PRIMARY KEY,
    name         TEXT NOT NULL UNIQUE,
    root         TEXT NOT NULL,              -- absolute path of the data set directory
    manifest     TEXT NOT NULL,              -- dataset.json, as JSON
    content_hash TEXT NOT NULL,              -- sha256 (hex) of dataset.json + every clip.json
    imported_at  TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE clips (
    id              INTEGER PRIMARY KEY,
    dataset_id      INTEGER NOT NULL REFERENCES datasets (id) ON DELETE CASCADE,
    clip_id         TEXT NOT NULL,
    split           TEXT NOT NULL CHECK (split IN ('train', 'val', 'test')),
    scenario        TEXT NOT NULL,
    cause           TEXT NOT NULL,
    labelled_start  INTEGER,                 -- inclusive frame range; both NULL when absent
    labelled_end    INTEGER,
    fps             REAL NOT NULL,
    image_width     INTEGER NOT NULL,
    image_height    INTEGER NOT NULL,
    UNIQUE (dataset_id, clip_id),
    CHECK ((labelled_start IS NULL) = (labelled_end IS NULL))
);
CREATE INDEX clips_by_split ON clips (dataset_id, split, scenario);

CREATE TABLE frames (
    clip            INTEGER NOT NULL REFERENCES clips (id) ON DELETE CASCADE,
    frame_index     INTEGER NOT NULL,
    timestamp_s     REAL NOT NULL,
    image           TEXT NOT NULL,           -- relative to the data set root: clips/<id>/frames/…
    ego_speed_mps   REAL NOT NULL,
    ego_yaw_rate_rps REAL NOT NULL,
    ego_x_m         REAL NOT NULL,
    ego_y_m         REAL NOT NULL,
    ego_heading_rad REAL NOT NULL,
    behaviour       TEXT NOT NULL CHECK (behaviour IN ('go', 'stop')),
    bev             TEXT NOT NULL DEFAULT '[]', -- JSON array of BevAgent
    PRIMARY KEY (clip, frame_index)
) WITHOUT ROWID;

CREATE TABLE tracks (
    clip      INTEGER NOT NULL REFERENCES clips (id) ON DELETE CASCADE,
    track_id  INTEGER NOT NULL,
    category  TEXT NOT NULL CHECK (category IN ('vehicle', 'pedestrian', 'cyclist')),
    PRIMARY KEY (clip, track_id)
) WITHOUT ROWID;

CREATE TABLE boxes (
    clip        INTEGER NOT NULL,
    track_id    INTEGER NOT NULL,
    frame_index INTEGER NOT NULL,
    x1          REAL NOT NULL,
    y1          REAL NOT NULL,
    x2          REAL NOT NULL,
    y2          REAL NOT NULL,
    visibility  REAL NOT NULL,
    PRIMARY KEY (clip, track_id, frame_index),
    FOREIGN KEY (clip, track_id) REFERENCES tracks (clip, track_id) ON DELETE CASCADE,
    FOREIGN KEY (clip, frame_index) REFERENCES frames (clip, frame_index) ON DELETE CASCADE
) WITHOUT ROWID;
CREATE INDEX boxes_by_frame ON boxes (clip, frame_index);

-- The dataset's ground-truth risk object set (clip.json `risk_objects`), in file order.
CREATE TABLE risk_objects (
    clip      INTEGER NOT NULL,
    track_id  INTEGER NOT NULL,
    position  INTEGER NOT NULL,
    PRIMARY KEY (clip, track_id),
    FOREIGN KEY (clip, track_id) REFERENCES tracks (clip, track_id) ON DELETE CASCADE
) WITHOUT ROWID;

CREATE TABLE counterfactuals (
    id              INTEGER PRIMARY KEY,
    clip            INTEGER NOT NULL REFERENCES clips (id) ON DELETE CASCADE,
    position        INTEGER NOT NULL,        -- order in clip.json
    removed         TEXT NOT NULL,           -- canonical RemovalSet key, e.g. '3,5'
    ego_still_stops INTEGER NOT NULL CHECK (ego_still_stops IN (0, 1)),
    behaviour       TEXT NOT NULL,           -- JSON array, one per frame
    speed_mps       TEXT NOT NULL,           -- JSON array, one per frame
    UNIQUE (clip, removed)
);

-- Models whose results are stored, by the sha256 of the ONNX graph the numbers came from.
CREATE TABLE models (
    sha256        TEXT PRIMARY KEY,
    name          TEXT NOT NULL,
    variant       TEXT NOT NULL,             -- the card's `variant`, e.g. 'partial_cnn_object'
    card          TEXT NOT NULL,             -- the model card, as JSON
    path          TEXT NOT NULL,             -- where it was loaded from (informative only)
    registered_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

-- Provenance: one row per `causeway infer` (or other producing) invocation.
CREATE TABLE runs (
    id              INTEGER PRIMARY KEY,
    command         TEXT NOT NULL,           -- the command line, for humans
    model_sha256    TEXT REFERENCES models (sha256),
    operator        TEXT,
    engine_version  TEXT NOT NULL,
    started_at      TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    finished_at     TEXT,
    windows_computed INTEGER NOT NULL DEFAULT 0,
    windows_cached  INTEGER NOT NULL DEFAULT 0
);

-- One model evaluation: a window of a clip with a set of tracks removed by an operator.
CREATE TABLE results (
    id            INTEGER PRIMARY KEY,
    clip          INTEGER NOT NULL REFERENCES clips (id) ON DELETE CASCADE,
    window_end    INTEGER NOT NULL,
    window_len    INTEGER NOT NULL CHECK (window_len >= 1 AND window_len <= window_end + 1),
    model_sha256  TEXT NOT NULL,
    operator      TEXT NOT NULL CHECK (operator IN ('conv-mask', 'rgb-mask', 'feature')),
    removed       TEXT NOT NULL,             -- canonical RemovalSet key; '' = factual
    p_go          REAL NOT NULL,
    logit_go      REAL NOT NULL,
    logit_stop    REAL NOT NULL,
    attention     TEXT,                      -- attention variant only: JSON [[track, weight], …]
    engine_version TEXT NOT NULL,
    elapsed_ms    REAL NOT NULL,
    run_id        INTEGER REFERENCES runs (id) ON DELETE SET NULL,
    created_at    TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    UNIQUE (clip, window_end, window_len, model_sha256, operator, removed)
);
CREATE INDEX results_by_model ON results (model_sha256, operator, clip);

-- Reviewers' opinion of a clip's risk objects, separate from the dataset's ground truth.
CREATE TABLE review_labels (
    id           INTEGER PRIMARY KEY,
    dataset      TEXT NOT NULL,
    clip_id      TEXT NOT NULL,
    risk_objects TEXT NOT NULL,              -- canonical RemovalSet key; '' = no object is the cause
    note         TEXT NOT NULL DEFAULT '',
    reviewer     TEXT NOT NULL,
    updated_at   TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    UNIQUE (dataset, clip_id)
);

-- Every change to review_labels: who, when, old → new (NULL old = first label).
CREATE TABLE review_audit (
    id          INTEGER PRIMARY KEY,
    dataset     TEXT NOT NULL,
    clip_id     TEXT NOT NULL,
    reviewer    TEXT NOT NULL,
    at          TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    old_risk_objects TEXT,
    old_note    TEXT,
    new_risk_objects TEXT NOT NULL,
    new_note    TEXT NOT NULL
);
CREATE INDEX review_audit_by_clip ON review_audit (dataset, clip_id, id);
