//! The frame player: every frame fetched when the clip opens (never one at a time), boxes in
//! SVG over the frame, and a scrubber that shows the labelled window.
//!
//! Colours: each track its own Okabe–Ito colour with its number printed on the box; the
//! ground-truth risk object gets a red *solid* outline and a "GT" tag, the model's answer a
//! green *dashed* outline and a "pred" tag (the paper's Fig. 3, plus a cue that is not colour).

use causeway_core::TrackId;
use leptos::prelude::*;

use super::ClipState;
use crate::format::{GT_RED, PRED_GREEN};

#[component]
pub fn FramePlayer(s: ClipState) -> impl IntoView {
    let (w, h, fps, frames) = s
        .detail
        .with_value(|d| (d.image_width, d.image_height, d.fps, d.frames.clone()));
    let n = frames.len() as u32;
    // Playback: one interval while playing, rebuilt when the speed changes.
    let timer = StoredValue::new(None::<IntervalHandle>);
    Effect::new(move |_| {
        let playing = s.playing.get();
        let speed = s.speed.get();
        if let Some(t) = timer.get_value() {
            t.clear();
        }
        timer.set_value(None);
        if playing {
            if s.frame.get_untracked() + 1 >= n {
                s.frame.set(0);
            }
            let ms = (1000.0 / (fps.max(1.0) * speed)).max(16.0) as u64;
            let handle = set_interval_with_handle(
                move || {
                    let f = s.frame.get_untracked();
                    if f + 1 >= n {
                        s.playing.set(false);
                    } else {
                        s.frame.set(f + 1);
                    }
                },
                std::time::Duration::from_millis(ms),
            )
            .ok();
            timer.set_value(handle);
        }
    });
    on_cleanup(move || {
        if let Some(t) = timer.get_value() {
            t.clear();
        }
    });
    let images = frames
        .iter()
        .map(|f| {
            let index = f.index;
            view! {
                <img
                    src=f.url.clone()
                    alt=format!("frame {}", index + 1)
                    class:shown=move || s.frame.get() == index
                    on:load=move |_| s.loaded.update(|l| *l += 1)
                />
            }
        })
        .collect_view();
    let hovered = move || {
        s.hover.get().map(|t| {
            let state = if s.removed.with(|r| r.contains(&t)) {
                " (removed in the what-if)"
            } else {
                ""
            };
            format!("{}{state}", s.track_name(t))
        })
    };
    view! {
        <div class="player" data-testid="player">
            <div class="stage" style:aspect-ratio=format!("{w} / {h}")>
                {images}
                <svg class="boxes" viewBox=format!("0 0 {w} {h}") preserveAspectRatio="none">
                    <Boxes s=s />
                </svg>
                <Show when=move || { s.loaded.get() < n }>
                    <span class="buffering">{move || format!("loading frames {} / {n}", s.loaded.get())}</span>
                </Show>
            </div>
            <Controls s=s n=n />
            <div class="under-player">
                <span class="legend-item"><span class="cue gt"></span>"GT: risk object (label)"</span>
                <span class="legend-item"><span class="cue pred"></span>"pred: model's answer"</span>
                <span class="hovered">{move || hovered().unwrap_or_else(|| if s.can_review { "click a box: risk object · shift-click: add".into() } else { "hover a box to name it".into() })}</span>
            </div>
        </div>
    }
}

#[component]
fn Boxes(s: ClipState) -> impl IntoView {
    move || {
        let f = s.frame.get();
        let gt = s.label.state.with(|l| l.risk_objects.clone());
        let pred = s
            .window
            .with(|w| w.as_ref().and_then(|w| w.abstaining_risk_object));
        let removed = s.removed.get();
        let hover = s.hover.get();
        // Tags and strokes in units of the image, sized to read as ~11 px at the usual width.
        let k = s.detail.with_value(|d| d.image_width as f32 / 600.0);
        let tracks: Vec<(TrackId, [f32; 4])> = s.detail.with_value(|d| {
            d.tracks
                .iter()
                .filter_map(|t| {
                    t.boxes
                        .iter()
                        .find(|b| b.frame == f)
                        .map(|b| (t.id, b.bbox))
                })
                .collect()
        });
        tracks
            .into_iter()
            .map(|(id, [x1, y1, x2, y2])| {
                let colour = s.colour(id);
                let is_gt = gt.contains(&id);
                let is_pred = pred == Some(id);
                let is_removed = removed.contains(&id);
                let (bw, bh) = ((x2 - x1).max(1.0), (y2 - y1).max(1.0));
                let click = move |ev: leptos::ev::MouseEvent| {
                    if s.can_review {
                        s.label.set_risk(id, ev.shift_key());
                    }
                };
                view! {
                    <g
                        class="box"
                        class:hover=hover == Some(id)
                        class:removed=is_removed
                        data-testid="frame-box"
                        data-track=id.0
                        data-gt=is_gt.to_string()
                        data-pred=is_pred.to_string()
                        on:mouseenter=move |_| s.hover.set(Some(id))
                        on:mouseleave=move |_| s.hover.set(None)
                        on:click=click
                    >
                        <title>{s.track_name(id)}</title>
                        <rect x=x1 y=y1 width=bw height=bh fill=colour fill-opacity="0.08" stroke=colour stroke-width=2.0 * k />
                        {is_gt.then(|| view! {
                            <rect x=x1 - 2.0 * k y=y1 - 2.0 * k width=bw + 4.0 * k height=bh + 4.0 * k fill="none" stroke=GT_RED stroke-width=2.5 * k />
                            <rect x=x1 - 2.0 * k y=y1 - 15.0 * k width=20.0 * k height=13.0 * k fill=GT_RED />
                            <text x=x1 + 1.0 * k y=y1 - 5.0 * k font-size=10.0 * k class="tag">"GT"</text>
                        })}
                        {is_pred.then(|| view! {
                            <rect x=x1 - 5.0 * k y=y1 - 5.0 * k width=bw + 10.0 * k height=bh + 10.0 * k fill="none" stroke=PRED_GREEN stroke-width=2.5 * k stroke-dasharray=format!("{} {}", 6.0 * k, 4.0 * k) />
                            <rect x=x2 - 22.0 * k y=y2 + 5.0 * k width=27.0 * k height=13.0 * k fill=PRED_GREEN />
                            <text x=x2 - 20.0 * k y=y2 + 15.0 * k font-size=10.0 * k class="tag">"pred"</text>
                        })}
                        <rect x=x1 y=y2 - 13.0 * k width=(8.0 + 6.0 * id.0.to_string().len() as f32) * k height=13.0 * k fill=colour />
                        <text x=x1 + 2.0 * k y=y2 - 3.0 * k font-size=10.0 * k class="num-tag">{id.0}</text>
                        {is_removed.then(|| view! {
                            <line x1=x1 y1=y1 x2=x2 y2=y2 stroke="#222" stroke-width=2.0 * k />
                            <line x1=x2 y1=y1 x2=x1 y2=y2 stroke="#222" stroke-width=2.0 * k />
                        })}
                    </g>
                }
            })
            .collect_view()
    }
}

#[component]
fn Controls(s: ClipState, n: u32) -> impl IntoView {
    let (band, judged, fps) = s
        .detail
        .with_value(|d| (d.labelled_window, super::judged_frame(d), d.fps));
    let last = n.saturating_sub(1).max(1) as f64;
    let pct = move |f: u32| f as f64 / last * 100.0;
    let step = move |d: i64| {
        s.playing.set(false);
        s.frame
            .update(|f| *f = (*f as i64 + d).clamp(0, n as i64 - 1) as u32);
    };
    view! {
        <div class="controls">
            <button title="first frame (Home)" on:click=move |_| step(-(n as i64))>"«"</button>
            <button title="previous frame (←)" on:click=move |_| step(-1)>"◀"</button>
            <button class="play" title="play / pause (Space)" data-testid="play" on:click=move |_| s.playing.update(|p| *p = !*p)>
                {move || if s.playing.get() { "❚❚ pause" } else { "▶ play" }}
            </button>
            <button title="next frame (→)" on:click=move |_| step(1)>"▶"</button>
            <button title="last frame (End)" on:click=move |_| step(n as i64)>"»"</button>
            <div class="scrub">
                {band.map(|b| view! {
                    <div class="band" title="labelled window" style:left=format!("{:.2}%", pct(b.start)) style:width=format!("{:.2}%", pct(b.end) - pct(b.start))></div>
                })}
                <div class="judged" title="judged frame" style:left=format!("{:.2}%", pct(judged))></div>
                <div class="buffered" style:width=move || format!("{:.1}%", s.loaded.get() as f64 / n.max(1) as f64 * 100.0)></div>
                <input
                    type="range"
                    min="0"
                    max=n.saturating_sub(1)
                    prop:value=move || s.frame.get().to_string()
                    data-testid="scrubber"
                    aria-label="frame"
                    on:input=move |ev| {
                        s.playing.set(false);
                        if let Ok(f) = event_target_value(&ev).parse::<u32>() {
                            s.frame.set(f.min(n.saturating_sub(1)));
                        }
                    }
                />
            </div>
            <span class="frame-no num" data-testid="frame-no">{move || format!("frame {} / {n}", s.frame.get() + 1)}</span>
            <span class="time num">{move || format!("{:.1} s", s.frame.get() as f64 / fps.max(1.0))}</span>
            <select title="speed" on:change=move |ev| s.speed.set(event_target_value(&ev).parse().unwrap_or(1.0))>
                <option value="0.25">"¼×"</option>
                <option value="0.5">"½×"</option>
                <option value="1" selected>"1×"</option>
                <option value="2">"2×"</option>
            </select>
        </div>
    }
}
