//! Benchmark v3's crossing vehicle, round 2 (the leaks measured in
//! `models/results/v3/notes.md`): in the clips where one of two cars waiting at the right-hand
//! corner signals, the ego's camera must see *both* corner cars in the scored windows, and
//! neither may move there — otherwise "the corner car that is visible" or "the corner car that
//! moves" names the cause without looking at the signal.
//!
//! Scored windows are the evaluation's sample rule (`causeway_core::metrics::
//! is_ground_truth_sample`): the last frame is a labelled `stop` and the cause has a box in it.
//! Clips are labelled without painting pixels ([`label_clip`]), on seeds no other test uses.

mod common;

use std::f64::consts::FRAC_PI_2;

use causeway_core::inference::WindowRef;
use causeway_core::metrics::is_ground_truth_sample;
use causeway_core::{Clip, Scenario};
use causeway_sim::agents::{Agent, Reaction};
use causeway_sim::clip::{Accepted, label_clip};
use causeway_sim::{Generation, SimConfig};

const SEED: u64 = 3_311;
const CLIPS: usize = 24;
/// The share of scored windows in which both corner cars must have a box. Round 1 (cars side
/// by side at the line) had both boxed in 26–38 % of the windows with a standing cause
/// (notes.md: 33 of 125 val, 35 of 91 test). Staggered (the kerb-side car crept forward) both
/// are boxed in 98.3 % here (345 of 351 windows): one hides the other only while the ego is
/// still far (the rays to both nearly coincide) or when a car from the left passes in front.
/// 90 % leaves room for those on other seeds and fails the old layout by a wide margin.
const BOTH_BOXED_MIN: f64 = 0.90;

fn v3() -> SimConfig {
    SimConfig {
        generation: Generation::V3,
        ..common::small_config()
    }
}

/// The signalling car and the other car waiting at the same corner, as agent indices.
fn corner_pair(acc: &Accepted) -> Option<(usize, usize)> {
    let agents = &acc.spec.agents;
    let signaller = agents.iter().position(|a| {
        a.kind.is_vehicle()
            && a.turn_signal
            && matches!(a.reaction, Reaction::CrossWhenEgoStops { .. })
    })?;
    let s0 = agents[signaller].trajectory.at(0);
    let waiting_at_corner = |a: &Agent| {
        let p = a.trajectory.at(0);
        a.kind.is_vehicle()
            && (p.heading - FRAC_PI_2).abs() < 0.1
            && (p.x - s0.x).abs() < 4.0
            && (p.y - s0.y).abs() < 9.0
            && a.trajectory.poses.iter().all(|q| q.speed == 0.0)
    };
    let twin = agents
        .iter()
        .enumerate()
        .position(|(k, a)| k != signaller && waiting_at_corner(a))?;
    Some((signaller, twin))
}

fn scored_windows(clip: &Clip) -> Vec<u32> {
    (2..clip.frames.len() as u32)
        .filter(|&end| {
            is_ground_truth_sample(
                clip,
                WindowRef {
                    end_frame: end,
                    len: 3,
                },
            )
        })
        .collect()
}

#[test]
fn in_benchmark_v3_both_cars_waiting_at_the_corner_are_seen_and_stand_still_in_the_scored_windows()
{
    let cfg = v3();
    let (mut windows, mut both_boxed, mut signalling_clips) = (0usize, 0usize, 0usize);
    for i in 0..CLIPS {
        let (clip, acc, _) =
            label_clip(&cfg, SEED, i, Scenario::CrossingVehicle).expect("clip simulates");
        let Some((signaller, twin)) = corner_pair(&acc) else {
            continue;
        };
        signalling_clips += 1;
        assert_eq!(
            clip.risk_objects,
            vec![acc.spec.agents[signaller].id],
            "clip {i}: the signalling car is the cause"
        );
        let boxed = |agent: usize, frame: u32| {
            clip.tracks
                .iter()
                .find(|t| t.id == acc.spec.agents[agent].id)
                .is_some_and(|t| t.box_at(frame).is_some())
        };
        for end in scored_windows(&clip) {
            windows += 1;
            if boxed(signaller, end) && boxed(twin, end) {
                both_boxed += 1;
            }
            // Neither car moves in any frame of a scored window.
            for f in end - 2..=end {
                let step = acc.frame_steps[f as usize];
                for (who, k) in [("signaller", signaller), ("twin", twin)] {
                    let speed = acc.spec.agents[k].trajectory.at(step).speed;
                    assert!(
                        speed == 0.0,
                        "clip {i}, frame {f}: the {who} moves at {speed:.2} m/s in a scored window"
                    );
                }
            }
        }
    }
    let share = both_boxed as f64 / windows.max(1) as f64;
    println!(
        "{signalling_clips} signalling clips of {CLIPS}, {windows} scored windows, both corner cars boxed in {both_boxed} ({:.1} %)",
        100.0 * share
    );
    assert!(
        signalling_clips >= CLIPS / 2,
        "only {signalling_clips} signalling clips"
    );
    assert!(
        windows >= 5 * signalling_clips,
        "only {windows} scored windows"
    );
    assert!(
        share >= BOTH_BOXED_MIN,
        "both corner cars boxed in {:.1} % of scored windows (bar {:.0} %)",
        100.0 * share,
        100.0 * BOTH_BOXED_MIN
    );
}
