//! Two models on the same clips (issue 26 item 2), in the browser: pick model A and model B
//! in the clips grid, find a "fixed" clip and a "broken" clip through the "changed" facet,
//! sort by |ΔP(go)|, open a fixed clip and see A's and B's bars side by side, and check that
//! the overview's paired table matches a recomputation in Python (tests/e2e/compare_check.py,
//! stdlib only) from the API's per-clip numbers.
//!
//! The template data set is scored by the reference model only; this test scores it with the
//! shipped candidates for model B too (`causeway infer --model …`, real ONNX Runtime), on this
//! process's own template copy, before a server starts. Model B is the first candidate whose
//! diff against the reference has both a fixed and a broken clip: chosen from the API, never
//! hard-coded, and the test fails (never skips) if none has. Screenshots go under
//! `target/e2e-screenshots/compare/`, at 1280×720, 1920×1080 and 800×900.

use std::process::Command;

use anyhow::{Context, Result, bail, ensure};
use causeway_core::api::{ComparedClips, ModelComparison, ModelInfo};
use causeway_e2e::{
    Browser, REVIEWER, Server, causeway_bin, eventually, screenshot_dir, serial, template_db,
    workspace,
};
use fantoccini::Locator;

const VIEWPORTS: [(u32, u32); 3] = [(1280, 720), (1920, 1080), (800, 900)];

/// The shipped models tried as model B, in order (each with the operator its list uses).
const CANDIDATES_B: [&str; 2] = [
    "causeway-synth-v2-boxes.onnx",
    "causeway-synth-v2-attention.onnx",
];

async fn look_at(b: &Browser, name: &str, ready: &str) -> Result<()> {
    std::fs::create_dir_all(screenshot_dir().join("compare"))?;
    for (w, h) in VIEWPORTS {
        b.set_viewport(w, h).await?;
        b.wait_for(ready).await?;
        // The element looked at on top, whatever the page above it.
        b.client
            .execute(
                "document.querySelector(arguments[0]).scrollIntoView({block: 'start'})",
                vec![ready.into()],
            )
            .await?;
        tokio::time::sleep(std::time::Duration::from_millis(300)).await;
        b.screenshot(&format!("compare/{name}-{w}x{h}")).await?;
    }
    b.set_viewport(1280, 720).await
}

/// Scores this process's template with each candidate model B.
fn score_candidates() -> Result<()> {
    let bin = causeway_bin()?;
    let db = template_db()?;
    for file in CANDIDATES_B {
        let model = workspace().join("models").join(file);
        let out = Command::new(&bin)
            .args(["infer", "--db"])
            .arg(&db)
            .arg("--model")
            .arg(&model)
            .output()
            .context("cannot run causeway infer")?;
        ensure!(
            out.status.success(),
            "causeway infer --model {file} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    Ok(())
}

/// The cards shown now: (clip name, data-class of its diff, |ΔP(go)| text).
async fn cards(b: &Browser) -> Result<Vec<(String, String, String)>> {
    let v = b
        .client
        .execute(
            "return [...document.querySelectorAll('[data-testid=clip-card]')].map(c => [c.dataset.clip, (c.querySelector('[data-testid=diff-class]') || {dataset: {class: ''}}).dataset.class, (c.querySelector('[data-testid=diff-delta]') || {textContent: ''}).textContent])",
            vec![],
        )
        .await?;
    Ok(serde_json::from_value(v)?)
}

#[tokio::test]
async fn two_models_their_fixed_and_broken_clips_and_the_paired_table() -> Result<()> {
    let _one = serial().await;
    score_candidates()?;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;

    let models: Vec<ModelInfo> = b.get_json("/api/models").await?;
    let a = models
        .iter()
        .find(|m| m.name == "causeway-synth-v2")
        .context("the reference model is listed")?
        .name
        .clone();
    // Model B: the first candidate with both a fixed and a broken clip (any split).
    let mut chosen = None;
    let mut tried = Vec::new();
    for file in CANDIDATES_B {
        let name = file.trim_end_matches(".onnx");
        let page: ComparedClips = b
            .get_json(&format!(
                "/api/compare/clips?model={a}&model_b={name}&limit=1"
            ))
            .await?;
        let count = |v: &str| {
            page.changed
                .iter()
                .find(|(k, _)| k == v)
                .map_or(0, |(_, n)| *n)
        };
        tried.push(format!(
            "{name}: {} fixed, {} broken",
            count("fixed"),
            count("broken")
        ));
        if count("fixed") > 0 && count("broken") > 0 {
            chosen = Some((name.to_owned(), count("fixed"), count("broken")));
            break;
        }
    }
    let Some((model_b, fixed_n, broken_n)) = chosen else {
        bail!("no shipped model B has both a fixed and a broken clip against {a}: {tried:?}");
    };

    // The grid: A and B picked in the sidebar's selects.
    b.client.goto(&format!("{}/clips", server.url)).await?;
    b.wait_for("[data-testid=clip-card]").await?;
    let pick = |key: &'static str, value: String| {
        let b = &b;
        async move {
            b.wait_for(&format!(
                "[data-testid=select-{key}] option[value='{value}']"
            ))
            .await?;
            b.client
                .execute(
                    "const s = document.querySelector(arguments[0]); s.value = arguments[1]; s.dispatchEvent(new Event('change', {bubbles: true}));",
                    vec![format!("[data-testid=select-{key}]").into(), value.into()],
                )
                .await?;
            anyhow::Ok(())
        }
    };
    pick("model", a.clone()).await?;
    pick("model_b", model_b.clone()).await?;
    b.wait_for("[data-testid=facet-changed]").await?;
    // The split the grid shows may have been chosen for it; the counts are of all clips.
    let url = b.client.current_url().await?;
    ensure!(
        url.query().is_some_and(|q| q.contains("model_b=")),
        "model B is in the URL: {url}"
    );
    if url.query().is_some_and(|q| q.contains("split=")) {
        b.client
            .goto(&format!("{}/clips?model={a}&model_b={model_b}", server.url))
            .await?;
    }
    for (class, n) in [("fixed", fixed_n), ("broken", broken_n)] {
        let count = b
            .text_of(&format!("[data-testid=filter-changed-{class}] .count"))
            .await?;
        ensure!(
            count == n.to_string(),
            "{class}: facet says {count}, API {n}"
        );
        b.wait_for(&format!("[data-testid=filter-changed-{class}]"))
            .await?
            .click()
            .await?;
        eventually!(format!("only {class} clips are shown"), {
            let shown = cards(&b).await?;
            Ok(!shown.is_empty()
                && shown.len() as u64 == n.min(48)
                && shown.iter().all(|(_, c, _)| c == class))
        })?;
        look_at(&b, &format!("grid-{class}"), "header, nav, body").await?;
        // Back to every clip (clicking the value again clears it).
        b.wait_for(&format!("[data-testid=filter-changed-{class}]"))
            .await?
            .click()
            .await?;
        b.wait_for("[data-testid=facet-changed]").await?;
    }

    // The sort by |ΔP(go)|, largest first.
    pick("sort", "-delta_p_go".into()).await?;
    eventually!("the cards are ordered by |ΔP(go)|", {
        let deltas: Vec<f64> = cards(&b)
            .await?
            .iter()
            .filter_map(|(_, _, d)| {
                d.trim_start_matches("|ΔP(go)| ")
                    .trim_end_matches(" %")
                    .trim_end_matches('%')
                    .parse()
                    .ok()
            })
            .collect();
        Ok(deltas.len() > 2 && deltas.windows(2).all(|w| w[0] >= w[1]))
    })?;
    look_at(&b, "grid-sorted", "header, nav, body").await?;

    // A fixed clip in the clip view: both models' bars, labelled as whose they are.
    b.client
        .goto(&format!(
            "{}/clips?model={a}&model_b={model_b}&changed=fixed",
            server.url
        ))
        .await?;
    b.wait_for("[data-testid=clip-card] [data-testid=diff-class]")
        .await?
        .click()
        .await?;
    let panel = b.wait_for("[data-testid=compare-class]").await?;
    ensure!(
        panel.attr("data-class").await?.as_deref() == Some("fixed"),
        "the clip view pairs the verdicts as the grid did"
    );
    let side_a = b.text_of("[data-testid=compare-side-a] h3").await?;
    let side_b = b.text_of("[data-testid=compare-side-b] h3").await?;
    ensure!(side_a == format!("Model A ({a})"), "{side_a}");
    ensure!(side_b == format!("Model B ({model_b})"), "{side_b}");
    ensure!(
        !b.client
            .find_all(Locator::Css("[data-testid=compare-go-a]"))
            .await?
            .is_empty()
            && !b
                .client
                .find_all(Locator::Css("[data-testid=compare-go-b]"))
                .await?
                .is_empty(),
        "both models' Go lines are drawn"
    );
    look_at(&b, "clip-view", "header, nav, body").await?;
    look_at(&b, "clip-view-panel", "[data-testid=compare-panel]").await?;

    // The overview's paired table, on the split with the most pairs.
    let mut best: Option<(String, ModelComparison)> = None;
    for split in ["test", "val", "train"] {
        let cmp: ModelComparison = b
            .get_json(&format!(
                "/api/compare?model={a}&model_b={model_b}&split={split}"
            ))
            .await?;
        if best
            .as_ref()
            .is_none_or(|(_, c)| cmp.all.counts.n > c.all.counts.n)
        {
            best = Some((split.to_owned(), cmp));
        }
    }
    let (split, _) = best.context("a split")?;
    b.client
        .goto(&format!(
            "{}/?model={a}&model_b={model_b}&split={split}",
            server.url
        ))
        .await?;
    b.wait_for("[data-testid=paired-table]").await?;
    // The API's answer for exactly what the overview asked (its data set and split).
    let dataset: String = {
        let v = b
            .client
            .execute(
                "return fetch('/api/datasets').then(r => r.json()).then(d => d[0].name)",
                vec![],
            )
            .await?;
        v.as_str().context("a data set name")?.to_owned()
    };
    let cmp: serde_json::Value = b
        .get_json(&format!(
            "/api/compare?model={a}&model_b={model_b}&split={split}&dataset={dataset}"
        ))
        .await?;
    let shown = b
        .client
        .execute(
            "return [...document.querySelectorAll('[data-testid=paired-row]')].map(r => {
                const n = c => Number(r.querySelector(`[data-col=${c}]`).textContent);
                return {scenario: r.dataset.scenario, n: n('n'), both_right: n('both_right'), fixed: n('fixed'),
                        broken: n('broken'), both_wrong: n('both_wrong'), p: Number(r.querySelector('[data-col=p]').dataset.p)};
            })",
            vec![],
        )
        .await?;
    let dir = tempfile::tempdir()?;
    let api_file = dir.path().join("comparison.json");
    let table_file = dir.path().join("table.json");
    std::fs::write(&api_file, serde_json::to_vec(&cmp)?)?;
    std::fs::write(&table_file, serde_json::to_vec(&shown)?)?;
    let check = Command::new("python3")
        .arg(workspace().join("tests/e2e/compare_check.py"))
        .arg(&api_file)
        .arg(&table_file)
        .output()
        .context("cannot run python3")?;
    let said = String::from_utf8_lossy(&check.stdout);
    ensure!(
        check.status.success(),
        "the paired table does not match the Python recomputation:\n{said}{}",
        String::from_utf8_lossy(&check.stderr)
    );
    eprintln!("compare_check.py: {said}");
    ensure!(
        shown.as_array().is_some_and(|rows| rows.len() >= 2),
        "a scenario row and the total row: {shown}"
    );
    look_at(&b, "overview", "[data-testid=overview-compare]").await?;
    b.close().await
}
