//! What-if: remove any set of objects and ask the server to re-run the model.
//!
//! For a set S at the current window the panel asks for P(go | S removed) (the chart's line)
//! and P(go | S ∪ {k} removed) for every other object k (its bars), one request each, so the
//! chart stays the paper's Fig. 5 of the world without S. Every set tried stays listed with
//! its P(go): one click goes back to it (the What-If Tool's history). Its controls give the
//! focus back once clicked, so the keyboard shortcuts keep working.

use causeway_core::TrackId;
use causeway_core::api::{InterventionRequest, InterventionResponse};
use leptos::prelude::*;
use leptos::task::spawn_local;

use super::ClipState;
use crate::api;
use crate::format::percent;

#[derive(Debug, Clone, PartialEq)]
pub struct WhatIfResult {
    pub removed: Vec<TrackId>,
    pub window_end: u32,
    pub base: InterventionResponse,
    pub bars: Vec<(TrackId, f32)>,
    /// Every number came from the store's cache.
    pub all_cached: bool,
    pub elapsed_ms: f64,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub enum WhatIf {
    #[default]
    Off,
    Computing,
    Ready(WhatIfResult),
    Failed(String),
}

/// One removal set the reviewer tried.
#[derive(Debug, Clone, PartialEq)]
pub struct Tried {
    pub removed: Vec<TrackId>,
    pub window_end: u32,
    pub p_go: f32,
    pub cached: bool,
}

/// Recomputes whenever the set or the window changes (stale answers are dropped).
pub fn run(s: ClipState) {
    let generation = StoredValue::new(0u64);
    let (model, operator, id) = s.detail.with_value(|d| {
        (
            d.results
                .as_ref()
                .map(|r| r.provenance.model.sha256.clone()),
            d.results.as_ref().map(|r| r.provenance.operator),
            d.id,
        )
    });
    Effect::new(move |_| {
        let removed = s.removed.get();
        let window = s.window.get();
        generation.update_value(|g| *g += 1);
        let mine = generation.get_value();
        let Some(window) = window.filter(|_| !removed.is_empty()) else {
            s.whatif.set(WhatIf::Off);
            return;
        };
        s.whatif.set(WhatIf::Computing);
        // Every object of the window, untested ones included: a what-if is the reviewer's
        // own question, and the server answers it for any object.
        let objects = s.window_tracks();
        let model = model.clone();
        spawn_local(async move {
            let url = format!("/api/clips/{id}/interventions");
            let ask = |set: Vec<TrackId>| {
                let body = InterventionRequest {
                    model: model.clone(),
                    operator,
                    window_end: window.window.end_frame,
                    removed: set,
                };
                let url = url.clone();
                async move { api::send::<_, InterventionResponse>(api::Method::Post, &url, &body).await }
            };
            let result = async {
                let base = ask(removed.clone()).await?;
                let mut bars = Vec::new();
                let mut all_cached = base.cached;
                let mut elapsed = base.elapsed_ms;
                for &track in objects.iter().filter(|t| !removed.contains(t)) {
                    if generation.try_get_value() != Some(mine) {
                        break;
                    }
                    let mut set = removed.clone();
                    set.push(track);
                    set.sort();
                    let r = ask(set).await?;
                    all_cached &= r.cached;
                    elapsed += r.elapsed_ms;
                    bars.push((track, r.p_go));
                }
                Ok::<_, api::ApiError>(WhatIfResult {
                    removed: removed.clone(),
                    window_end: window.window.end_frame,
                    base,
                    bars,
                    all_cached,
                    elapsed_ms: elapsed,
                })
            }
            .await;
            if generation.try_get_value() != Some(mine) {
                return;
            }
            match result {
                Ok(r) => {
                    s.tried.update(|t| {
                        let entry = Tried {
                            removed: r.removed.clone(),
                            window_end: r.window_end,
                            p_go: r.base.p_go,
                            cached: r.base.cached,
                        };
                        t.retain(|e| {
                            !(e.removed == entry.removed && e.window_end == entry.window_end)
                        });
                        t.insert(0, entry);
                        t.truncate(12);
                    });
                    s.whatif.set(WhatIf::Ready(r));
                }
                Err(e) => s.whatif.set(WhatIf::Failed(e.message)),
            }
        });
    });
}

fn set_words(set: &[TrackId]) -> String {
    if set.is_empty() {
        "nothing".into()
    } else {
        set.iter()
            .map(|t| t.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[component]
pub fn WhatIfPanel(s: ClipState) -> impl IntoView {
    if !s.can_review {
        return view! { <p class="hint">"What-if removals need a reviewer's account."</p> }
            .into_any();
    }
    let toggles = move || {
        s.window.get().map(|_| {
            s.objects()
                .into_iter()
                .map(|t| {
                    let colour = s.colour(t);
                    view! {
                        <label class="toggle" class:hover=move || s.hover.get() == Some(t)
                            on:mouseenter=move |_| s.hover.set(Some(t)) on:mouseleave=move |_| s.hover.set(None)>
                            <input type="checkbox" data-testid="whatif-toggle" data-track=t.0
                                prop:checked=move || s.removed.with(|r| r.contains(&t))
                                on:change=move |_| s.toggle_removed(t) />
                            <span class="swatch" style:background=colour></span>
                            {match s.key_of(t) { Some(k) => format!("{k}. {}", s.track_name(t)), None => s.track_name(t) }}
                        </label>
                    }
                })
                .collect_view()
        })
    };
    let status = move || match s.whatif.get() {
        WhatIf::Off => {
            view! { <span class="hint">"Tick objects to remove them and re-run the model."</span> }
                .into_any()
        }
        WhatIf::Computing => {
            view! { <span class="loading">"computing with the model…"</span> }.into_any()
        }
        WhatIf::Failed(e) => view! { <span class="error">{e}</span> }.into_any(),
        WhatIf::Ready(r) => {
            let source = if r.all_cached {
                "from the cache".to_owned()
            } else {
                format!("computed by the model in {:.0} ms", r.elapsed_ms)
            };
            // Two short lines, the answer first; the provenance under it names the operator
            // (the model's name is in the tooltip and the page header).
            view! {
                <span data-testid="whatif-result" title=format!("model {}", r.base.model.name)>
                    <strong>{format!("Without {}: P(go) {}", set_words(&r.removed), percent(r.base.p_go as f64))}</strong>
                    {format!(" (was {})", percent(r.base.factual_p_go as f64))}
                    <br />
                    <span class="meta">{format!("{} · {source}", r.base.operator.as_str())}</span>
                </span>
            }
            .into_any()
        }
    };
    view! {
        // A ticked checkbox gives the focus back: the next Space plays the clip (see
        // `label::give_focus_back`).
        <div class="whatif" data-testid="whatif" on:click=move |_| super::label::give_focus_back()>
            <div class="whatif-head">
                <strong>"What if…"</strong>
                <button class="link" title="R" on:click=move |_| s.removed.set(Vec::new())>"reset"</button>
            </div>
            <div class="toggles">{toggles}</div>
            <div class="whatif-status">{status}</div>
            // The sets tried, as one wrapping row of chips (the panel's height is bounded, and a
            // list of sentences ran past its bottom edge); each chip's tooltip says it in full.
            <Show when=move || s.tried.with(|t| !t.is_empty())>
                <div class="tried-row">
                    <span class="meta">"Tried:"</span>
                    <ol class="tried" data-testid="whatif-history">
                        {move || s.tried.get().into_iter().map(|t| {
                            let end = t.window_end;
                            let full = format!(
                                "P(go) without {} at frame {}: {}{}",
                                set_words(&t.removed),
                                end + 1,
                                percent(t.p_go as f64),
                                if t.cached { " (from the cache)" } else { "" }
                            );
                            let short = format!("−{} (frame {}): {}", set_words(&t.removed), end + 1, percent(t.p_go as f64));
                            let set = t.removed.clone();
                            let current = move || {
                                s.removed.with(|r| *r == t.removed)
                                    && s.window.with(|w| w.as_ref().map(|w| w.window.end_frame) == Some(end))
                            };
                            view! {
                                <li class:current=current><button class="link" title=full on:click=move |_| {
                                    s.frame.set(end);
                                    s.removed.set(set.clone());
                                }>{short}</button></li>
                            }
                        }).collect_view()}
                    </ol>
                </div>
            </Show>
        </div>
    }
    .into_any()
}
