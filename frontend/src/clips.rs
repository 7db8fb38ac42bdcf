//! The clip list: a filter sidebar (with how many clips each value would keep) and a grid of
//! thumbnails carrying each clip's verdict and margin.
//!
//! Why it is shaped so: the URL's query *is* the filter — the sidebar only rewrites it, and the
//! list is fetched from `/api/clips?<the same query>` — so a filtered view can be bookmarked
//! and shared, and J / K in the clip view walk the same list. A card's link carries the filter
//! too (`filter=`, [`crate::session::FILTER_KEY`]), so a reload of the clip keeps "3 of 7".
//!
//! Two models (issue 26 item 2): with a model B chosen (`model_b=`), the grid is A's list from
//! `/api/compare/clips` (every filter still applies to A's verdicts), each card carries B's
//! verdict and how it relates to A's, the sidebar gains the "changed" facet (fixed, broken,
//! still wrong, changed its risk object) and the sort by |ΔP(go)| between the two. The other
//! facets then count A's filtered clips before the "changed" choice.
//!
//! Opened without a split, the grid shows the split the model has results for when another
//! split has none ([`scored_split`]): a reviewer came to see verdicts, not hundreds of "not
//! scored yet" cards. The choice is written into the URL and said above the grid; clearing the
//! split filter shows every clip.

use causeway_core::Operator;
use causeway_core::api::{
    ClipDiff, ClipList, ClipListItem, ComparedClips, DatasetInfo, ModelInfo, ModelRef, Verdict,
};
use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;
use crate::format::{percent, wire, words};
use crate::route;
use crate::session::session;

const PAGE: u64 = 48;

/// The query keys the list route understands (anything else in the URL is not sent).
pub const FILTER_KEYS: &[&str] = &[
    "dataset",
    "split",
    "scenario",
    "cause",
    "model",
    "operator",
    "verdict",
    "iou",
    "margin_below",
    "reviewed",
    "bucket",
    "labelled",
    "sort",
    // Two models (issue 26): model B and the "changed" facet.
    "model_b",
    "changed",
];

/// What the grid knows of model B (when one is chosen): each shown clip's diff, the "changed"
/// facet's counts, and which model B is.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub diffs: Vec<ClipDiff>,
    pub changed: Vec<(String, u64)>,
    pub b: ModelRef,
}

/// The "changed" facet's values in words: always as "model B" against "model A".
pub fn changed_words(value: &str) -> String {
    match value {
        "fixed" => "fixed by B (A wrong, B right)".into(),
        "broken" => "broken by B (A right, B wrong)".into(),
        "still_wrong" => "still wrong (neither right)".into(),
        "both_right" => "both right".into(),
        "changed_object" => "B names another risk object".into(),
        other => words(other),
    }
}

/// The query of `pairs` switched to one queue tab: `Some("false")` the clips that need a
/// label, `Some("true")` the labelled ones, `None` all. The "needs a label" queue comes in its
/// own order — the clips the model is least sure of first (|factual P(go) − threshold| at the
/// judged window), where a reviewer's time tells the most — which goes away with it; the
/// other filters stay; paging starts again.
pub fn queue_query(pairs: &[(String, String)], labelled: Option<&str>) -> String {
    let mut out = route::with(pairs, "offset", "");
    out = route::with(&out, "labelled", labelled.unwrap_or(""));
    let sort = route::get(&out, "sort").map(str::to_owned);
    if labelled == Some("false") {
        out = route::with(&out, "sort", "uncertain");
    } else if sort.as_deref() == Some("uncertain") {
        out = route::with(&out, "sort", "");
    }
    route::encode_query(&out)
}

/// The split to open the grid on: the one with the most judged clips (`judged`: split → clips
/// with a verdict), when some split of `all` (split → clips) has none judged; `None` when
/// every split has verdicts (nothing to hide) or none has (nothing to prefer). Ties go to
/// test, then val, then train.
pub fn scored_split(all: &[(String, u64)], judged: &[(String, u64)]) -> Option<String> {
    let judged_in = |split: &str| {
        judged
            .iter()
            .filter(|(s, _)| s == split)
            .map(|(_, n)| *n)
            .sum::<u64>()
    };
    let some_unjudged = all.iter().any(|(s, n)| *n > 0 && judged_in(s) == 0);
    if !some_unjudged {
        return None;
    }
    let rank = |s: &str| match s {
        "test" => 0,
        "val" => 1,
        "train" => 2,
        _ => 3,
    };
    all.iter()
        .map(|(s, _)| (judged_in(s), s))
        .filter(|(n, _)| *n > 0)
        .max_by(|(na, a), (nb, b)| na.cmp(nb).then(rank(b).cmp(&rank(a))))
        .map(|(_, s)| s.clone())
}

pub fn filter_query(pairs: &[(String, String)]) -> String {
    let kept: Vec<(String, String)> = pairs
        .iter()
        .filter(|(k, _)| FILTER_KEYS.contains(&k.as_str()))
        .cloned()
        .collect();
    route::encode_query(&kept)
}

#[component]
pub fn ClipsPage() -> impl IntoView {
    let loc = route::location();
    let session = session();
    let list = RwSignal::new(None::<Result<ClipList, api::ApiError>>);
    let datasets = RwSignal::new(Vec::<DatasetInfo>::new());
    let models = RwSignal::new(Vec::<ModelInfo>::new());
    // The data sets again whenever an upload's clips were imported: the new data set belongs
    // in the filter's list at once, not after a reload.
    Effect::new(move |_| {
        crate::upload::imports().track();
        spawn_local(async move {
            if let Ok(d) = api::get("/api/datasets").await {
                datasets.set(d);
            }
        });
    });
    spawn_local(async move {
        if let Ok(m) = api::get("/api/models").await {
            models.set(m);
        }
    });
    // Opened with no split, verdict, bucket or queue chosen: find the split with results first
    // (see `scored_split`), and fetch the list only then (no flash of unscored cards).
    let opened_with = loc.pairs_untracked();
    let choose_split = ["split", "labelled", "verdict", "bucket"]
        .iter()
        .all(|k| route::get(&opened_with, k).is_none());
    let ready = RwSignal::new(!choose_split);
    let auto_split = RwSignal::new(None::<String>);
    if choose_split {
        let base = filter_query(&opened_with);
        spawn_local(async move {
            let sep = if base.is_empty() { "" } else { "&" };
            let mut all = Vec::new();
            let mut judged = Vec::new();
            if let Ok(l) = api::get::<ClipList>(&format!("/api/clips?{base}{sep}limit=1")).await {
                all = l.facets.split;
                for verdict in ["correct", "wrong", "abstained"] {
                    let url = format!("/api/clips?{base}{sep}verdict={verdict}&limit=1");
                    if let Ok(l) = api::get::<ClipList>(&url).await {
                        judged.extend(l.facets.split);
                    }
                }
            }
            if let Some(split) = scored_split(&all, &judged) {
                // Still the page it was opened as (the reviewer may have moved on meanwhile).
                let now = route::location().pairs_untracked();
                if route::location().path.get_untracked() == "/clips"
                    && route::get(&now, "split").is_none()
                {
                    route::replace_query(&route::with(&now, "split", &split));
                    let _ = auto_split.try_set(Some(split));
                }
            }
            let _ = ready.try_set(true);
        });
    }
    let query = Memo::new(move |_| {
        let pairs = loc.pairs();
        (
            filter_query(&pairs),
            route::get(&pairs, "offset")
                .and_then(|o| o.parse::<u64>().ok())
                .unwrap_or(0),
        )
    });
    let comparison = RwSignal::new(None::<Comparison>);
    let generation = StoredValue::new(0u64);
    Effect::new(move |_| {
        crate::upload::imports().track(); // an upload's clips were imported: fetch again
        if !ready.get() {
            return;
        }
        let (filter, offset) = query.get();
        session.last_filter.set(filter.clone());
        generation.update_value(|g| *g += 1);
        let mine = generation.get_value();
        let compared = route::get(&route::parse_query(&filter), "model_b").is_some();
        spawn_local(async move {
            let sep = if filter.is_empty() { "" } else { "&" };
            let (r, c) = if compared {
                // A's list with each clip's diff against B (the same filters, plus `changed`).
                match api::get::<ComparedClips>(&format!(
                    "/api/compare/clips?{filter}{sep}limit={PAGE}&offset={offset}"
                ))
                .await
                {
                    Ok(got) => (
                        Ok(got.list),
                        Some(Comparison {
                            diffs: got.diffs,
                            changed: got.changed,
                            b: got.b,
                        }),
                    ),
                    Err(e) => (Err(e), None),
                }
            } else {
                let r = api::get::<ClipList>(&format!(
                    "/api/clips?{filter}{sep}limit={PAGE}&offset={offset}"
                ))
                .await;
                (r, None)
            };
            if generation.try_get_value() == Some(mine) {
                comparison.set(c);
                list.set(Some(r));
            }
        });
    });
    view! {
        <div class="clips-layout">
            <FilterSidebar list=list datasets=datasets models=models comparison=comparison />
            <section class="clip-grid-wrap">
                <crate::upload::UploadPanel />
                <QueueTabs list=list />
                {move || auto_split.get().filter(|s| route::get(&loc.pairs(), "split") == Some(s.as_str())).map(|s| view! {
                    <p class="hint" data-testid="auto-split">
                        {format!("Showing split {s}: the split with the model's verdicts (the others are not scored yet). Clear \u{201c}Split\u{201d} on the left to see every clip.")}
                    </p>
                })}
                {move || match list.get() {
                    None => view! { <p class="loading">"Loading clips…"</p> }.into_any(),
                    Some(Err(e)) => view! { <p class="error">{e.message}</p> }.into_any(),
                    Some(Ok(l)) => view! { <ClipGrid list=l offset=query.get().1 comparison=comparison.get_untracked() models=models /> }.into_any(),
                }}
            </section>
        </div>
    }
}

/// All clips, the "needs a label" queue, the labelled ones: tabs over the grid, each with its
/// count from the facets (`labelled` / `needs_label`), the choice in the URL (`labelled=`).
#[component]
fn QueueTabs(list: RwSignal<Option<Result<ClipList, api::ApiError>>>) -> impl IntoView {
    let loc = route::location();
    let count = move |value: &'static str| {
        list.with(|l| match l {
            Some(Ok(l)) => l
                .facets
                .labelled
                .iter()
                .find(|(k, _)| k == value)
                .map(|(_, n)| *n)
                .or_else(|| (!l.facets.labelled.is_empty()).then_some(0)),
            _ => None,
        })
    };
    let tab = move |labelled: Option<&'static str>,
                    text: &'static str,
                    facet: Option<&'static str>,
                    testid: &'static str| {
        let on = move || route::get(&loc.pairs(), "labelled") == labelled;
        view! {
            <button
                class="tab"
                class:on=on
                data-testid=testid
                on:click=move |_| route::navigate(&format!("/clips?{}", queue_query(&loc.pairs(), labelled)))
            >
                {text}
                {move || facet.and_then(count).map(|n| view! { <span class="count num" data-testid=format!("{testid}-count")>{n}</span> })}
            </button>
        }
    };
    view! {
        <div class="tabs queue-tabs" data-testid="queue-tabs">
            {tab(None, "All clips", None, "queue-all")}
            {tab(Some("false"), "Needs a label", Some("needs_label"), "queue-needs-label")}
            {tab(Some("true"), "Labelled", Some("labelled"), "queue-labelled")}
            <Show when=move || route::get(&loc.pairs(), "labelled") == Some("false")>
                <span class="hint">"No ground truth yet. Ordered by how unsure the model is (factual P(go) nearest the threshold first); clips no model has scored come last."</span>
            </Show>
        </div>
    }
}

/// One facet: its values with counts; clicking a value filters on it, clicking again clears it.
#[component]
fn FacetGroup(title: &'static str, key: &'static str, values: Vec<(String, u64)>) -> impl IntoView {
    let loc = route::location();
    let active = move || route::get(&loc.pairs(), key).map(str::to_owned);
    view! {
        <fieldset class="facet" data-testid=format!("facet-{key}")>
            <legend>
                {title}
                {move || active().map(|_| view! {
                    <button class="link clear" on:click=move |_| route::navigate(&format!("/clips?{}", route::encode_query(&route::with(&route::with(&loc.pairs(), key, ""), "offset", "")))) >"clear"</button>
                })}
            </legend>
            {values
                .into_iter()
                .map(|(value, n)| {
                    let v = value.clone();
                    let v2 = value.clone();
                    let label = match (key, value.as_str()) {
                        ("bucket", _) => causeway_core::api::Bucket::parse(&value)
                            .map(|b| b.describe().to_owned())
                            .unwrap_or_else(|| words(&value)),
                        // The wire says true/false; a reviewer reads a state.
                        ("reviewed", "true") => "reviewed".to_owned(),
                        ("reviewed", "false") => "not reviewed".to_owned(),
                        // No verdict: no model result, or no ground truth to judge it by.
                        ("verdict", "no result") => "no verdict".to_owned(),
                        ("cause", "unlabelled") => "no ground truth".to_owned(),
                        ("changed", v) => changed_words(v),
                        _ => words(&value),
                    };
                    view! {
                        <button
                            class="facet-value"
                            data-testid=format!("filter-{key}-{value}")
                            class:on=move || active().as_deref() == Some(v.as_str())
                            on:click=move |_| {
                                let now = active();
                                let next = if now.as_deref() == Some(v2.as_str()) { "" } else { v2.as_str() };
                                let pairs = route::with(&route::with(&loc.pairs(), key, next), "offset", "");
                                route::navigate(&format!("/clips?{}", route::encode_query(&pairs)));
                            }
                        >
                            <span>{label}</span>
                            <span class="count">{n}</span>
                        </button>
                    }
                })
                .collect_view()}
        </fieldset>
    }
}

/// A `<select>` that writes one query key.
#[component]
fn SelectFilter(
    title: &'static str,
    key: &'static str,
    options: Signal<Vec<(String, String)>>,
    any: &'static str,
) -> impl IntoView {
    let loc = route::location();
    view! {
        <label class="select-filter">
            <span>{title}</span>
            <select
                data-testid=format!("select-{key}")
                on:change=move |ev| {
                    let pairs = route::with(&route::with(&loc.pairs(), key, &event_target_value(&ev)), "offset", "");
                    route::navigate(&format!("/clips?{}", route::encode_query(&pairs)));
                }
            >
                <option value="" selected=move || route::get(&loc.pairs(), key).is_none()>{any}</option>
                {move || {
                    let current = route::get(&loc.pairs(), key).map(str::to_owned);
                    options
                        .get()
                        .into_iter()
                        .map(|(value, label)| {
                            let sel = current.as_deref() == Some(value.as_str());
                            view! { <option value=value selected=sel>{label}</option> }
                        })
                        .collect_view()
                }}
            </select>
        </label>
    }
}

#[component]
fn FilterSidebar(
    list: RwSignal<Option<Result<ClipList, api::ApiError>>>,
    datasets: RwSignal<Vec<DatasetInfo>>,
    models: RwSignal<Vec<ModelInfo>>,
    comparison: RwSignal<Option<Comparison>>,
) -> impl IntoView {
    let loc = route::location();
    let dataset_options = Signal::derive(move || {
        datasets
            .get()
            .into_iter()
            .map(|d| (d.name.clone(), format!("{} ({})", d.name, d.clips)))
            .collect()
    });
    let model_options = Signal::derive(move || {
        models
            .get()
            .into_iter()
            .map(|m| {
                let note = if m.stale {
                    " (superseded)"
                } else if m.served {
                    ""
                } else {
                    " (stored results only)"
                };
                // What it was trained with, beside its name (issue 28).
                let label = crate::supervision::option_label(&m.name, &m.supervision);
                (m.name.clone(), format!("{label}{note}"))
            })
            .collect()
    });
    let operator_options = Signal::derive(|| {
        Operator::ALL
            .iter()
            .map(|o| (o.as_str().to_owned(), o.as_str().to_owned()))
            .collect()
    });
    let margin_options = Signal::derive(|| {
        ["0.05", "0.1", "0.2", "0.3"]
            .iter()
            .map(|m| (m.to_string(), format!("below {m}")))
            .collect()
    });
    let sort_options = Signal::derive(move || {
        let mut options = vec![
            ("clip", "clip id"),
            ("margin", "margin, smallest first"),
            ("-margin", "margin, largest first"),
            ("p_go", "factual P(go), lowest first"),
            ("scenario", "scenario"),
            ("uncertain", "model least sure first"),
        ];
        // Only with a model B: |ΔP(go)| between the two at each one's judged window.
        if route::get(&loc.pairs(), "model_b").is_some() {
            options.push(("-delta_p_go", "|ΔP(go)| A vs B, largest first"));
            options.push(("delta_p_go", "|ΔP(go)| A vs B, smallest first"));
        }
        options
            .iter()
            .map(|(v, l)| (v.to_string(), l.to_string()))
            .collect()
    });
    view! {
        <aside class="sidebar" data-testid="filters">
            <SelectFilter title="Data set" key="dataset" options=dataset_options any="all data sets" />
            <SelectFilter title="Model (A)" key="model" options=model_options any="first served model" />
            <SelectFilter title="Compare with model B" key="model_b" options=model_options any="no model B" />
            <SelectFilter title="Operator" key="operator" options=operator_options any="conv-mask (default)" />
            <SelectFilter title="Margin" key="margin_below" options=margin_options any="any margin" />
            <SelectFilter title="Sort" key="sort" options=sort_options any="clip id" />
            {move || {
                list.with(|l| match l {
                    Some(Ok(l)) => {
                        let f = l.facets.clone();
                        let changed = comparison.get().map(|c| c.changed);
                        let compared = changed.is_some();
                        view! {
                            {changed.map(|values| view! { <FacetGroup title="Changed, A → B" key="changed" values=values /> })}
                            <FacetGroup title=if compared { "Verdict of model A" } else { "Verdict" } key="verdict" values=f.verdict />
                            <FacetGroup title="Triage" key="bucket" values=f.bucket />
                            <FacetGroup title="Scenario" key="scenario" values=f.scenario />
                            <FacetGroup title="Cause" key="cause" values=f.cause />
                            <FacetGroup title="Split" key="split" values=f.split />
                            <FacetGroup title="Reviewed" key="reviewed" values=f.reviewed />
                        }
                        .into_any()
                    }
                    _ => ().into_any(),
                })
            }}
        </aside>
    }
}

/// A card's verdict: its class and words. A clip without ground truth has nothing to be
/// right or wrong about, so it says so instead of "not scored".
fn verdict_words(v: Option<Verdict>, labelled: bool) -> (&'static str, &'static str) {
    match v {
        _ if !labelled => ("unlabelled", "no ground truth — needs a label"),
        Some(Verdict::Correct) => ("correct", "✓ correct"),
        Some(Verdict::Wrong) => ("wrong", "✗ wrong"),
        Some(Verdict::Abstained) => ("abstained", "– abstained"),
        None => ("none", "not scored yet"),
    }
}

#[component]
fn ClipGrid(
    list: ClipList,
    offset: u64,
    comparison: Option<Comparison>,
    models: RwSignal<Vec<ModelInfo>>,
) -> impl IntoView {
    let loc = route::location();
    let total = list.total;
    let shown = list.items.len() as u64;
    // Each model named with what it was trained with (issue 28), once the model list is in.
    let named = move |m: &ModelRef| {
        models.with(|l| match crate::supervision::of_model(l, &m.sha256) {
            Some(s) => format!("{} ({})", m.name, s.short()),
            None => m.name.clone(),
        })
    };
    let all_unlabelled = list.items.iter().all(|i| !i.labelled);
    let (model, operator) = (list.model.clone(), list.operator);
    let model_b = comparison.as_ref().map(|c| c.b.clone());
    let model_note = move || match &model {
        // A page of clips without ground truth has the model's numbers but no verdict.
        Some(m) if all_unlabelled => format!(
            "the model's numbers: {} · {} (no verdicts without ground truth)",
            named(m),
            operator.as_str()
        ),
        Some(m) => match &model_b {
            Some(b) => format!(
                "model A: {} · {}; each card also says what model B ({}) answers",
                named(m),
                operator.as_str(),
                named(b)
            ),
            None => format!("verdicts of {} · {}", named(m), operator.as_str()),
        },
        None => "no model has results for these clips yet".into(),
    };
    let page_link = move |to: u64| {
        let pairs = route::with(
            &loc.pairs_untracked(),
            "offset",
            &if to == 0 {
                String::new()
            } else {
                to.to_string()
            },
        );
        format!("/clips?{}", route::encode_query(&pairs))
    };
    if list.items.is_empty() {
        let text = if route::get(&loc.pairs_untracked(), "labelled") == Some("false") {
            "No clip in this filter needs a label: every one has ground truth."
        } else {
            "No clip matches this filter. Clear a filter on the left to see more."
        };
        return view! { <p class="empty" data-testid="clip-count">{text}</p> }.into_any();
    }
    view! {
        <div class="grid-head">
            <span data-testid="clip-count">{format!("{}–{} of {total} clips", offset + 1, offset + shown)}</span>
            <span class="hint" data-testid="grid-model-note">{model_note}</span>
            <span class="spacer"></span>
            {(offset > 0).then(|| view! { <a class="button" href=page_link(offset.saturating_sub(PAGE))>"← previous"</a> })}
            {(offset + shown < total).then(|| view! { <a class="button" href=page_link(offset + PAGE)>"next →"</a> })}
        </div>
        <div class="clip-grid">
            {list.items.into_iter().map(|item| {
                let diff = comparison.as_ref().and_then(|c| c.diffs.iter().find(|d| d.id == item.id).cloned());
                view! { <ClipCard item=item diff=diff /> }
            }).collect_view()}
        </div>
    }
    .into_any()
}

#[component]
fn ClipCard(item: ClipListItem, diff: Option<ClipDiff>) -> impl IntoView {
    let loc = route::location();
    let (class, words_) = verdict_words(item.verdict, item.labelled);
    // Beside model B's lines, model A's own are named as A's.
    let whose_a = if diff.is_some() { "A: " } else { "" };
    let words_ = format!("{whose_a}{words_}");
    let pairs = loc.pairs_untracked();
    let mut carry: Vec<(String, String)> = pairs
        .iter()
        .filter(|(k, _)| k == "model" || k == "operator" || k == "model_b")
        .cloned()
        .collect();
    // The filter the card was found in, so the clip's "n of m" and J / K survive a reload.
    carry.push((crate::session::FILTER_KEY.to_owned(), filter_query(&pairs)));
    let q = route::encode_query(&carry);
    // The clip's named URL (issue 25), its key remembered so the link opens without a lookup.
    route::remember_clip(item.id, &item.dataset, &item.clip);
    let path = route::clip_path(item.id, &item.dataset, &item.clip);
    let href = if q.is_empty() {
        path
    } else {
        format!("{path}?{q}")
    };
    let margin = item
        .margin
        .map(|m| format!("margin {m:.2}"))
        .unwrap_or_default();
    // On a clip without ground truth the number is the model's and nothing else: say whose.
    let p_go = item
        .factual_p_go
        .map(|p| {
            let whose = if item.labelled { "" } else { "model " };
            format!("{whose_a}{whose}P(go) {}", percent(p as f64))
        })
        .unwrap_or_default();
    let thumbnail_missing = RwSignal::new(false);
    let thumbnail = item.thumbnail.clone();
    let clip_name = item.clip.to_string();
    view! {
        <a class="clip-card" href=href data-testid="clip-card" data-verdict=class data-labelled=item.labelled.to_string() data-clip=item.clip.to_string()>
            // A frame file that is not on disk (the demo keeps only the test split's) shows a
            // plain "no picture" tile, not a broken image; the clip view says why.
            {move || if thumbnail_missing.get() {
                view! { <span class="thumb-missing">"no picture on disk"</span> }.into_any()
            } else {
                view! {
                    <img src=thumbnail.clone() alt=format!("clip {clip_name}") loading="lazy"
                        on:error=move |_| thumbnail_missing.set(true) />
                }.into_any()
            }}
            <div class="card-text">
                <strong>{item.clip.to_string()}</strong>
                <span class=format!("verdict v-{class}")>{words_}</span>
                <span class="meta">{words(&wire(&item.scenario))}</span>
                {(!margin.is_empty()).then(|| view! { <span class="meta num">{margin}</span> })}
                <span class="meta num">{p_go}</span>
                {item.reviewed.then(|| view! { <span class="reviewed">"reviewed"</span> })}
                {diff.map(|d| view! { <DiffLines d=d /> })}
            </div>
        </a>
    }
}

/// A card's model-B lines: B's verdict, the class, and |ΔP(go)|, each worded as the models'.
#[component]
fn DiffLines(d: ClipDiff) -> impl IntoView {
    let class = d.class.map(|c| c.as_str());
    let b_verdict = match d.verdict_b {
        Some(v) => format!("B: {}", verdict_words(Some(v), true).1),
        None if d.p_go_b.is_none() => "B: not scored yet".to_owned(),
        None => "B: no verdict".to_owned(),
    };
    let delta = d
        .delta_p_go
        .map(|x| format!("|ΔP(go)| {}", percent(x as f64)))
        .unwrap_or_default();
    view! {
        <span class="meta diff-b" data-testid="diff-b">{b_verdict}</span>
        {class.filter(|c| *c != "both_right").map(|c| view! {
            <span class=format!("diff-class c-{c}") data-testid="diff-class" data-class=c>{changed_words(c)}</span>
        })}
        {d.changed_object.then(|| view! { <span class="meta" data-testid="diff-changed-object">"B names another risk object"</span> })}
        {(!delta.is_empty()).then(|| view! { <span class="meta num" data-testid="diff-delta">{delta}</span> })}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_needs_a_label_tab_brings_its_order_and_takes_it_away_again() {
        let pairs = route::parse_query("dataset=footage&offset=48&sort=margin");
        assert_eq!(
            queue_query(&pairs, Some("false")),
            "dataset=footage&sort=uncertain&labelled=false"
        );
        let queued = route::parse_query(&queue_query(&pairs, Some("false")));
        assert_eq!(queue_query(&queued, None), "dataset=footage");
        assert_eq!(
            queue_query(&queued, Some("true")),
            "dataset=footage&labelled=true"
        );
        // Another order the reviewer chose stays when the queue is left.
        assert_eq!(queue_query(&pairs, None), "dataset=footage&sort=margin");
    }

    #[test]
    fn the_queue_filter_is_one_the_list_route_is_sent() {
        let pairs = route::parse_query("labelled=false&sort=uncertain&frame=3");
        assert_eq!(filter_query(&pairs), "labelled=false&sort=uncertain");
    }

    #[test]
    fn the_grid_opens_on_the_split_with_verdicts_only_when_another_has_none() {
        let all = |v: &[(&str, u64)]| {
            v.iter()
                .map(|(s, n)| (s.to_string(), *n))
                .collect::<Vec<_>>()
        };
        // The demo's store: only test was run.
        assert_eq!(
            scored_split(
                &all(&[("test", 106), ("train", 490), ("val", 104)]),
                &all(&[("test", 60), ("test", 30), ("test", 16)])
            ),
            Some("test".into())
        );
        // Every split has verdicts: nothing to hide.
        assert_eq!(
            scored_split(
                &all(&[("test", 3), ("val", 2)]),
                &all(&[("test", 1), ("val", 2)])
            ),
            None
        );
        // None has: nothing to prefer.
        assert_eq!(scored_split(&all(&[("test", 3), ("val", 2)]), &[]), None);
        // Two scored, one not: the one with more verdicts; a tie goes to test.
        assert_eq!(
            scored_split(
                &all(&[("train", 9), ("val", 2), ("test", 2)]),
                &all(&[("val", 2), ("test", 2)])
            ),
            Some("test".into())
        );
    }

    #[test]
    fn a_clip_without_ground_truth_is_never_called_right_wrong_or_unscored() {
        for v in [None, Some(Verdict::Correct), Some(Verdict::Wrong)] {
            assert_eq!(
                verdict_words(v, false),
                ("unlabelled", "no ground truth — needs a label")
            );
        }
        assert_eq!(verdict_words(None, true).1, "not scored yet");
    }
}
