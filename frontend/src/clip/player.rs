//! The frame player: every frame fetched when the clip opens (never one at a time), boxes in
//! SVG over the frame, and a scrubber that shows the labelled window.
//!
//! Colours: each track its own Okabe–Ito colour with its number printed on the box; the
//! ground-truth risk object gets a red *solid* outline and a "GT" tag, the model's answer a
//! green *dashed* outline and a "pred" tag (the paper's Fig. 3, plus a cue that is not colour).
//!
//! A tracked clip (a tracker made the shown tracks, see [`super::tracking`]): every box is
//! labelled with the tracker's id, category and detection score ("#12 vehicle 0.87"); while the
//! data set's label is in effect its risk object is drawn at the ground truth's *own* box (never
//! at the shown track that happens to carry the same number); the "Ground-truth boxes" toggle
//! (key G) overlays every ground-truth box as a thin dashed neutral outline ("gt 3"). The
//! overlay takes no clicks: a label always names shown tracks.

use causeway_core::{Category, TrackId};
use leptos::prelude::*;
use wasm_bindgen::JsCast;

use super::ClipState;
use super::tracking;
use crate::format::{GT_RED, PRED_GREEN};

/// Approximate advance of one character of the box tags (font size 10 in image units × k).
const CHAR_W: f32 = 5.9;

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
    let provenance = s
        .detail
        .with_value(|d| d.tracking.as_ref().map(tracking::provenance));
    let source = s.detail.with_value(|d| {
        d.tracking
            .as_ref()
            .map(|t| format!("tracked from data set {}", t.source_dataset))
    });
    let gt_legend = move || {
        if s.tracked && s.dataset_label_in_effect() {
            "GT: risk object (data set's box)"
        } else {
            "GT: risk object (label)"
        }
    };
    view! {
        <div class="player" data-testid="player">
            {s.tracked.then(|| view! {
                <div class="track-row">
                    <span class="provenance" data-testid="track-provenance" title=source.clone().unwrap_or_default()>
                        {provenance.clone().unwrap_or_else(|| "Tracks: not the data set's own (not ground truth)".into())}
                    </span>
                    <label class="check gt-toggle" title="key G">
                        <input
                            type="checkbox"
                            data-testid="gt-toggle"
                            prop:checked=move || s.show_gt.get()
                            on:change=move |ev| {
                                s.show_gt.set(event_target_checked(&ev));
                                // Give the keys back to the shortcuts: a focused checkbox
                                // would take the next Space.
                                if let Some(el) = ev.target().and_then(|t| t.dyn_into::<web_sys::HtmlElement>().ok()) {
                                    let _ = el.blur();
                                }
                            }
                        />
                        "Ground-truth boxes (G)"
                    </label>
                </div>
            })}
            <div class="stage" style:aspect-ratio=format!("{w} / {h}")>
                {images}
                <svg class="boxes" viewBox=format!("0 0 {w} {h}") preserveAspectRatio="none">
                    <Boxes s=s />
                    <GroundTruthBoxes s=s />
                </svg>
                <Show when=move || { s.loaded.get() < n }>
                    <span class="buffering">{move || format!("loading frames {} / {n}", s.loaded.get())}</span>
                </Show>
            </div>
            <Controls s=s n=n />
            <div class="under-player">
                <span class="legend-item"><span class="cue gt"></span>{gt_legend}</span>
                <span class="legend-item"><span class="cue pred"></span>"pred: model's answer"</span>
                {s.tracked.then(|| view! {
                    <Show when=move || s.show_gt.get()>
                        <span class="legend-item"><span class="cue gt-track"></span>"gt n: ground-truth track"</span>
                    </Show>
                })}
                <span class="hovered">{move || hovered().unwrap_or_else(|| if s.can_review { "click a box: risk object · shift-click: add".into() } else { "hover a box to name it".into() })}</span>
            </div>
        </div>
    }
}

#[component]
fn Boxes(s: ClipState) -> impl IntoView {
    move || {
        let f = s.frame.get();
        // On a tracked clip whose label is still the data set's, the risk object is the ground
        // truth's own track, drawn by `GroundTruthBoxes`: no shown track is marked GT.
        let gt = if s.tracked && s.dataset_label_in_effect() {
            Vec::new()
        } else {
            s.label.state.with(|l| l.risk_objects.clone())
        };
        let tracked = s.tracked;
        let pred = s
            .window
            .with(|w| w.as_ref().and_then(|w| w.abstaining_risk_object));
        let removed = s.removed.get();
        let hover = s.hover.get();
        // Tags and strokes in units of the image, sized to read as ~11 px at the usual width.
        let k = s.detail.with_value(|d| d.image_width as f32 / 600.0);
        let tracks: Vec<(TrackId, Category, Option<f32>, [f32; 4])> = s.detail.with_value(|d| {
            d.tracks
                .iter()
                .filter_map(|t| {
                    t.boxes
                        .iter()
                        .find(|b| b.frame == f)
                        .map(|b| (t.id, t.category, b.score, b.bbox))
                })
                .collect()
        });
        tracks
            .into_iter()
            .map(|(id, cat, score, [x1, y1, x2, y2])| {
                let (bw, bh) = ((x2 - x1).max(1.0), (y2 - y1).max(1.0));
                // A tracked box's tag: as much of "#12 vehicle 0.87" as fits the box (plus a
                // little), all of it while hovered.
                let tag = if !tracked {
                    id.0.to_string()
                } else if hover == Some(id) {
                    tracking::box_label(id, cat, score)
                } else {
                    tracking::fitting_box_label(id, cat, score, (bw / k + 20.0) / CHAR_W)
                };
                let title = if tracked {
                    let score = score
                        .filter(|v| v.is_finite())
                        .map(|v| format!(" · detection score {v:.2}"))
                        .unwrap_or_default();
                    format!("{}{score}", s.track_name(id))
                } else {
                    s.track_name(id)
                };
                let tag_w = (4.0 + CHAR_W * tag.chars().count() as f32) * k;
                let colour = s.colour(id);
                let is_gt = gt.contains(&id);
                let is_pred = pred == Some(id);
                let is_removed = removed.contains(&id);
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
                        <title>{title}</title>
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
                        <rect x=x1 y=y2 - 13.0 * k width=tag_w height=13.0 * k fill=colour />
                        <text x=x1 + 2.0 * k y=y2 - 3.0 * k font-size=10.0 * k class="num-tag" data-testid="box-label">{tag}</text>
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

/// The ground truth's own boxes of the current frame on a tracked clip: its risk objects in the
/// GT style while the data set's label is in effect (or always, with the toggle on), every
/// other ground-truth track as a thin dashed neutral outline while the toggle is on.
#[component]
fn GroundTruthBoxes(s: ClipState) -> impl IntoView {
    move || {
        if !s.tracked {
            return None;
        }
        let f = s.frame.get();
        let all = s.show_gt.get();
        let dataset_label = s.dataset_label_in_effect();
        let k = s.detail.with_value(|d| d.image_width as f32 / 600.0);
        let boxes: Vec<(TrackId, [f32; 4], bool)> = s.detail.with_value(|d| {
            let risk = &d.ground_truth.risk_objects;
            d.ground_truth
                .tracks
                .iter()
                .flatten()
                .filter_map(|t| {
                    let b = t.boxes.iter().find(|b| b.frame == f)?;
                    let is_risk = risk.contains(&t.id);
                    (all || (is_risk && dataset_label)).then_some((t.id, b.bbox, is_risk))
                })
                .collect()
        });
        // Neutral boxes first, the risk objects on top.
        let mut boxes = boxes;
        boxes.sort_by_key(|(id, _, risk)| (*risk, *id));
        Some(
            boxes
                .into_iter()
                .map(|(id, [x1, y1, x2, y2], is_risk)| {
                    let (bw, bh) = ((x2 - x1).max(1.0), (y2 - y1).max(1.0));
                    let tag = match (is_risk, dataset_label) {
                        (true, true) => format!("GT · gt {id}"),
                        (true, false) => format!("data set GT · gt {id}"),
                        (false, _) => format!("gt {id}"),
                    };
                    let tag_w = (4.0 + CHAR_W * tag.chars().count() as f32) * k;
                    // Tags sit above the box's top-right corner: the shown track's tag is at its
                    // bottom-left, the prediction's at its bottom-right.
                    let tx = (x2 - tag_w).max(0.0);
                    let ty = (y1 - 16.0 * k).max(0.0);
                    view! {
                        <g class="gt-box" class:risk=is_risk data-testid="gt-box" data-gt-track=id.0 data-risk=is_risk.to_string() data-bbox=format!("{x1} {y1} {x2} {y2}")>
                            {if is_risk {
                                view! {
                                    <rect x=x1 - 2.0 * k y=y1 - 2.0 * k width=bw + 4.0 * k height=bh + 4.0 * k fill="none" stroke=GT_RED stroke-width=2.5 * k />
                                    <rect x=tx y=ty width=tag_w height=13.0 * k fill=GT_RED />
                                    <text x=tx + 2.0 * k y=ty + 10.0 * k font-size=10.0 * k class="tag">{tag}</text>
                                }
                                .into_any()
                            } else {
                                view! {
                                    <rect x=x1 y=y1 width=bw height=bh fill="none" stroke="#000" stroke-opacity="0.55" stroke-width=2.4 * k />
                                    <rect x=x1 y=y1 width=bw height=bh fill="none" stroke="#fff" stroke-width=1.2 * k stroke-dasharray=format!("{} {}", 4.0 * k, 3.0 * k) />
                                    <rect x=tx y=ty width=tag_w height=13.0 * k fill="#333" fill-opacity="0.8" />
                                    <text x=tx + 2.0 * k y=ty + 10.0 * k font-size=10.0 * k class="tag">{tag}</text>
                                }
                                .into_any()
                            }}
                        </g>
                    }
                })
                .collect_view(),
        )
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
