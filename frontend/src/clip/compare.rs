//! Model A against model B on this clip (issue 26 item 2): the two models' risk bars for the
//! same window side by side, and each one's verdict at its judged window.
//!
//! Why it is shaped so: two small charts with one y axis and one object order, each titled
//! "Model A (name)" / "Model B (name)", rather than interleaved bars: a reader compares the
//! same object across the two by position and can never take one model's bar for the other's.
//! B is chosen here or in the clips grid (`model_b=` in the URL, like `model=`); its numbers
//! are its own clip detail (`/api/clips/{id}?model=B`), so the verdicts are the server's, the
//! same as in B's clip list. Both charts read the window that ends at the shown frame (the
//! nearest earlier one where a model has none there: [`super::window_at`]); a model whose
//! window is another says which frames it reads.

use causeway_core::TrackId;
use causeway_core::api::{ClipDetail, Verdict, WindowScores};
use causeway_core::paired::PairedClass;
use leptos::prelude::*;
use leptos::task::spawn_local;

use super::{ClipState, window_at};
use crate::api;
use crate::format::percent;
use crate::route;

const W: f64 = 170.0;
const H: f64 = 190.0;
const LEFT: f64 = 30.0;
const TOP: f64 = 14.0;
const BOTTOM: f64 = 22.0;

fn y(p: f64) -> f64 {
    TOP + (1.0 - p.clamp(0.0, 1.0)) * (H - TOP - BOTTOM)
}

/// The objects both charts show, in one order: A's window's, then any only B scored.
pub fn shared_objects(a: Option<&WindowScores>, b: Option<&WindowScores>) -> Vec<TrackId> {
    let mut out: Vec<TrackId> = a
        .map(|w| w.scores.iter().map(|s| s.track).collect())
        .unwrap_or_default();
    for t in b.iter().flat_map(|w| w.scores.iter().map(|s| s.track)) {
        if !out.contains(&t) {
            out.push(t);
        }
    }
    out
}

/// How B's verdict relates to A's, in words ("" unless both have one).
pub fn class_words(a: Option<Verdict>, b: Option<Verdict>) -> Option<(&'static str, &'static str)> {
    let class = PairedClass::of(a?, b?);
    Some(match class {
        PairedClass::Fixed => ("fixed", "Fixed: model B is right where model A is not."),
        PairedClass::Broken => ("broken", "Broken: model A is right, model B is not."),
        PairedClass::StillWrong => ("still_wrong", "Still wrong: neither model is right."),
        PairedClass::BothRight => ("both_right", "Both models are right."),
    })
}

fn verdict_word(v: Option<Verdict>) -> &'static str {
    match v {
        Some(Verdict::Correct) => "correct",
        Some(Verdict::Wrong) => "wrong",
        Some(Verdict::Abstained) => "abstained",
        None => "no verdict",
    }
}

/// One model's chart: its bars for `objects` in `window`, and its factual P(go) line.
fn mini_chart(
    s: ClipState,
    which: &'static str,
    window: Option<WindowScores>,
    objects: &[TrackId],
    threshold: f64,
) -> AnyView {
    let Some(window) = window else {
        return view! { <p class="empty" data-testid=format!("compare-{which}-empty")>"No scores for this frame."</p> }.into_any();
    };
    let n = objects.len().max(1) as f64;
    let w_total = W.max(LEFT + 8.0 + n * 24.0);
    let slot = (w_total - LEFT - 6.0) / n;
    let bw = (slot * 0.7).min(30.0);
    let bars = objects
        .iter()
        .enumerate()
        .map(|(i, &track)| {
            let x = LEFT + 3.0 + i as f64 * slot + (slot - bw) / 2.0;
            let tick = s.track_number(track);
            let name = s.track_name(track);
            match window.scores.iter().find(|sc| sc.track == track) {
                Some(sc) => {
                    let p = sc.p_go_removed as f64;
                    let top = y(p);
                    view! {
                        <g data-testid=format!("compare-bar-{which}") data-track=track.0 data-p-go=format!("{p:.6}")>
                            <title>{format!("Model {}: {name}, P(go) {} with it removed", which.to_uppercase(), percent(p))}</title>
                            <rect x=x y=top width=bw height=(y(0.0) - top).max(0.5) fill=s.colour(track) />
                            <text x=x + bw / 2.0 y=H - BOTTOM + 12.0 class="tick" text-anchor="middle">{tick}</text>
                        </g>
                    }
                    .into_any()
                }
                None => view! {
                    <g data-testid=format!("compare-unscored-{which}") data-track=track.0>
                        <title>{format!("Model {}: no score for {name} in this window", which.to_uppercase())}</title>
                        <rect x=x y=y(1.0) width=bw height=y(0.0) - y(1.0) fill="none" stroke=s.colour(track) stroke-dasharray="1 3" />
                        <text x=x + bw / 2.0 y=H - BOTTOM + 12.0 class="tick" text-anchor="middle">{tick}</text>
                    </g>
                }
                .into_any(),
            }
        })
        .collect_view();
    let line = window.factual_p_go as f64;
    view! {
        <svg class="compare-chart" viewBox=format!("0 0 {w_total} {H}") data-testid=format!("compare-chart-{which}")>
            {[0.0, 0.5, 1.0].into_iter().map(|t| view! {
                <text x=LEFT - 4.0 y=y(t) + 3.5 class="tick" text-anchor="end">{format!("{t}")}</text>
            }).collect_view()}
            <line x1=LEFT y1=y(0.0) x2=LEFT y2=y(1.0) stroke="#444" />
            <line x1=LEFT y1=y(0.0) x2=w_total - 3.0 y2=y(0.0) stroke="#444" />
            {bars}
            <line x1=LEFT y1=y(threshold) x2=w_total - 3.0 y2=y(threshold) stroke="#555" stroke-dasharray="4 3" />
            <line x1=LEFT y1=y(line) x2=w_total - 3.0 y2=y(line) stroke="#000" stroke-width="2.5" data-testid=format!("compare-go-{which}") data-p-go=format!("{line:.6}") />
        </svg>
    }
    .into_any()
}

/// A model's verdict line under its chart, worded as the model's answer.
fn verdict_line(s: ClipState, d: &ClipDetail) -> String {
    let Some(r) = &d.results else {
        return "no results on this clip".into();
    };
    let j = &r.judgement;
    let named = match j.predicted {
        Some(t) => format!("it blames {}", s.track_name(t)),
        None => "it blames no object".into(),
    };
    format!(
        "{} at frame {} — {named}",
        verdict_word(j.verdict),
        j.frame + 1
    )
}

#[component]
pub fn ComparePanel(s: ClipState) -> impl IntoView {
    let loc = route::location();
    let (id, a_name, operator, others) = s.detail.with_value(|d| {
        let a = d.results.as_ref().map(|r| r.provenance.model.name.clone());
        // (name, sha256): the graph says what the model was trained with (issue 28).
        let mut others: Vec<(String, String)> = d
            .available
            .iter()
            .map(|(m, _)| (m.name.clone(), m.sha256.clone()))
            .filter(|(n, _)| Some(n) != a.as_ref())
            .collect();
        others.dedup_by(|x, y| x.0 == y.0);
        (
            d.id,
            a,
            d.results.as_ref().map(|r| r.provenance.operator),
            others,
        )
    });
    let model_b = Memo::new(move |_| route::get(&loc.pairs(), "model_b").map(str::to_owned));
    let detail_b = RwSignal::new(None::<Result<ClipDetail, api::ApiError>>);
    Effect::new(move |_| {
        let Some(b) = model_b.get() else {
            detail_b.set(None);
            return;
        };
        detail_b.set(None);
        let op = operator
            .map(|o| format!("&operator={}", o.as_str()))
            .unwrap_or_default();
        spawn_local(async move {
            let got =
                api::get::<ClipDetail>(&format!("/api/clips/{id}?model={}{op}", api::q(&b))).await;
            let _ = detail_b.try_set(Some(got));
        });
    });
    let choose = move |ev: leptos::ev::Event| {
        let v = event_target_value(&ev);
        let pairs = route::with(&route::location().pairs_untracked(), "model_b", &v);
        route::navigate(&format!(
            "{}?{}",
            route::location().path.get_untracked(),
            route::encode_query(&pairs)
        ));
    };
    let a_label = a_name.clone().unwrap_or_else(|| "none".into());
    let models = crate::supervision::model_list();
    let picker = {
        let current = model_b.get_untracked();
        view! {
            <label class="compare-pick">
                <span>"Compare with model B"</span>
                <select data-testid="compare-model-b" on:change=choose>
                    <option value="" selected=current.is_none()>"— none —"</option>
                    {others.into_iter().map(|(m, sha)| {
                        let sel = current.as_deref() == Some(m.as_str());
                        let label = {
                            let m = m.clone();
                            move || models.with(|l| match crate::supervision::of_model(l, &sha) {
                                Some(s) => crate::supervision::option_label(&m, &s),
                                None => m.clone(),
                            })
                        };
                        view! { <option value=m.clone() selected=sel>{label}</option> }
                    }).collect_view()}
                </select>
            </label>
        }
    };
    let threshold = s.threshold() as f64;
    let body = move || {
        model_b.get()?;
        Some(match detail_b.get() {
            None => view! { <p class="loading">"Loading model B's numbers (scoring the clip first if it has none)…"</p> }.into_any(),
            Some(Err(e)) => view! { <p class="error" data-testid="compare-error">{format!("Model B: {}", e.message)}</p> }.into_any(),
            Some(Ok(b)) => {
                let frame = s.frame.get();
                let wa = s.window.get();
                let b_windows = b.results.as_ref().map(|r| r.windows.clone()).unwrap_or_default();
                let wb = window_at(&b_windows, frame);
                let objects = shared_objects(wa.as_ref(), wb.as_ref());
                let b_name = b.results.as_ref().map_or_else(|| "none".to_owned(), |r| r.provenance.model.name.clone());
                let va = s.detail.with_value(|d| d.results.as_ref().and_then(|r| r.judgement.verdict));
                let vb = b.results.as_ref().and_then(|r| r.judgement.verdict);
                let class = class_words(va, vb);
                let line_a = s.detail.with_value(|d| verdict_line(s, d));
                let line_b = verdict_line(s, &b);
                let frames_of = |w: &Option<WindowScores>| w.as_ref().map(|w| format!("frames {}–{}", w.window.start_frame() + 1, w.window.end_frame + 1));
                let (fa, fb) = (frames_of(&wa), frames_of(&wb));
                let window_note = if fa == fb {
                    fa.map(|f| format!("Same window for both: {f}."))
                } else {
                    Some(format!("Windows differ: model A reads {}, model B {}.", fa.unwrap_or_else(|| "none".into()), fb.unwrap_or_else(|| "none".into())))
                };
                let pa = wa.as_ref().map(|w| percent(w.factual_p_go as f64)).unwrap_or_else(|| "–".into());
                let pb = wb.as_ref().map(|w| percent(w.factual_p_go as f64)).unwrap_or_else(|| "–".into());
                view! {
                    {class.map(|(kind, words)| view! { <p class=format!("compare-class c-{kind}") data-testid="compare-class" data-class=kind>{words}" (each at its judged window, against the ground truth)"</p> })}
                    <div class="compare-pair">
                        <div class="compare-side" data-testid="compare-side-a">
                            <h3>{format!("Model A ({})", a_label.clone())}</h3>
                            {mini_chart(s, "a", wa.clone(), &objects, threshold)}
                            <p class="meta">{format!("Go line (no removal): {pa}")}</p>
                            <p class="meta" data-testid="compare-verdict-a">{format!("Model A's verdict: {line_a}")}</p>
                        </div>
                        <div class="compare-side" data-testid="compare-side-b">
                            <h3>{format!("Model B ({b_name})")}</h3>
                            {mini_chart(s, "b", wb.clone(), &objects, threshold)}
                            <p class="meta">{format!("Go line (no removal): {pb}")}</p>
                            <p class="meta" data-testid="compare-verdict-b">{format!("Model B's verdict: {line_b}")}</p>
                        </div>
                    </div>
                    {window_note.map(|n| view! { <p class="note">{n}" Bars: P(go) with that object removed; black line: P(go) with nothing removed; dashed: the 0.5 threshold."</p> })}
                }
                .into_any()
            }
        })
    };
    view! {
        <figure class="chart-box compare-box" data-testid="compare-panel">
            <figcaption>"Two models, same clip" {picker}</figcaption>
            {body}
        </figure>
    }
}

#[cfg(test)]
mod tests {
    use causeway_core::WindowRef;
    use causeway_core::inference::TrackScore;

    use super::*;

    fn window(tracks: &[u32]) -> WindowScores {
        WindowScores {
            window: WindowRef {
                end_frame: 4,
                len: 3,
            },
            factual_p_go: 0.2,
            scores: tracks
                .iter()
                .map(|&t| TrackScore {
                    track: TrackId(t),
                    p_go_removed: 0.5,
                })
                .collect(),
            risk_object: None,
            abstaining_risk_object: None,
        }
    }

    #[test]
    fn both_charts_share_one_object_order_a_first() {
        let a = window(&[3, 1]);
        let b = window(&[1, 7]);
        assert_eq!(
            shared_objects(Some(&a), Some(&b)),
            vec![TrackId(3), TrackId(1), TrackId(7)]
        );
        assert_eq!(shared_objects(None, Some(&b)), vec![TrackId(1), TrackId(7)]);
    }

    #[test]
    fn the_class_is_worded_only_when_both_have_a_verdict() {
        use Verdict::*;
        assert_eq!(
            class_words(Some(Wrong), Some(Correct)).map(|c| c.0),
            Some("fixed")
        );
        assert_eq!(
            class_words(Some(Correct), Some(Abstained)).map(|c| c.0),
            Some("broken")
        );
        assert_eq!(class_words(None, Some(Correct)), None);
    }
}
