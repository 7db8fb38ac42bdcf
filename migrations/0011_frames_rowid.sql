-- no-transaction
-- Schema version 11: `frames` becomes an ordinary (rowid) table.
--
-- Why it is shaped so:
-- * Since version 4 `frames` was a WITHOUT ROWID table. SQLite's documentation advises against
--   that for rows larger than about a twentieth of a page, and a frame's row carries its
--   bird's-eye view as JSON (1.8 KB a frame on benchmark v3): stored in the primary key's B-tree
--   such rows spill into overflow pages, and the table took 97 MB for 40 MB of content in the
--   default benchmark's database. As a rowid table it takes 59 MB (the first run's whole
--   `.causeway/` 307 → about 270 MB; docs/first-run.md). `PRIMARY KEY (clip, frame_index)` stays,
--   now as a unique index, so the boxes' foreign key and every lookup by (clip, frame) are as
--   before, and rows are copied in that order, so a clip's frames stay together.
-- * Rebuilt as version 4 did (create, copy, drop, rename) with foreign keys off, outside sqlx's
--   transaction; `foreign_key_check` proves every reference still resolves before the commit.
--   An existing file keeps its size (the freed pages are reused by later writes; `VACUUM`
--   returns them to the disk).
PRAGMA foreign_keys = OFF;
BEGIN IMMEDIATE;

CREATE TABLE frames_v11 (
    clip            INTEGER NOT NULL REFERENCES clips (id) ON DELETE CASCADE,
    frame_index     INTEGER NOT NULL,
    timestamp_s     REAL NOT NULL,
    image           TEXT NOT NULL,           -- relative to the data set root: clips/<id>/frames/…
    ego_speed_mps   REAL,                    -- the five ego columns: all NULL or none
    ego_yaw_rate_rps REAL,
    ego_x_m         REAL,
    ego_y_m         REAL,
    ego_heading_rad REAL,
    behaviour       TEXT CHECK (behaviour IS NULL OR behaviour IN ('go', 'stop')),
    bev             TEXT NOT NULL DEFAULT '[]', -- JSON array of BevAgent
    PRIMARY KEY (clip, frame_index),
    CHECK ((ego_speed_mps IS NULL) = (ego_yaw_rate_rps IS NULL)
       AND (ego_speed_mps IS NULL) = (ego_x_m IS NULL)
       AND (ego_speed_mps IS NULL) = (ego_y_m IS NULL)
       AND (ego_speed_mps IS NULL) = (ego_heading_rad IS NULL))
);
INSERT INTO frames_v11 SELECT clip, frame_index, timestamp_s, image, ego_speed_mps,
    ego_yaw_rate_rps, ego_x_m, ego_y_m, ego_heading_rad, behaviour, bev FROM frames
    ORDER BY clip, frame_index;
DROP TABLE frames;
ALTER TABLE frames_v11 RENAME TO frames;

CREATE TEMP TABLE migration_11_broken_references (n INTEGER CHECK (n = 0));
INSERT INTO migration_11_broken_references SELECT count(*) FROM pragma_foreign_key_check;
DROP TABLE migration_11_broken_references;
COMMIT;
PRAGMA foreign_keys = ON;
