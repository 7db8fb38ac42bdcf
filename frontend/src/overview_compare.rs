//! The overview's "model A against model B" table (issue 26 item 2): per scenario, how many
//! clips both models get right, which B fixed, which it broke, which both get wrong, and
//! McNemar's test on the paired verdicts (`GET /api/compare`).
//!
//! Why it is shaped so: the numbers are the server's (`causeway_core::paired`, the clip list's
//! verdicts); the page only lays them out. The two models are picked here (`model=` and
//! `model_b=` in the URL, as in the clips grid); by default A is the first served model and B
//! the next, so the table is there on first look. Every count links to those clips in the grid
//! (the `changed` facet), so a reader can look at the clips behind a number. The p-value says
//! which test gave it (exact binomial below 25 discordant clips, else χ² with continuity
//! correction), as docs/metrics.md defines.

use causeway_core::api::{ModelComparison, ModelInfo, PairedRow};
use causeway_core::paired::McNemarMethod;
use leptos::prelude::*;
use leptos::task::spawn_local;

use crate::api;
use crate::format::{wire, words};
use crate::route;

/// The p-value as printed: three decimals, "< 0.001" below that.
pub fn p_text(p: f64) -> String {
    if p < 0.001 {
        "< 0.001".into()
    } else {
        format!("{p:.3}")
    }
}

/// The test behind a p, in a few words.
pub fn method_text(m: McNemarMethod) -> &'static str {
    match m {
        McNemarMethod::ExactBinomial => "exact",
        McNemarMethod::ChiSquareCorrected => "χ²",
    }
}

/// The grid's URL of the clips behind one count.
pub fn count_link(cmp: &ModelComparison, scenario: Option<&str>, changed: Option<&str>) -> String {
    let mut pairs: Vec<(String, String)> = vec![
        ("model".into(), cmp.a.name.clone()),
        ("model_b".into(), cmp.b.name.clone()),
        ("split".into(), wire(&cmp.split)),
    ];
    if let Some(d) = &cmp.dataset {
        pairs.push(("dataset".into(), d.clone()));
    }
    if let Some(s) = scenario {
        pairs.push(("scenario".into(), s.to_owned()));
    }
    if let Some(c) = changed {
        pairs.push(("changed".into(), c.to_owned()));
    }
    format!("/clips?{}", route::encode_query(&pairs))
}

#[component]
pub fn OverviewCompare(dataset: String, split: String) -> impl IntoView {
    let loc = route::location();
    let models = RwSignal::new(Vec::<ModelInfo>::new());
    spawn_local(async move {
        if let Ok(m) = api::get::<Vec<ModelInfo>>("/api/models").await {
            let _ = models.try_set(m);
        }
    });
    // (A, B): the URL's, else the first two models the server lists (served first).
    let chosen = Memo::new(move |_| {
        let pairs = loc.pairs();
        let names: Vec<String> = models.with(|m| m.iter().map(|m| m.name.clone()).collect());
        let a = route::get(&pairs, "model")
            .map(str::to_owned)
            .or_else(|| names.first().cloned())?;
        let b = route::get(&pairs, "model_b")
            .map(str::to_owned)
            .or_else(|| names.iter().find(|n| **n != a).cloned())?;
        Some((a, b))
    });
    let result = RwSignal::new(None::<Result<ModelComparison, api::ApiError>>);
    let (ds, sp) = (dataset.clone(), split.clone());
    Effect::new(move |_| {
        let Some((a, b)) = chosen.get() else {
            return;
        };
        result.set(None);
        let url = format!(
            "/api/compare?model={}&model_b={}&dataset={}&split={}",
            api::q(&a),
            api::q(&b),
            api::q(&ds),
            api::q(&sp)
        );
        spawn_local(async move {
            let _ = result.try_set(Some(api::get(&url).await));
        });
    });
    let pick = move |key: &'static str, title: &'static str| {
        view! {
            <label class="select-filter">
                <span>{title}</span>
                <select data-testid=format!("overview-compare-{key}") on:change=move |ev| {
                    let pairs = route::with(&route::location().pairs_untracked(), key, &event_target_value(&ev));
                    route::navigate(&format!("{}?{}", route::location().path.get_untracked(), route::encode_query(&pairs)));
                }>
                    {move || {
                        let current = chosen.get().map(|(a, b)| if key == "model" { a } else { b });
                        models.get().into_iter().map(|m| {
                            let sel = current.as_deref() == Some(m.name.as_str());
                            let label = crate::supervision::option_label(&m.name, &m.supervision);
                            view! { <option value=m.name.clone() selected=sel>{label}</option> }
                        }).collect_view()
                    }}
                </select>
            </label>
        }
    };
    let table = move || {
        chosen.get()?;
        Some(match result.get() {
            None => view! { <p class="loading">"Pairing the two models' verdicts…"</p> }.into_any(),
            Some(Err(e)) => view! { <p class="error" data-testid="overview-compare-error">{e.message}</p> }.into_any(),
            Some(Ok(cmp)) if cmp.all.counts.n == 0 => view! {
                <p class="empty" data-testid="overview-compare-empty">
                    {format!("No clip of split {split_name} has a verdict under both {} and {}: run both models on it first.", cmp.a.name, cmp.b.name, split_name = wire(&cmp.split))}
                </p>
            }.into_any(),
            Some(Ok(cmp)) => view! { <PairedTable cmp=cmp /> }.into_any(),
        })
    };
    view! {
        <section class="overview-compare" data-testid="overview-compare">
            <h2>"Model A against model B, clip by clip"</h2>
            <div class="compare-pickers">
                {pick("model", "Model A")}
                {pick("model_b", "Model B")}
            </div>
            {table}
        </section>
    }
}

#[component]
fn PairedTable(cmp: ModelComparison) -> impl IntoView {
    let row_view = |row: &PairedRow, cmp: &ModelComparison| {
        let scenario = row.scenario.map(|s| wire(&s));
        let name = scenario
            .as_deref()
            .map_or_else(|| "all scenarios".to_owned(), words);
        let link = |changed: Option<&str>, n: u64, col: &'static str| {
            let href = count_link(cmp, scenario.as_deref(), changed);
            view! { <td class="num" data-col=col><a href=href>{n}</a></td> }
        };
        let c = row.counts;
        let m = row.mcnemar;
        let title = format!(
            "McNemar on the {} discordant clips (b = {} broken, c = {} fixed): {}",
            m.b + m.c,
            m.b,
            m.c,
            match m.method {
                McNemarMethod::ExactBinomial =>
                    "exact two-sided binomial p (fewer than 25 discordant clips)",
                McNemarMethod::ChiSquareCorrected =>
                    "χ² with one degree of freedom, continuity-corrected",
            }
        );
        view! {
            <tr data-testid="paired-row" data-scenario=scenario.clone().unwrap_or_else(|| "all".into()) class:total=row.scenario.is_none()>
                <th scope="row">{name}</th>
                <td class="num" data-col="n">{c.n}</td>
                {link(Some("both_right"), c.both_right, "both_right")}
                {link(Some("fixed"), c.fixed, "fixed")}
                {link(Some("broken"), c.broken, "broken")}
                {link(Some("still_wrong"), c.both_wrong, "both_wrong")}
                <td class="num" data-col="statistic">{m.statistic.map(|x| format!("{x:.2}")).unwrap_or_else(|| "–".into())}</td>
                <td class="num" data-col="p" data-p=format!("{:.9}", m.p) title=title>{format!("{} ({})", p_text(m.p), method_text(m.method))}</td>
            </tr>
        }
    };
    let rows = cmp
        .scenarios
        .iter()
        .filter(|r| r.counts.n > 0)
        .map(|r| row_view(r, &cmp))
        .collect_view();
    let all = row_view(&cmp.all, &cmp);
    let skipped = cmp.scenarios.iter().filter(|r| r.counts.n == 0).count();
    view! {
        <table class="paired-table" data-testid="paired-table" data-a=cmp.a.name.clone() data-b=cmp.b.name.clone()>
            <thead>
                <tr>
                    <th scope="col">"scenario"</th>
                    <th scope="col" class="num" title="clips with a verdict under both models">"clips"</th>
                    <th scope="col" class="num">"both right"</th>
                    <th scope="col" class="num" title="model A wrong or abstaining, model B right">"fixed by B"</th>
                    <th scope="col" class="num" title="model A right, model B wrong or abstaining">"broken by B"</th>
                    <th scope="col" class="num">"both wrong"</th>
                    <th scope="col" class="num" title="continuity-corrected McNemar χ²">"χ²"</th>
                    <th scope="col" class="num" title="two-sided McNemar p">"p"</th>
                </tr>
            </thead>
            <tbody>{rows}{all}</tbody>
        </table>
        <p class="hint">
            {format!("Model A: {} · model B: {} ({} · {}). Verdicts as in the clips grid, each model at its judged window. McNemar's test reads only the clips where exactly one model is right; p is exact (binomial) below 25 such clips, else χ² with continuity correction. A small p says the two models' accuracies differ by more than chance; it does not say which clips matter more.", cmp.a.name, cmp.b.name, cmp.operator_a.as_str(), cmp.operator_b.as_str())}
            {(skipped > 0).then(|| format!(" {skipped} scenario(s) without a clip judged by both are left out."))}
        </p>
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_p_value_reads_three_decimals_and_never_zero() {
        assert_eq!(p_text(0.21875), "0.219");
        assert_eq!(p_text(0.0004), "< 0.001");
        assert_eq!(p_text(1.0), "1.000");
    }
}
