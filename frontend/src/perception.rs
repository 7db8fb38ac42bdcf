//! The overview's "Perception" section: the served model's accuracy on the same clips when
//! the tracks come from the ground truth, from a tracker over the data set's (simulated, noisy)
//! detections, and from a tracker over a detector's — side by side, with the trackers' own
//! tracking metrics (HOTA, MOTA, IDF1) beside them.
//!
//! Why it is shaped so: `causeway track` writes a new data set whose manifest names the one it
//! was tracked from (`tracking.source_dataset`), so a *family* is a data set and every data set
//! tracked from it. Each member's numbers are its own `GET /api/metrics` table, shown as the
//! API returned them (the first intervention method of each table, i.e. the served model), with
//! what stands behind them: the split, the clips per scenario, the samples of each cell and
//! whose labels are the ground truth. The pure parts (who is in the family, in what order, what
//! a row is called) are tested natively.

use causeway_core::Scenario;
use causeway_core::api::{DatasetInfo, MetricsResponse};
use causeway_core::dataset::DetectionSource;
use causeway_core::metrics::Metrics;
use causeway_core::table::{MethodKind, MethodRow, Table};
use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;
use crate::clip::tracker_name;
use crate::format::{metric, wire, words};

/// The data sets to compare with `current`: the one the tracks were first made from (ground
/// truth), every data set tracked from it, and any tracked from `current` itself; ground truth
/// first, then trackers over the data set's detections, then over detectors (by name).
pub fn family(list: &[DatasetInfo], current: &str) -> Vec<DatasetInfo> {
    let Some(cur) = list.iter().find(|d| d.name == current) else {
        return Vec::new();
    };
    let root = cur
        .tracking
        .as_ref()
        .map(|t| t.source_dataset.clone())
        .unwrap_or_else(|| cur.name.clone());
    let mut members: Vec<DatasetInfo> = list
        .iter()
        .filter(|d| {
            d.name == root
                || d.name == current
                || d.tracking
                    .as_ref()
                    .is_some_and(|t| t.source_dataset == root || t.source_dataset == current)
        })
        .cloned()
        .collect();
    members.sort_by_key(|d| {
        let rank = match &d.tracking {
            None => 0,
            Some(t) if t.detections == DetectionSource::Detections => 1,
            Some(_) => 2,
        };
        let detector = d.tracking.as_ref().and_then(|t| t.detector.clone());
        (rank, detector, d.name.clone())
    });
    members
}

/// Where a member's tracks came from, as a row's name.
pub fn source_words(d: &DatasetInfo) -> String {
    match &d.tracking {
        None => "ground-truth tracks".into(),
        Some(t) => match (t.detections, &t.detector) {
            (DetectionSource::Detections, _) => {
                format!("{} on the data set's detections", tracker_name(&t.tracker))
            }
            (DetectionSource::Detector, Some(name)) => {
                format!("{} on detector {name}", tracker_name(&t.tracker))
            }
            (DetectionSource::Detector, None) => {
                format!("{} on a detector", tracker_name(&t.tracker))
            }
        },
    }
}

/// The row of the served model: the table's first intervention method.
pub fn model_row(table: &Table) -> Option<&MethodRow> {
    table
        .methods
        .iter()
        .find(|r| r.kind == MethodKind::Intervention)
}

/// HOTA, MOTA and IDF1 over every clip of the table's split (`table.tracking.all`), when the
/// table has tracking metrics, with what stood behind them in words.
pub fn tracking_numbers(table: &Table) -> Option<([Option<f64>; 3], String)> {
    let t = table.tracking.as_ref()?;
    let a = &t.all;
    let mut basis = format!(
        "{} ground-truth boxes of {} tracks, {} tracker boxes of {} tracks",
        a.gt_dets, a.gt_ids, a.pred_dets, a.pred_ids
    );
    let o = &t.options;
    if let Some(h) = o.min_gt_height {
        basis.push_str(&format!("; ground-truth boxes under {h} px high ignored"));
    }
    if let Some(v) = o.min_gt_visibility {
        basis.push_str(&format!("; ground-truth boxes under {v} visible ignored"));
    }
    if o.class_agnostic {
        basis.push_str("; categories not compared");
    }
    Some(([a.hota, a.mota, a.idf1], basis))
}

/// One cell: the API's number as text and as it came (for tests), and what stands behind it
/// (for its tooltip).
fn acc_cell(m: Option<&Metrics>, which: usize) -> (String, Option<f64>, String) {
    let Some(m) = m else {
        return (
            "not scored".into(),
            None,
            "the model has no result for this scenario".into(),
        );
    };
    let n = m.counts.samples;
    let (v, k) = match which {
        0 => (m.acc_50, Some(m.counts.correct[0])),
        1 => (m.acc_75, Some(m.counts.correct[5])),
        _ => (m.macc, None),
    };
    let basis = match k {
        Some(k) => format!("{k} of {n} samples"),
        None => format!("mean over IoU 0.5–0.95 of {n} samples"),
    };
    (metric(v), v, basis)
}

/// A number as the API sent it, for a cell's `data-value` (empty when there is none).
fn raw(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

type Loaded = Option<Result<MetricsResponse, api::ApiError>>;

#[component]
pub fn Perception(list: Vec<DatasetInfo>, dataset: String, split: String) -> impl IntoView {
    let members = family(&list, &dataset);
    if members.len() < 2 {
        return ().into_any();
    }
    let results: Vec<RwSignal<Loaded>> = members.iter().map(|_| RwSignal::new(None)).collect();
    for (d, r) in members.iter().zip(&results) {
        let (r, url) = (
            *r,
            format!(
                "/api/metrics?dataset={}&split={}",
                api::q(&d.name),
                api::q(&split)
            ),
        );
        spawn_local(async move {
            let answer = api::get::<MetricsResponse>(&url).await;
            // The overview may have moved on to another data set meanwhile.
            let _ = r.try_set(Some(answer));
        });
    }
    let scenarios = Scenario::BENCHMARK;
    // Clips per scenario, from whichever tables have come back (they share their clips).
    let loaded = results.clone();
    let header = move || {
        let counts: Vec<Vec<usize>> = scenarios
            .iter()
            .map(|s| {
                let mut c: Vec<usize> = loaded
                    .iter()
                    .filter_map(|r| {
                        r.with(|r| match r {
                            Some(Ok(m)) => Some(m.table.clips.get(s).copied().unwrap_or(0)),
                            _ => None,
                        })
                    })
                    .collect();
                c.sort();
                c.dedup();
                c
            })
            .collect();
        scenarios
            .iter()
            .zip(counts)
            .map(|(s, c)| {
                let clips = match c.as_slice() {
                    [] => String::new(),
                    [1] => " · 1 clip".into(),
                    [n] => format!(" · {n} clips"),
                    [lo, .., hi] => format!(" · {lo}–{hi} clips"),
                };
                view! { <th colspan="3" class="group" scope="colgroup">{format!("{}{clips}", words(&wire(s)))}</th> }
            })
            .collect_view()
    };
    let by_scenario = members
        .iter()
        .zip(&results)
        .filter(|(d, _)| d.tracking.is_some())
        .map(|(d, r)| view! { <TrackingRow d=d.clone() r=*r /> })
        .collect_view();
    let rows = members
        .into_iter()
        .zip(results)
        .map(|(d, r)| view! { <PerceptionRow d=d r=r /> })
        .collect_view();
    let split_words = split.clone();
    view! {
        <section class="perception" data-testid="perception">
            <h2>"Perception: the same model and clips, with tracks from the ground truth and from trackers"</h2>
            <div class="table-scroll">
                <table class="metrics perception-table" data-testid="perception-table">
                    <thead>
                        <tr>
                            <th rowspan="2" class="source">"tracks from"</th>
                            <th colspan="3" class="group" scope="colgroup" title="the tracker's tracks against the ground truth's, over every clip of the split">"tracks · all scenarios"</th>
                            {header}
                        </tr>
                        <tr>
                            <th class="sub">"HOTA"</th><th class="sub">"MOTA"</th><th class="sub last">"IDF1"</th>
                            {scenarios.iter().map(|_| view! { <th class="sub">"Acc@0.5"</th><th class="sub">"Acc@0.75"</th><th class="sub last">"mAcc"</th> }).collect_view()}
                        </tr>
                    </thead>
                    <tbody>{rows}</tbody>
                </table>
            </div>
            <h3>"Tracking per scenario"</h3>
            <div class="table-scroll">
                <table class="metrics perception-table" data-testid="tracking-table">
                    <thead>
                        <tr>
                            <th rowspan="2" class="source">"tracks from"</th>
                            {scenarios.iter().map(|s| view! { <th colspan="3" class="group" scope="colgroup">{words(&wire(s))}</th> }).collect_view()}
                        </tr>
                        <tr>
                            {scenarios.iter().map(|_| view! { <th class="sub">"HOTA"</th><th class="sub">"MOTA"</th><th class="sub last">"IDF1"</th> }).collect_view()}
                        </tr>
                    </thead>
                    <tbody>{by_scenario}</tbody>
                </table>
            </div>
            <p class="hint">
                {format!(
                    "Split {split_words}. HOTA, MOTA, IDF1: the tracker's tracks against the ground truth's (TrackEval's definitions); — for the ground truth itself. Then each row's own evaluation table (GET /api/metrics), its first intervention method: the named object counts as right when its box overlaps a ground-truth risk object's box (IoU ≥ 0.5 / 0.75; mAcc averages IoU 0.5–0.95), whatever ids the tracker gave. Hover a cell for the samples behind it."
                )}
            </p>
        </section>
    }
    .into_any()
}

/// One tracked data set's HOTA, MOTA and IDF1 in each of the paper's four scenarios, as its
/// table (`tracking.scenarios`) has them.
#[component]
fn TrackingRow(d: DatasetInfo, r: RwSignal<Loaded>) -> impl IntoView {
    let source = source_words(&d);
    let name = d.name.clone();
    move || {
        let cells = match r.get() {
            None => view! { <td colspan="12" class="loading">"Computing…"</td> }.into_any(),
            Some(Err(e)) => view! { <td colspan="12" class="error-cell">{e.message}</td> }.into_any(),
            Some(Ok(m)) => match m.table.tracking {
                None => view! {
                    <td colspan="12" class="unscored last">"this server's table has no tracking metrics for this data set"</td>
                }
                .into_any(),
                Some(t) => Scenario::BENCHMARK
                    .iter()
                    .map(|s| {
                        let scenario = words(&wire(s));
                        let Some(summary) = t.scenarios.get(s) else {
                            return view! {
                                <td colspan="3" class="unscored last" title=format!("{scenario}: no clip of this scenario in the split")>"not scored"</td>
                            }
                            .into_any();
                        };
                        let basis = format!(
                            "{scenario}: {} ground-truth boxes, {} tracker boxes, {} id switches",
                            summary.gt_dets, summary.pred_dets, summary.id_switches
                        );
                        [("HOTA", "hota", summary.hota), ("MOTA", "mota", summary.mota), ("IDF1", "idf1", summary.idf1)]
                            .into_iter()
                            .map(|(label, col, v)| view! {
                                <td class="num" class:last=col == "idf1" title=format!("{label} · {basis}")
                                    data-testid="tracking-cell" data-scenario=wire(s) data-metric=col data-value=raw(v)>{metric(v)}</td>
                            })
                            .collect_view()
                            .into_any()
                    })
                    .collect_view()
                    .into_any(),
            },
        };
        view! {
            <tr data-testid="tracking-row" data-dataset=name.clone()>
                <td class="method">
                    <span class="source-name">{source.clone()}</span>
                    <span class="meta">{name.clone()}</span>
                </td>
                {cells}
            </tr>
        }
    }
}

#[component]
fn PerceptionRow(d: DatasetInfo, r: RwSignal<Loaded>) -> impl IntoView {
    let source = source_words(&d);
    let name = d.name.clone();
    let ground_truth = d.tracking.is_none();
    let kind = match &d.tracking {
        None => "ground-truth",
        Some(t) if t.detections == DetectionSource::Detections => "detections",
        Some(_) => "detector",
    };
    move || {
        let head = |basis: String| {
            view! {
                <td class="method">
                    <span class="source-name">{source.clone()}</span>
                    <span class="meta">{format!("{name} · {basis}")}</span>
                </td>
            }
        };
        match r.get() {
            None => view! {
                <tr data-testid="perception-row" data-source=kind data-dataset=name.clone()>
                    {head("computing…".into())}
                    <td colspan="15" class="loading">"Computing this data set's evaluation table…"</td>
                </tr>
            }
            .into_any(),
            Some(Err(e)) => view! {
                <tr data-testid="perception-row" data-source=kind data-dataset=name.clone()>
                    {head("no numbers".into())}
                    <td colspan="15" class="error-cell">{e.message}</td>
                </tr>
            }
            .into_any(),
            Some(Ok(m)) => {
                let table = &m.table;
                let labels = if m.overridden_clips > 0 {
                    format!(
                        "ground truth: the data set's, {} clip(s) a reviewer's",
                        m.overridden_clips
                    )
                } else {
                    "ground truth: the data set's".into()
                };
                let Some(row) = model_row(table) else {
                    return view! {
                        <tr data-testid="perception-row" data-source=kind data-dataset=name.clone()>
                            {head(labels)}
                            <td colspan="15" class="empty">"No intervention model has results on this data set yet: run causeway infer."</td>
                        </tr>
                    }
                    .into_any();
                };
                let method = row.method.clone();
                let accs = Scenario::BENCHMARK
                    .iter()
                    .map(|s| {
                        let scenario = words(&wire(s));
                        if !table.scenarios.contains(s) {
                            // Nothing to score: one cell says so, never 0 %.
                            return view! {
                                <td colspan="3" class="unscored last" title=format!("{scenario}: no clip of this scenario in the split")
                                    data-testid="perception-cell" data-scenario=wire(s) data-metric="none">"not scored"</td>
                            }
                            .into_any();
                        }
                        let m = row.scenarios.get(s);
                        (0..3)
                            .map(|c| {
                                let (text, value, basis) = acc_cell(m, c);
                                let col = ["acc50", "acc75", "macc"][c];
                                let title = format!("{scenario} · {}: {basis}", ["Acc@0.5", "Acc@0.75", "mAcc"][c]);
                                view! {
                                    <td class="num" class:last=c == 2 title=title
                                        data-testid="perception-cell" data-scenario=wire(s) data-metric=col data-value=raw(value)>{text}</td>
                                }
                            })
                            .collect_view()
                            .into_any()
                    })
                    .collect_view();
                let tracking = if ground_truth {
                    ["HOTA", "MOTA", "IDF1"]
                        .iter()
                        .zip(["hota", "mota", "idf1"])
                        .map(|(label, col)| view! {
                            <td class="num" class:last=col == "idf1" title=format!("{label}: the ground truth's own tracks, nothing to score") data-testid="perception-cell" data-metric=col>"—"</td>
                        })
                        .collect_view()
                        .into_any()
                } else {
                    match tracking_numbers(table) {
                        Some((vals, basis)) => ["HOTA", "MOTA", "IDF1"]
                            .iter()
                            .zip(["hota", "mota", "idf1"])
                            .zip(vals)
                            .map(|((label, col), v)| view! {
                                <td class="num" class:last=col == "idf1" title=format!("{label} over every clip of the split: {basis}") data-testid="perception-cell" data-metric=col data-value=raw(v)>{metric(v)}</td>
                            })
                            .collect_view()
                            .into_any(),
                        None => view! {
                            <td colspan="3" class="unscored last" title="this server's table has no tracking metrics for this data set">"not scored"</td>
                        }
                        .into_any(),
                    }
                };
                view! {
                    <tr data-testid="perception-row" data-source=kind data-dataset=name.clone() data-method=method.clone()>
                        {head(format!("{} · {labels}", crate::overview::name_with_supervision(row)))}
                        {tracking}
                        {accs}
                    </tr>
                }
                .into_any()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use causeway_core::dataset::Tracking;

    fn ds(name: &str, tracking: Option<(DetectionSource, Option<&str>, &str)>) -> DatasetInfo {
        DatasetInfo {
            name: name.into(),
            clips: 10,
            splits: Vec::new(),
            generator: None,
            imported_at: String::new(),
            tracking: tracking.map(|(detections, detector, source)| Tracking {
                detections,
                detector: detector.map(str::to_owned),
                detector_sha256: None,
                tracker: "bytetrack".into(),
                config: serde_json::Value::Null,
                source_dataset: source.into(),
            }),
            source: None,
            labelled_clips: 10,
        }
    }

    fn names(v: &[DatasetInfo]) -> Vec<&str> {
        v.iter().map(|d| d.name.as_str()).collect()
    }

    #[test]
    fn a_family_is_the_source_and_everything_tracked_from_it_ground_truth_first() {
        let list = [
            ds(
                "synth+det",
                Some((
                    DetectionSource::Detector,
                    Some("causeway-detector-v1"),
                    "synth",
                )),
            ),
            ds("other", None),
            ds(
                "synth+detections",
                Some((DetectionSource::Detections, None, "synth")),
            ),
            ds("synth", None),
            ds(
                "other+detections",
                Some((DetectionSource::Detections, None, "other")),
            ),
        ];
        let want = ["synth", "synth+detections", "synth+det"];
        assert_eq!(names(&family(&list, "synth")), want);
        // From a tracked member: its source and its siblings.
        assert_eq!(names(&family(&list, "synth+det")), want);
        assert_eq!(
            names(&family(&list, "other")),
            ["other", "other+detections"]
        );
        assert!(family(&list, "missing").is_empty());
        // Alone: a family of one (the section stays hidden).
        assert_eq!(names(&family(&[ds("solo", None)], "solo")), ["solo"]);
    }

    #[test]
    fn a_row_says_where_its_tracks_came_from() {
        assert_eq!(source_words(&ds("a", None)), "ground-truth tracks");
        assert_eq!(
            source_words(&ds("b", Some((DetectionSource::Detections, None, "a")))),
            "ByteTrack on the data set's detections"
        );
        assert_eq!(
            source_words(&ds(
                "c",
                Some((DetectionSource::Detector, Some("causeway-detector-v1"), "a"))
            )),
            "ByteTrack on detector causeway-detector-v1"
        );
    }
}
