//! The paper's Fig. 5: one bar per object of the current window, its height P(go) with that
//! object removed; a solid black line at the factual P(go) ("Go (no intervention)"); a thin
//! dashed line at the 0.5 threshold; axis 0–1. With a what-if removal set active, the chart is
//! the same picture of the world without those objects: the line is P(go | set removed) and
//! each bar P(go | set and that object removed), all as the server computed them. An object
//! the method did not test (the pixel-attention baseline's causality test) keeps its slot,
//! drawn empty and named in a note: a missing number must never read as "no effect".
//!
//! Bars and boxes show the same objects on every frame (issue 25): the chart's slots are the
//! objects with a box in the shown frame — the window's numbers for those it scored, an empty
//! "no score" slot for those it did not (a frame before the first full window) — and objects
//! of the window that are not in the shown frame are named in a note, not drawn as bars
//! without boxes. The chart's width grows with its slots (the SVG's viewBox widens, so value
//! labels keep their room and never overlap), and the figure grows with the window.

use causeway_core::TrackId;
use leptos::prelude::*;

use super::{ClipState, WhatIf};
use crate::format::percent;

const W: f64 = 330.0;
const H: f64 = 252.0;
const LEFT: f64 = 44.0;
/// Room above the plot for its legend (the line's label and the threshold's), so that neither
/// label can land on a bar's value.
const TOP: f64 = 36.0;
const BOTTOM: f64 = 36.0;
/// The narrowest slot, in viewBox units: room for a value label ("0.10") and a gap.
const MIN_SLOT: f64 = 30.0;

fn y(p: f64) -> f64 {
    TOP + (1.0 - p.clamp(0.0, 1.0)) * (H - TOP - BOTTOM)
}

/// What one object's slot of the chart shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Slot {
    /// P(go) with this object removed (on top of the what-if set, if any).
    PGo(f32),
    /// The object is itself in the what-if removal set.
    Removed,
    /// The method did not test this object (the pixel-attention baseline's causality test
    /// removes only what its attention covers): no number exists, so none is drawn.
    Untested,
    /// The object is in the shown frame but not in the window the numbers are of (a frame
    /// before the first full window): it has no score yet.
    NotInWindow,
}

/// A slot: the object, and what the chart shows for it.
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    pub track: TrackId,
    pub slot: Slot,
}

/// What the chart shows now: one slot per object of the window (in [`ClipState::objects`]'s
/// order, which the number keys share), the line, and whether the numbers are still coming.
pub fn chart_numbers(s: ClipState) -> Option<(Vec<Bar>, f32, bool)> {
    let (bars, line, pending) = window_numbers(s)?;
    let in_frame = frame_objects(s);
    let mut shown: Vec<Bar> = bars
        .into_iter()
        .filter(|b| in_frame.contains(&b.track))
        .collect();
    for t in in_frame {
        if !shown.iter().any(|b| b.track == t) {
            shown.push(Bar {
                track: t,
                slot: Slot::NotInWindow,
            });
        }
    }
    Some((shown, line, pending))
}

/// The objects with a box in the shown frame, in the clip's track-list order.
fn frame_objects(s: ClipState) -> Vec<TrackId> {
    let f = s.frame.get();
    s.detail.with_value(|d| {
        d.tracks
            .iter()
            .filter(|t| t.boxes.iter().any(|b| b.frame == f))
            .map(|t| t.id)
            .collect()
    })
}

/// The window's objects that are not in the shown frame (named under the chart).
fn window_objects_elsewhere(s: ClipState) -> Vec<TrackId> {
    let in_frame = frame_objects(s);
    s.objects()
        .into_iter()
        .filter(|t| !in_frame.contains(t))
        .collect()
}

/// The slots of the window's own objects (every panel's order).
fn window_numbers(s: ClipState) -> Option<(Vec<Bar>, f32, bool)> {
    let window = s.window.get()?;
    let objects = s.objects();
    let removed = s.removed.get();
    // The stored single removals: what the chart shows with nothing removed, and meanwhile.
    let stored_bars = || {
        objects
            .iter()
            .map(|&track| Bar {
                track,
                slot: window
                    .scores
                    .iter()
                    .find(|sc| sc.track == track)
                    .map_or(Slot::Untested, |sc| Slot::PGo(sc.p_go_removed)),
            })
            .collect()
    };
    if removed.is_empty() {
        return Some((stored_bars(), window.factual_p_go, false));
    }
    match s.whatif.get() {
        WhatIf::Ready(r) if r.removed == removed && r.window_end == window.window.end_frame => {
            let bars = objects
                .iter()
                .map(|&track| Bar {
                    track,
                    slot: if removed.contains(&track) {
                        Slot::Removed
                    } else {
                        r.bars
                            .iter()
                            .find(|(t, _)| *t == track)
                            .map_or(Slot::Untested, |(_, p)| Slot::PGo(*p))
                    },
                })
                .collect();
            Some((bars, r.base.p_go, false))
        }
        _ => Some((stored_bars(), window.factual_p_go, true)),
    }
}

#[component]
pub fn RiskChart(s: ClipState) -> impl IntoView {
    let threshold = s.threshold() as f64;
    let body = move || {
        let Some((bars, line, pending)) = chart_numbers(s) else {
            return view! { <p class="empty">"No results for this model yet — computing…"</p> }
                .into_any();
        };
        let removed = s.removed.get();
        let n = bars.len().max(1) as f64;
        // At least MIN_SLOT units per slot: a wider chart, not narrower slots, for many objects.
        let w_total = W.max(LEFT + 12.0 + n * MIN_SLOT);
        let slot = (w_total - LEFT - 8.0) / n;
        let bw = (slot * 0.7).min(46.0);
        let hover = s.hover.get();
        let line_label = if removed.is_empty() {
            "Go (no intervention)".to_owned()
        } else {
            format!(
                "Go (without {})",
                removed
                    .iter()
                    .map(|t| t.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let bars_view = bars
            .into_iter()
            .enumerate()
            .map(|(i, b)| {
                let stroke = s.colour(b.track);
                let x = LEFT + 4.0 + i as f64 * slot + (slot - bw) / 2.0;
                let colour = s.colour(b.track);
                let track = b.track;
                let name = s.track_name(track);
                let tick = s.track_number(track);
                let hovered = hover == Some(track);
                // The object's one key for the whole clip (not its place in this chart).
                let key = s.key_of(track).map(String::from).unwrap_or_default();
                match b.slot {
                    Slot::PGo(p) => {
                        let top = y(p as f64);
                        view! {
                            <g class="bar" class:hover=hovered data-testid="risk-bar" data-track=track.0 data-p-go=format!("{p:.6}")
                                on:mouseenter=move |_| s.hover.set(Some(track)) on:mouseleave=move |_| s.hover.set(None)>
                                <title>{format!("{name}: P(go) {} with it removed", percent(p as f64))}</title>
                                <rect x=x y=top width=bw height=(y(0.0) - top).max(0.5) fill=colour stroke=if hovered { "#000".to_owned() } else { "none".to_owned() } stroke-width="2" />
                                <text x=x + bw / 2.0 y=top - 3.0 class="value" text-anchor="middle">{bar_value(p, slot)}</text>
                                <text x=x + bw / 2.0 y=H - BOTTOM + 13.0 class="tick" text-anchor="middle">{tick.clone()}</text>
                                <text x=x + bw / 2.0 y=H - BOTTOM + 25.0 class="key" text-anchor="middle">{key}</text>
                            </g>
                        }
                        .into_any()
                    }
                    Slot::Untested => view! {
                        <g class="bar off" data-testid="untested-slot" data-track=track.0
                            on:mouseenter=move |_| s.hover.set(Some(track)) on:mouseleave=move |_| s.hover.set(None)>
                            <title>{format!("{name}: not tested — this method removes only the objects its attention covers")}</title>
                            <rect x=x y=y(1.0) width=bw height=y(0.0) - y(1.0) fill="none" stroke=colour stroke-dasharray="1 3" />
                            <text x=x + bw / 2.0 y=y(0.75) class="tick" text-anchor="middle" transform=format!("rotate(-90 {} {})", x + bw / 2.0, y(0.75))>"not tested"</text>
                            <text x=x + bw / 2.0 y=H - BOTTOM + 13.0 class="tick" text-anchor="middle">{tick.clone()}</text>
                            <text x=x + bw / 2.0 y=H - BOTTOM + 25.0 class="key" text-anchor="middle">{key}</text>
                        </g>
                    }
                    .into_any(),
                    Slot::NotInWindow => view! {
                        <g class="bar off" data-testid="unscored-slot" data-track=track.0
                            on:mouseenter=move |_| s.hover.set(Some(track)) on:mouseleave=move |_| s.hover.set(None)>
                            <title>{format!("{name}: no score — the window the chart shows does not end at this frame")}</title>
                            <rect x=x y=y(1.0) width=bw height=y(0.0) - y(1.0) fill="none" stroke=stroke stroke-dasharray="1 3" />
                            <text x=x + bw / 2.0 y=y(0.75) class="tick" text-anchor="middle" transform=format!("rotate(-90 {} {})", x + bw / 2.0, y(0.75))>"no score yet"</text>
                            <text x=x + bw / 2.0 y=H - BOTTOM + 13.0 class="tick" text-anchor="middle">{tick.clone()}</text>
                            <text x=x + bw / 2.0 y=H - BOTTOM + 25.0 class="key" text-anchor="middle">{key}</text>
                        </g>
                    }
                    .into_any(),
                    Slot::Removed => view! {
                        <g class="bar off" data-testid="risk-bar" data-track=track.0 data-removed="true"
                            on:mouseenter=move |_| s.hover.set(Some(track)) on:mouseleave=move |_| s.hover.set(None)>
                            <title>{format!("{name}: removed in this what-if")}</title>
                            <rect x=x y=y(1.0) width=bw height=y(0.0) - y(1.0) fill="none" stroke=colour stroke-dasharray="3 3" />
                            <text x=x + bw / 2.0 y=y(0.5) class="tick" text-anchor="middle">"off"</text>
                            <text x=x + bw / 2.0 y=H - BOTTOM + 13.0 class="tick" text-anchor="middle">{tick.clone()}</text>
                        </g>
                    }
                    .into_any(),
                }
            })
            .collect_view();
        let ly = y(line as f64);
        view! {
            <svg class="risk-chart" class:pending=pending viewBox=format!("0 0 {w_total} {H}") style:max-width=format!("{}px", (w_total * 1.6).round()) data-testid="risk-chart">
                {[0.0, 0.25, 0.5, 0.75, 1.0].into_iter().map(|t| view! {
                    <line x1=LEFT - 3.0 y1=y(t) x2=LEFT y2=y(t) stroke="#444" />
                    <text x=LEFT - 5.0 y=y(t) + 3.5 class="tick" text-anchor="end">{format!("{t}")}</text>
                }).collect_view()}
                <line x1=LEFT y1=y(0.0) x2=LEFT y2=y(1.0) stroke="#444" />
                <line x1=LEFT y1=y(0.0) x2=w_total - 4.0 y2=y(0.0) stroke="#444" />
                <text x="8" y=y(0.5) class="axis" text-anchor="middle" transform=format!("rotate(-90 8 {})", y(0.5))>"P(go | object removed)"</text>
                {bars_view}
                <line x1=LEFT y1=y(threshold) x2=w_total - 4.0 y2=y(threshold) stroke="#555" stroke-width="1" stroke-dasharray="4 3" />
                <line x1=LEFT y1=ly x2=w_total - 4.0 y2=ly stroke="#000" stroke-width="2.5" data-testid="go-line" data-p-go=format!("{line:.6}") />
                // The legend: what the black line is (and its value), and the dashed one.
                <line x1=LEFT y1="9" x2=LEFT + 16.0 y2="9" stroke="#000" stroke-width="2.5" />
                <text x=LEFT + 20.0 y="13" class="go-label">{format!("{line_label}: {}", percent(line as f64))}</text>
                <line x1=LEFT y1="23" x2=LEFT + 16.0 y2="23" stroke="#555" stroke-width="1" stroke-dasharray="4 3" />
                <text x=LEFT + 20.0 y="26" class="tick">{format!("threshold {threshold}: above it, the driver goes")}</text>
                <text x=(w_total + LEFT) / 2.0 y=H - 1.0 class="axis" text-anchor="middle">"object (track number; key)"</text>
            </svg>
        }
        .into_any()
    };
    let caption = move || {
        s.window.get().map(|w| {
            let start = w.window.start_frame();
            format!(
                "window: frames {}–{} (T = {})",
                start + 1,
                w.window.end_frame + 1,
                w.window.len
            )
        })
    };
    // Named in words too, so that an empty slot never reads as "no effect".
    let untested = move || {
        let (bars, _, _) = chart_numbers(s)?;
        let missing: Vec<TrackId> = bars
            .iter()
            .filter(|b| b.slot == Slot::Untested)
            .map(|b| b.track)
            .collect();
        crate::caption::untested_note(&missing)
            .map(|note| view! { <p class="note" data-testid="untested">{note}</p> })
    };
    // The window's objects that are not in this frame: named, never drawn as bars whose boxes
    // are missing.
    let elsewhere = move || {
        let gone = window_objects_elsewhere(s);
        (!gone.is_empty()).then(|| {
            let names: Vec<String> = gone.iter().map(|t| s.track_name(*t)).collect();
            view! { <p class="note" data-testid="window-elsewhere">{format!("Not in this frame, so not drawn: {} (scored in the window).", names.join(", "))}</p> }
        })
    };
    view! {
        <figure class="chart-box">
            <figcaption>
                {move || if s.label.has_truth() { "Which removal lets the driver go?" } else { "The model: which removal lets it go?" }}
                <span class="meta">{caption}</span>
            </figcaption>
            {body}
            {untested}
            {elsewhere}
        </figure>
    }
}

/// A bar's P(go) as printed above it: two decimals, without the leading zero when the slots
/// are too narrow for four characters side by side (".10", as statistics tables write it).
fn bar_value(p: f32, slot: f64) -> String {
    let full = format!("{p:.2}");
    if slot < 28.0 {
        full.trim_start_matches('0').to_owned()
    } else {
        full
    }
}

#[cfg(test)]
mod tests {
    use super::bar_value;

    #[test]
    fn a_bar_value_drops_its_leading_zero_only_when_the_slots_are_narrow() {
        assert_eq!(bar_value(0.104, 40.0), "0.10");
        assert_eq!(bar_value(0.104, 24.0), ".10");
        assert_eq!(bar_value(1.0, 24.0), "1.00");
        assert_eq!(bar_value(0.0, 24.0), ".00");
    }
}
