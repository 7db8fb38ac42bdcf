//! The explorer end to end: real headless Chromium against a real `causeway serve` with a
//! fresh database (see the harness, `causeway_e2e`). Each test saves a screenshot of every
//! screen it visits under `target/e2e-screenshots/`.

use std::time::Instant;

use anyhow::{Context, Result, ensure};
use causeway_core::Scenario;
use causeway_core::api::{
    ClipDetail, ClipList, DatasetInfo, InterventionResponse, MetricsResponse, SessionInfo,
};
use causeway_core::table::MethodKind;
use causeway_e2e::{Browser, REVIEWER, REVIEWER2, Server, VIEWER, eventually, serial};
use fantoccini::Locator;
use serde_json::json;

/// The first clip with at least two objects in its judged window, by the API.
async fn a_clip_with_objects(b: &Browser) -> Result<ClipDetail> {
    a_clip_where(b, |w| w.scores.len() >= 2).await
}

/// A clip whose judged window has two objects and a model that says stop there: the case a
/// caption explains by an object.
async fn a_stop_clip_with_objects(b: &Browser) -> Result<ClipDetail> {
    a_clip_where(b, |w| w.scores.len() >= 2 && w.factual_p_go <= 0.5).await
}

async fn a_clip_where(
    b: &Browser,
    wanted: impl Fn(&causeway_core::api::WindowScores) -> bool,
) -> Result<ClipDetail> {
    let list: ClipList = b.get_json("/api/clips?limit=100").await?;
    for item in &list.items {
        let d: ClipDetail = b.get_json(&format!("/api/clips/{}", item.id)).await?;
        if judged_window(&d).is_some_and(|w| wanted(&w)) {
            return Ok(d);
        }
    }
    anyhow::bail!("no clip of the test data set has the judged window this test needs")
}

fn judged_window(d: &ClipDetail) -> Option<causeway_core::api::WindowScores> {
    let ws = &d.results.as_ref()?.windows;
    causeway_core::decision::window_for_frame(ws, |w| w.window.end_frame, judged_frame(d)).cloned()
}

/// The frame the clip's verdict reads, as the server judged it (the clip view opens there).
fn judged_frame(d: &ClipDetail) -> u32 {
    match &d.results {
        Some(r) => r.judgement.frame,
        None => causeway_core::decision::judged_frame(d.labelled_window, d.frames.len(), |f| {
            d.frames.get(f as usize).and_then(|fr| fr.behaviour)
        }),
    }
}

async fn attr_f32(e: &fantoccini::elements::Element, name: &str) -> Result<f32> {
    let v = e
        .attr(name)
        .await?
        .with_context(|| format!("no {name} attribute"))?;
    Ok(v.parse()?)
}

async fn bars(b: &Browser) -> Result<Vec<(u32, Option<f32>)>> {
    let mut out = Vec::new();
    for e in b
        .client
        .find_all(Locator::Css("[data-testid=risk-bar]"))
        .await?
    {
        let track: u32 = e
            .attr("data-track")
            .await?
            .context("bar without data-track")?
            .parse()?;
        let p = match e.attr("data-p-go").await? {
            Some(v) => Some(v.parse::<f32>()?),
            None => None,
        };
        out.push((track, p));
    }
    Ok(out)
}

/// Waits until the label panel says the label is saved as `version`.
async fn label_version_is(b: &Browser, version: u32, what: &str) -> Result<()> {
    let want = version.to_string();
    eventually!(what, {
        Ok(b.wait_for("[data-testid=label-status]")
            .await?
            .attr("data-version")
            .await?
            .as_deref()
            == Some(want.as_str()))
    })
}

async fn post_intervention(
    b: &Browser,
    clip: i64,
    window_end: u32,
    removed: &[u32],
) -> Result<InterventionResponse> {
    let session: SessionInfo = b.get_json("/api/session").await?;
    let (status, body) = b
        .fetch(
            &format!("/api/clips/{clip}/interventions"),
            json!({"method": "POST", "headers": {"Content-Type": "application/json", "X-CSRF-Token": session.csrf_token},
                   "body": json!({"window_end": window_end, "removed": removed}).to_string()}),
        )
        .await?;
    ensure!(status == 200, "intervention answered {status}: {body}");
    Ok(serde_json::from_value(body)?)
}

#[tokio::test]
async fn a_reviewer_logs_in_and_sees_the_evaluation_overview() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.client.goto(&format!("{}/", server.url)).await?;
    b.wait_for("input[name=username]").await?;
    ensure!(
        b.client.current_url().await?.path() == "/login",
        "an anonymous visitor is sent to the login page"
    );
    b.screenshot("01-login").await?;
    b.log_in(&server, REVIEWER).await?;
    b.wait_for("[data-testid=metrics-table]").await?;
    b.wait_for("[data-testid=metrics-chart]").await?;
    // The causal contrast, in words, from the model's stored scores.
    let contrast = b.text_of("[data-testid=contrast-note]").await?;
    ensure!(
        contrast.contains("removing the risk object changes P(go) by"),
        "contrast note reads {contrast:?}"
    );
    let progress = b.text_of("[data-testid=review-progress]").await?;
    ensure!(
        progress.contains("0 of"),
        "review progress reads {progress:?}"
    );
    b.screenshot("02-overview").await?;
    b.close().await
}

#[tokio::test]
async fn filtering_to_wrong_predictions_puts_the_filter_in_the_url() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    b.client.goto(&format!("{}/clips", server.url)).await?;
    b.wait_for("[data-testid=clip-card]").await?;
    b.screenshot("03-clips").await?;
    // Facets read as states, not as the wire's booleans.
    let unreviewed = b.text_of("[data-testid=filter-reviewed-false]").await?;
    ensure!(
        unreviewed.starts_with("not reviewed"),
        "the reviewed facet's false value reads {unreviewed:?}"
    );
    let all: ClipList = b.get_json("/api/clips").await?;
    let wrong: ClipList = b.get_json("/api/clips?verdict=wrong").await?;
    ensure!(
        wrong.total > 0,
        "the test data set has no wrong prediction to filter to (facets: {:?})",
        all.facets.verdict
    );
    b.wait_for("[data-testid=filter-verdict-wrong]")
        .await?
        .click()
        .await?;
    eventually!("the URL carries verdict=wrong", {
        Ok(b.client
            .current_url()
            .await?
            .query()
            .unwrap_or_default()
            .contains("verdict=wrong"))
    })?;
    eventually!("only the wrong predictions are listed", {
        let cards = b
            .client
            .find_all(Locator::Css("[data-testid=clip-card]"))
            .await?;
        let mut verdicts = Vec::new();
        for c in &cards {
            verdicts.push(c.attr("data-verdict").await?.unwrap_or_default());
        }
        Ok(cards.len() as u64 == wrong.total.min(48) && verdicts.iter().all(|v| v == "wrong"))
    })?;
    b.screenshot("04-clips-wrong").await?;
    // The filtered URL is a bookmark: loading it afresh shows the same list.
    let url = b.client.current_url().await?;
    b.client.goto(url.as_str()).await?;
    b.wait_for("[data-testid=filter-verdict-wrong].on").await?;
    // And the first card opens its clip.
    b.wait_for("[data-testid=clip-card]").await?.click().await?;
    b.wait_for("[data-testid=risk-chart]").await?;
    ensure!(
        b.client.current_url().await?.path().starts_with("/clips/"),
        "a card opens /clips/{{id}}"
    );
    b.close().await
}

#[tokio::test]
async fn the_risk_chart_has_one_bar_per_object_and_its_line_at_the_factual_p_go() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let d = a_clip_with_objects(&b).await?;
    let w = judged_window(&d).context("judged window")?;
    let started = Instant::now();
    b.client
        .goto(&format!("{}/clips/{}", server.url, d.id))
        .await?;
    b.wait_for("[data-testid=risk-bar]").await?;
    let interactive = started.elapsed();
    let nav_ms = b.client.execute("return performance.now()", vec![]).await?;
    eprintln!(
        "e2e: clip view interactive {:.0} ms after navigation (page clock: {nav_ms} ms)",
        interactive.as_secs_f64() * 1000.0
    );
    let shown = bars(&b).await?;
    ensure!(
        shown.len() == w.scores.len(),
        "{} bars for {} objects in the window",
        shown.len(),
        w.scores.len()
    );
    for sc in &w.scores {
        let p = shown
            .iter()
            .find(|(t, _)| *t == sc.track.0)
            .and_then(|(_, p)| *p)
            .with_context(|| format!("no bar for track {}", sc.track))?;
        ensure!(
            (p - sc.p_go_removed).abs() < 1e-4,
            "bar {} shows {p}, the API says {}",
            sc.track,
            sc.p_go_removed
        );
    }
    let line = attr_f32(&b.wait_for("[data-testid=go-line]").await?, "data-p-go").await?;
    ensure!(
        (line - w.factual_p_go).abs() < 1e-4,
        "the go line sits at {line}, the API's factual P(go) is {}",
        w.factual_p_go
    );
    let text = b.text_of("svg.risk-chart").await?;
    ensure!(
        text.contains("Go (no intervention)"),
        "the line is labelled: {text:?}"
    );
    let boxes = b
        .client
        .find_all(Locator::Css("[data-testid=frame-box]"))
        .await?;
    ensure!(!boxes.is_empty(), "boxes are drawn over the frame");
    b.wait_for("[data-testid=timeline]").await?;
    let frame_no = b.text_of("[data-testid=frame-no]").await?;
    ensure!(
        frame_no == format!("frame {} / {}", judged_frame(&d) + 1, d.frames.len()),
        "the player opens at the judged frame: {frame_no:?}"
    );
    // → steps one frame and the URL follows.
    b.press("ArrowRight", "ArrowRight", false).await?;
    eventually!("→ moves to the next frame", {
        Ok(b.client
            .current_url()
            .await?
            .query()
            .unwrap_or_default()
            .contains(&format!(
                // `?frame=` counts from 1, as the screen does.
                "frame={}",
                (judged_frame(&d) + 1).min(d.frames.len() as u32 - 1) + 1
            )))
    })?;
    b.press("ArrowLeft", "ArrowLeft", false).await?;
    b.screenshot("05-clip").await?;
    b.press("?", "Slash", true).await?;
    b.wait_for("[data-testid=help]").await?;
    b.screenshot("06-keys").await?;
    b.close().await
}

#[tokio::test]
async fn a_what_if_toggle_changes_the_bars_to_the_servers_numbers() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let d = a_clip_with_objects(&b).await?;
    let w = judged_window(&d).context("judged window")?;
    b.client
        .goto(&format!("{}/clips/{}", server.url, d.id))
        .await?;
    let removed = w.scores[0].track.0;
    b.wait_for(&format!(
        "[data-testid=whatif-toggle][data-track='{removed}']"
    ))
    .await?
    .click()
    .await?;
    b.wait_for("[data-testid=whatif-result]").await?;
    let end = w.window.end_frame;
    let base = post_intervention(&b, d.id.0, end, &[removed]).await?;
    let mut want = Vec::new();
    for sc in w.scores.iter().filter(|s| s.track.0 != removed) {
        let mut set = vec![removed, sc.track.0];
        set.sort();
        want.push((
            sc.track.0,
            post_intervention(&b, d.id.0, end, &set).await?.p_go,
        ));
    }
    eventually!("the chart shows the recomputed numbers", {
        let line = attr_f32(&b.wait_for("[data-testid=go-line]").await?, "data-p-go").await?;
        let shown = bars(&b).await?;
        let bars_ok = want.iter().all(|(t, p)| {
            shown
                .iter()
                .any(|(st, sp)| st == t && sp.is_some_and(|sp| (sp - p).abs() < 1e-4))
        });
        let off = shown.iter().any(|(t, p)| *t == removed && p.is_none());
        Ok((line - base.p_go).abs() < 1e-4 && bars_ok && off && shown.len() == w.scores.len())
    })?;
    let shown = b.wait_for("[data-testid=whatif-result]").await?;
    let result = shown.text().await?;
    let model = shown.attr("title").await?.unwrap_or_default();
    ensure!(
        result.contains(&format!("Without {removed}: P(go)"))
            && result.contains(base.operator.as_str())
            && model.contains(&base.model.name),
        "the result names the set, the operator and (in its tooltip) the model: {result:?} / {model:?}"
    );
    b.wait_for("[data-testid=whatif-history] li").await?;
    b.screenshot("07-whatif").await?;
    b.close().await
}

#[tokio::test]
async fn an_object_the_pixel_baseline_did_not_test_can_still_be_labelled_by_its_key() -> Result<()>
{
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    // The pixel-attention baseline removes only the objects its attention covers: find a
    // judged window where it left one of the last frame's objects without a score.
    let query = "model=causeway-synth-v2-pixel&operator=rgb-mask";
    let list: ClipList = b.get_json("/api/clips?limit=100").await?;
    let mut found = None;
    for item in &list.items {
        let d: ClipDetail = b
            .get_json(&format!("/api/clips/{}?{query}", item.id))
            .await?;
        let Some(w) = judged_window(&d) else { continue };
        let end = w.window.end_frame;
        let mut untested: Vec<u32> = d
            .tracks
            .iter()
            .filter(|t| t.boxes.iter().any(|bx| bx.frame == end))
            .map(|t| t.id.0)
            .filter(|id| !w.scores.iter().any(|sc| sc.track.0 == *id))
            .collect();
        untested.sort();
        if let Some(&first) = untested.first()
            && w.scores.len() < 9
        {
            found = Some((d, w, first));
            break;
        }
    }
    let (d, w, untested) =
        found.context("no clip of the test data set has an object the pixel baseline skipped")?;
    b.client
        .goto(&format!(
            "{}/clips/{}?{query}&frame={}",
            server.url,
            d.id,
            w.window.end_frame + 1
        ))
        .await?;
    // The chart keeps a slot for it, says why it has no bar, and the label panel and the
    // what-if list both offer it.
    b.wait_for(&format!(
        "[data-testid=untested-slot][data-track='{untested}']"
    ))
    .await?;
    let note = b.text_of("[data-testid=untested]").await?;
    ensure!(
        note.contains(&untested.to_string()) && note.contains("attention"),
        "the note names the untested object: {note:?}"
    );
    b.wait_for(&format!("[data-testid=risk-chip][data-track='{untested}']"))
        .await?;
    b.wait_for(&format!(
        "[data-testid=whatif-toggle][data-track='{untested}']"
    ))
    .await?;
    b.screenshot("05b-untested").await?;
    // Its key is its own for the whole clip, by its place in the clip's track list (1–9, 0,
    // then free letters); in label mode it sets the risk object.
    let position = d
        .tracks
        .iter()
        .position(|t| t.id.0 == untested)
        .context("the untested object is not in the track list")?;
    let key = match position {
        0..=8 => (position + 1).to_string(),
        9 => "0".to_owned(),
        p => ["b", "c", "i", "m", "q", "s", "t", "v", "x", "y", "z"]
            .get(p - 10)
            .context("the object has no key")?
            .to_string(),
    };
    let code = if key.chars().all(|c| c.is_ascii_digit()) {
        format!("Digit{key}")
    } else {
        format!("Key{}", key.to_uppercase())
    };
    b.wait_for("[data-testid=label-mode]")
        .await?
        .click()
        .await?;
    b.press(&key, &code, false).await?;
    label_version_is(&b, 1, "the label is saved as version 1").await?;
    let after: ClipDetail = b.get_json(&format!("/api/clips/{}?{query}", d.id)).await?;
    let risk = after
        .label
        .context("no label after saving")?
        .state
        .risk_objects;
    ensure!(
        risk.iter().map(|t| t.0).collect::<Vec<_>>() == [untested],
        "key {key} labels object {untested}; the stored label says {risk:?}"
    );
    b.close().await
}

#[tokio::test]
async fn a_risk_object_set_by_clicking_a_box_survives_a_reload() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let d = a_clip_with_objects(&b).await?;
    let w = judged_window(&d).context("judged window")?;
    let url = format!(
        "{}/clips/{}?frame={}",
        server.url,
        d.id,
        w.window.end_frame + 1
    );
    b.client.goto(&url).await?;
    // Pick an object that is not already the data set's risk object, so the change shows.
    let track = w
        .scores
        .iter()
        .map(|s| s.track)
        .find(|t| !d.ground_truth.risk_objects.contains(t))
        .unwrap_or(w.scores[0].track);
    b.wait_for(&format!("[data-testid=frame-box][data-track='{track}']"))
        .await?;
    // A click on a box labels only in label mode (outside it, it inspects).
    b.wait_for("[data-testid=label-mode]")
        .await?
        .click()
        .await?;
    b.client
        .execute(
            "document.querySelector(`[data-testid=frame-box][data-track='${arguments[0]}'] rect`).dispatchEvent(new MouseEvent('click', {bubbles: true}))",
            vec![json!(track.0)],
        )
        .await?;
    label_version_is(&b, 1, "the label is saved as version 1").await?;
    b.client.refresh().await?;
    let box_ = b
        .wait_for(&format!("[data-testid=frame-box][data-track='{track}']"))
        .await?;
    ensure!(
        box_.attr("data-gt").await?.as_deref() == Some("true"),
        "after reload, box {track} is the GT risk object"
    );
    let status = b.text_of("[data-testid=label-status]").await?;
    ensure!(
        status.contains("version 1") && status.contains(REVIEWER),
        "status after reload: {status:?}"
    );
    b.wait_for("[data-testid=history-toggle]")
        .await?
        .click()
        .await?;
    b.wait_for("[data-testid=history] li").await?;
    b.screenshot("08-labelled").await?;
    b.close().await
}

#[tokio::test]
async fn a_stale_edit_from_a_second_browser_session_shows_the_conflict() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let first = Browser::start().await?;
    let second = Browser::start().await?;
    first.log_in(&server, REVIEWER).await?;
    second.log_in(&server, REVIEWER2).await?;
    let d = a_clip_with_objects(&first).await?;
    let w = judged_window(&d).context("judged window")?;
    let url = format!(
        "{}/clips/{}?frame={}",
        server.url,
        d.id,
        w.window.end_frame + 1
    );
    first.client.goto(&url).await?;
    second.client.goto(&url).await?;
    let (a, b2) = (w.scores[0].track.0, w.scores[1].track.0);
    first
        .wait_for(&format!("[data-testid=risk-chip][data-track='{a}']"))
        .await?
        .click()
        .await?;
    label_version_is(&first, 1, "the first session saved").await?;
    // The second session still holds version 0: its edit is stale.
    second
        .wait_for(&format!("[data-testid=risk-chip][data-track='{b2}']"))
        .await?
        .click()
        .await?;
    let conflict = second.text_of("[data-testid=label-conflict]").await?;
    ensure!(
        conflict.contains(REVIEWER) && conflict.contains("version 1"),
        "the conflict names the other change: {conflict:?}"
    );
    second.screenshot("09-conflict").await?;
    // Overwriting knowingly saves version 2.
    second
        .wait_for("[data-testid=keep-mine]")
        .await?
        .click()
        .await?;
    label_version_is(&second, 2, "the overwrite is saved as version 2").await?;
    first.close().await?;
    second.close().await
}

#[tokio::test]
async fn presenter_mode_shows_a_plain_words_caption() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, VIEWER).await?;
    let d = a_stop_clip_with_objects(&b).await?;
    b.client
        .goto(&format!("{}/present/{}", server.url, d.id))
        .await?;
    let caption = b.text_of("[data-testid=caption]").await?;
    ensure!(
        caption.contains("confidence that the driver would go"),
        "caption: {caption:?}"
    );
    b.screenshot("10-present").await?;
    b.wait_for("[data-testid=present-next]")
        .await?
        .click()
        .await?;
    eventually!("the next step names an object", {
        Ok(b.text_of("[data-testid=caption]")
            .await?
            .starts_with("Without "))
    })?;
    b.screenshot("11-present-step").await?;
    ensure!(
        b.client
            .find_all(Locator::Css(
                "[data-testid=label-editor], [data-testid=whatif-toggle]"
            ))
            .await?
            .is_empty(),
        "presenter mode is read-only"
    );
    b.close().await
}

#[tokio::test]
async fn a_viewer_sees_no_edit_controls_and_a_forced_edit_is_refused() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, VIEWER).await?;
    let d = a_clip_with_objects(&b).await?;
    b.client
        .goto(&format!("{}/clips/{}", server.url, d.id))
        .await?;
    b.wait_for("[data-testid=read-only]").await?;
    for css in [
        "[data-testid=label-editor]",
        "[data-testid=whatif-toggle]",
        "[data-testid=undo]",
        "[data-testid=comment]",
    ] {
        ensure!(
            b.client.find_all(Locator::Css(css)).await?.is_empty(),
            "a viewer sees {css}"
        );
    }
    b.screenshot("12-viewer").await?;
    let session: SessionInfo = b.get_json("/api/session").await?;
    let (status, body) = b
        .fetch(
            &format!("/api/clips/{}/label", d.id),
            json!({"method": "PUT", "headers": {"Content-Type": "application/json", "X-CSRF-Token": session.csrf_token},
                   "body": json!({"risk_objects": [], "cause": "none", "version": 0}).to_string()}),
        )
        .await?;
    ensure!(
        status == 403,
        "a viewer's forced label edit answered {status}: {body}"
    );
    ensure!(
        body["error"]["code"] == "forbidden",
        "the refusal says why: {body}"
    );
    b.close().await
}

/// The texts of every element matching `css`.
async fn texts(b: &Browser, css: &str) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for e in b.client.find_all(Locator::Css(css)).await? {
        out.push(e.text().await?);
    }
    Ok(out)
}

/// `data-gt-track` of every ground-truth box drawn, sorted.
async fn gt_boxes_drawn(b: &Browser) -> Result<Vec<u32>> {
    let mut out = Vec::new();
    for e in b
        .client
        .find_all(Locator::Css("[data-testid=gt-box]"))
        .await?
    {
        out.push(
            e.attr("data-gt-track")
                .await?
                .context("gt box without data-gt-track")?
                .parse()?,
        );
    }
    out.sort();
    Ok(out)
}

/// A key press sent to whatever has the focus (bubbling to `window`), as a keyboard does.
async fn press_on_focus(b: &Browser, key: &str, code: &str) -> Result<()> {
    b.client
        .execute(
            "(document.activeElement || document.body).dispatchEvent(new KeyboardEvent('keydown', {key: arguments[0], code: arguments[1], bubbles: true, cancelable: true}))",
            vec![key.into(), code.into()],
        )
        .await?;
    Ok(())
}

/// A tracked clip whose judged frame has shown boxes, ground-truth boxes, and a shown track
/// standing for the risk object.
async fn a_tracked_clip(b: &Browser, dataset: &str) -> Result<ClipDetail> {
    let list: ClipList = b
        .get_json(&format!(
            "/api/clips?dataset={}&limit=100",
            dataset.replace('+', "%2B")
        ))
        .await?;
    for item in &list.items {
        let d: ClipDetail = b.get_json(&format!("/api/clips/{}", item.id)).await?;
        let f = judged_frame(&d);
        let Some(gt) = d.ground_truth.tracks.as_ref() else {
            continue;
        };
        let shown = d
            .tracks
            .iter()
            .filter(|t| t.boxes.iter().any(|bx| bx.frame == f))
            .count();
        let gt_here = gt
            .iter()
            .filter(|t| t.boxes.iter().any(|bx| bx.frame == f))
            .count();
        if d.tracking.is_some()
            && shown >= 2
            && gt_here >= 2
            && !d.ground_truth.risk_tracks.is_empty()
        {
            return Ok(d);
        }
    }
    anyhow::bail!("no clip of the tracked data set has the judged frame this test needs")
}

#[tokio::test]
async fn a_tracked_data_set_shows_tracker_ids_its_ground_truth_boxes_and_the_perception_table()
-> Result<()> {
    let _one = serial().await;
    let server = Server::start_tracked()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let datasets: Vec<DatasetInfo> = b.get_json("/api/datasets").await?;
    let tracked = datasets
        .iter()
        .find(|d| d.tracking.is_some())
        .context("the tracked template has no tracked data set")?;
    let source = tracked
        .tracking
        .as_ref()
        .map(|t| t.source_dataset.clone())
        .unwrap_or_default();
    ensure!(
        datasets.iter().any(|d| d.name == source),
        "the data set {source:?} the tracks were made from is imported too"
    );

    // The clip view: where the tracks came from, and the tracker's ids on every box.
    let d = a_tracked_clip(&b, &tracked.name).await?;
    let f = judged_frame(&d);
    b.client
        .goto(&format!("{}/clips/{}?frame={}", server.url, d.id, f + 1))
        .await?;
    let provenance = b.text_of("[data-testid=track-provenance]").await?;
    ensure!(
        provenance.contains("ByteTrack")
            && provenance.contains("the data set's detections")
            && provenance.contains("not ground truth"),
        "the provenance line reads {provenance:?}"
    );
    b.wait_for("[data-testid=frame-box]").await?;
    let shown: Vec<u32> = d
        .tracks
        .iter()
        .filter(|t| t.boxes.iter().any(|bx| bx.frame == f))
        .map(|t| t.id.0)
        .collect();
    for e in b
        .client
        .find_all(Locator::Css("[data-testid=frame-box]"))
        .await?
    {
        let track: u32 = e.attr("data-track").await?.context("data-track")?.parse()?;
        let label = e
            .find(Locator::Css("[data-testid=box-label]"))
            .await?
            .text()
            .await?;
        ensure!(
            shown.contains(&track) && label.starts_with(&format!("#{track}")),
            "box {track} is labelled {label:?} (the tracker's ids here: {shown:?})"
        );
    }
    let labels = texts(&b, "[data-testid=box-label]").await?;
    ensure!(
        labels.len() == shown.len(),
        "{} box labels for {} shown tracks",
        labels.len(),
        shown.len()
    );

    // Unreviewed: the data set's risk objects are drawn at the ground truth's own boxes, no
    // shown track is marked GT because of a number it happens to share, and the label panel
    // starts from the shown tracks that stand for the risk objects.
    let gt_tracks = d.ground_truth.tracks.clone().unwrap_or_default();
    let here = |id: &u32| {
        gt_tracks
            .iter()
            .any(|t| t.id.0 == *id && t.boxes.iter().any(|bx| bx.frame == f))
    };
    let mut risk_here: Vec<u32> = d
        .ground_truth
        .risk_objects
        .iter()
        .map(|t| t.0)
        .filter(here)
        .collect();
    risk_here.sort();
    let mut all_here: Vec<u32> = gt_tracks.iter().map(|t| t.id.0).filter(here).collect();
    all_here.sort();
    eventually!("only the risk objects' own ground-truth boxes are drawn", {
        Ok(gt_boxes_drawn(&b).await? == risk_here)
    })?;
    ensure!(
        b.client
            .find_all(Locator::Css("[data-testid=frame-box][data-gt=true]"))
            .await?
            .is_empty(),
        "no shown track is marked GT while the data set's label (in its own ids) is in effect"
    );
    for id in &risk_here {
        let el = b
            .wait_for(&format!("[data-testid=gt-box][data-gt-track='{id}']"))
            .await?;
        let drawn = el.attr("data-bbox").await?.unwrap_or_default();
        let own = gt_tracks
            .iter()
            .find(|t| t.id.0 == *id)
            .and_then(|t| t.boxes.iter().find(|bx| bx.frame == f))
            .map(|bx| bx.bbox)
            .context("risk box")?;
        let want = format!("{} {} {} {}", own[0], own[1], own[2], own[3]);
        ensure!(
            drawn == want,
            "gt {id} is drawn at {drawn:?}, its own box is {want:?}"
        );
    }
    for t in &d.ground_truth.risk_tracks {
        b.wait_for(&format!("[data-testid=risk-chip][data-track='{t}'].on"))
            .await
            .with_context(|| format!("the label starts from shown track #{t}"))?;
    }
    let current = b.text_of("[data-testid=label-current]").await?;
    ensure!(
        d.ground_truth
            .risk_tracks
            .iter()
            .all(|t| current.contains(&format!("#{t}"))),
        "the label panel names the shown tracks {:?}: {current:?}",
        d.ground_truth.risk_tracks
    );
    let cover = b.text_of("[data-testid=gt-cover]").await?;
    ensure!(
        cover.starts_with("The labelled risk object")
            && d.ground_truth
                .risk_objects
                .iter()
                .all(|t| cover.contains(&format!("gt {t}"))),
        "the panel says which shown track stands for the risk object: {cover:?}"
    );
    b.screenshot("13-tracked-clip").await?;
    b.set_viewport(1920, 1080).await?;
    b.screenshot("13b-tracked-clip-1920").await?;
    b.set_viewport(800, 900).await?;
    b.screenshot("13c-tracked-clip-800").await?;
    b.set_viewport(1280, 720).await?;

    // The toggle draws every ground-truth box of the frame; G takes it off again, even while
    // the checkbox has the focus.
    b.wait_for("[data-testid=gt-toggle]").await?.click().await?;
    eventually!("every ground-truth box of the frame is drawn", {
        Ok(gt_boxes_drawn(&b).await? == all_here)
    })?;
    let gt_texts = texts(&b, "[data-testid=gt-box] text").await?;
    ensure!(
        gt_texts
            .iter()
            .any(|t| t.starts_with("gt ") && !t.contains("GT")),
        "the other ground-truth boxes are labelled \"gt N\": {gt_texts:?}"
    );
    eventually!("the URL carries gt=1", {
        Ok(b.client
            .current_url()
            .await?
            .query()
            .unwrap_or_default()
            .contains("gt=1"))
    })?;
    b.screenshot("14-tracked-clip-gt").await?;
    b.set_viewport(1920, 1080).await?;
    b.screenshot("14b-tracked-clip-gt-1920").await?;
    b.set_viewport(800, 900).await?;
    b.screenshot("14c-tracked-clip-gt-800").await?;
    b.set_viewport(1280, 720).await?;
    b.client
        .execute(
            "document.querySelector('[data-testid=gt-toggle]').focus()",
            vec![],
        )
        .await?;
    press_on_focus(&b, "g", "KeyG").await?;
    eventually!("G with the checkbox focused takes the overlay off", {
        Ok(gt_boxes_drawn(&b).await? == risk_here)
    })?;
    b.press("G", "KeyG", true).await?;
    eventually!("G puts it back", {
        Ok(gt_boxes_drawn(&b).await? == all_here)
    })?;
    b.press("?", "Slash", true).await?;
    let help = b.text_of("[data-testid=help]").await?;
    ensure!(
        help.contains("ground-truth boxes"),
        "the ? overlay lists G: {help:?}"
    );
    b.press("Escape", "Escape", false).await?;
    ensure!(
        b.get_json::<ClipDetail>(&format!("/api/clips/{}", d.id))
            .await?
            .label
            .is_none(),
        "looking at the ground truth saved no label"
    );

    // The overview: the same table on ground-truth tracks and on the tracker's, side by side,
    // with the API's numbers.
    b.client
        .goto(&format!(
            "{}/?dataset={}&split=test",
            server.url,
            source.replace('+', "%2B")
        ))
        .await?;
    b.wait_for("[data-testid=perception-table]").await?;
    let mut names = Vec::new();
    for (kind, name) in [
        ("ground-truth", source.as_str()),
        ("detections", tracked.name.as_str()),
    ] {
        names.push(name.to_owned());
        let m: MetricsResponse = b
            .get_json(&format!(
                "/api/metrics?dataset={}&split=test",
                name.replace('+', "%2B")
            ))
            .await?;
        let row_css =
            format!("[data-testid=perception-row][data-source={kind}][data-dataset='{name}']");
        let method = m
            .table
            .methods
            .iter()
            .find(|r| r.kind == MethodKind::Intervention)
            .context("an intervention method row")?;
        eventually!(format!("the {kind} row has its numbers"), {
            Ok(b.wait_for(&row_css)
                .await?
                .attr("data-method")
                .await?
                .as_deref()
                == Some(method.method.as_str()))
        })?;
        let row = b.wait_for(&row_css).await?;
        let mut checked = 0;
        for s in Scenario::BENCHMARK {
            if !m.table.scenarios.contains(&s) {
                continue;
            }
            let sm = method.scenarios.get(&s);
            for (col, want) in [
                ("acc50", sm.and_then(|x| x.acc_50)),
                ("acc75", sm.and_then(|x| x.acc_75)),
                ("macc", sm.and_then(|x| x.macc)),
            ] {
                let cell = row
                    .find(Locator::Css(&format!(
                        "[data-scenario={}][data-metric={col}]",
                        s.as_str()
                    )))
                    .await?;
                let shown = cell.attr("data-value").await?.unwrap_or_default();
                let text = cell.text().await?;
                let want_text = want.map(|v| v.to_string()).unwrap_or_default();
                ensure!(
                    shown == want_text && (want.is_none() || text.ends_with('%')),
                    "{kind} · {} · {col}: the cell shows {text:?} ({shown:?}), the API says {want:?}",
                    s.as_str()
                );
                checked += 1;
            }
        }
        ensure!(checked > 0, "the {kind} row has no scored scenario");
        let tracking = m.table.tracking.as_ref();
        for (col, want) in [
            ("hota", tracking.map(|t| t.all.hota)),
            ("mota", tracking.map(|t| t.all.mota)),
            ("idf1", tracking.map(|t| t.all.idf1)),
        ] {
            let cell = row
                .find(Locator::Css(&format!("[data-metric={col}]")))
                .await?;
            let text = cell.text().await?;
            match (kind, want) {
                ("ground-truth", _) => ensure!(text == "—", "ground truth's {col} reads {text:?}"),
                (_, Some(want)) => {
                    let shown = cell.attr("data-value").await?.unwrap_or_default();
                    ensure!(
                        shown == want.map(|v| v.to_string()).unwrap_or_default(),
                        "{kind} · {col}: the cell shows {text:?} ({shown:?}), the API says {want:?}"
                    );
                }
                (_, None) => anyhow::bail!("the tracked data set's table has no tracking metrics"),
            }
        }
        // The tracking table below: the tracked data set's HOTA, MOTA and IDF1 per scenario.
        if let Some(t) = tracking {
            let row = b
                .wait_for(&format!(
                    "[data-testid=tracking-row][data-dataset='{name}']"
                ))
                .await?;
            let mut scored = 0;
            for (s, summary) in t
                .scenarios
                .iter()
                .filter(|(s, _)| Scenario::BENCHMARK.contains(s))
            {
                for (col, want) in [
                    ("hota", summary.hota),
                    ("mota", summary.mota),
                    ("idf1", summary.idf1),
                ] {
                    let cell = row
                        .find(Locator::Css(&format!(
                            "[data-testid=tracking-cell][data-scenario={}][data-metric={col}]",
                            s.as_str()
                        )))
                        .await?;
                    let shown = cell.attr("data-value").await?.unwrap_or_default();
                    ensure!(
                        shown == want.map(|v| v.to_string()).unwrap_or_default(),
                        "tracking · {} · {col}: the cell has {shown:?}, the API says {want:?}",
                        s.as_str()
                    );
                    scored += 1;
                }
            }
            ensure!(scored > 0, "no benchmark scenario has tracking metrics");
        } else {
            ensure!(
                b.client
                    .find_all(Locator::Css(&format!(
                        "[data-testid=tracking-row][data-dataset='{name}']"
                    )))
                    .await?
                    .is_empty(),
                "the ground truth has no tracking row"
            );
        }
    }
    let rows = b
        .client
        .find_all(Locator::Css("[data-testid=perception-row]"))
        .await?;
    ensure!(
        rows.len() == names.len(),
        "{} perception rows for the family {names:?}",
        rows.len()
    );
    b.client
        .execute(
            "document.querySelector('[data-testid=perception]').scrollIntoView()",
            vec![],
        )
        .await?;
    b.screenshot("15-perception").await?;
    b.set_viewport(1920, 1080).await?;
    b.screenshot("15b-perception-1920").await?;
    b.set_viewport(800, 900).await?;
    b.client
        .execute(
            "document.querySelector('[data-testid=perception]').scrollIntoView()",
            vec![],
        )
        .await?;
    b.screenshot("15c-perception-800").await?;
    b.close().await
}
