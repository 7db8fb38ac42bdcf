//! Types shared by the inference engine (server), the store and the browser: what an
//! intervention run is keyed by and what it returns. Kept here so the frontend decodes the
//! JSON API with the very types the server encodes.

use serde::{Deserialize, Serialize};

use crate::ids::{ClipId, TrackId};

/// How an object is removed from the model's input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub enum Operator {
    /// The paper: zero the object's box in the partial-convolution mask, drop it from the
    /// object list.
    ConvMask,
    /// Zero the object's pixels in the RGB input instead (mask stays all ones).
    RgbMask,
    /// Run the encoder once per frame, zero the box region on the feature map, decoder only.
    Feature,
}

impl Operator {
    pub const ALL: [Operator; 3] = [Operator::ConvMask, Operator::RgbMask, Operator::Feature];

    pub fn as_str(self) -> &'static str {
        match self {
            Operator::ConvMask => "conv-mask",
            Operator::RgbMask => "rgb-mask",
            Operator::Feature => "feature",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|op| op.as_str() == s)
    }
}

impl std::fmt::Display for Operator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Operator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s).ok_or_else(|| {
            let all: Vec<&str> = Self::ALL.iter().map(|o| o.as_str()).collect();
            format!("unknown operator {s:?} (one of {})", all.join(", "))
        })
    }
}

/// A set of removed tracks, kept sorted and deduplicated so that equal sets have one
/// canonical form (and one cache key: `"3,5"`; the empty set is the factual run, `""`).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize)]
#[serde(from = "Vec<TrackId>", into = "Vec<TrackId>")]
pub struct RemovalSet(Vec<TrackId>);

impl RemovalSet {
    pub fn factual() -> Self {
        Self(Vec::new())
    }

    pub fn single(track: TrackId) -> Self {
        Self(vec![track])
    }

    pub fn tracks(&self) -> &[TrackId] {
        &self.0
    }

    pub fn contains(&self, track: TrackId) -> bool {
        self.0.binary_search(&track).is_ok()
    }

    pub fn is_factual(&self) -> bool {
        self.0.is_empty()
    }

    /// The canonical text key, e.g. `"3,5"`.
    pub fn key(&self) -> String {
        self.0
            .iter()
            .map(|t| t.0.to_string())
            .collect::<Vec<_>>()
            .join(",")
    }

    /// Parses a key written by [`RemovalSet::key`] (any order, duplicates allowed).
    pub fn parse_key(key: &str) -> Option<Self> {
        if key.trim().is_empty() {
            return Some(Self::factual());
        }
        key.split(',')
            .map(|p| p.trim().parse::<u32>().ok().map(TrackId))
            .collect::<Option<Vec<_>>>()
            .map(Self::from)
    }
}

impl From<Vec<TrackId>> for RemovalSet {
    fn from(mut tracks: Vec<TrackId>) -> Self {
        tracks.sort_unstable();
        tracks.dedup();
        Self(tracks)
    }
}

impl From<RemovalSet> for Vec<TrackId> {
    fn from(set: RemovalSet) -> Self {
        set.0
    }
}

/// A window of T frames, named by its last frame (the paper's windows end at the moment
/// being judged): frames `end_frame + 1 - T ..= end_frame`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct WindowRef {
    pub end_frame: u32,
    pub len: u32,
}

impl WindowRef {
    pub fn start_frame(&self) -> u32 {
        self.end_frame + 1 - self.len
    }
}

/// One track's risk score in a window: P(go | this track removed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct TrackScore {
    pub track: TrackId,
    pub p_go_removed: f32,
}

/// The outcome of the intervention procedure (or of a baseline) on one window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowResult {
    pub clip: ClipId,
    pub window: WindowRef,
    /// P(go) with nothing removed. Baselines that have no such notion leave it `None`.
    pub factual_p_go: Option<f32>,
    /// Every track present in the window, with its score (higher = more likely the cause).
    /// For the model this is P(go | removed); baselines use their own score in [0, 1].
    pub scores: Vec<TrackScore>,
    /// The predicted risk object, or `None` when the factual prediction is already `go` or no
    /// removal lifts P(go) over the threshold.
    pub predicted: Option<TrackId>,
}
