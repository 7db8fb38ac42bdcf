//! The overview: the evaluation table as a person reads it (the model against its baselines,
//! one scenario at a time, with a chart of mAcc over every scenario) and how far review is.
//!
//! Why it is shaped so: the table is `causeway_core::table::Table`, the very struct
//! `causeway evaluate --json` prints, so the browser shows the command line's numbers. A
//! scenario × method × five-metric grid is too wide for 1280 px, so the table shows one
//! scenario (tabs) and the chart shows all of them.
//!
//! No number without its basis (issue 25): a method with no result on the split (a model
//! nobody ran there) reads "not scored", never the 0 % its empty tally would give, and no
//! "best" is drawn in a column while any method of it is unscored. Every number links to the
//! clips behind it in the grid, the filter in the URL ([`cell_link`]). Each method keeps its
//! own colour in the chart ([`method_colour`]), never one shared with another method.
//!
//! No number without its spread (issue 24): under each number its clip-bootstrap 95 % interval
//! as a compact range ([`interval_range`]; the cell's tooltip says over how many clips,
//! [`interval_title`]), a coverage column (how often the method named an object at all), and
//! the method's flag rule as its name's tooltip ([`flag_rule_title`]). The chart draws mAcc's
//! interval as a whisker on each bar. Two short lines per cell keep seven columns inside the
//! 1280 px table column; the longer words live in tooltips and one hint line.
//!
//! Named for what it is (issue 28): a learned method's name is followed by its supervision in
//! short ("simulator-supervised", "weakly supervised"; the full words as its tooltip), in the
//! table, the chart's legend and the contrast note, so a simulator-supervised number is never
//! read as the paper's go/stop-only setting. `data-method` stays the method's name.

use causeway_core::Scenario;
use causeway_core::api::{DatasetInfo, MetricsResponse};
use causeway_core::metrics::Metrics;
use causeway_core::table::{MethodKind, MethodRow, Table};
use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;
use crate::format::{metric, percent, wire, words};
use crate::route;

#[component]
pub fn Overview() -> impl IntoView {
    let loc = route::location();
    let datasets = RwSignal::new(None::<Result<Vec<DatasetInfo>, api::ApiError>>);
    spawn_local(async move { datasets.set(Some(api::get("/api/datasets").await)) });
    let metrics = RwSignal::new(None::<Result<MetricsResponse, api::ApiError>>);
    let selected = Memo::new(move |_| {
        let pairs = loc.pairs();
        let ds = datasets.with(|d| match d {
            Some(Ok(list)) => list.first().map(|d| {
                (
                    d.name.clone(),
                    d.splits.iter().map(|(s, _)| wire(s)).collect::<Vec<_>>(),
                )
            }),
            _ => None,
        });
        ds.map(|(first, splits)| {
            let dataset = route::get(&pairs, "dataset")
                .map(str::to_owned)
                .unwrap_or(first);
            let split = route::get(&pairs, "split")
                .map(str::to_owned)
                .unwrap_or_else(|| {
                    if splits.iter().any(|s| s == "test") {
                        "test".into()
                    } else {
                        splits.first().cloned().unwrap_or_default()
                    }
                });
            (dataset, split)
        })
    });
    Effect::new(move |_| {
        if let Some((dataset, split)) = selected.get() {
            metrics.set(None);
            spawn_local(async move {
                let url = format!(
                    "/api/metrics?dataset={}&split={}",
                    api::q(&dataset),
                    api::q(&split)
                );
                metrics.set(Some(api::get(&url).await));
            });
        }
    });
    view! {
        <section class="overview">
            <div class="overview-head">
                <h1>"Who made the driver stop? — evaluation"</h1>
                <ExportLinks />
            </div>
            {move || match datasets.get() {
                None => view! { <p class="loading">"Loading data sets…"</p> }.into_any(),
                Some(Err(e)) => view! { <p class="error">{e.message}</p> }.into_any(),
                Some(Ok(list)) if list.is_empty() => view! {
                    <p class="empty">"No data set is imported yet. Run "<code>"causeway import DIR"</code>" and reload."</p>
                }.into_any(),
                Some(Ok(list)) => view! { <DatasetPicker list=list selected=selected /> }.into_any(),
            }}
            {move || match metrics.get() {
                None if selected.get().is_some() => view! { <p class="loading">"Computing the evaluation table…"</p> }.into_any(),
                None => ().into_any(),
                Some(Err(e)) => view! { <p class="error">{e.message}</p> }.into_any(),
                Some(Ok(m)) => view! { <Evaluation m=m /> }.into_any(),
            }}
            // The same table on tracks from ground truth and from trackers, side by side
            // (hidden unless the data set has tracked relatives).
            {move || {
                let (dataset, split) = selected.get()?;
                let list = datasets.with(|d| match d {
                    Some(Ok(list)) => Some(list.clone()),
                    _ => None,
                })?;
                Some(view! { <crate::perception::Perception list=list dataset=dataset split=split /> })
            }}
            // Inter-reviewer agreement, κ over the doubly-labelled clips (issue 26, I).
            {move || selected.get().map(|(dataset, _)| view! { <crate::agreement::Agreement dataset=dataset /> })}
            // Model A against model B on the same clips (issue 26, H).
            {move || selected.get().map(|(dataset, split)| view! { <crate::overview_compare::OverviewCompare dataset=dataset split=split /> })}
        </section>
    }
}

#[component]
fn DatasetPicker(
    list: Vec<DatasetInfo>,
    selected: Memo<Option<(String, String)>>,
) -> impl IntoView {
    let loc = route::location();
    let current = move || selected.get().unwrap_or_default();
    view! {
        <div class="picker">
            {list
                .into_iter()
                .map(|d| {
                    let name = d.name.clone();
                    let splits = d.splits.clone();
                    let tracked = d.tracking.as_ref().map(|t| {
                        let words = crate::perception::source_words(&d);
                        (format!(" ({words})"), format!("tracked from {} by causeway track", t.source_dataset))
                    });
                    let footage = d.source.as_ref().map(|src| {
                        (format!(" (footage: {})", words(&src.kind)), format!("ingested from {}", src.inputs.join(", ")))
                    });
                    let progress = labelling_progress(&d);
                    view! {
                        <span class="dataset">
                            <strong>{d.name.clone()}</strong>
                            {tracked.map(|(w, title)| view! { <span class="meta" title=title>{w}</span> })}
                            {footage.map(|(w, title)| view! { <span class="meta" title=title>{w}</span> })}
                            {format!(" · {} clips · ", d.clips)}
                            {progress}
                            " · split "
                            {splits
                                .into_iter()
                                .map(|(split, n)| {
                                    let s = wire(&split);
                                    let (name, s2, s3) = (name.clone(), s.clone(), s.clone());
                                    let n1 = name.clone();
                                    view! {
                                        <button
                                            class="chip"
                                            class:on=move || current() == (n1.clone(), s2.clone())
                                            on:click=move |_| {
                                                let pairs = route::with(&loc.pairs(), "dataset", &name);
                                                route::replace_query(&route::with(&pairs, "split", &s3));
                                            }
                                        >
                                            {format!("{s} ({n})")}
                                        </button>
                                    }
                                })
                                .collect_view()}
                        </span>
                    }
                })
                .collect_view()}
        </div>
    }
}

/// How many of a data set's clips have ground truth (the data set's or a reviewer's), with a
/// link to the ones that wait for a label.
fn labelling_progress(d: &DatasetInfo) -> impl IntoView + use<> {
    let (done, total) = (d.labelled_clips, d.clips);
    let fraction = if total > 0 {
        done as f64 / total as f64
    } else {
        0.0
    };
    let waiting = total.saturating_sub(done);
    let queue = format!(
        "/clips?dataset={}&labelled=false&sort=uncertain",
        api::q(&d.name)
    );
    view! {
        <span class="labelled-progress" data-testid="labelled-progress" data-dataset=d.name.clone() data-labelled=done data-clips=total
            title="clips with ground truth: the data set's own, or a reviewer's label">
            <span class="bar"><span class="fill" style:width=format!("{:.1}%", fraction * 100.0)></span></span>
            <span class="num">{format!("{done} of {total} labelled")}</span>
            {(waiting > 0).then(|| view! { " (" <a href=queue>{format!("{waiting} need a label")}</a> ")" })}
        </span>
    }
}

/// Did the method produce any result behind these metrics: a ground-truth sample it answered,
/// or a window whose go/stop it said (a go/stop rule names no object, so it has only those)?
/// A model nobody ran on the split has a tally of samples and no result: its "0 %" (and its
/// false-alarm "0 %", counted over windows whether or not there was a result) would be
/// numbers without a basis.
pub fn has_results(m: &Metrics) -> bool {
    m.counts.samples_with_result > 0 || m.counts.go_stop_windows > 0
}

/// Was the method scored on the split at all (any scenario with results)? Decided per row, not
/// per cell: a box rule has no ground-truth sample in a scenario without risk objects, and
/// its false alarms there are still its own.
pub fn scored(row: &MethodRow) -> bool {
    row.scenarios.values().any(has_results)
}

/// The grid's query for the clips behind one cell: the data set, split and scenario, the
/// model and operator for a model's row (a baseline has no per-clip verdicts in the grid, so
/// its cells open the scenario's clips under the default model), and for the false-alarm
/// column the false-alarm triage bucket.
pub fn cell_link(table: &Table, row: &MethodRow, scenario: Scenario, column: &str) -> String {
    let mut pairs = vec![
        ("dataset".to_owned(), table.dataset.clone()),
        ("split".to_owned(), wire(&table.split)),
        ("scenario".to_owned(), wire(&scenario)),
    ];
    if row.kind != MethodKind::Baseline
        && let Some(sha) = &row.model_sha256
    {
        pairs.push(("model".into(), sha.chars().take(12).collect()));
        if let Some(op) = row.operator {
            pairs.push(("operator".into(), op.as_str().to_owned()));
        }
    }
    if column == "false_alarm" {
        pairs.push(("bucket".into(), "false_alarm".into()));
    }
    format!("/clips?{}", route::encode_query(&pairs))
}

/// The label export (`GET /api/export`) in each of its layouts, as downloads.
#[component]
fn ExportLinks() -> impl IntoView {
    view! {
        <span class="export-links" data-testid="export-links">
            <span class="meta">"Export labels:"</span>
            <a href="/api/export?format=json" download="labels.json" data-testid="export-json">"JSON"</a>
            <a href="/api/export?format=csv" download="labels.csv" data-testid="export-csv">"CSV"</a>
            <a href="/api/export?format=riskbench" download="labels-riskbench.json" title="the RiskBench layout">"RiskBench"</a>
        </span>
    }
}

/// What a learned method was trained with, (short, full words); `None` for a rule.
pub fn supervision_words(row: &MethodRow) -> Option<(String, String)> {
    (row.kind != MethodKind::Baseline).then(|| (row.supervision.short(), row.supervision.words()))
}

/// A method's name with its supervision in short, where only one line of text fits.
pub fn name_with_supervision(row: &MethodRow) -> String {
    match supervision_words(row) {
        Some((short, _)) => format!("{} ({short})", row.method),
        None => row.method.clone(),
    }
}

fn method_label(row: &MethodRow) -> String {
    let kind = match row.kind {
        MethodKind::Intervention => "",
        // The server already names it "attention (model)".
        MethodKind::Attention => "",
        MethodKind::Baseline if row.oracle_state => " (baseline, reads exact simulator state)",
        MethodKind::Baseline => " (baseline)",
    };
    format!("{}{kind}", row.method)
}

#[component]
fn Evaluation(m: MetricsResponse) -> impl IntoView {
    let table = m.table.clone();
    // The tab in the URL (`scenario`, the grid's own key), so a view of one scenario's numbers
    // can be linked to; else the first.
    let loc = route::location();
    let asked = route::get(&loc.pairs_untracked(), "scenario")
        .and_then(|w| table.scenarios.iter().copied().find(|s| wire(s) == w));
    let scenario = RwSignal::new(asked.or_else(|| table.scenarios.first().copied()));
    let progress = if m.total_clips > 0 {
        m.reviewed_clips as f64 / m.total_clips as f64
    } else {
        0.0
    };
    let override_note = if m.overridden_clips > 0 {
        format!(
            "Ground truth of {} clip(s) is a reviewer's label, not the data set's: these numbers include reviewers' corrections.",
            m.overridden_clips
        )
    } else {
        "No reviewer's label overrides the data set's ground truth yet: these are the data set's numbers.".into()
    };
    // A split whose every clip waits for a label has no number to show: say so, not "–"s.
    let nothing_scored = table.scenarios.is_empty() && m.unlabelled_clips > 0;
    // Clips nobody has labelled are in no number above: say how many, and where they wait.
    let unlabelled_note = (m.unlabelled_clips > 0).then(|| {
        let queue = format!(
            "/clips?dataset={}&split={}&labelled=false&sort=uncertain",
            api::q(&table.dataset),
            wire(&table.split)
        );
        view! {
            <p class="note" data-testid="unlabelled-note" data-unlabelled=m.unlabelled_clips>
                {format!(
                    "{} {} of this split {} no ground truth yet: counted in no metric until a reviewer labels {}. ",
                    m.unlabelled_clips,
                    if m.unlabelled_clips == 1 { "clip" } else { "clips" },
                    if m.unlabelled_clips == 1 { "has" } else { "have" },
                    if m.unlabelled_clips == 1 { "it" } else { "them" },
                )}
                <a href=queue>"Open the queue"</a>
            </p>
        }
    });
    // Models that have no result on this split at all: said once, above the table.
    let unscored: Vec<String> = table
        .methods
        .iter()
        .filter(|r| r.kind != MethodKind::Baseline)
        .filter(|r| !scored(r))
        .map(|r| r.method.clone())
        .collect();
    let unscored_note = (!unscored.is_empty() && !table.scenarios.is_empty()).then(|| {
        view! {
            <p class="note" data-testid="not-scored-note">
                {format!(
                    "Not scored on split {}: {}. No model was run on these clips, so their cells say \"not scored\" and no method is marked best against them.",
                    wire(&table.split),
                    unscored.join(", ")
                )}
            </p>
        }
    });
    let t2 = table.clone();
    let t3 = table.clone();
    view! {
        <div class="review-progress" data-testid="review-progress">
            <div class="bar"><div class="fill" style:width=format!("{:.1}%", progress * 100.0)></div></div>
            <span>
                {format!("{} of {} clips reviewed ({})", m.reviewed_clips, m.total_clips, percent(progress))}
                {(m.disagreeing_clips > 0).then(|| format!(" · {} disagree with the data set", m.disagreeing_clips))}
            </span>
        </div>
        {(!nothing_scored).then(|| view! { <p class="note" data-testid="override-note">{override_note}</p> })}
        {unlabelled_note}
        {unscored_note}
        {nothing_scored.then(|| view! {
            <p class="empty" data-testid="nothing-scored">
                {format!("No clip of split {} has ground truth yet, so there is nothing to score: the table and the chart appear as clips are labelled.", wire(&table.split))}
            </p>
        })}
        <div class="overview-grid" class:hidden=nothing_scored>
            <div>
                <div class="tabs">
                    {table
                        .scenarios
                        .iter()
                        .map(|s| {
                            let s = *s;
                            let n = table.clips.get(&s).copied().unwrap_or(0);
                            let title = format!("the numbers and intervals of this scenario come from its {}", clips_words(n as u64));
                            view! {
                                <button class="tab" class:on=move || scenario.get() == Some(s) on:click=move |_| {
                                    scenario.set(Some(s));
                                    route::replace_query(&route::with(&loc.pairs_untracked(), "scenario", &wire(&s)));
                                }
                                    title=title data-testid="scenario-tab" data-clips=n>
                                    {format!("{} ({n})", words(&wire(&s)))}
                                </button>
                            }
                        })
                        .collect_view()}
                </div>
                {move || scenario.get().map(|s| view! { <MetricsTable table=table.clone() scenario=s /> })}
                {move || scenario.get().map(|s| view! { <ContrastNote table=t3.clone() scenario=s /> })}
                <p class="hint">
                    {format!(
                        "Split {} of {} · window T = {} frames · go when P(go) > {}. Acc@0.5 / Acc@0.75: the named object overlaps a ground-truth risk object with IoU ≥ 0.5 / 0.75; mAcc averages over IoU 0.5–0.95; false alarms: windows where no object is to blame but one is named.",
                        wire(&t2.split), t2.dataset, t2.window_len, t2.threshold
                    )}
                </p>
                // The server's notes: fitted thresholds, and why a method a reader might look
                // for is not in the table.
                {t2.notes.iter().map(|note| view! {
                    <p class="hint" data-testid="table-note">{note_sentence(note)}</p>
                }).collect_view()}
            </div>
            <MaccChart table=t2.clone() />
        </div>
    }
}

/// One number of the table: its value, its 95 % interval and the link to its clips.
struct TableCell {
    value: Option<f64>,
    ci: Option<[f64; 2]>,
    link: String,
}

/// One row of the table: the method's label and flag rule, whether it was scored, the clips
/// behind its cells and its cells in [`COLUMNS`] order.
struct TableRow {
    label: String,
    /// A learned method's supervision: (short, full words); `None` for a rule baseline.
    supervision: Option<(String, String)>,
    rule: String,
    scored: bool,
    clips: u64,
    cells: Vec<TableCell>,
}

/// The metric columns' names, as their cells' `data-metric` says them.
const COLUMNS: [&str; 7] = [
    "acc50",
    "acc75",
    "macc",
    "f1",
    "false_alarm",
    "go_stop",
    "coverage",
];

/// The columns where one value is best (bold): the first six. Coverage is not a score —
/// naming an object in more samples is neither better nor worse by itself. Go/stop sits in the
/// table (not only in a note) so that a rule that only says go or stop, the ego-motion rule,
/// stands beside the models' go/stop accuracy instead of a row of dashes.
const RANKED_COLUMNS: usize = 6;

/// What the go/stop column means, as its header's tooltip.
const GO_STOP_WORDS: &str = "go/stop: share of the scenario's windows where the method's go or stop agrees with the label's (only methods that say go or stop: the models and the ego-motion rule)";

/// What the coverage column means, as its header's tooltip and the hint under the table.
const COVERAGE_WORDS: &str = "coverage: share of ground-truth samples where the method named an object; where it abstains, Acc still ranks its fallback scores";

/// A 95 % interval of fractions as a compact range of percentages, one decimal, no sign:
/// `[0.648, 0.845]` → `64.8–84.5` (the cell's value above it carries the `%`).
pub fn interval_range(ci: [f64; 2]) -> String {
    format!("{:.1}–{:.1}", ci[0] * 100.0, ci[1] * 100.0)
}

/// The small line under a number: its interval; none over a single clip, whose every
/// resample is that clip (the "interval" would be the point itself, a false certainty; the
/// hint under the table says so once instead of "1 clip" in every cell).
pub fn interval_line(ci: [f64; 2], clips: u64) -> Option<String> {
    (clips > 1).then(|| interval_range(ci))
}

/// `1 clip`, `24 clips`.
pub fn clips_words(n: u64) -> String {
    format!("{n} {}", if n == 1 { "clip" } else { "clips" })
}

/// A scored cell's tooltip: its interval and the clips resampled for it, then where the link
/// goes. A value without an interval says why there is none.
pub fn interval_title(value: Option<f64>, ci: Option<[f64; 2]>, clips: u64) -> String {
    let basis = match (value, ci) {
        (None, _) => "nothing to count here".to_owned(),
        (Some(_), Some(_)) if clips <= 1 => {
            "one clip: resampling it shows no spread, so there is no interval".to_owned()
        }
        (Some(_), Some(ci)) => format!(
            "95 % clip-bootstrap interval over {}: {} %",
            clips_words(clips),
            interval_range(ci)
        ),
        (Some(_), None) => format!("no interval (not resampled) · {}", clips_words(clips)),
    };
    format!("{basis} · open the clips behind this number")
}

/// The method name's tooltip: when it flags (names) an object, the one rule of
/// docs/metrics.md in this method's words.
pub fn flag_rule_title(row: &MethodRow) -> String {
    if row.flag_rule.is_empty() {
        "flag rule not recorded (a table from before issue 24)".to_owned()
    } else {
        format!("flags: {}", row.flag_rule)
    }
}

/// The line under the table: what the small numbers are, and what coverage means.
pub fn ci_hint(clips: u64) -> String {
    let intervals = if clips <= 1 {
        format!(
            "Under each number: its 95 % clip-bootstrap interval, but this scenario has {}, so there is no spread to show",
            clips_words(clips)
        )
    } else {
        format!(
            "Under each number: its 95 % interval, the scenario's {} drawn with replacement 1,000 times",
            clips_words(clips)
        )
    };
    format!(
        "{intervals}. {}.",
        note_sentence(COVERAGE_WORDS).trim_end_matches('.')
    )
}

/// A server note as a sentence under the table: capitalised, with its full stop.
pub fn note_sentence(note: &str) -> String {
    let note = note.trim().trim_end_matches('.');
    let mut chars = note.chars();
    match chars.next() {
        Some(first) => format!("{}{}.", first.to_uppercase(), chars.as_str()),
        None => String::new(),
    }
}

/// A scenario's value and 95 % interval per column, in [`COLUMNS`] order.
fn column_values(m: &Metrics) -> [(Option<f64>, Option<[f64; 2]>); 7] {
    [
        (m.acc_50, m.ci95.acc_50),
        (m.acc_75, m.ci95.acc_75),
        (m.macc, m.ci95.macc),
        (m.f1, m.ci95.f1),
        (m.false_alarm, m.ci95.false_alarm),
        (m.go_stop_accuracy, m.ci95.go_stop_accuracy),
        (m.coverage, m.ci95.coverage),
    ]
}

#[component]
fn MetricsTable(table: Table, scenario: Scenario) -> impl IntoView {
    let scenario_clips = table.clips.get(&scenario).copied().unwrap_or(0) as u64;
    let rows: Vec<TableRow> = table
        .methods
        .iter()
        .map(|r| {
            let m = r.scenarios.get(&scenario);
            let values = m.map(column_values).unwrap_or([(None, None); 7]);
            TableRow {
                label: method_label(r),
                supervision: supervision_words(r),
                rule: flag_rule_title(r),
                scored: scored(r),
                // The cell's own count; a table from before the intervals has only the tab's.
                clips: m
                    .map(|m| m.clips)
                    .filter(|&n| n > 0)
                    .unwrap_or(scenario_clips),
                cells: values
                    .into_iter()
                    .zip(COLUMNS)
                    .map(|((value, ci), c)| TableCell {
                        value,
                        ci,
                        link: cell_link(&table, r, scenario, c),
                    })
                    .collect(),
            }
        })
        .collect();
    // Best value per column, to bold it (false alarms: lowest) — only where every method was
    // scored: a baseline is not "best" against a model nobody ran.
    let all_scored = rows.iter().all(|r| r.scored);
    let best: Vec<Option<f64>> = (0..COLUMNS.len())
        .map(|c| {
            let vals = rows.iter().filter_map(|r| r.cells[c].value);
            let best = match c {
                4 => vals.reduce(f64::min),
                c if c < RANKED_COLUMNS => vals.reduce(f64::max),
                _ => None,
            };
            best.filter(|_| all_scored)
        })
        .collect();
    let hint = ci_hint(scenario_clips);
    view! {
        <table class="metrics" data-testid="metrics-table">
            <thead>
                <tr>
                    <th>"method"</th><th>"Acc@0.5"</th><th>"Acc@0.75"</th><th>"mAcc"</th><th>"F1"</th><th>"false alarms"</th>
                    <th title=GO_STOP_WORDS>"go/stop"</th>
                    <th title=COVERAGE_WORDS data-testid="coverage-header">"coverage"</th>
                </tr>
            </thead>
            <tbody>
                {rows
                    .into_iter()
                    .map(|row| {
                        let best = best.clone();
                        let TableRow { label, supervision, rule, scored: is_scored, clips, cells } = row;
                        let method = label.clone();
                        view! {
                            <tr data-testid="metrics-row" data-method=method data-scored=is_scored.to_string() data-clips=clips>
                                <td class="method" title=rule data-testid="method-name">
                                    {label}
                                    {supervision.map(|(short, full)| view! { <span class="supervision" data-testid="method-supervision" title=full>{short}</span> })}
                                </td>
                                {cells
                                    .into_iter()
                                    .enumerate()
                                    .map(|(c, cell)| {
                                        let TableCell { value: v, ci, link } = cell;
                                        let (text, value) = if is_scored {
                                            (metric(v), v.map(|v| v.to_string()).unwrap_or_default())
                                        } else {
                                            ("not scored".to_owned(), String::new())
                                        };
                                        let title = if is_scored {
                                            interval_title(v, ci, clips)
                                        } else {
                                            "no result of this method on this split: open its clips".to_owned()
                                        };
                                        // An interval only under a number that has one.
                                        let range = ci.filter(|_| is_scored && v.is_some());
                                        view! {
                                            <td class="num" class:best=is_scored && v.is_some() && v == best[c] class:not-scored=!is_scored
                                                data-metric=COLUMNS[c] data-value=value data-scored=is_scored.to_string()
                                                data-ci=range.map(|r| format!("{} {}", r[0], r[1])).unwrap_or_default()>
                                                <a href=link title=title data-testid="cell-link">
                                                    {text}
                                                    {range.and_then(|r| interval_line(r, clips)).map(|line| view! { <span class="ci" data-testid="cell-ci">{line}</span> })}
                                                </a>
                                            </td>
                                        }
                                    })
                                    .collect_view()}
                            </tr>
                        }
                    })
                    .collect_view()}
            </tbody>
        </table>
        <p class="hint ci-hint" data-testid="ci-hint">{hint}</p>
    }
}

/// The causal contrast in words, per intervention model: does removing the cause move the
/// model's P(go) more than removing a bystander? The question a non-engineer asks of "the
/// model found the risk object": did it find it for the right reason.
#[component]
fn ContrastNote(table: Table, scenario: Scenario) -> impl IntoView {
    let lines: Vec<String> = table
        .methods
        .iter()
        .filter(|r| r.kind == MethodKind::Intervention)
        .filter_map(|r| {
            let m = r.scenarios.get(&scenario)?;
            let (risk, other) = (m.d_risk?, m.d_nonrisk?);
            let ratio = if other > 0.005 && risk > 0.0 {
                format!(" ({:.1}× as much)", risk / other)
            } else {
                String::new()
            };
            Some(format!(
                "{}: removing the risk object changes P(go) by {risk:+.2} on average, removing another object by {other:+.2}{ratio}.",
                name_with_supervision(r)
            ))
        })
        .collect();
    (!lines.is_empty()).then(|| {
        view! {
            <div class="note" data-testid="contrast-note">
                {lines.into_iter().map(|l| view! { <p>{l}</p> }).collect_view()}
            </div>
        }
    })
}

/// mAcc of every method in every scenario: grouped horizontal bars.
#[component]
fn MaccChart(table: Table) -> impl IntoView {
    let methods: Vec<&MethodRow> = table.methods.iter().collect();
    let row_h = 9.0;
    let group_h = methods.len() as f64 * row_h + 14.0;
    let left = 130.0;
    let width = 420.0;
    let height = table.scenarios.len() as f64 * group_h + 30.0;
    let bar_w = width - left - 40.0;
    let groups = table
        .scenarios
        .iter()
        .enumerate()
        .map(|(g, s)| {
            let y0 = 8.0 + g as f64 * group_h;
            let bars = methods
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let is_scored = scored(r);
                    let v = r.scenarios.get(s).and_then(|m| m.macc).filter(|_| is_scored);
                    let y = y0 + 12.0 + i as f64 * row_h;
                    let w = v.unwrap_or(0.0) * bar_w;
                    let text = if is_scored { metric(v) } else { "not scored".to_owned() };
                    let cell = r.scenarios.get(s);
                    let clips = cell.map(|m| m.clips).filter(|&n| n > 0)
                        .unwrap_or(table.clips.get(s).copied().unwrap_or(0) as u64);
                    // No whisker over a single clip: its every resample is the point itself.
                    let ci = cell.and_then(|m| m.ci95.macc).filter(|_| v.is_some() && clips > 1);
                    let title = match ci {
                        Some(ci) => format!("{} · {}: mAcc {text}, 95 % clip-bootstrap interval over {}: {} %", name_with_supervision(r), words(&wire(s)), clips_words(clips), interval_range(ci)),
                        None => format!("{} · {}: mAcc {text}", name_with_supervision(r), words(&wire(s))),
                    };
                    // The label clears the whisker, which may reach past the bar.
                    let label_x = left + ci.map_or(w, |ci| w.max(ci[1] * bar_w)) + 3.0;
                    let mid = y + (row_h - 2.0) / 2.0;
                    view! {
                        <rect x=left y=y width=w height=row_h - 2.0 fill=method_colour(i) data-method=r.method.clone()>
                            <title>{title}</title>
                        </rect>
                        {ci.map(|ci| {
                            let (x1, x2) = (left + ci[0] * bar_w, left + ci[1] * bar_w);
                            view! {
                                <g class="whisker" data-testid="chart-whisker">
                                    <line x1=x1 y1=mid x2=x2 y2=mid />
                                    <line x1=x1 y1=mid - 2.5 x2=x1 y2=mid + 2.5 />
                                    <line x1=x2 y1=mid - 2.5 x2=x2 y2=mid + 2.5 />
                                </g>
                            }
                        })}
                        <text x=label_x y=y + row_h - 3.0 class="tick" class:not-scored=!is_scored>{text.clone()}</text>
                    }
                })
                .collect_view();
            view! {
                <text x=0 y=y0 + 10.0 class="group">{words(&wire(s))}</text>
                {bars}
            }
        })
        .collect_view();
    view! {
        <figure class="chart">
            <figcaption>"mAcc per scenario" <span class="meta">"(whiskers: 95 % clip-bootstrap intervals)"</span></figcaption>
            <svg viewBox=format!("0 0 {width} {height}") data-testid="metrics-chart">
                {groups}
                <line x1=left y1=height - 22.0 x2=left + bar_w y2=height - 22.0 stroke="#444" />
                <text x=left y=height - 8.0 class="tick">"0"</text>
                <text x=left + bar_w / 2.0 y=height - 8.0 class="tick">"50 %"</text>
                <text x=left + bar_w - 16.0 y=height - 8.0 class="tick">"100 %"</text>
            </svg>
            <ul class="legend">
                {methods
                    .iter()
                    .enumerate()
                    .map(|(i, r)| view! { <li data-testid="chart-legend-item" data-colour=method_colour(i)><span class="swatch" style:background=method_colour(i)></span>{name_with_supervision(r)}</li> })
                    .collect_view()}
            </ul>
        </figure>
    }
}

/// Colours of the chart's methods, one each: the Okabe–Ito palette with its two blues far
/// apart (the first method, a model, is the dark blue; the sky blue comes eighth), then black,
/// grey and three of Paul Tol's muted colours. Past them, golden-angle hues: still one colour
/// per method, never a repeat.
const METHOD_COLOURS: [&str; 13] = [
    "#0072B2", "#E69F00", "#009E73", "#CC79A7", "#D55E00", "#000000", "#F0E442", "#56B4E9",
    "#999999", "#882255", "#44AA99", "#DDCC77", "#332288",
];

/// The colour of the `i`-th method of the table.
pub fn method_colour(i: usize) -> String {
    match METHOD_COLOURS.get(i) {
        Some(c) => (*c).to_owned(),
        None => format!("hsl({:.0}, 65%, 42%)", (i as f64 * 137.508) % 360.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use causeway_core::metrics::Tally;

    fn metrics(samples: u64, with_result: u64) -> Metrics {
        Tally {
            samples,
            samples_with_result: with_result,
            ..Tally::default()
        }
        .metrics()
    }

    #[test]
    fn every_method_of_a_big_table_gets_a_colour_of_its_own() {
        let colours: Vec<String> = (0..40).map(method_colour).collect();
        let mut unique = colours.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), colours.len(), "{colours:?}");
    }

    #[test]
    fn a_model_nobody_ran_on_the_split_is_not_scored_though_its_tally_reads_zero() {
        let unrun = metrics(30, 0);
        assert_eq!(unrun.acc_50, Some(0.0), "the tally alone would say 0 %");
        assert!(!has_results(&unrun));
        assert!(has_results(&metrics(30, 12)));
        // A go/stop rule answers windows, never samples.
        let go_stop = Tally {
            go_stop_windows: 40,
            ..Tally::default()
        }
        .metrics();
        assert!(has_results(&go_stop));
        let row = |per: Vec<Metrics>| -> MethodRow {
            let scenarios: serde_json::Map<String, serde_json::Value> =
                [Scenario::CrossingPedestrian, Scenario::Go]
                    .iter()
                    .zip(per)
                    .map(|(s, m)| (wire(s), serde_json::to_value(m).expect("metrics")))
                    .collect();
            serde_json::from_value(serde_json::json!({
                "method": "m", "kind": "intervention", "model_sha256": null, "operator": null,
                "scenarios": scenarios,
            }))
            .expect("a row")
        };
        assert!(!scored(&row(vec![metrics(30, 0), metrics(0, 0)])));
        // Scored where it had samples; its scenario without risk objects is still its own.
        assert!(scored(&row(vec![metrics(30, 12), metrics(0, 0)])));
    }

    #[test]
    fn a_cell_links_to_its_clips_with_the_filter_the_grid_understands() {
        // From JSON, as the server sends them (fields added to the rows keep their defaults).
        let table: Table = serde_json::from_value(serde_json::json!({
            "dataset": "sim", "split": "test", "window_len": 3, "threshold": 0.5,
            "scenarios": ["crossing_pedestrian"], "clips": {}, "methods": [],
        }))
        .expect("a table");
        let row = |kind: &str, sha: Option<&str>, op: Option<&str>| -> MethodRow {
            serde_json::from_value(serde_json::json!({
                "method": "m", "kind": kind, "model_sha256": sha, "operator": op, "scenarios": {},
            }))
            .expect("a row")
        };
        let model = row(
            "intervention",
            Some("0123456789abcdef0123"),
            Some("conv-mask"),
        );
        assert_eq!(
            cell_link(&table, &model, Scenario::CrossingPedestrian, "acc50"),
            "/clips?dataset=sim&split=test&scenario=crossing_pedestrian&model=0123456789ab&operator=conv-mask"
        );
        let baseline = row("baseline", None, None);
        assert_eq!(
            cell_link(
                &table,
                &baseline,
                Scenario::CrossingPedestrian,
                "false_alarm"
            ),
            "/clips?dataset=sim&split=test&scenario=crossing_pedestrian&bucket=false_alarm"
        );
        for key in [
            "dataset", "split", "scenario", "model", "operator", "bucket",
        ] {
            assert!(crate::clips::FILTER_KEYS.contains(&key), "{key}");
        }
    }

    #[test]
    fn an_interval_reads_as_a_compact_range_of_percentages() {
        assert_eq!(interval_range([0.648, 0.845]), "64.8–84.5");
        assert_eq!(interval_range([0.0, 1.0]), "0.0–100.0");
        // Rounded as the value above it is, not truncated.
        assert_eq!(interval_range([0.12345, 0.99951]), "12.3–100.0");
    }

    #[test]
    fn a_cells_tooltip_says_its_interval_and_the_clips_behind_it() {
        assert_eq!(
            interval_title(Some(0.75), Some([0.648, 0.845]), 24),
            "95 % clip-bootstrap interval over 24 clips: 64.8–84.5 % · open the clips behind this number"
        );
        assert!(
            interval_title(Some(0.5), None, 3).starts_with("no interval (not resampled) · 3 clips")
        );
        assert!(interval_title(None, None, 3).starts_with("nothing to count here"));
        // One clip: every resample is that clip; its "interval" is the point, said in words.
        assert!(interval_title(Some(1.0), Some([1.0, 1.0]), 1).starts_with("one clip:"));
        assert_eq!(interval_line([0.714, 0.714], 1), None);
        assert_eq!(
            interval_line([0.648, 0.845], 24).as_deref(),
            Some("64.8–84.5")
        );
        assert!(ci_hint(1).contains("1 clip, so there is no spread"));
        assert!(ci_hint(24).contains("24 clips drawn with replacement"));
        assert!(ci_hint(24).contains(". Coverage: share of ground-truth samples"));
    }

    #[test]
    fn a_learned_row_names_its_supervision_and_a_rule_does_not() {
        let row = |kind: &str, supervision: Option<&str>| -> MethodRow {
            let mut json = serde_json::json!({
                "method": "m conv-mask", "kind": kind, "model_sha256": null, "operator": null, "scenarios": {},
            });
            if let Some(s) = supervision {
                json["supervision"] = serde_json::json!(s);
            }
            serde_json::from_value(json).expect("a row")
        };
        let simulator = row(
            "intervention",
            Some("simulator-supervised (counterfactual records)"),
        );
        assert_eq!(
            supervision_words(&simulator),
            Some((
                "simulator-supervised".to_owned(),
                "simulator-supervised (counterfactual records)".to_owned()
            ))
        );
        assert_eq!(
            name_with_supervision(&simulator),
            "m conv-mask (simulator-supervised)"
        );
        let weak = row(
            "attention",
            Some("weakly supervised (go/stop only); no intervention"),
        );
        assert_eq!(
            name_with_supervision(&weak),
            "m conv-mask (weakly supervised)"
        );
        // A table from before issue 28: not guessed.
        assert_eq!(
            name_with_supervision(&row("intervention", None)),
            "m conv-mask (supervision not recorded)"
        );
        assert_eq!(
            supervision_words(&row("baseline", Some("rule (no trained model)"))),
            None
        );
    }

    #[test]
    fn the_method_names_tooltip_is_its_flag_rule_and_notes_read_as_sentences() {
        let row = |rule: &str| -> MethodRow {
            serde_json::from_value(serde_json::json!({
                "method": "largest", "kind": "baseline", "model_sha256": null, "operator": null,
                "flag_rule": rule, "fitted_threshold": 0.016, "scenarios": {},
            }))
            .expect("a row")
        };
        assert_eq!(
            flag_rule_title(&row("names its top box when its score is above 0.016")),
            "flags: names its top box when its score is above 0.016"
        );
        assert!(flag_rule_title(&row("")).contains("not recorded"));
        assert_eq!(
            note_sentence("box rules name their top box above a threshold: largest 0.016"),
            "Box rules name their top box above a threshold: largest 0.016."
        );
        assert_eq!(note_sentence("already a sentence."), "Already a sentence.");
        assert_eq!(note_sentence(""), "");
    }
}
