-- Schema version 3: data sets whose tracks a tracker made (dataset format version 2).
--
-- Why it is shaped so:
-- * Such a clip keeps two track lists: `tracks`/`boxes` hold what the model is shown and
--   intervenes on (the tracker's), and `clips.ground_truth` holds the labels' own tracks as
--   one JSON document (clip.json `ground_truth`), NULL when the two are the same. The ground
--   truth is read only with its whole clip (to score and to draw), never queried by box, so
--   it needs no tables of its own.
-- * `risk_objects`, the counterfactuals and the bird's-eye view name ground-truth tracks, so
--   `risk_objects` can no longer point into `tracks`: it is rebuilt with its foreign key on
--   the clip alone (SQLite cannot drop a constraint in place).
-- * A tracker's box carries the confidence of the detection it came from (`boxes.score`,
--   NULL for ground-truth boxes).

ALTER TABLE clips ADD COLUMN ground_truth TEXT;  -- JSON GroundTruth, or NULL
ALTER TABLE boxes ADD COLUMN score REAL CHECK (score IS NULL OR (score >= 0 AND score <= 1));

CREATE TABLE risk_objects_v3 (
    clip      INTEGER NOT NULL REFERENCES clips (id) ON DELETE CASCADE,
    track_id  INTEGER NOT NULL,
    position  INTEGER NOT NULL,
    PRIMARY KEY (clip, track_id)
) WITHOUT ROWID;
INSERT INTO risk_objects_v3 (clip, track_id, position)
    SELECT clip, track_id, position FROM risk_objects;
DROP TABLE risk_objects;
ALTER TABLE risk_objects_v3 RENAME TO risk_objects;
