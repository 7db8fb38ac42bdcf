//! The random baseline: every candidate gets a uniform score in `[0, 1)`, drawn from a ChaCha8
//! stream seeded by `(seed, clip id, window)`. Seeding by the window rather than by a running
//! stream makes a window's result independent of which other windows were scored and in what
//! order, so it is reproducible one window at a time (the API asks for single windows).
//!
//! Flag rule: after the scores, one more draw from the same stream decides whether it names
//! its top candidate at all ([`NAME_PROBABILITY`]), so its coverage and false-alarm rate are
//! those of a coin, comparable with every other method's, instead of "always flags".

use causeway_core::{Clip, WindowRef, WindowResult};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};

use super::{candidates, result};

/// The seed of [`random`], the evaluation table's random row.
pub const DEFAULT_SEED: u64 = 0;

/// The chance that the random baseline names its top candidate in a window.
pub const NAME_PROBABILITY: f32 = 0.5;

/// [`random_seeded`] with [`DEFAULT_SEED`].
pub fn random(clip: &Clip, window: WindowRef) -> WindowResult {
    random_seeded(clip, window, DEFAULT_SEED)
}

pub fn random_seeded(clip: &Clip, window: WindowRef, seed: u64) -> WindowResult {
    let mut rng = ChaCha8Rng::from_seed(stream_seed(seed, clip, window));
    let scores = candidates(clip, window)
        .into_iter()
        .map(|t| (t.id, rng.random::<f32>()))
        .collect();
    let names = rng.random::<f32>() < NAME_PROBABILITY;
    result(clip, window, scores, |_| names)
}

/// A stable digest (not `std`'s hasher, whose output may change between Rust releases).
fn stream_seed(seed: u64, clip: &Clip, window: WindowRef) -> [u8; 32] {
    let mut hash = Sha256::new();
    hash.update(b"causeway-baseline-random\0");
    hash.update(seed.to_le_bytes());
    hash.update(clip.id.as_str().as_bytes());
    hash.update([0]);
    hash.update(window.end_frame.to_le_bytes());
    hash.update(window.len.to_le_bytes());
    hash.finalize().into()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::test_clips::{ClipBuilder, parked, window};

    fn three_track_clip() -> Clip {
        ClipBuilder::new("random-1")
            .agent(parked(1, 10.0, 3.0))
            .agent(parked(2, 20.0, -3.0))
            .agent(parked(3, 30.0, 3.0))
            .build()
    }

    #[test]
    fn the_same_seed_gives_the_same_scores() {
        let clip = three_track_clip();
        assert_eq!(
            random_seeded(&clip, window(5), 7),
            random_seeded(&clip, window(5), 7)
        );
    }

    #[test]
    fn the_scores_change_with_the_seed_and_the_window() {
        let clip = three_track_clip();
        let base = random_seeded(&clip, window(5), 7);
        assert_ne!(base.scores, random_seeded(&clip, window(5), 8).scores);
        assert_ne!(base.scores, random_seeded(&clip, window(6), 7).scores);
        let mut other = clip.clone();
        other.id = causeway_core::ClipId::parse("random-2").expect("valid id");
        assert_ne!(base.scores, random_seeded(&other, window(5), 7).scores);
    }

    #[test]
    fn every_candidate_gets_a_unit_score_and_the_top_one_is_named_by_a_coin() {
        let clip = three_track_clip();
        let mut named = 0;
        for seed in 0..40 {
            let r = random_seeded(&clip, window(4), seed);
            assert_eq!(r.scores.len(), 3);
            assert!(
                r.scores
                    .iter()
                    .all(|s| (0.0..=1.0).contains(&s.p_go_removed))
            );
            let top = r
                .scores
                .iter()
                .max_by(|a, b| a.p_go_removed.total_cmp(&b.p_go_removed))
                .map(|s| s.track);
            assert!(r.predicted.is_none() || r.predicted == top);
            named += usize::from(r.predicted.is_some());
            assert_eq!(r.factual_p_go, None);
        }
        // A fair coin over 40 windows: far from never and from always.
        assert!((8..=32).contains(&named), "{named}");
    }

    #[test]
    fn over_many_seeds_each_track_is_sometimes_predicted() {
        let clip = three_track_clip();
        let mut seen = std::collections::BTreeSet::new();
        for seed in 0..120 {
            seen.extend(random_seeded(&clip, window(4), seed).predicted);
        }
        assert_eq!(seen.len(), 3, "{seen:?}");
    }
}
