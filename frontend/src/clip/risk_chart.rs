//! The paper's Fig. 5: one bar per object of the current window, its height P(go) with that
//! object removed; a solid black line at the factual P(go) ("Go (no intervention)"); a thin
//! dashed line at the 0.5 threshold; axis 0–1. With a what-if removal set active, the chart is
//! the same picture of the world without those objects: the line is P(go | set removed) and
//! each bar P(go | set and that object removed), all as the server computed them.

use causeway_core::TrackId;
use leptos::prelude::*;

use super::{ClipState, WhatIf};
use crate::format::percent;

const W: f64 = 330.0;
const H: f64 = 230.0;
const LEFT: f64 = 44.0;
const TOP: f64 = 14.0;
const BOTTOM: f64 = 36.0;

fn y(p: f64) -> f64 {
    TOP + (1.0 - p.clamp(0.0, 1.0)) * (H - TOP - BOTTOM)
}

/// A bar: the object, and its P(go) (`None` when it is itself removed).
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    pub track: TrackId,
    pub p_go: Option<f32>,
}

/// What the chart shows now: its bars, the line, and whether the numbers are still coming.
pub fn chart_numbers(s: ClipState) -> Option<(Vec<Bar>, f32, bool)> {
    let window = s.window.get()?;
    let removed = s.removed.get();
    // The stored single removals: what the chart shows with nothing removed, and meanwhile.
    let stored_bars = || {
        window
            .scores
            .iter()
            .map(|sc| Bar {
                track: sc.track,
                p_go: Some(sc.p_go_removed),
            })
            .collect()
    };
    if removed.is_empty() {
        return Some((stored_bars(), window.factual_p_go, false));
    }
    match s.whatif.get() {
        WhatIf::Ready(r) if r.removed == removed && r.window_end == window.window.end_frame => {
            let bars = window
                .scores
                .iter()
                .map(|sc| Bar {
                    track: sc.track,
                    p_go: (!removed.contains(&sc.track))
                        .then(|| r.bars.iter().find(|(t, _)| *t == sc.track).map(|(_, p)| *p))
                        .flatten(),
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
        let slot = (W - LEFT - 8.0) / n;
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
                let x = LEFT + 4.0 + i as f64 * slot + (slot - bw) / 2.0;
                let colour = s.colour(b.track);
                let track = b.track;
                let name = s.track_name(track);
                let hovered = hover == Some(track);
                let key = if i < 9 { format!("{}", i + 1) } else { String::new() };
                match b.p_go {
                    Some(p) => {
                        let top = y(p as f64);
                        view! {
                            <g class="bar" class:hover=hovered data-testid="risk-bar" data-track=track.0 data-p-go=format!("{p:.6}")
                                on:mouseenter=move |_| s.hover.set(Some(track)) on:mouseleave=move |_| s.hover.set(None)>
                                <title>{format!("{name}: P(go) {} with it removed", percent(p as f64))}</title>
                                <rect x=x y=top width=bw height=(y(0.0) - top).max(0.5) fill=colour stroke=if hovered { "#000" } else { "none" } stroke-width="2" />
                                <text x=x + bw / 2.0 y=top - 3.0 class="value" text-anchor="middle">{format!("{:.2}", p)}</text>
                                <text x=x + bw / 2.0 y=H - BOTTOM + 13.0 class="tick" text-anchor="middle">{track.0}</text>
                                <text x=x + bw / 2.0 y=H - BOTTOM + 25.0 class="key" text-anchor="middle">{key}</text>
                            </g>
                        }
                        .into_any()
                    }
                    None => view! {
                        <g class="bar off" data-testid="risk-bar" data-track=track.0 data-removed="true"
                            on:mouseenter=move |_| s.hover.set(Some(track)) on:mouseleave=move |_| s.hover.set(None)>
                            <title>{format!("{name}: removed in this what-if")}</title>
                            <rect x=x y=y(1.0) width=bw height=y(0.0) - y(1.0) fill="none" stroke=colour stroke-dasharray="3 3" />
                            <text x=x + bw / 2.0 y=y(0.5) class="tick" text-anchor="middle">"off"</text>
                            <text x=x + bw / 2.0 y=H - BOTTOM + 13.0 class="tick" text-anchor="middle">{track.0}</text>
                        </g>
                    }
                    .into_any(),
                }
            })
            .collect_view();
        let ly = y(line as f64);
        view! {
            <svg class="risk-chart" class:pending=pending viewBox=format!("0 0 {W} {H}") data-testid="risk-chart">
                {[0.0, 0.25, 0.5, 0.75, 1.0].into_iter().map(|t| view! {
                    <line x1=LEFT - 3.0 y1=y(t) x2=LEFT y2=y(t) stroke="#444" />
                    <text x=LEFT - 5.0 y=y(t) + 3.5 class="tick" text-anchor="end">{format!("{t}")}</text>
                }).collect_view()}
                <line x1=LEFT y1=y(0.0) x2=LEFT y2=y(1.0) stroke="#444" />
                <line x1=LEFT y1=y(0.0) x2=W - 4.0 y2=y(0.0) stroke="#444" />
                <text x="8" y=y(0.5) class="axis" text-anchor="middle" transform=format!("rotate(-90 8 {})", y(0.5))>"P(go | object removed)"</text>
                {bars_view}
                <line x1=LEFT y1=y(threshold) x2=W - 4.0 y2=y(threshold) stroke="#555" stroke-width="1" stroke-dasharray="4 3" />
                <text x=W - 6.0 y=y(threshold) - 3.0 class="tick" text-anchor="end">{format!("threshold {threshold}")}</text>
                <line x1=LEFT y1=ly x2=W - 4.0 y2=ly stroke="#000" stroke-width="2.5" data-testid="go-line" data-p-go=format!("{line:.6}") />
                <text x=LEFT + 4.0 y=if ly < TOP + 12.0 { ly + 12.0 } else { ly - 4.0 } class="go-label">{format!("{line_label}: {}", percent(line as f64))}</text>
                <text x=(W + LEFT) / 2.0 y=H - 1.0 class="axis" text-anchor="middle">"object (track number; key)"</text>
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
    // Objects of the window's last frame without a score (only the pixel-attention baseline
    // leaves some untested; the attention selector's weights cover every object).
    let untested = move || {
        let w = s.window.get()?;
        let end = w.window.end_frame;
        let missing: Vec<TrackId> = s.detail.with_value(|d| {
            d.tracks
                .iter()
                .filter(|t| t.boxes.iter().any(|b| b.frame == end))
                .map(|t| t.id)
                .filter(|id| !w.scores.iter().any(|sc| sc.track == *id))
                .collect()
        });
        crate::caption::untested_note(&missing)
            .map(|note| view! { <p class="note" data-testid="untested">{note}</p> })
    };
    view! {
        <figure class="chart-box">
            <figcaption>"Which removal lets the driver go?"<span class="meta">{caption}</span></figcaption>
            {body}
            {untested}
        </figure>
    }
}
