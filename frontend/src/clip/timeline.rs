//! P(go) over the whole clip, synced to the player: the factual curve (black), one curve per
//! object with it removed (its track colour), the labelled window shaded, the 0.5 threshold
//! dashed, the current frame as a vertical line. Click anywhere to seek.
//!
//! Issue 25: a legend under the chart (black line, each object's colour, number and key, the
//! shaded window, the threshold); a tick per frame, numbered at a readable step; and a gap
//! wherever a curve has no score — a window that was not scored, or an object absent from a
//! window — never a straight line drawn across it ([`curve_path`]).

use std::collections::BTreeMap;

use causeway_core::TrackId;
use leptos::prelude::*;

use super::ClipState;

const W: f64 = 900.0;
const H: f64 = 120.0;
const LEFT: f64 = 30.0;
const RIGHT: f64 = 8.0;
const TOP: f64 = 8.0;
const BOTTOM: f64 = 18.0;

/// The 1-based frames whose ticks carry a number: the first, the multiples of a step that
/// gives at most about 16 numbers, and the last — leaving out a multiple that would crowd the
/// first or the last (closer than a step).
pub fn tick_labels(n: u32) -> Vec<u32> {
    if n == 0 {
        return Vec::new();
    }
    let step = n.div_ceil(16).max(1);
    let mut labels = vec![1];
    let near = |a: u32, b: u32| a.abs_diff(b) < step;
    for f in (step..n).step_by(step as usize) {
        if !near(f, 1) && !near(f, n) && f != 1 {
            labels.push(f);
        }
    }
    if n > 1 {
        labels.push(n);
    }
    labels
}

/// An SVG path through `points` (frame, P(go)), sorted by frame, that lifts the pen (a new
/// `M`) wherever the next point is not the next frame: a frame without a score is a gap.
pub fn curve_path(points: &[(u32, f32)], x: impl Fn(u32) -> f64, y: impl Fn(f64) -> f64) -> String {
    let mut d = String::new();
    let mut previous: Option<u32> = None;
    for &(f, p) in points {
        if !p.is_finite() {
            previous = None;
            continue;
        }
        let pen = if previous.is_some_and(|q| q + 1 == f) {
            "L"
        } else {
            "M"
        };
        d.push_str(&format!("{pen}{:.1},{:.1} ", x(f), y(p as f64)));
        // A zero-length segment after each pen-down: with round caps a lone point shows as a
        // dot instead of vanishing.
        if pen == "M" {
            d.push_str("l0,0 ");
        }
        previous = Some(f);
    }
    d
}

#[component]
pub fn Timeline(s: ClipState) -> impl IntoView {
    let (windows, n, threshold) = s.detail.with_value(|d| {
        (
            d.results
                .as_ref()
                .map(|r| r.windows.clone())
                .unwrap_or_default(),
            d.frames.len() as u32,
            s.threshold() as f64,
        )
    });
    let last = n.saturating_sub(1).max(1) as f64;
    let x = move |f: u32| LEFT + f as f64 / last * (W - LEFT - RIGHT);
    let y = |p: f64| TOP + (1.0 - p.clamp(0.0, 1.0)) * (H - TOP - BOTTOM);
    let mut sorted = windows.clone();
    sorted.sort_by_key(|w| w.window.end_frame);
    let factual_points: Vec<(u32, f32)> = sorted
        .iter()
        .map(|w| (w.window.end_frame, w.factual_p_go))
        .collect();
    let factual = curve_path(&factual_points, x, y);
    let mut per_track: BTreeMap<TrackId, Vec<(u32, f32)>> = BTreeMap::new();
    for w in &sorted {
        for sc in &w.scores {
            per_track
                .entry(sc.track)
                .or_default()
                .push((w.window.end_frame, sc.p_go_removed));
        }
    }
    let legend_tracks: Vec<TrackId> = per_track.keys().copied().collect();
    let curves = per_track
        .into_iter()
        .map(|(t, points)| {
            let d = curve_path(&points, x, y);
            let colour = s.colour(t);
            view! {
                <path d=d fill="none" stroke-linecap="round" stroke=colour stroke-width=move || if s.hover.get() == Some(t) { "3.5" } else { "1.6" } data-track=t.0>
                    <title>{format!("P(go) without {}", s.track_name(t))}</title>
                </path>
            }
        })
        .collect_view();
    let seek = move |ev: leptos::ev::MouseEvent| {
        use wasm_bindgen::JsCast;
        let Some(el) = ev
            .current_target()
            .and_then(|t| t.dyn_into::<web_sys::Element>().ok())
        else {
            return;
        };
        let rect = el.get_bounding_client_rect();
        if rect.width() <= 0.0 {
            return;
        }
        let vx = (ev.client_x() as f64 - rect.left()) / rect.width() * W;
        let f = ((vx - LEFT) / (W - LEFT - RIGHT) * last)
            .round()
            .clamp(0.0, last) as u32;
        s.playing.set(false);
        s.frame.set(f);
    };
    let empty = windows.is_empty();
    // A tick per frame; numbers at a step that keeps them apart.
    let labels = tick_labels(n);
    let ticks = (0..n)
        .map(|f| {
            let labelled = labels.contains(&(f + 1));
            view! {
                <line x1=x(f) x2=x(f) y1=H - BOTTOM y2=H - BOTTOM + if labelled { 4.0 } else { 2.0 } stroke="#444" vector-effect="non-scaling-stroke" />
                {labelled.then(|| view! { <text x=x(f) y=H - 4.0 class="tick" text-anchor="middle" data-testid="timeline-tick">{f + 1}</text> })}
            }
        })
        .collect_view();
    view! {
        <figure class="timeline-box">
            <figcaption>{move || if s.label.has_truth() {
                "The model's P(go) over the clip — black: no intervention; colours: each object removed; shaded: where the driver stops (label)"
            } else {
                "The model's P(go) over the clip — black: no intervention; colours: each object removed (no ground truth yet: nothing here is a fact about the drive)"
            }}</figcaption>
            <svg class="timeline" viewBox=format!("0 0 {W} {H}") preserveAspectRatio="none" data-testid="timeline" on:click=seek>
                // The window in effect (a reviewer's mark as it moves, else the data set's).
                {move || s.label.window().map(|b| view! { <rect x=x(b.start) y=TOP width=(x(b.end) - x(b.start)).max(2.0) height=H - TOP - BOTTOM fill="#000" fill-opacity="0.07" data-testid="timeline-window" /> })}
                {[0.0, 0.5, 1.0].into_iter().map(|t| view! { <text x=LEFT - 4.0 y=y(t) + 3.5 class="tick" text-anchor="end">{format!("{t}")}</text> }).collect_view()}
                <line x1=LEFT y1=y(threshold) x2=W - RIGHT y2=y(threshold) stroke="#777" stroke-dasharray="4 3" vector-effect="non-scaling-stroke" />
                <line x1=LEFT y1=y(0.0) x2=W - RIGHT y2=y(0.0) stroke="#444" vector-effect="non-scaling-stroke" />
                {curves}
                <path d=factual fill="none" stroke-linecap="round" stroke="#000" stroke-width="2.5" />
                <line x1=move || x(s.frame.get()) x2=move || x(s.frame.get()) y1=TOP y2=H - BOTTOM stroke="#D62728" stroke-width="2" data-testid="timeline-cursor" vector-effect="non-scaling-stroke" />
                {ticks}
            </svg>
            <div class="timeline-legend" data-testid="timeline-legend">
                <span class="legend-item"><span class="line-cue black"></span>"no intervention"</span>
                {legend_tracks.into_iter().map(|t| {
                    let key = s.key_of(t).map(|k| format!(" (key {k})")).unwrap_or_default();
                    view! { <span class="legend-item" data-testid="timeline-legend-track" data-track=t.0
                        on:mouseenter=move |_| s.hover.set(Some(t)) on:mouseleave=move |_| s.hover.set(None)>
                        <span class="line-cue" style:background=s.colour(t)></span>{format!("without {}{key}", s.track_name(t))}</span> }
                }).collect_view()}
                <span class="legend-item"><span class="line-cue dashed"></span>{format!("threshold {threshold}")}</span>
                <span class="legend-item"><span class="cue window"></span>"where the driver stops"</span>
                <span class="legend-item">"gaps: no score"</span>
            </div>
            {empty.then(|| view! { <p class="empty">"No windows scored for this model yet."</p> })}
        </figure>
    }
}

#[cfg(test)]
mod tests {
    use super::curve_path;

    #[test]
    fn tick_numbers_never_crowd_each_other() {
        assert_eq!(
            super::tick_labels(30),
            [1, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30]
        );
        assert_eq!(super::tick_labels(12), (1..=12).collect::<Vec<_>>());
        assert_eq!(super::tick_labels(1), [1]);
        let l = super::tick_labels(100);
        assert_eq!((l[0], l[1], *l.last().unwrap_or(&0)), (1, 14, 100));
        assert!(l.windows(2).all(|w| w[1] - w[0] >= 3), "{l:?}");
    }

    #[test]
    fn a_frame_without_a_score_is_a_gap_not_a_line_across() {
        let d = curve_path(
            &[(2, 0.5), (3, 0.5), (6, 0.2), (7, f32::NAN), (8, 0.1)],
            |f| f as f64,
            |p| p,
        );
        assert_eq!(d, "M2.0,0.5 l0,0 L3.0,0.5 M6.0,0.2 l0,0 M8.0,0.1 l0,0 ");
    }
}
