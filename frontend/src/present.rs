//! Presenter mode: one clip for people who do not read charts. Full screen, read-only, the
//! judged frame with its boxes, the risk chart and a caption in plain words drawn from the
//! numbers; step through the interventions (factual first, then each object, most decisive
//! first); export the current view as a PNG (a canvas drawing of the frame, the boxes, the
//! chart and the caption).
//!
//! Truth first (issue 25): every step shows the ground truth (a reviewer's label, else the
//! data set's) beside the model's answer — the GT box red and solid with a "GT" tag, the
//! model's green and dashed with a "pred" tag — and the caption says what the model *thinks*
//! and whether the label agrees ([`crate::caption::model_vs_label`]); a clip whose cause is a
//! light or a sign says there is no object to blame; an unlabelled clip says it has no label.
//! The frame shown is the one the clip's verdict reads (the server's judgement). The chart is
//! the clip view's own ([`crate::clip::RiskChart`]) on a still [`ClipState`]; the PNG draws its
//! own copy of the chart with canvas calls, since an SVG on the page cannot be painted into a
//! canvas without an asynchronous image round trip.
//!
//! Named for what it is (issue 28): under the caption, which model gave these numbers and what
//! it was trained with, in one plain sentence (the server's model list, looked up by the graph's
//! sha256; [`crate::supervision`]); the exported PNG carries the same sentence.

use causeway_core::TrackId;
use causeway_core::api::{ClipDetail, ClipKey, WindowScores};
use causeway_core::decision::says_go;
use causeway_core::narration::boxes_at;
use leptos::prelude::*;
use leptos::task::spawn_local;
use wasm_bindgen::JsCast;

use crate::api;
use crate::caption::{Truth, capitalised, step_caption, steps, truth_headline, truth_of};
use crate::clip::tracks::{out_of_frame_sentence, track_runs};
use crate::clip::{ClipState, RiskChart, carried_query, verdict_frame, window_at};
use crate::format::{GT_RED, PRED_GREEN, colour_in_clip, percent, track_colour, wire, words};
use crate::route;

#[component]
pub fn Presenter(id: ClipKey) -> impl IntoView {
    let loc = route::location();
    let q = carried_query(&loc.pairs_untracked());
    let detail = RwSignal::new(None::<Result<ClipDetail, api::ApiError>>);
    spawn_local(async move {
        let url = if q.is_empty() {
            format!("/api/clips/{id}")
        } else {
            format!("/api/clips/{id}?{q}")
        };
        let got = api::get::<ClipDetail>(&url).await;
        // An old integer URL becomes the clip's named one (issue 25; see `route`).
        if let Ok(d) = &got {
            route::show_clip_name(d.id, &d.dataset, &d.clip);
        }
        detail.set(Some(got));
    });
    view! {
        <section class="present" data-testid="presenter">
            {move || match detail.get() {
                None => view! { <p class="loading">"Loading…"</p> }.into_any(),
                Some(Err(e)) => view! { <p class="error">{e.message}</p> }.into_any(),
                Some(Ok(d)) => view! { <Stage d=d /> }.into_any(),
            }}
        </section>
    }
}

/// A box to draw: where, its colour, and its role.
#[derive(Debug, Clone)]
struct Drawn {
    track: TrackId,
    bbox: [f32; 4],
    colour: String,
    /// A ground-truth risk object (drawn again in red, solid, "GT").
    gt: bool,
    /// The model's answer (drawn again in green, dashed, "pred").
    pred: bool,
    /// The step removes it.
    removed: bool,
    /// Printed on its tag: "9", "#9", or "gt 3" for a ground-truth track of a tracked clip.
    tag: String,
}

/// The sentences for ground-truth risk objects that have no box in `frame` (the label's, in
/// the shown tracks; or, on a tracked clip whose label is the data set's, the ground truth's
/// own tracks).
fn truth_notes(d: &ClipDetail, frame: u32) -> Vec<String> {
    let hash = if d.ground_truth.tracks.is_some() {
        "#"
    } else {
        ""
    };
    let (ids, tracks, prefix) = match (&d.label, &d.ground_truth.tracks) {
        (Some(l), _) => (l.state.risk_objects.clone(), d.tracks.as_slice(), hash),
        (None, Some(gt)) => (d.ground_truth.risk_objects.clone(), gt.as_slice(), "gt "),
        (None, None) => (d.ground_truth.risk_objects.clone(), d.tracks.as_slice(), ""),
    };
    let mut notes = Vec::new();
    for id in &ids {
        let Some(t) = tracks.iter().find(|t| t.id == *id) else {
            continue;
        };
        if !t.boxes.iter().any(|b| b.frame == frame) {
            notes.push(out_of_frame_sentence(
                &capitalised(&format!(
                    "{} {prefix}{id}",
                    crate::format::category(t.category)
                )),
                &track_runs(t),
            ));
        }
    }
    notes
}

/// The frame's boxes with their roles, by the rule the server's narrated export draws with
/// too ([`causeway_core::narration::boxes_at`]), in the explorer's colours; and the notes for
/// ground-truth objects out of the frame.
fn drawn_boxes(
    d: &ClipDetail,
    frame: u32,
    predicted: Option<TrackId>,
    removed: Option<TrackId>,
) -> (Vec<Drawn>, Vec<String>) {
    let boxes = boxes_at(d, frame, predicted, removed)
        .into_iter()
        .map(|b| Drawn {
            colour: match b.colour_position {
                Some(position) => track_colour(position),
                None => GT_RED.into(),
            },
            track: b.track,
            bbox: b.bbox,
            gt: b.gt,
            pred: b.pred,
            removed: b.removed,
            tag: b.tag,
        })
        .collect();
    (boxes, truth_notes(d, frame))
}

#[component]
fn Stage(d: ClipDetail) -> impl IntoView {
    let Some(results) = d.results.clone() else {
        return view! { <p class="error">"No results for this clip and model: nothing to present."</p> }.into_any();
    };
    // The frame the clip's verdict reads (the server's judgement), else the labelled one.
    let frame = verdict_frame(&d);
    let Some(w) = window_at(&results.windows, frame) else {
        return view! { <p class="error">"This clip has no scored window."</p> }.into_any();
    };
    let threshold = results.threshold;
    // Which model thinks so, and what it was taught with (issue 28).
    let models = crate::supervision::model_list();
    let (model_name, model_sha) = (
        results.provenance.model.name.clone(),
        results.provenance.model.sha256.clone(),
    );
    let model_line = Memo::new(move |_| {
        models.with(|list| {
            crate::supervision::of_model(list, &model_sha)
                .map(|s| format!("The model, {model_name}, {}", s.predicate()))
        })
    });
    let truth = truth_of(&d);
    let all = steps(&w);
    let count = all.len();
    let step = RwSignal::new(0usize);
    let chart_state = ClipState::still(d.clone(), frame);
    let d = StoredValue::new(d);
    let w = StoredValue::new(w);
    let all = StoredValue::new(all);
    let truth = StoredValue::new(truth);
    let current = move || all.with_value(|a| a.get(step.get()).copied().flatten());
    // The chart highlights the object the step removes.
    Effect::new(move |_| chart_state.hover.set(current()));
    let caption = Memo::new(move |_| {
        let s = current();
        d.with_value(|d| {
            w.with_value(|w| truth.with_value(|truth| step_caption(d, w, threshold, s, truth)))
        })
    });
    let key = window_event_listener(leptos::ev::keydown, move |ev| match ev.key().as_str() {
        "ArrowRight" | " " | "PageDown" => {
            ev.prevent_default();
            step.update(|s| *s = (*s + 1).min(count - 1));
        }
        "ArrowLeft" | "PageUp" => step.update(|s| *s = s.saturating_sub(1)),
        "f" | "F" => full_screen(),
        _ => {}
    });
    on_cleanup(move || key.remove());
    let img_ref = NodeRef::<leptos::html::Img>::new();
    let (iw, ih, url, title, headline) = d.with_value(|d| {
        let f = &d.frames[frame as usize];
        (
            d.image_width,
            d.image_height,
            f.url.clone(),
            format!(
                "{} · {} · frame {} / {} (the judged frame)",
                d.clip,
                words(&wire(&d.scenario)),
                frame + 1,
                d.frames.len()
            ),
            truth.with_value(|t| truth_headline(d, t)),
        )
    });
    let unlabelled = truth.with_value(|t| *t == Truth::Unlabelled);
    // The label in full (its window, its flags), as the clip view's label panel words it.
    let truth_detail = d.with_value(crate::clip::label::truth_words);
    let predicted = w.with_value(|w| w.abstaining_risk_object);
    let abstains = predicted.is_none().then(|| {
        let go = w.with_value(|w| says_go(w.factual_p_go, threshold));
        if go {
            "The model abstains: it says go here, so it blames no object (no green box)."
        } else {
            "The model abstains: no single removal lets it go, so it names no object (no green box)."
        }
    });
    // Strokes and tags in image units, sized for a frame shown ~1000 px wide.
    let k = iw as f32 / 1000.0;
    let drawn = move || {
        let removed = current();
        d.with_value(|d| drawn_boxes(d, frame, predicted, removed))
    };
    let notes = d.with_value(|d| drawn_boxes(d, frame, predicted, None).1);
    let boxes = move || {
        drawn()
            .0
            .into_iter()
            .map(|b| svg_box(b, k, iw as f32, ih as f32))
            .collect_view()
    };
    let export = move |_| {
        if let Some(img) = img_ref.get_untracked() {
            let removed = current();
            let text = match model_line.get_untracked() {
                Some(line) => format!("{} {line}", caption.get_untracked()),
                None => caption.get_untracked(),
            };
            d.with_value(|d| {
                w.with_value(|w| {
                    let boxes = drawn_boxes(d, frame, predicted, removed).0;
                    export_png(
                        &img,
                        d,
                        w,
                        threshold,
                        frame,
                        &boxes,
                        &headline_for_png(d, truth),
                        &text,
                        removed,
                    )
                })
            });
        }
    };
    // The narrated export of exactly the results shown: this model (by sha256) and operator.
    let (export_base, export_model) = d.with_value(|d| {
        (
            format!(
                "/api/clips/{}/export.{{ext}}?model={}&operator={}",
                d.id,
                results.provenance.model.sha256,
                results.provenance.operator.as_str()
            ),
            format!("causeway-{}-{}", d.clip, results.provenance.model.name),
        )
    });
    let export_url = move |ext: &str| export_base.replace("{ext}", ext);
    let export_file = move |ext: &str| format!("{export_model}.{ext}");
    let back = d.with_value(|d| route::clip_path(d.id, &d.dataset, &d.clip));
    view! {
        <div class="present-top">
            <a href=back>"← back to the clip"</a>
            <span class="present-title">{title}</span>
            <span class="spacer"></span>
            <span class="num">{move || format!("step {} / {count}", step.get() + 1)}</span>
            <button on:click=move |_| step.update(|s| *s = s.saturating_sub(1))>"◀ previous"</button>
            <button data-testid="present-next" on:click=move |_| step.update(|s| *s = (*s + 1).min(count - 1))>"next ▶"</button>
            <button on:click=move |_| full_screen()>"full screen (F)"</button>
            <button data-testid="export-png" on:click=export>"export PNG"</button>
            <span class="export-group" title="the whole clip narrated, for slides: its frames with the boxes, the bars and the captions, then each step of the judged frame">
                <ExportButton url=export_url("gif") file=export_file("gif") format="gif" />
                <ExportButton url=export_url("mp4") file=export_file("mp4") format="mp4" />
            </span>
        </div>
        <p class="truth" class:none=unlabelled data-testid="present-truth" title=truth_detail>{headline}</p>
        <div class="present-body">
            <div class="present-stage" style:aspect-ratio=format!("{iw} / {ih}")>
                <img node_ref=img_ref src=url alt="judged frame" />
                <svg viewBox=format!("0 0 {iw} {ih}") preserveAspectRatio="none">{boxes}</svg>
            </div>
            <div class="present-chart"><RiskChart s=chart_state /></div>
        </div>
        <p class="caption" data-testid="caption">{move || caption.get()}</p>
        <p class="note" data-testid="present-supervision">{move || model_line.get().unwrap_or_default()}</p>
        {abstains.map(|a| view! { <p class="note" data-testid="abstains">{a}</p> })}
        {notes.into_iter().map(|n| view! { <p class="note gt-note" data-testid="gt-out-of-frame">{n}</p> }).collect_view()}
        <p class="legend-line">
            <span class="legend-item"><span class="cue gt"></span>"GT: what the label says"</span>
            <span class="legend-item"><span class="cue pred"></span>"pred: the model's answer"</span>
        </p>
        <p class="meta">{move || {
            let s = current();
            w.with_value(|w| match s {
                None => format!("No intervention: P(go) {}", percent(w.factual_p_go as f64)),
                Some(t) => format!("Object {t} removed: P(go) {}", percent(w.scores.iter().find(|x| x.track == t).map(|x| x.p_go_removed).unwrap_or(0.0) as f64)),
            })
        }}</p>
    }
    .into_any()
}

fn headline_for_png(d: &ClipDetail, truth: StoredValue<Truth>) -> String {
    truth.with_value(|t| truth_headline(d, t))
}

/// One box in SVG: its track colour and number; red solid "GT" and green dashed "pred"
/// outlines around it where it has those roles (tags kept inside the image).
fn svg_box(b: Drawn, k: f32, iw: f32, ih: f32) -> impl IntoView {
    let [x1, y1, x2, y2] = b.bbox;
    let (bw, bh) = ((x2 - x1).max(1.0), (y2 - y1).max(1.0));
    let tag_w = (8.0 + 7.0 * b.tag.chars().count() as f32) * k;
    let own_gt = b.tag.starts_with("gt ");
    let (tw, th) = (34.0 * k, 16.0 * k);
    let gt_tag = (x1.max(0.0).min(iw - tw), (y1 - th - 2.0 * k).max(0.0));
    let pred_tag = (
        (x2 - tw).max(0.0).min(iw - tw),
        if y2 + 4.0 * k + th <= ih {
            y2 + 4.0 * k
        } else {
            (y1 - th - 4.0 * k).max(0.0)
        },
    );
    let colour = b.colour.clone();
    let colour2 = b.colour.clone();
    view! {
        <g data-testid=if b.gt { "gt-box" } else { "present-box" } data-track=b.track.0 class:removed=b.removed data-pred=b.pred.to_string()>
            {(!own_gt).then(|| view! {
                <rect x=x1 y=y1 width=bw height=bh fill="none" stroke=colour stroke-width=2.5 * k />
                <rect x=x1 y=y2 - 14.0 * k width=tag_w height=14.0 * k fill=colour2 />
                <text x=x1 + 2.0 * k y=y2 - 3.0 * k font-size=11.0 * k class="num-tag">{b.tag.clone()}</text>
            })}
            {b.gt.then(|| view! {
                <rect x=x1 - 3.0 * k y=y1 - 3.0 * k width=bw + 6.0 * k height=bh + 6.0 * k fill="none" stroke=GT_RED stroke-width=3.5 * k />
                <rect x=gt_tag.0 y=gt_tag.1 width=tw height=th fill=GT_RED />
                <text x=gt_tag.0 + 4.0 * k y=gt_tag.1 + 12.0 * k font-size=12.0 * k class="tag">{if own_gt { b.tag.replace("gt ", "GT ") } else { "GT".to_owned() }}</text>
            })}
            {b.pred.then(|| view! {
                <rect data-testid="pred-box" x=x1 - 7.0 * k y=y1 - 7.0 * k width=bw + 14.0 * k height=bh + 14.0 * k fill="none" stroke=PRED_GREEN stroke-width=3.5 * k stroke-dasharray=format!("{} {}", 9.0 * k, 6.0 * k) />
                <rect x=pred_tag.0 y=pred_tag.1 width=tw height=th fill=PRED_GREEN />
                <text x=pred_tag.0 + 4.0 * k y=pred_tag.1 + 12.0 * k font-size=12.0 * k class="tag">"pred"</text>
            })}
            {b.removed.then(|| view! {
                <line x1=x1 y1=y1 x2=x2 y2=y2 stroke="#fff" stroke-width=2.5 * k />
                <line x1=x2 y1=y1 x2=x1 y2=y2 stroke="#fff" stroke-width=2.5 * k />
            })}
        </g>
    }
}

fn full_screen() {
    if let Some(el) = document().document_element() {
        let _ = el.request_fullscreen();
    }
}

/// The width the exported frame is drawn at: the source's own, or larger for a small source
/// (at least 1280 px wide, in whole multiples), so the PNG is never smaller than the frame.
pub fn export_scale(image_width: u32) -> f64 {
    (1280.0 / image_width.max(1) as f64).ceil().max(1.0)
}

/// Wraps `text` into lines no wider than `max` by `measure`.
fn wrap(text: &str, max: f64, measure: impl Fn(&str) -> f64) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let trial = if line.is_empty() {
            word.to_owned()
        } else {
            format!("{line} {word}")
        };
        if measure(&trial) > max && !line.is_empty() {
            lines.push(std::mem::replace(&mut line, word.to_owned()));
        } else {
            line = trial;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Draws the frame at full size or larger, its boxes, the risk chart beside it and the truth
/// line and caption under both on a canvas, and downloads it as a PNG.
#[allow(clippy::too_many_arguments)]
fn export_png(
    img: &web_sys::HtmlImageElement,
    d: &ClipDetail,
    w: &WindowScores,
    threshold: f32,
    frame: u32,
    boxes: &[Drawn],
    headline: &str,
    caption: &str,
    removed: Option<TrackId>,
) {
    let scale = export_scale(d.image_width);
    let (fw, fh) = (d.image_width as f64 * scale, d.image_height as f64 * scale);
    let chart_w = (fw * 0.45).round();
    let total_w = fw + chart_w;
    let size = (total_w / 70.0).clamp(14.0, 30.0);
    let Ok(canvas) = document().create_element("canvas") else {
        return;
    };
    let Ok(canvas) = canvas.dyn_into::<web_sys::HtmlCanvasElement>() else {
        return;
    };
    let Some(ctx) = canvas
        .get_context("2d")
        .ok()
        .flatten()
        .and_then(|c| c.dyn_into::<web_sys::CanvasRenderingContext2d>().ok())
    else {
        return;
    };
    // The text's height depends on its wrapping, measured at the font it is drawn in.
    ctx.set_font(&format!("{size}px sans-serif"));
    let measure = |t: &str| ctx.measure_text(t).map(|m| m.width()).unwrap_or(0.0);
    let head_lines = wrap(headline, total_w - 2.0 * size, measure);
    let caption_lines = wrap(caption, total_w - 2.0 * size, measure);
    let text_h = (head_lines.len() + caption_lines.len()) as f64 * size * 1.35 + size * 2.0;
    canvas.set_width(total_w as u32);
    canvas.set_height((fh + text_h) as u32);
    ctx.set_fill_style_str("#fff");
    ctx.fill_rect(0.0, 0.0, total_w, fh + text_h);
    let _ = ctx.draw_image_with_html_image_element_and_dw_and_dh(img, 0.0, 0.0, fw, fh);
    let k = fw / 1000.0;
    for b in boxes {
        let [x1, y1, x2, y2] = b.bbox.map(|v| v as f64 * scale);
        if !b.tag.starts_with("gt ") {
            ctx.set_line_width(2.5 * k);
            ctx.set_stroke_style_str(&b.colour);
            ctx.stroke_rect(x1, y1, x2 - x1, y2 - y1);
            ctx.set_fill_style_str(&b.colour);
            ctx.fill_rect(
                x1,
                y2 - 16.0 * k,
                (10.0 + 8.0 * b.tag.len() as f64) * k,
                16.0 * k,
            );
            ctx.set_fill_style_str("#000");
            ctx.set_font(&format!("bold {}px sans-serif", 12.0 * k));
            let _ = ctx.fill_text(&b.tag, x1 + 3.0 * k, y2 - 4.0 * k);
        }
        if b.removed {
            ctx.set_stroke_style_str("#fff");
            ctx.begin_path();
            ctx.move_to(x1, y1);
            ctx.line_to(x2, y2);
            ctx.move_to(x2, y1);
            ctx.line_to(x1, y2);
            ctx.stroke();
        }
        let (tw, th) = (40.0 * k, 18.0 * k);
        if b.gt {
            ctx.set_line_width(3.5 * k);
            ctx.set_stroke_style_str(GT_RED);
            ctx.stroke_rect(
                x1 - 3.0 * k,
                y1 - 3.0 * k,
                x2 - x1 + 6.0 * k,
                y2 - y1 + 6.0 * k,
            );
            let (tx, ty) = (x1.max(0.0).min(fw - tw), (y1 - th - 3.0 * k).max(0.0));
            ctx.set_fill_style_str(GT_RED);
            ctx.fill_rect(tx, ty, tw, th);
            ctx.set_fill_style_str("#fff");
            ctx.set_font(&format!("bold {}px sans-serif", 13.0 * k));
            let _ = ctx.fill_text("GT", tx + 5.0 * k, ty + 14.0 * k);
        }
        if b.pred {
            ctx.set_line_width(3.5 * k);
            ctx.set_stroke_style_str(PRED_GREEN);
            let dash = js_sys::Array::of2(&(9.0 * k).into(), &(6.0 * k).into());
            let _ = ctx.set_line_dash(&dash);
            ctx.stroke_rect(
                x1 - 7.0 * k,
                y1 - 7.0 * k,
                x2 - x1 + 14.0 * k,
                y2 - y1 + 14.0 * k,
            );
            let _ = ctx.set_line_dash(&js_sys::Array::new());
            let tx = (x2 - tw).max(0.0).min(fw - tw);
            let ty = if y2 + 5.0 * k + th <= fh {
                y2 + 5.0 * k
            } else {
                (y1 - th - 5.0 * k).max(0.0)
            };
            ctx.set_fill_style_str(PRED_GREEN);
            ctx.fill_rect(tx, ty, tw, th);
            ctx.set_fill_style_str("#fff");
            ctx.set_font(&format!("bold {}px sans-serif", 13.0 * k));
            let _ = ctx.fill_text("pred", tx + 4.0 * k, ty + 14.0 * k);
        }
    }
    draw_chart(&ctx, d, w, threshold, removed, fw, 0.0, chart_w, fh);
    // The truth line, then the caption, wrapped to the width.
    let mut y = fh + size * 1.5;
    ctx.set_font(&format!("bold {size}px sans-serif"));
    ctx.set_fill_style_str(GT_RED);
    for line in &head_lines {
        let _ = ctx.fill_text(line, size, y);
        y += size * 1.35;
    }
    ctx.set_font(&format!("{size}px sans-serif"));
    ctx.set_fill_style_str("#111");
    for line in &caption_lines {
        let _ = ctx.fill_text(line, size, y);
        y += size * 1.35;
    }
    let Ok(url) = canvas.to_data_url_with_type("image/png") else {
        return;
    };
    if let Ok(a) = document().create_element("a").and_then(|a| {
        a.dyn_into::<web_sys::HtmlAnchorElement>()
            .map_err(Into::into)
    }) {
        a.set_href(&url);
        a.set_attribute("data-testid", "export-link").ok();
        a.set_attribute("data-width", &canvas.width().to_string())
            .ok();
        a.set_attribute("data-height", &canvas.height().to_string())
            .ok();
        a.set_download(&format!("causeway-{}-frame{}.png", d.clip, frame + 1));
        a.click();
    }
}

/// The risk chart (the paper's Fig. 5) with canvas calls, in the box `(x0, y0, w, h)`: one bar
/// per scored object in its colour, the factual P(go) as a solid black line, the threshold
/// dashed, axis 0–1.
#[allow(clippy::too_many_arguments)]
fn draw_chart(
    ctx: &web_sys::CanvasRenderingContext2d,
    d: &ClipDetail,
    w: &WindowScores,
    threshold: f32,
    removed: Option<TrackId>,
    x0: f64,
    y0: f64,
    cw: f64,
    ch: f64,
) {
    let font = (cw / 26.0).clamp(11.0, 22.0);
    let (left, right, top, bottom) = (
        x0 + font * 3.2,
        x0 + cw - font,
        y0 + font * 3.5,
        y0 + ch - font * 3.0,
    );
    let y = |p: f64| bottom - p.clamp(0.0, 1.0) * (bottom - top);
    ctx.set_fill_style_str("#fafafa");
    ctx.fill_rect(x0, y0, cw, ch);
    ctx.set_fill_style_str("#111");
    ctx.set_font(&format!("bold {font}px sans-serif"));
    let _ = ctx.fill_text("P(go | object removed)", left, y0 + font * 1.4);
    ctx.set_font(&format!("{}px sans-serif", font * 0.85));
    let _ = ctx.fill_text(
        &format!(
            "black: Go (no intervention) {} · dashed: threshold {threshold}",
            percent(w.factual_p_go as f64)
        ),
        left,
        y0 + font * 2.6,
    );
    ctx.set_stroke_style_str("#444");
    ctx.set_line_width(1.0);
    ctx.begin_path();
    ctx.move_to(left, top);
    ctx.line_to(left, bottom);
    ctx.line_to(right, bottom);
    ctx.stroke();
    for t in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let _ = ctx.fill_text(&format!("{t}"), x0 + font * 0.4, y(t) + font * 0.3);
    }
    let n = w.scores.len().max(1) as f64;
    let slot = (right - left) / n;
    let bw = (slot * 0.7).min(font * 4.0);
    let ids: Vec<TrackId> = d.tracks.iter().map(|t| t.id).collect();
    for (i, sc) in w.scores.iter().enumerate() {
        let x = left + i as f64 * slot + (slot - bw) / 2.0;
        let p = sc.p_go_removed as f64;
        ctx.set_fill_style_str(&colour_in_clip(ids.iter().copied(), sc.track));
        ctx.fill_rect(x, y(p), bw, bottom - y(p));
        if removed == Some(sc.track) {
            ctx.set_stroke_style_str("#000");
            ctx.set_line_width(3.0);
            ctx.stroke_rect(x, y(p), bw, bottom - y(p));
        }
        ctx.set_fill_style_str("#111");
        ctx.set_font(&format!("{}px sans-serif", font * 0.8));
        let _ = ctx.fill_text(&format!("{p:.2}"), x, y(p) - font * 0.3);
        let _ = ctx.fill_text(
            &sc.track.to_string(),
            x + bw / 2.0 - font * 0.3,
            bottom + font * 1.2,
        );
    }
    ctx.set_stroke_style_str("#555");
    ctx.set_line_width(1.0);
    let _ = ctx.set_line_dash(&js_sys::Array::of2(&6.0.into(), &4.0.into()));
    ctx.begin_path();
    ctx.move_to(left, y(threshold as f64));
    ctx.line_to(right, y(threshold as f64));
    ctx.stroke();
    let _ = ctx.set_line_dash(&js_sys::Array::new());
    ctx.set_stroke_style_str("#000");
    ctx.set_line_width(3.0);
    ctx.begin_path();
    ctx.move_to(left, y(w.factual_p_go as f64));
    ctx.line_to(right, y(w.factual_p_go as f64));
    ctx.stroke();
    ctx.set_fill_style_str("#111");
    ctx.set_font(&format!("{}px sans-serif", font * 0.85));
    let _ = ctx.fill_text("object (track number)", left, bottom + font * 2.5);
}

/// Where a narrated export stands.
#[derive(Debug, Clone, PartialEq)]
enum ExportState {
    Idle,
    /// The server is rendering it.
    Busy,
    /// Saved; the object URL of the file, to save again.
    Ready(String),
    Failed(String),
}

/// "export GIF" / "export MP4": asks the server for the narrated file (issue 26:
/// `GET /api/clips/{id}/export.{gif,mp4}`), says so while the server renders, saves it, and
/// says why when it fails. The button carries the URL it fetches (`data-url`).
#[component]
fn ExportButton(url: String, file: String, format: &'static str) -> impl IntoView {
    let state = RwSignal::new(ExportState::Idle);
    let upper = format.to_ascii_uppercase();
    let fetch_url = url.clone();
    let file_name = file.clone();
    let click = move |_| {
        if state.get_untracked() == ExportState::Busy {
            return;
        }
        state.set(ExportState::Busy);
        let url = fetch_url.clone();
        let file = file_name.clone();
        spawn_local(async move {
            let next = match api::get_bytes(&url).await {
                Ok(bytes) => match save_bytes(&bytes, &file) {
                    Some(href) => ExportState::Ready(href),
                    None => ExportState::Failed("The browser could not save the file.".into()),
                },
                Err(e) => ExportState::Failed(format!("Export failed: {}", e.message)),
            };
            state.set(next);
        });
    };
    let label = upper.clone();
    view! {
        <span class="export-narrated">
            <button
                data-testid=format!("export-{format}")
                data-url=url
                aria-busy=move || (state.get() == ExportState::Busy).to_string()
                disabled=move || state.get() == ExportState::Busy
                on:click=click
            >
                {move || if state.get() == ExportState::Busy {
                    format!("rendering {label}…")
                } else {
                    format!("export {label}")
                }}
            </button>
            {move || match state.get() {
                ExportState::Ready(href) => view! {
                    <a class="export-saved" data-testid=format!("export-{format}-link") href=href download=file.clone()>
                        {format!("{upper} saved ↓")}
                    </a>
                }.into_any(),
                ExportState::Failed(message) => view! {
                    <span class="error export-error" role="alert" data-testid=format!("export-{format}-error")>{message}</span>
                }.into_any(),
                _ => ().into_any(),
            }}
        </span>
    }
}

/// Saves `bytes` as `file` through an object URL and a download link; the URL, to save again.
fn save_bytes(bytes: &[u8], file: &str) -> Option<String> {
    let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
    let blob = web_sys::Blob::new_with_u8_array_sequence(&parts).ok()?;
    let href = web_sys::Url::create_object_url_with_blob(&blob).ok()?;
    let a = document()
        .create_element("a")
        .ok()?
        .dyn_into::<web_sys::HtmlAnchorElement>()
        .ok()?;
    a.set_href(&href);
    a.set_download(file);
    a.click();
    Some(href)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_export_is_never_smaller_than_the_source_frame() {
        assert_eq!(export_scale(320), 4.0);
        assert_eq!(export_scale(640), 2.0);
        assert_eq!(export_scale(1280), 1.0);
        assert_eq!(export_scale(1920), 1.0);
        assert!(export_scale(1000) * 1000.0 >= 1280.0);
    }

    #[test]
    fn long_text_wraps_at_word_boundaries() {
        let lines = wrap("aa bb cc dd", 5.0, |t| t.len() as f64);
        assert_eq!(lines, ["aa bb", "cc dd"]);
    }
}
