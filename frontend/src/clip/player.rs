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

use causeway_core::dataset::{Behaviour, FrameRange};
use causeway_core::{Category, TrackId};
use leptos::prelude::*;
use wasm_bindgen::JsCast;

use causeway_core::keymap::Action;

use super::ClipState;
use super::label::{Edge, dragged};
use super::tracking;
use crate::format::{GT_RED, PRED_GREEN};
use crate::settings::key_hint;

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
    // Frames whose files are not on disk (the demo keeps only the test split's): say why in
    // their place, keep the boxes, and never show a broken picture or a "loading" that never ends.
    let frames_missing = s.detail.with_value(|d| d.frames_missing.clone());
    let pictures_shown = frames_missing.is_none();
    let images = frames
        .iter()
        .filter(|_| pictures_shown)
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
    // The ego's speed as the data set recorded it, or a plain "not recorded" (footage: no
    // speed log, or one that only gave go/stop): never a guess.
    let speeds: Vec<Option<f64>> = frames.iter().map(|f| f.ego_speed_mps).collect();
    let recorded = speeds.iter().any(Option::is_some);
    let ego_speed = move || match speeds.get(s.frame.get() as usize).copied().flatten() {
        Some(v) => format!("ego {v:.1} m/s"),
        None if recorded => "ego speed —".to_owned(),
        None => "ego speed: not recorded".to_owned(),
    };
    let ego_title = if recorded {
        "the ego's speed at this frame, as the data set recorded it"
    } else {
        "the data set records no ego speed for this clip (footage)"
    };
    let has_behaviour = frames.iter().any(|f| f.behaviour.is_some());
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
                {frames_missing.map(|why| view! {
                    <p class="frames-missing" data-testid="frames-missing">{why}</p>
                })}
                <svg class="boxes" viewBox=format!("0 0 {w} {h}") preserveAspectRatio="none">
                    <Boxes s=s />
                    <GroundTruthBoxes s=s />
                </svg>
                <Show when=move || { pictures_shown && s.loaded.get() < n }>
                    <span class="buffering">{move || format!("loading frames {} / {n}", s.loaded.get())}</span>
                </Show>
            </div>
            <Controls s=s n=n />
            <div class="under-player">
                <span class="legend-item num" data-testid="ego-speed" title=ego_title>{ego_speed}</span>
                {has_behaviour.then(|| view! { <span class="legend-item"><span class="cue stop"></span>"data set: driver stops"</span> })}
                <span class="legend-item"><span class="cue gt"></span>{gt_legend}</span>
                <span class="legend-item"><span class="cue pred"></span>"pred: model's answer"</span>
                {move || abstains(s).map(|why| view! { <span class="legend-item abstains" data-testid="abstains">{why}</span> })}
                {s.tracked.then(|| view! {
                    <Show when=move || s.show_gt.get()>
                        <span class="legend-item"><span class="cue gt-track"></span>"gt n: ground-truth track"</span>
                    </Show>
                })}
                <span class="hovered">{move || hovered().unwrap_or_else(|| if s.can_review && s.label.mode.get() { "label mode: click a box: risk object · shift-click: add".into() } else { "click a box to inspect it".into() })}</span>
            </div>
        </div>
    }
}

/// Why no "pred" box is drawn, when none is: the model names nothing above the threshold in
/// this window. Never silently no box.
fn abstains(s: ClipState) -> Option<&'static str> {
    let threshold = s.threshold();
    s.window.with(|w| {
        let w = w.as_ref()?;
        if w.abstaining_risk_object.is_some() {
            return None;
        }
        Some(
            if causeway_core::decision::says_go(w.factual_p_go, threshold) {
                "the model abstains: it says go here, so it blames no object"
            } else {
                "the model abstains: no single removal lets it go, so it names no object"
            },
        )
    })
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
        let (img_w, img_h) = s
            .detail
            .with_value(|d| (d.image_width as f32, d.image_height as f32));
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
                let stroke = colour.clone();
                let tag_fill = colour.clone();
                // The "pred" tag sits under the box's bottom-right corner, kept inside the
                // image: left of the right edge, and above the box when it reaches the bottom.
                let (pred_w, pred_h) = (27.0 * k, 13.0 * k);
                let pred_x = (x2 - 22.0 * k).min(img_w - pred_w).max(0.0);
                let pred_y = if y2 + 5.0 * k + pred_h <= img_h {
                    y2 + 5.0 * k
                } else {
                    (y1 - 5.0 * k - pred_h).max(0.0)
                };
                let is_gt = gt.contains(&id);
                let is_pred = pred == Some(id);
                let is_removed = removed.contains(&id);
                let click = move |ev: leptos::ev::MouseEvent| s.label.box_click(id, ev.shift_key());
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
                        <rect x=x1 y=y1 width=bw height=bh fill=colour fill-opacity="0.08" stroke=stroke stroke-width=2.0 * k />
                        {is_gt.then(|| view! {
                            <rect x=x1 - 2.0 * k y=y1 - 2.0 * k width=bw + 4.0 * k height=bh + 4.0 * k fill="none" stroke=GT_RED stroke-width=2.5 * k />
                            <rect x=x1 - 2.0 * k y=y1 - 15.0 * k width=20.0 * k height=13.0 * k fill=GT_RED />
                            <text x=x1 + 1.0 * k y=y1 - 5.0 * k font-size=10.0 * k class="tag">"GT"</text>
                        })}
                        {is_pred.then(|| view! {
                            <rect x=x1 - 5.0 * k y=y1 - 5.0 * k width=bw + 10.0 * k height=bh + 10.0 * k fill="none" stroke=PRED_GREEN stroke-width=2.5 * k stroke-dasharray=format!("{} {}", 6.0 * k, 4.0 * k) />
                            <rect x=pred_x y=pred_y width=pred_w height=pred_h fill=PRED_GREEN data-testid="pred-tag" />
                            <text x=pred_x + 2.0 * k y=pred_y + 10.0 * k font-size=10.0 * k class="tag">"pred"</text>
                        })}
                        <rect x=x1 y=y2 - 13.0 * k width=tag_w height=13.0 * k fill=tag_fill />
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

/// Where frame `f` of `n` sits on the scrubber, as a CSS length: the centre of the range
/// input's thumb (Chromium's is 16 px wide, so the track runs from 8 px to the width less
/// 8 px). The window band, its handles, the go/stop strip and the judged tick all use it, so
/// they line up with the thumb. Each frame owns the cell from half a frame before it to half a
/// frame after: a window of frames 4–6 covers three cells, a one-frame window one.
pub(super) fn scrub_left(f: f64, n: u32) -> String {
    let last = n.saturating_sub(1).max(1) as f64;
    format!(
        "calc({THUMB_HALF}px + (100% - {}px) * {:.5})",
        2.0 * THUMB_HALF,
        f / last
    )
}

/// The width of `frames` cells on the scrubber (see [`scrub_left`]).
pub(super) fn scrub_width(frames: f64, n: u32) -> String {
    let last = n.saturating_sub(1).max(1) as f64;
    format!(
        "calc((100% - {}px) * {:.5})",
        2.0 * THUMB_HALF,
        frames / last
    )
}

/// Half the width of the range input's thumb, in CSS pixels.
const THUMB_HALF: f64 = 8.0;

/// Where `client_x` is on the scrubber element `el`, in frames (a fraction between two frames;
/// the inverse of [`scrub_left`]).
fn frame_position(el: &web_sys::Element, client_x: i32, n: u32) -> f64 {
    let rect = el.get_bounding_client_rect();
    let track = (rect.width() - 2.0 * THUMB_HALF).max(1.0);
    (client_x as f64 - rect.left() - THUMB_HALF) / track * n.saturating_sub(1) as f64
}

/// A window handle being dragged: which edge, the window when the drag began and now, and
/// where on the handle it was grabbed (in frames from the edge's frame), so that grabbing
/// does not move it and moving by one frame's width moves it by one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Drag {
    edge: Edge,
    from: FrameRange,
    now: FrameRange,
    grab: f64,
}

#[component]
fn Controls(s: ClipState, n: u32) -> impl IntoView {
    let fps = s.detail.with_value(|d| d.fps);
    let l = s.label;
    let step = move |d: i64| {
        s.playing.set(false);
        s.frame
            .update(|f| *f = (*f as i64 + d).clamp(0, n as i64 - 1) as u32);
    };
    let scrub = NodeRef::<leptos::html::Div>::new();
    let drag = RwSignal::new(None::<Drag>);
    // The window drawn: the one being dragged, else the one in effect.
    let shown_window = move || drag.get().map(|d| d.now).or_else(|| l.window());
    let has_window = Memo::new(move |_| shown_window().is_some());
    // The frame the verdict reads (the server's judgement, which follows the evaluation
    // table's sample rule) while the window is the one the clip opened with; while a reviewer
    // moves the window, the frame that window points at.
    let opened_window = l.window_untracked();
    let judged_by_server = s
        .detail
        .with_value(|d| d.results.as_ref().map(|r| r.judgement.frame));
    let judged = move || {
        let w = shown_window();
        match judged_by_server {
            Some(f) if w == opened_window => f,
            _ => s.detail.with_value(|d| super::judged_frame_in(d, w)),
        }
    };
    let band_title = move || {
        if l.window_is_marked() || drag.get().is_some() {
            "where the driver stops: marked here"
        } else if l.has_ground_truth {
            "labelled window (the data set's)"
        } else {
            "where the driver stops: from the speed log"
        }
    };
    let start_drag = move |edge: Edge, ev: leptos::ev::PointerEvent| {
        let (Some(w), Some(el)) = (l.window_untracked(), scrub.get_untracked()) else {
            return;
        };
        let edge_frame = match edge {
            Edge::Start => w.start,
            Edge::End => w.end,
        };
        let grab = frame_position(&el, ev.client_x(), n) - edge_frame as f64;
        ev.prevent_default();
        ev.stop_propagation();
        if let Some(el) = ev
            .current_target()
            .and_then(|t| t.dyn_into::<web_sys::Element>().ok())
        {
            let _ = el.set_pointer_capture(ev.pointer_id());
        }
        s.playing.set(false);
        drag.set(Some(Drag {
            edge,
            from: w,
            now: w,
            grab,
        }));
    };
    let move_drag = move |ev: leptos::ev::PointerEvent| {
        let (Some(d), Some(el)) = (drag.get_untracked(), scrub.get_untracked()) else {
            return;
        };
        let last = n.saturating_sub(1) as f64;
        let frame = (frame_position(&el, ev.client_x(), n) - d.grab)
            .round()
            .clamp(0.0, last) as u32;
        let now = dragged(d.from, d.edge, frame);
        if now != d.now {
            drag.set(Some(Drag { now, ..d }));
        }
        // The frame under the handle is on screen while it moves.
        s.frame.set(match d.edge {
            Edge::Start => now.start,
            Edge::End => now.end,
        });
    };
    let end_drag = move |_ev: leptos::ev::PointerEvent| {
        if let Some(d) = drag.get_untracked() {
            drag.set(None);
            if d.now != d.from {
                l.set_window(d.now);
            }
        }
    };
    let handle = move |edge: Edge| {
        let (testid, class, title) = match edge {
            Edge::Start => (
                "window-handle-start",
                "handle start",
                "drag: where the stop starts (key [ marks the current frame)",
            ),
            Edge::End => (
                "window-handle-end",
                "handle end",
                "drag: where the stop ends (key ] marks the current frame)",
            ),
        };
        view! {
            <div
                class=class
                data-testid=testid
                title=title
                style:left=move || {
                    shown_window()
                        // Kept on the scrubber when the window reaches the clip's ends.
                        .map(|w| match edge {
                            Edge::Start => format!("max(0px, {})", scrub_left(w.start as f64 - 0.5, n)),
                            Edge::End => format!("min(100%, {})", scrub_left(w.end as f64 + 0.5, n)),
                        })
                        .unwrap_or_default()
                }
                on:pointerdown=move |ev| start_drag(edge, ev)
                on:pointermove=move_drag
                on:pointerup=end_drag
                on:pointercancel=end_drag
            ></div>
        }
    };
    // The data set's go/stop per frame, where it has one (never on footage without a speed
    // log: no strip is better than a made-up one).
    let behaviour: Vec<(u32, Behaviour)> = s.detail.with_value(|d| {
        d.frames
            .iter()
            .filter_map(|f| f.behaviour.map(|b| (f.index, b)))
            .collect()
    });
    let strip = (!behaviour.is_empty()).then(|| {
        let cells = behaviour
            .into_iter()
            .map(|(f, b)| {
                let stop = b == Behaviour::Stop;
                view! {
                    <span
                        class="cell"
                        class:stop=stop
                        style:left=scrub_left(f as f64 - 0.5, n)
                        style:width=scrub_width(1.0, n)
                        title=format!("frame {}: {} (data set)", f + 1, if stop { "the driver stops" } else { "the driver goes" })
                    ></span>
                }
            })
            .collect_view();
        view! { <div class="gostop" data-testid="gostop-strip">{cells}</div> }
    });
    // The scrubber on a row of its own, as wide as the frame: a window is marked on it to the
    // frame, and a 30-frame clip in a narrow strip left each frame a few pixels.
    view! {
        <div class="scrub" node_ref=scrub class:dragging=move || drag.get().is_some()>
            // The lanes clip the cells of the first and last frames to the scrubber.
            <div class="lanes">
                {strip}
                {move || shown_window().map(|w| view! {
                    <div class="band" class:marked=move || l.window_is_marked() || drag.get().is_some() data-testid="window-band"
                        title=band_title
                        style:left=scrub_left(w.start as f64 - 0.5, n)
                        style:width=scrub_width((w.end - w.start + 1) as f64, n)></div>
                })}
            </div>
            // data-frame is 1-based: the frame number as the screen shows it ("frame 27 / 30").
            // The marker is named by the button under it (a text on the scrubber's lanes
            // would cover the window band or its handles).
            <div class="judged" data-testid="judged-frame" data-frame=move || judged() + 1
                title=move || format!("judged frame: the verdict reads the window ending at frame {}", judged() + 1)
                style:left=move || scrub_left(judged() as f64, n)>
            </div>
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
            // Rebuilt only when a window comes or goes: a handle rebuilt mid-drag would lose
            // the pointer it captured.
            {move || (s.can_review && has_window.get()).then(|| view! { {handle(Edge::Start)} {handle(Edge::End)} })}
        </div>
        // Issue 26: where removing one object flips the model's go / stop, on the scrubber's
        // geometry.
        <super::flip_lane::FlipLane s=s n=n />
        <div class="controls">
            <button title=move || format!("first frame ({})", key_hint(Action::FirstFrame)) on:click=move |_| step(-(n as i64))>"«"</button>
            <button title=move || format!("previous frame ({})", key_hint(Action::FrameBack)) on:click=move |_| step(-1)>"◀"</button>
            <button class="play" title=move || format!("play / pause ({})", key_hint(Action::PlayPause)) data-testid="play" on:click=move |_| s.playing.update(|p| *p = !*p)>
                {move || if s.playing.get() { "❚❚ pause" } else { "▶ play" }}
            </button>
            <button title=move || format!("next frame ({})", key_hint(Action::FrameForward)) on:click=move |_| step(1)>"▶"</button>
            <button title=move || format!("last frame ({})", key_hint(Action::LastFrame)) on:click=move |_| step(n as i64)>"»"</button>
            <span class="frame-no num" data-testid="frame-no">{move || format!("frame {} / {n}", s.frame.get() + 1)}</span>
            <button class="judged-jump" data-testid="judged-frame-name" title="the frame whose window the verdict reads"
                on:click=move |_| { s.playing.set(false); s.frame.set(judged()); super::label::give_focus_back(); }>
                {move || if s.frame.get() == judged() { format!("judged frame {} (shown)", judged() + 1) } else { format!("judged frame: {} ›", judged() + 1) }}
            </button>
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
