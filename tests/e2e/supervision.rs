//! Supervision named for what it is (issue 28, item 1), in real headless Chromium against a
//! real `causeway serve`: the clip grid's model pickers, the clip view's picker, the overview's
//! table and the presenter each name what the shown model was trained with, in the words of
//! `causeway_core::supervision` — and the words come from the API (the cards), never from the
//! page's guess: every listed model is checked against its own `supervision`. Screenshots go
//! under `target/e2e-screenshots/supervision/` at 1280×720, 1920×1080 and 800×900.

use anyhow::{Context, Result, ensure};
use causeway_core::api::{ClipList, MetricsResponse, ModelInfo};
use causeway_core::supervision::Supervision;
use causeway_core::table::MethodKind;
use causeway_e2e::{Browser, REVIEWER, Server, eventually, screenshot_dir, serial};

const VIEWPORTS: [(u32, u32); 3] = [(1280, 720), (1920, 1080), (800, 900)];

async fn look_at(b: &Browser, name: &str, ready: &str) -> Result<()> {
    std::fs::create_dir_all(screenshot_dir().join("supervision"))?;
    for (w, h) in VIEWPORTS {
        b.set_viewport(w, h).await?;
        b.wait_for(ready).await?;
        b.client
            .execute(
                "document.querySelector(arguments[0]).scrollIntoView({block: 'center'})",
                vec![ready.into()],
            )
            .await?;
        tokio::time::sleep(std::time::Duration::from_millis(300)).await;
        b.screenshot(&format!("supervision/{name}-{w}x{h}")).await?;
    }
    b.set_viewport(1280, 720).await
}

/// The text a picker shows for its current choice (a select's chosen option, else the text).
async fn shown_choice(b: &Browser, css: &str) -> Result<String> {
    let v = b
        .client
        .execute(
            "const e = document.querySelector(arguments[0]); if (!e) return ''; return e.tagName === 'SELECT' ? e.options[e.selectedIndex].text : e.textContent;",
            vec![css.into()],
        )
        .await?;
    Ok(v.as_str().unwrap_or_default().to_owned())
}

#[tokio::test]
async fn every_screen_that_shows_a_models_numbers_names_its_supervision() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;

    let models: Vec<ModelInfo> = b.get_json("/api/models").await?;
    let reference = models
        .iter()
        .find(|m| m.name == "causeway-synth-v2")
        .context("the reference model is listed")?;
    ensure!(
        reference.supervision.words() == "simulator-supervised (counterfactual records)",
        "the reference's card: {}",
        reference.supervision
    );

    // The clip grid's pickers: every model's option says its own supervision.
    b.client.goto(&format!("{}/clips", server.url)).await?;
    for key in ["model", "model_b"] {
        for m in &models {
            let css = format!("[data-testid=select-{key}] option[value='{}']", m.name);
            let text = b.text_of(&css).await?;
            ensure!(
                text.starts_with(&m.name) && text.contains(&m.supervision.short()),
                "{key} picker, {}: {text:?} does not say {:?}",
                m.name,
                m.supervision.short()
            );
        }
    }
    // The grid says whose verdicts it shows, and what that model was trained with.
    eventually!("the grid names the model's supervision", {
        let note = b.text_of("[data-testid=grid-model-note]").await?;
        Ok(note.starts_with("verdicts of causeway-synth-v2 (simulator-supervised) · "))
    })?;
    look_at(&b, "clips-picker", "[data-testid=select-model]").await?;

    // The overview's table: each learned row says its supervision under its name (the full
    // words as its tooltip); a rule row says nothing of training.
    b.client.goto(&format!("{}/", server.url)).await?;
    b.wait_for("[data-testid=metrics-table]").await?;
    let metrics: MetricsResponse = b.get_json("/api/metrics").await?;
    let mut learned = 0;
    for row in &metrics.table.methods {
        let css = format!(
            "[data-testid=metrics-row][data-method='{}'] [data-testid=method-supervision]",
            row.method
        );
        if row.kind == MethodKind::Baseline {
            continue;
        }
        let span = b.wait_for(&css).await?;
        let text = span.text().await?;
        let title = span.attr("title").await?.unwrap_or_default();
        ensure!(
            text == row.supervision.short() && title == row.supervision.words(),
            "{}: shows {text:?} / {title:?}, the table says {}",
            row.method,
            row.supervision
        );
        ensure!(
            row.supervision != Supervision::Unknown,
            "{}: every shipped model's card names its supervision",
            row.method
        );
        learned += 1;
    }
    // The template is scored by the reference only: its row at least (any other stored model too).
    ensure!(learned >= 1, "the overview has a learned model's row");
    let rule_spans = b
        .client
        .execute(
            "return [...document.querySelectorAll('[data-testid=metrics-row]')].filter(r => r.dataset.method.endsWith('(baseline)') && r.querySelector('[data-testid=method-supervision]')).length",
            vec![],
        )
        .await?;
    ensure!(
        rule_spans == 0,
        "a rule baseline names no supervision: {rule_spans}"
    );
    let reference_row = metrics
        .table
        .methods
        .iter()
        .find(|r| r.kind == MethodKind::Intervention && r.method.starts_with("causeway-synth-v2 "))
        .context("the reference's row")?;
    look_at(
        &b,
        "overview-table",
        &format!(
            "[data-testid=metrics-row][data-method='{}']",
            reference_row.method
        ),
    )
    .await?;

    // The clip view's picker and the presenter: the reference's numbers, named so.
    let list: ClipList = b.get_json("/api/clips?limit=1").await?;
    let clip = list.items.first().context("a clip")?;
    b.client
        .goto(&format!("{}/clips/{}", server.url, clip.id))
        .await?;
    b.wait_for("[data-testid=model]").await?;
    eventually!("the clip view's picker names the model's supervision", {
        let shown = shown_choice(&b, "[data-testid=model]").await?;
        Ok(shown.starts_with("causeway-synth-v2 — simulator-supervised"))
    })?;
    look_at(&b, "clip-picker", "[data-testid=model]").await?;

    b.client
        .goto(&format!("{}/present/{}", server.url, clip.id))
        .await?;
    b.wait_for("[data-testid=caption]").await?;
    eventually!("the presenter says what the model was trained with", {
        let said = b.text_of("[data-testid=present-supervision]").await?;
        Ok(
            said.starts_with("The model, causeway-synth-v2, was trained on")
                && said.contains("simulator-supervised")
                && said.contains("counterfactual records"),
        )
    })?;
    look_at(&b, "presenter", "[data-testid=present-supervision]").await?;
    b.close().await
}
