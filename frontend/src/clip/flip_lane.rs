//! The flip lane under the scrubber (issue 26 item 4): one thin lane per object with the
//! model's ΔP(go) for it over the clip — P(go | object removed) − factual P(go), from the same
//! stored per-window numbers the timeline draws — and a mark at every frame where removing
//! the object flips the model's go / stop ([`causeway_core::flips`] defines "flips").
//!
//! Why it is shaped so: the lane sits under the scrubber and uses its geometry
//! ([`super::player::scrub_left`]), so a mark lines up with the thumb at that frame. Each
//! frame is a cell: a bar up from the lane's middle when removing the object raises the
//! model's P(go), down when it lowers it, its height |ΔP(go)|, in the object's own colour
//! (the box's, the bar's and the timeline curve's). A flip is a full-height outlined mark
//! with `data-frame` (1-based, as on screen) and `data-track`. `N` / `Shift+N` jump between
//! the flip frames of any object ([`flip_frames_of`]). Everything is worded as the model's:
//! a flip says what the model would decide, never what the driver did.

use std::collections::BTreeMap;

use causeway_core::TrackId;
use causeway_core::flips::{Flip, clip_flips, flip_frames};
use causeway_core::keymap::{Action, key_label};
use leptos::prelude::*;

use super::ClipState;
use super::player::{scrub_left, scrub_width};

/// The flip frames (0-based) of the clip's results, any object, ascending.
pub fn flip_frames_of(s: ClipState) -> Vec<u32> {
    s.detail.with_value(|d| {
        d.results
            .as_ref()
            .map(|r| flip_frames(&clip_flips(r)))
            .unwrap_or_default()
    })
}

/// One window of one object's lane: (end frame, factual P(go), P(go | object removed)).
type LaneCell = (u32, f32, f32);

/// Each scored object's ΔP(go) per window end frame, in track-list order.
fn deltas(s: ClipState) -> Vec<(TrackId, Vec<LaneCell>)> {
    s.detail.with_value(|d| {
        let Some(r) = d.results.as_ref().filter(|r| !r.attention) else {
            return Vec::new();
        };
        let mut by_track: BTreeMap<TrackId, Vec<LaneCell>> = BTreeMap::new();
        for w in &r.windows {
            for sc in &w.scores {
                if sc.p_go_removed.is_finite() && w.factual_p_go.is_finite() {
                    by_track.entry(sc.track).or_default().push((
                        w.window.end_frame,
                        w.factual_p_go,
                        sc.p_go_removed,
                    ));
                }
            }
        }
        d.tracks
            .iter()
            .filter_map(|t| by_track.remove(&t.id).map(|v| (t.id, v)))
            .collect()
    })
}

fn direction(f: &Flip) -> &'static str {
    if f.to_go() {
        "stop → go"
    } else {
        "go → stop"
    }
}

#[component]
pub fn FlipLane(s: ClipState, n: u32) -> impl IntoView {
    let attention = s
        .detail
        .with_value(|d| d.results.as_ref().map(|r| r.attention));
    let flips: Vec<Flip> = s
        .detail
        .with_value(|d| d.results.as_ref().map(clip_flips).unwrap_or_default());
    let lanes = deltas(s);
    if attention == Some(true) {
        return view! {
            <p class="flip-note meta" data-testid="flip-lane-none">"No flip lane: this model's scores are attention weights, not P(go) with an object removed."</p>
        }
        .into_any();
    }
    if lanes.is_empty() {
        return ().into_any();
    }
    let count = flip_frames(&flips).len();
    // Objects whose removal never flips the decision keep their lanes, folded away by default:
    // thirteen lanes would push the player's controls and the timeline below the fold.
    let show_all = RwSignal::new(false);
    let quiet = lanes
        .iter()
        .filter(|(t, _)| !flips.iter().any(|f| f.track == *t))
        .count();
    let rows = lanes
        .into_iter()
        .map(|(track, cells)| {
            let flipping = flips.iter().any(|f| f.track == track);
            let colour = s.colour(track);
            let name = s.track_name(track);
            let number = s.track_number(track);
            let bars = cells
                .iter()
                .map(|&(frame, factual, removed)| {
                    let delta = removed - factual;
                    let height = format!("{:.1}%", (delta.abs().min(1.0) * 50.0).max(2.0));
                    let up = delta >= 0.0;
                    let title = format!(
                        "frame {}: the model's P(go) {:.2}, without {name} {:.2} (ΔP(go) {:+.2})",
                        frame + 1,
                        factual,
                        removed,
                        delta
                    );
                    view! {
                        <span class="flip-cell" style:left=scrub_left(frame as f64 - 0.5, n) style:width=scrub_width(1.0, n) title=title>
                            <span class="flip-bar" class:up=up class:down=!up style:height=height style:background=colour.clone()></span>
                        </span>
                    }
                })
                .collect_view();
            let marks = flips
                .iter()
                .filter(|f| f.track == track)
                .map(|f| {
                    let title = format!(
                        "frame {}: removing {name} flips the model from {} (P(go) {:.2} → {:.2})",
                        f.frame + 1,
                        direction(f),
                        f.factual_p_go,
                        f.p_go_removed
                    );
                    let frame = f.frame;
                    view! {
                        <span class="flip-mark" data-testid="flip-mark" data-frame=f.frame + 1 data-track=track.0
                            class:to-go=f.to_go() style:left=scrub_left(f.frame as f64, n) style:border-color=colour.clone() title=title
                            on:click=move |_| { s.playing.set(false); s.frame.set(frame); }></span>
                    }
                })
                .collect_view();
            view! {
                <div class="flip-lane" data-testid="flip-lane" data-track=track.0
                    style:display=move || if flipping || show_all.get() { "" } else { "none" }
                    class:hover=move || s.hover.get() == Some(track)
                    on:mouseenter=move |_| s.hover.set(Some(track)) on:mouseleave=move |_| s.hover.set(None)
                    title=format!("{name}: the model's ΔP(go) with it removed")>
                    <span class="flip-mid"></span>
                    {bars}
                    {marks}
                    <span class="flip-num" style:color=colour.clone()>{number}</span>
                </div>
            }
        })
        .collect_view();
    let keys = move || {
        let map = crate::settings::keymap_tracked();
        map.keys(Action::NextFlip)
            .first()
            .map(|k| {
                let k = key_label(k);
                format!("{k} / Shift+{k}: next / previous flip of any object")
            })
            .unwrap_or_else(|| "no key for the next flip (Settings)".into())
    };
    view! {
        <div class="flip-lanes" data-testid="flip-lanes" data-flips=count>
            {rows}
        </div>
        <p class="flip-legend meta" data-testid="flip-legend">
            "Lanes: the model's ΔP(go) without each object (up: more go). "
            <span class="flip-key"></span>
            {if count == 0 {
                " no frame where one removal flips the model's go / stop".to_owned()
            } else {
                format!(" {count} frame{} where one removal flips the model's go / stop · ", if count == 1 { "" } else { "s" })
            }}
            {move || (count > 0).then(keys)}
            {(quiet > 0).then(|| view! {
                " · "
                <button class="linkish" data-testid="flip-lanes-all" on:click=move |_| show_all.update(|a| *a = !*a)>
                    {move || if show_all.get() { format!("hide the {quiet} without a flip") } else { format!("show the {quiet} without a flip") }}
                </button>
            })}
        </p>
    }
    .into_any()
}
