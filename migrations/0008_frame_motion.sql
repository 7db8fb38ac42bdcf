-- Schema version 8: the ego-motion rule's per-frame motion, computed once and read thereafter.
--
-- Why it is shaped so:
-- * Computing a frame's motion decodes it and searches 13 magnifications (about 40 ms of CPU
--   a frame, half a minute for a benchmark's evaluation); the numbers depend only on the
--   frames and the algorithm, so every process after the first reads them from here.
-- * Keyed by the data set's content hash, not its row id: re-importing the same data set
--   (`--replace`, a new row id) keeps its profiles; a data set whose clips changed has a new
--   hash and so computes new ones. Rows of hashes no data set has any more are deleted when
--   new ones are written (`server/src/db/motion.rs`), so no foreign key is needed.
-- * `algorithm` is `ego_motion::algorithm()` (revision and parameters): rows of another
--   algorithm are never read, and are replaced when the clip is computed again.
-- * `frame_position` is the frame's position in the clip's frame list; `expansion` is NULL
--   for the first frame (it has no previous one). A clip's rows are written together, in one
--   transaction with every other clip computed alongside.
CREATE TABLE frame_motion (
    content_hash   TEXT NOT NULL,
    clip_id        TEXT NOT NULL,
    algorithm      TEXT NOT NULL,
    frame_position INTEGER NOT NULL CHECK (frame_position >= 0),
    expansion      REAL,
    PRIMARY KEY (content_hash, clip_id, algorithm, frame_position)
) WITHOUT ROWID;
