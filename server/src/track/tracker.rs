//! The streaming ByteTrack tracker: one [`ByteTracker::update`] per frame, in frame order.
//!
//! The shape follows BYTETracker's `update` step by step, each step a named method so the
//! order can be read off `ByteTracker::step`: split the detections by score, predict every
//! track, associate tracked + lost tracks with the high detections, the still unmatched
//! *tracked* tracks with the low ones (the "BYTE" step that rescues partly occluded objects),
//! unconfirmed tracks with the leftover high detections, start new tracks, then expire lost
//! tracks and drop duplicates. Differences from the reference, each deliberate:
//! * frame indices are the caller's, gaps allowed: a gap is run as empty frames (what a video
//!   without detections there would have given), at most as many as can still change state;
//! * associations are restricted to one category (config `same_category`), since a vehicle
//!   must not continue as a pedestrian;
//! * association IoU is computed on buffered boxes (config `iou_buffer`, wider for newborn
//!   tracks: `unconfirmed_iou_buffer`), with an optional Mahalanobis gate, for 3 fps footage
//!   where boxes move far between frames;
//! * unconfirmed tracks are predicted too (the reference skips them; with their zero velocity
//!   that only widens their covariance);
//! * a track gets its public id when it is confirmed *and* has `min_hits` matches, not when
//!   it is born, so ids are dense (1, 2, …), count only tracks that are output, and clutter
//!   that never confirms uses none. The order is that of reaching this point, which is birth
//!   order except when a track born on the very first frame (confirmed at once, as in
//!   ByteTrack) reaches `min_hits` later than a younger one.
//!
//! The tracker also keeps every confirmed track's history, so [`ByteTracker::finish`] can
//! return whole-clip [`Track`]s; [`super::track_clip`] is `update` in a loop plus `finish`.

use std::cmp::Ordering;

use causeway_core::{Category, Detection, ImageSize, Track, TrackBox, TrackId};

use super::config::{OutputBox, TrackerConfig};
use super::kalman::{KalmanBox, KalmanWeights, tlbr_to_xyah};
use super::matching::{CostMatrix, buffered, fuse_score, iou, linear_assignment};

/// A confirmed track that was matched to a detection on the frame just given to
/// [`ByteTracker::update`].
#[derive(Debug, Clone, PartialEq)]
pub struct ActiveTrack {
    /// Stable for the life of the track; 1, 2, … in order of confirmation (see the module
    /// docs), the same id [`ByteTracker::finish`] gives the track.
    pub id: TrackId,
    /// Majority category of its matched detections so far (ties to the earliest).
    pub category: Category,
    /// The box this frame: the detection's or the filtered one, per `config.output_box`.
    pub bbox: [f32; 4],
    /// The matched detection's score.
    pub score: f32,
    /// Frames on which the track has been matched, this one included.
    pub hits: u32,
}

/// A whole-clip track with the detection score of each of its boxes.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackedObject {
    /// `boxes` has one entry per frame where the track was matched to a detection, with
    /// that detection's `score`. `visibility` is always 1.0: occlusion is not observable by
    /// a tracker (a caller that needs it must estimate it elsewhere).
    pub track: Track,
    /// `scores[i]` is the score of the detection matched at `track.boxes[i]` (the same as
    /// its `score`, kept as a plain slice for callers that want the numbers alone).
    pub scores: Vec<f32>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// Matched on the latest frame.
    Tracked,
    /// Unmatched since `last_frame`, kept for re-identification.
    Lost,
    /// Confirmed and removed this frame (expired or a duplicate): moves to `finished`.
    Removed,
    /// Unconfirmed and unmatched: forgotten.
    Discarded,
}

#[derive(Debug, Clone)]
struct STrack {
    /// Birth order among all tracks ever started (confirmed or not).
    seq: u64,
    /// ByteTrack's `is_activated`: matched on a second frame (or born on the first frame).
    /// Only confirmed tracks take part in the first association and can be lost.
    confirmed: bool,
    /// The public id, given once the track is confirmed and has `min_hits` matches.
    id: Option<TrackId>,
    kf: KalmanBox,
    state: State,
    /// The category the track associates as: that of its first detection (with
    /// `same_category` every later match has it too).
    category: Category,
    /// Category votes in order of first appearance.
    votes: Vec<(Category, u32)>,
    start_frame: u32,
    /// The last frame it was matched on.
    last_frame: u32,
    boxes: Vec<TrackBox>,
    scores: Vec<f32>,
}

impl STrack {
    fn confirmed(&self) -> bool {
        self.confirmed
    }

    fn majority_category(&self) -> Category {
        let mut best = (self.category, 0);
        for &(c, n) in &self.votes {
            if n > best.1 {
                best = (c, n);
            }
        }
        best.0
    }

    fn hits(&self) -> u32 {
        u32::try_from(self.boxes.len()).unwrap_or(u32::MAX)
    }
}

/// A detection that passed the input checks, with its box in filter space.
#[derive(Debug, Clone, Copy)]
struct Det {
    bbox: [f32; 4],
    category: Category,
    score: f32,
}

/// The streaming tracker. Build with [`ByteTracker::new`], feed frames in increasing order
/// with [`ByteTracker::update`], collect the clip with [`ByteTracker::finish`].
#[derive(Debug, Clone)]
pub struct ByteTracker {
    config: TrackerConfig,
    weights: KalmanWeights,
    max_time_lost: u32,
    image: Option<ImageSize>,
    /// Tracked, lost and unconfirmed tracks, in birth order.
    tracks: Vec<STrack>,
    /// Removed confirmed tracks (expired or duplicates), kept for [`Self::finish`].
    finished: Vec<STrack>,
    next_seq: u64,
    next_id: u32,
    last_frame: Option<u32>,
}

impl ByteTracker {
    /// A tracker for footage at `fps` frames per second (used to turn
    /// `config.max_time_lost_s` into frames).
    pub fn new(config: TrackerConfig, fps: f64) -> Self {
        let weights = KalmanWeights {
            position: finite_or(config.std_weight_position, 1.0 / 20.0),
            velocity: finite_or(config.std_weight_velocity, 1.0 / 160.0),
        };
        let max_time_lost = config.max_time_lost_frames(fps);
        Self {
            config,
            weights,
            max_time_lost,
            image: None,
            tracks: Vec::new(),
            finished: Vec::new(),
            next_seq: 0,
            next_id: 1,
            last_frame: None,
        }
    }

    /// Clamp every detection (and so every reported box) to a `width × height` image.
    pub fn with_image(mut self, image: ImageSize) -> Self {
        self.image = Some(image);
        self
    }

    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// `config.max_time_lost_s` in frames at this tracker's fps.
    pub fn max_time_lost_frames(&self) -> u32 {
        self.max_time_lost
    }

    /// Process frame `frame` and return the confirmed tracks matched on it.
    ///
    /// Frames must come in increasing order; missing frames are treated as frames without
    /// detections. A frame index not after the previous one is ignored (logged, returns no
    /// tracks), since its boxes cannot be placed in time. Invalid detections (non-finite
    /// values, non-positive size, area under `min_box_area`, score under `low_thresh`) are
    /// dropped.
    pub fn update(&mut self, frame: u32, detections: &[Detection]) -> Vec<ActiveTrack> {
        if let Some(last) = self.last_frame {
            if frame <= last {
                tracing::warn!(frame, last, "tracker: frame out of order, ignored");
                return Vec::new();
            }
            // Run skipped frames as empty ones, but only as many as can still change state:
            // after max_time_lost + 1 empty frames every lost track has expired.
            let gap = frame - last - 1;
            let empty = gap.min(self.max_time_lost.saturating_add(2));
            for k in 1..=empty {
                self.step(last + k, &[]);
            }
        }
        let matched = self.step(frame, detections);
        matched
            .into_iter()
            .filter_map(|i| {
                let t = &self.tracks[i];
                let id = t.id?;
                let b = t.boxes.last()?;
                Some(ActiveTrack {
                    id,
                    category: t.majority_category(),
                    bbox: b.bbox,
                    score: t.scores.last().copied().unwrap_or(0.0),
                    hits: t.hits(),
                })
            })
            .collect()
    }

    /// Every track that got an id (confirmed, matched on at least `min_hits` frames), by id,
    /// with its whole history: the same ids and boxes [`Self::update`] reported, plus the
    /// boxes from before the id was given (a new track's first frame).
    pub fn finish(self) -> Vec<TrackedObject> {
        let mut all: Vec<(TrackId, STrack)> = self
            .finished
            .into_iter()
            .chain(self.tracks)
            .filter_map(|t| Some((t.id?, t)))
            .collect();
        all.sort_by_key(|(id, _)| *id);
        all.into_iter()
            .map(|(id, t)| TrackedObject {
                track: Track {
                    id,
                    category: t.majority_category(),
                    boxes: t.boxes,
                },
                scores: t.scores,
            })
            .collect()
    }

    /// One frame of ByteTrack. Returns the indices into `self.tracks` of the tracks matched
    /// on this frame (after the frame's removals).
    fn step(&mut self, frame: u32, detections: &[Detection]) -> Vec<usize> {
        let first_frame = self.last_frame.is_none();
        self.last_frame = Some(frame);

        let (high, low) = self.split_detections(detections);
        self.predict_tracks();

        let mut matched: Vec<usize> = Vec::new();
        let (pool_left, high_left) = self.first_association(frame, &high, &mut matched);
        self.second_association(frame, &pool_left, &low, &mut matched);
        let high_left = self.associate_unconfirmed(frame, &high, high_left, &mut matched);
        self.start_tracks(frame, &high, &high_left, first_frame, &mut matched);
        self.remove_expired(frame);
        self.remove_duplicates();

        // Indices move with the removals: find the matched tracks again by birth order.
        let mut matched_seq: Vec<u64> = matched
            .iter()
            .filter(|&&i| self.tracks[i].state == State::Tracked)
            .map(|&i| self.tracks[i].seq)
            .collect();
        matched_seq.sort_unstable();
        self.compact();
        self.assign_ids();
        self.tracks
            .iter()
            .enumerate()
            .filter(|(_, t)| matched_seq.binary_search(&t.seq).is_ok())
            .map(|(i, _)| i)
            .collect()
    }

    /// Valid detections split into high (score ≥ `track_high_thresh`) and low
    /// (`low_thresh` ≤ score < `track_high_thresh`).
    fn split_detections(&self, detections: &[Detection]) -> (Vec<Det>, Vec<Det>) {
        let c = &self.config;
        let (mut high, mut low) = (Vec::new(), Vec::new());
        for d in detections {
            let Some(bbox) = self.clean_box(d.bbox) else {
                continue;
            };
            if !d.score.is_finite() || d.score < c.low_thresh {
                continue;
            }
            let det = Det {
                bbox,
                category: d.category,
                score: d.score,
            };
            if d.score >= c.track_high_thresh {
                high.push(det);
            } else {
                low.push(det);
            }
        }
        (high, low)
    }

    /// The box clamped to the image (when known), or `None` when it is unusable.
    fn clean_box(&self, b: [f32; 4]) -> Option<[f32; 4]> {
        if !b.iter().all(|v| v.is_finite()) {
            return None;
        }
        let b = match self.image {
            Some(img) => {
                let (w, h) = (img.width as f32, img.height as f32);
                [
                    b[0].clamp(0.0, w),
                    b[1].clamp(0.0, h),
                    b[2].clamp(0.0, w),
                    b[3].clamp(0.0, h),
                ]
            }
            None => b,
        };
        let (w, h) = (b[2] - b[0], b[3] - b[1]);
        let area = w * h;
        // A NaN minimum area rejects nothing rather than everything.
        let min_area = finite_or(self.config.min_box_area, 0.0) as f32;
        (w > 0.0 && h > 0.0 && area.is_finite() && area >= min_area).then_some(b)
    }

    /// Kalman prediction for every track; tracks not currently tracked keep their height
    /// (ByteTrack zeroes their height velocity first).
    fn predict_tracks(&mut self) {
        for t in &mut self.tracks {
            if t.state != State::Tracked {
                t.kf.freeze_height();
            }
            t.kf.predict(self.weights);
        }
    }

    /// The association cost of track `t` and detection `d`: 1 − IoU (buffered boxes),
    /// optionally fused with the score; +∞ for a different category or a failed gate.
    fn cost(&self, t: &STrack, d: &Det, fuse: bool) -> f32 {
        if self.config.same_category && t.category != d.category {
            return f32::INFINITY;
        }
        if let Some(gate) = self.config.mahalanobis_gate {
            let m = t.kf.mahalanobis_sq(tlbr_to_xyah(d.bbox), self.weights);
            // A NaN gate (or distance) rejects nothing.
            if m > f64::from(gate) {
                return f32::INFINITY;
            }
        }
        // A newborn track has no velocity yet, so it gets its own (wider) buffer.
        let buffer = if t.confirmed {
            self.config.iou_buffer
        } else {
            self.config.unconfirmed_iou_buffer
        };
        let buffer = finite_or(buffer, 0.0).clamp(0.0, 2.0) as f32;
        let overlap = iou(buffered(t.kf.tlbr(), buffer), buffered(d.bbox, buffer));
        if fuse {
            fuse_score(overlap, d.score)
        } else {
            1.0 - overlap
        }
    }

    fn costs(&self, rows: &[usize], dets: &[Det], cols: &[usize], fuse: bool) -> CostMatrix {
        CostMatrix::from_fn(rows.len(), cols.len(), |r, c| {
            self.cost(&self.tracks[rows[r]], &dets[cols[c]], fuse)
        })
    }

    /// Step 2: confirmed tracks, tracked or lost, against the high detections. Returns the
    /// pool tracks left unmatched and the high detections left unmatched (indices).
    fn first_association(
        &mut self,
        frame: u32,
        high: &[Det],
        matched: &mut Vec<usize>,
    ) -> (Vec<usize>, Vec<usize>) {
        let pool: Vec<usize> = (0..self.tracks.len())
            .filter(|&i| self.tracks[i].confirmed())
            .collect();
        let cols: Vec<usize> = (0..high.len()).collect();
        let costs = self.costs(&pool, high, &cols, self.config.fuse_score);
        let a = linear_assignment(&costs, thresh(self.config.match_thresh));
        for &(r, c) in &a.matches {
            self.apply_match(pool[r], &high[cols[c]], frame);
            matched.push(pool[r]);
        }
        (
            a.unmatched_rows.iter().map(|&r| pool[r]).collect(),
            a.unmatched_cols.iter().map(|&c| cols[c]).collect(),
        )
    }

    /// Step 3 (BYTE): the pool tracks that were tracked on the previous frame and found no
    /// high detection, against the low detections, plain IoU; those still unmatched become
    /// lost.
    fn second_association(
        &mut self,
        frame: u32,
        pool_left: &[usize],
        low: &[Det],
        matched: &mut Vec<usize>,
    ) {
        let rows: Vec<usize> = pool_left
            .iter()
            .copied()
            .filter(|&i| self.tracks[i].state == State::Tracked)
            .collect();
        let cols: Vec<usize> = (0..low.len()).collect();
        let costs = self.costs(&rows, low, &cols, false);
        let a = linear_assignment(&costs, thresh(self.config.second_match_thresh));
        for &(r, c) in &a.matches {
            self.apply_match(rows[r], &low[cols[c]], frame);
            matched.push(rows[r]);
        }
        for &r in &a.unmatched_rows {
            self.tracks[rows[r]].state = State::Lost;
        }
    }

    /// Unconfirmed tracks (born on the previous frame) against the high detections the
    /// first association left. A match confirms the track (it gets its id); an unconfirmed
    /// track without a match is dropped. Returns the high detections still left.
    fn associate_unconfirmed(
        &mut self,
        frame: u32,
        high: &[Det],
        high_left: Vec<usize>,
        matched: &mut Vec<usize>,
    ) -> Vec<usize> {
        let rows: Vec<usize> = (0..self.tracks.len())
            .filter(|&i| !self.tracks[i].confirmed())
            .collect();
        let costs = self.costs(&rows, high, &high_left, self.config.fuse_score);
        let a = linear_assignment(&costs, thresh(self.config.unconfirmed_match_thresh));
        for &(r, c) in &a.matches {
            self.apply_match(rows[r], &high[high_left[c]], frame);
            self.tracks[rows[r]].confirmed = true;
            matched.push(rows[r]);
        }
        for &r in &a.unmatched_rows {
            // An unconfirmed track has nothing worth keeping.
            self.tracks[rows[r]].state = State::Discarded;
        }
        a.unmatched_cols.iter().map(|&c| high_left[c]).collect()
    }

    /// Step 4: births. A leftover high detection scoring at least `new_track_thresh` starts a
    /// track, unconfirmed except on the tracker's first frame (as ByteTrack).
    fn start_tracks(
        &mut self,
        frame: u32,
        high: &[Det],
        left: &[usize],
        first_frame: bool,
        matched: &mut Vec<usize>,
    ) {
        for &j in left {
            let d = &high[j];
            // `score` is finite here; a NaN threshold starts nothing.
            let starts = d.score.partial_cmp(&self.config.new_track_thresh);
            if !matches!(starts, Some(Ordering::Greater | Ordering::Equal)) {
                continue;
            }
            let kf = KalmanBox::initiate(tlbr_to_xyah(d.bbox), self.weights);
            let track = STrack {
                seq: self.next_seq,
                confirmed: false,
                id: None,
                kf,
                state: State::Tracked,
                category: d.category,
                votes: vec![(d.category, 1)],
                start_frame: frame,
                last_frame: frame,
                boxes: vec![TrackBox {
                    frame,
                    bbox: self.report_box(d.bbox, &kf),
                    visibility: 1.0,
                    score: Some(d.score),
                }],
                scores: vec![d.score],
            };
            self.next_seq += 1;
            self.tracks.push(track);
            let i = self.tracks.len() - 1;
            if first_frame {
                self.tracks[i].confirmed = true;
            }
            matched.push(i);
        }
    }

    /// Step 5: a lost track unmatched for more than `max_time_lost` frames is removed.
    fn remove_expired(&mut self, frame: u32) {
        let max = self.max_time_lost;
        for t in &mut self.tracks {
            if t.state == State::Lost && frame.saturating_sub(t.last_frame) > max {
                t.state = State::Removed;
            }
        }
    }

    /// ByteTrack's `remove_duplicate_stracks`: a tracked and a lost track with nearly the
    /// same box are one object; the one tracked for the shorter time is dropped (the tracked
    /// one on a tie).
    fn remove_duplicates(&mut self) {
        let min_iou = finite_or(self.config.duplicate_iou, 0.85) as f32;
        let of_state = |state: State| -> Vec<usize> {
            (0..self.tracks.len())
                .filter(|&i| self.tracks[i].confirmed() && self.tracks[i].state == state)
                .collect()
        };
        let (tracked, lost) = (of_state(State::Tracked), of_state(State::Lost));
        let mut drop = Vec::new();
        for &p in &tracked {
            for &q in &lost {
                let (tp, tq) = (&self.tracks[p], &self.tracks[q]);
                if self.config.same_category && tp.category != tq.category {
                    continue;
                }
                if iou(tp.kf.tlbr(), tq.kf.tlbr()) > min_iou {
                    let age_p = tp.last_frame - tp.start_frame;
                    let age_q = tq.last_frame - tq.start_frame;
                    drop.push(if age_p > age_q { q } else { p });
                }
            }
        }
        for i in drop {
            self.tracks[i].state = State::Removed;
        }
    }

    /// Moves removed tracks to `finished` and forgets discarded ones.
    fn compact(&mut self) {
        for t in std::mem::take(&mut self.tracks) {
            match t.state {
                State::Tracked | State::Lost => self.tracks.push(t),
                State::Removed => self.finished.push(t),
                State::Discarded => {}
            }
        }
    }

    /// Gives the next ids, in birth order, to the confirmed tracks that now have `min_hits`
    /// matches (at least one).
    fn assign_ids(&mut self) {
        let min_hits = self.config.min_hits.max(1);
        for t in &mut self.tracks {
            if t.id.is_none() && t.confirmed && t.hits() >= min_hits {
                t.id = Some(TrackId(self.next_id));
                self.next_id = self.next_id.saturating_add(1);
            }
        }
    }

    /// Kalman update with the detection and record it in the track's history.
    fn apply_match(&mut self, i: usize, d: &Det, frame: u32) {
        let weights = self.weights;
        let mut kf = self.tracks[i].kf;
        kf.update(tlbr_to_xyah(d.bbox), weights);
        let bbox = self.report_box(d.bbox, &kf);
        let t = &mut self.tracks[i];
        t.kf = kf;
        t.state = State::Tracked;
        t.last_frame = frame;
        t.boxes.push(TrackBox {
            frame,
            bbox,
            visibility: 1.0,
            score: Some(d.score),
        });
        t.scores.push(d.score);
        match t.votes.iter_mut().find(|(c, _)| *c == d.category) {
            Some((_, n)) => *n += 1,
            None => t.votes.push((d.category, 1)),
        }
    }

    fn report_box(&self, detection: [f32; 4], kf: &KalmanBox) -> [f32; 4] {
        match self.config.output_box {
            OutputBox::Detection => detection,
            OutputBox::Filtered => {
                let b = kf.tlbr();
                match (self.image, b.iter().all(|v| v.is_finite())) {
                    (_, false) => detection,
                    (Some(img), true) => {
                        let (w, h) = (img.width as f32, img.height as f32);
                        let c = [
                            b[0].clamp(0.0, w),
                            b[1].clamp(0.0, h),
                            b[2].clamp(0.0, w),
                            b[3].clamp(0.0, h),
                        ];
                        if c[2] > c[0] && c[3] > c[1] {
                            c
                        } else {
                            detection
                        }
                    }
                    (None, true) => {
                        if b[2] > b[0] && b[3] > b[1] {
                            b
                        } else {
                            detection
                        }
                    }
                }
            }
        }
    }
}

fn finite_or(v: f32, fallback: f64) -> f64 {
    if v.is_finite() {
        f64::from(v)
    } else {
        fallback
    }
}

/// Association thresholds are costs in [0, 1]; NaN means "match nothing".
fn thresh(v: f32) -> f32 {
    if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    }
}
