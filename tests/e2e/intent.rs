//! Labels change only on purpose, and the overview says what has no basis (issue 25, items 3
//! and 4): real headless Chromium against a real `causeway serve`, as the other suites.
//!
//! Why real input: the accidents these tests guard against come from the browser's own
//! behaviour — a clicked checkbox keeps the focus and takes the next Space — so the clicks and
//! keys here are WebDriver's (the focused element gets them), never a synthetic event on the
//! body, except the box clicks, which dispatch on the box's own rectangle (boxes overlap, and
//! a pointer click lands on whichever is on top). Each check reads the label's version from
//! the API, not only from the page. Screenshots go to `target/e2e-screenshots/intent/`.

use std::time::Duration;

use anyhow::{Context, Result, ensure};
use causeway_core::api::{ClipDetail, ClipList, MetricsResponse, SessionInfo};
use causeway_core::table::MethodKind;
use causeway_e2e::{Browser, REVIEWER, Server, eventually, screenshot_dir, serial};
use fantoccini::Locator;
use fantoccini::actions::{InputSource, KeyAction, KeyActions};
use serde_json::json;

/// A real key press: WebDriver sends it to whatever element has the focus.
async fn real_key(b: &Browser, key: char) -> Result<()> {
    let keys = KeyActions::new("keyboard".into())
        .then(KeyAction::Down { value: key })
        .then(KeyAction::Up { value: key });
    b.client.perform_actions(keys).await?;
    Ok(())
}

/// The label's version as the server has it (0: no reviewer's label).
async fn stored_version(b: &Browser, id: i64) -> Result<u32> {
    let d: ClipDetail = b.get_json(&format!("/api/clips/{id}")).await?;
    Ok(d.label.map_or(0, |l| l.version))
}

async fn shown_version(b: &Browser) -> Result<String> {
    Ok(b.wait_for("[data-testid=label-status]")
        .await?
        .attr("data-version")
        .await?
        .unwrap_or_default())
}

async fn version_shown_is(b: &Browser, version: u32, what: &str) -> Result<()> {
    let want = version.to_string();
    eventually!(what, Ok(shown_version(b).await? == want))
}

/// A clip with ground truth and a scored window with at least two objects, with that window.
async fn a_labelled_clip_with_objects(
    b: &Browser,
) -> Result<(ClipDetail, causeway_core::api::WindowScores)> {
    let list: ClipList = b.get_json("/api/clips?limit=100").await?;
    for item in list.items.iter().filter(|i| i.labelled) {
        let d: ClipDetail = b.get_json(&format!("/api/clips/{}", item.id)).await?;
        let window = d.results.as_ref().and_then(|r| {
            r.windows
                .iter()
                .find(|w| {
                    w.scores.len() >= 2
                        && w.scores.iter().all(|s| {
                            d.tracks.iter().any(|t| {
                                t.id == s.track
                                    && t.boxes.iter().any(|x| x.frame == w.window.end_frame)
                            })
                        })
                })
                .cloned()
        });
        if let Some(w) = window
            && d.ground_truth.cause.is_some()
        {
            return Ok((d, w));
        }
    }
    anyhow::bail!("no labelled clip of the test data set has a scored window with two objects")
}

/// Dispatches a click on box `track`'s rectangle, as a reviewer's click on it.
async fn click_box(b: &Browser, track: u32) -> Result<()> {
    b.wait_for(&format!("[data-testid=frame-box][data-track='{track}']"))
        .await?;
    b.client
        .execute(
            "document.querySelector(`[data-testid=frame-box][data-track='${arguments[0]}'] rect`).dispatchEvent(new MouseEvent('click', {bubbles: true}))",
            vec![json!(track)],
        )
        .await?;
    Ok(())
}

fn shot_dir() -> Result<()> {
    std::fs::create_dir_all(screenshot_dir().join("intent"))?;
    Ok(())
}

/// One screenshot under `intent/`.
async fn shot(b: &Browser, name: &str) -> Result<()> {
    shot_dir()?;
    b.screenshot(&format!("intent/{name}")).await?;
    Ok(())
}

/// Screenshots of the page at the three sizes the style guide names, back at 1280×720 after;
/// `show`: an element to scroll into view first (a narrow window puts it further down).
async fn shots(b: &Browser, name: &str, show: Option<&str>) -> Result<()> {
    shot_dir()?;
    for (w, h) in [(1280, 720), (1920, 1080), (800, 900)] {
        b.set_viewport(w, h).await?;
        tokio::time::sleep(Duration::from_millis(400)).await;
        if let Some(css) = show {
            b.client
                .execute(
                    "document.querySelector(arguments[0]).scrollIntoView({block: 'center'})",
                    vec![json!(css)],
                )
                .await?;
        }
        b.screenshot(&format!("intent/{name}-{w}x{h}")).await?;
    }
    b.set_viewport(1280, 720).await
}

#[tokio::test]
async fn space_after_clicking_ambiguous_plays_the_clip_and_saves_nothing() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let (d, _) = a_labelled_clip_with_objects(&b).await?;
    b.client
        .goto(&format!("{}/clips/{}?frame=1", server.url, d.id))
        .await?;
    // A real click: the checkbox would keep the focus.
    b.wait_for("[data-testid=ambiguous]").await?.click().await?;
    version_shown_is(&b, 1, "ticking ambiguous saves version 1").await?;
    ensure!(
        stored_version(&b, d.id.0).await? == 1,
        "the server has version 1"
    );
    real_key(&b, ' ').await?;
    // Give a save the time it would take, then ask the server.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let after: ClipDetail = b.get_json(&format!("/api/clips/{}", d.id)).await?;
    let label = after.label.context("the label is gone")?;
    ensure!(
        label.version == 1 && label.state.ambiguous,
        "Space changed the label: version {}, ambiguous {}",
        label.version,
        label.state.ambiguous
    );
    eventually!("Space plays the clip", {
        let play = b.text_of("[data-testid=play]").await?;
        let frame = b.text_of("[data-testid=frame-no]").await?;
        Ok(play.contains("pause") || !frame.starts_with("frame 1 /"))
    })?;
    ensure!(
        b.wait_for("[data-testid=ambiguous]")
            .await?
            .prop("checked")
            .await?
            .as_deref()
            == Some("true"),
        "the checkbox is still ticked"
    );
    let focused = b
        .client
        .execute(
            "return document.activeElement && document.activeElement.dataset.testid || ''",
            vec![],
        )
        .await?;
    ensure!(
        focused.as_str() != Some("ambiguous"),
        "the checkbox gave the focus back"
    );
    // The change came from a click: it is announced with an undo.
    b.wait_for("[data-testid=undo-toast][data-version='1'] [data-testid=toast-undo]")
        .await?;
    b.close().await
}

#[tokio::test]
async fn a_click_on_a_box_inspects_outside_label_mode_and_labels_in_it() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let (d, w) = a_labelled_clip_with_objects(&b).await?;
    let track = w
        .scores
        .iter()
        .map(|s| s.track)
        .find(|t| !d.ground_truth.risk_objects.contains(t))
        .context("every scored object is a risk object")?;
    b.client
        .goto(&format!(
            "{}/clips/{}?frame={}",
            server.url,
            d.id,
            w.window.end_frame + 1
        ))
        .await?;
    // Outside label mode: the click saves nothing, and names the object and its numbers.
    click_box(&b, track.0).await?;
    tokio::time::sleep(Duration::from_millis(1500)).await;
    ensure!(
        stored_version(&b, d.id.0).await? == 0 && shown_version(&b).await? == "0",
        "a click outside label mode saved a label"
    );
    let mode = b.wait_for("[data-testid=label-mode]").await?;
    ensure!(
        mode.attr("aria-pressed").await?.as_deref() == Some("false"),
        "a clip opens outside label mode"
    );
    let inspector = b
        .wait_for(&format!("[data-testid=inspector][data-track='{track}']"))
        .await?;
    let text = inspector.text().await?;
    ensure!(
        text.contains("P(go) without it") && text.contains("Nothing was saved"),
        "the inspector reads {text:?}"
    );
    let gt = b
        .wait_for(&format!("[data-testid=frame-box][data-track='{track}']"))
        .await?
        .attr("data-gt")
        .await?;
    ensure!(
        gt.as_deref() == Some("false"),
        "box {track} became the risk object"
    );
    shot(&b, "inspect-1280x720").await?;

    // Key E: label mode; now the click sets the risk object.
    real_key(&b, 'e').await?;
    eventually!("E turns label mode on", {
        Ok(b.wait_for("[data-testid=label-mode]")
            .await?
            .attr("aria-pressed")
            .await?
            .as_deref()
            == Some("true"))
    })?;
    click_box(&b, track.0).await?;
    version_shown_is(&b, 1, "a click in label mode saves version 1").await?;
    let saved: ClipDetail = b.get_json(&format!("/api/clips/{}", d.id)).await?;
    let risk = saved.label.context("no label saved")?.state.risk_objects;
    ensure!(risk == [track], "the saved risk objects are {risk:?}");

    // The toast's Undo of a first label puts the data set's back (as version 2).
    b.wait_for("[data-testid=undo-toast][data-version='1'] [data-testid=toast-undo]")
        .await?
        .click()
        .await?;
    version_shown_is(&b, 2, "Undo saves the data set's label as version 2").await?;
    let undone: ClipDetail = b.get_json(&format!("/api/clips/{}", d.id)).await?;
    let mut want = d.ground_truth.risk_objects.clone();
    want.sort();
    let state = undone.label.context("no label after undo")?.state;
    ensure!(
        state.risk_objects == want && Some(state.cause) == d.ground_truth.cause,
        "after Undo the label is {state:?}, the data set's is {want:?}"
    );
    b.close().await
}

#[tokio::test]
async fn a_comment_is_saved_as_it_is_typed_and_kept_on_reload() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let (d, _) = a_labelled_clip_with_objects(&b).await?;
    b.client
        .goto(&format!("{}/clips/{}", server.url, d.id))
        .await?;
    let comment = "the van hides the pedestrian";
    b.wait_for("[data-testid=comment]")
        .await?
        .send_keys(comment)
        .await?;
    // No blur, no Enter: the pause in typing saves it.
    eventually!("the comment says saved", {
        Ok(b.text_of("[data-testid=comment-state]").await? == "saved")
    })?;
    let saved: ClipDetail = b.get_json(&format!("/api/clips/{}", d.id)).await?;
    ensure!(
        saved.label.as_ref().map(|l| l.state.comment.as_str()) == Some(comment),
        "the server has the comment {:?}",
        saved.label.map(|l| l.state.comment)
    );
    b.client.refresh().await?;
    eventually!("the comment is back after a reload", {
        Ok(b.wait_for("[data-testid=comment]")
            .await?
            .prop("value")
            .await?
            .as_deref()
            == Some(comment))
    })?;
    b.close().await
}

#[tokio::test]
async fn a_conflict_with_the_same_users_other_tab_names_it_so() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let (d, _) = a_labelled_clip_with_objects(&b).await?;
    b.client
        .goto(&format!("{}/clips/{}", server.url, d.id))
        .await?;
    b.wait_for("[data-testid=ambiguous]").await?;
    // "Another tab": the same account saves first, with the page none the wiser.
    let session: SessionInfo = b.get_json("/api/session").await?;
    let (status, body) = b
        .fetch(
            &format!("/api/clips/{}/label", d.id),
            json!({"method": "PUT", "headers": {"Content-Type": "application/json", "X-CSRF-Token": session.csrf_token},
                   "body": json!({"risk_objects": [], "cause": "other", "version": 0}).to_string()}),
        )
        .await?;
    ensure!(
        status == 200,
        "the other tab's save answered {status}: {body}"
    );
    b.wait_for("[data-testid=ambiguous]").await?.click().await?;
    let who = b.wait_for("[data-testid=conflict-who]").await?;
    let text = who.text().await?;
    ensure!(
        text.contains("you, in another tab")
            && who.attr("data-same-user").await?.as_deref() == Some("true"),
        "the conflict banner reads {text:?}"
    );
    let status = b.text_of("[data-testid=label-status]").await?;
    ensure!(
        status.contains("you changed this label in another tab"),
        "the status reads {status:?}"
    );
    shots(&b, "conflict", Some("[data-testid=label-conflict]")).await?;
    b.close().await
}

#[tokio::test]
async fn an_unscored_split_says_not_scored_and_the_grid_opens_on_the_scored_one() -> Result<()> {
    let _one = serial().await;
    let server = Server::start_partly_scored()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    // The premise, from the API: a model row on train with no result behind it.
    let train: MetricsResponse = b.get_json("/api/metrics?split=train").await?;
    ensure!(
        train
            .table
            .methods
            .iter()
            .any(|r| r.kind != MethodKind::Baseline
                && r.scenarios
                    .values()
                    .all(|m| m.counts.samples_with_result == 0)),
        "the partly scored store has a model row without results on train: {:?}",
        train
            .table
            .methods
            .iter()
            .map(|r| &r.method)
            .collect::<Vec<_>>()
    );
    let unrun: Vec<String> = train
        .table
        .methods
        .iter()
        .filter(|r| r.kind != MethodKind::Baseline)
        .filter(|r| {
            r.scenarios
                .values()
                .all(|m| m.counts.samples_with_result == 0)
        })
        .map(|r| r.method.clone())
        .collect();
    b.client
        .goto(&format!("{}/?split=train", server.url))
        .await?;
    b.wait_for("[data-testid=metrics-table]").await?;
    for method in &unrun {
        let row = b
            .wait_for(&format!(
                "[data-testid=metrics-row][data-method='{method}']"
            ))
            .await?;
        let cells = row.find_all(Locator::Css("td[data-metric]")).await?;
        ensure!(!cells.is_empty(), "row {method} has no cells");
        for cell in &cells {
            let text = cell.text().await?;
            ensure!(
                text == "not scored",
                "the unscored model {method}'s cell reads {text:?}"
            );
        }
    }
    b.wait_for("[data-testid=not-scored-note]").await?;
    ensure!(
        b.client
            .find_all(Locator::Css("[data-testid=metrics-table] td.best"))
            .await?
            .is_empty(),
        "a method is drawn best against unscored models"
    );
    // Every number links to its clips, the filter in the URL.
    let link = b
        .wait_for("[data-testid=metrics-row] td[data-metric=acc50] a")
        .await?
        .attr("href")
        .await?
        .unwrap_or_default();
    ensure!(
        link.starts_with("/clips?") && link.contains("split=train") && link.contains("scenario="),
        "a cell links to {link:?}"
    );
    let chart = b.text_of("[data-testid=metrics-chart]").await?;
    ensure!(
        chart.contains("not scored"),
        "the chart says what is not scored: {chart:?}"
    );
    shots(&b, "overview-unscored", None).await?;
    b.client
        .goto(&format!("{}/?split=test", server.url))
        .await?;
    b.wait_for("[data-testid=metrics-table]").await?;
    shots(&b, "overview-scored", None).await?;

    // The grid opens on the split with verdicts, and says so.
    b.client.goto(&format!("{}/clips", server.url)).await?;
    b.wait_for("[data-testid=auto-split]").await?;
    let url = b.client.current_url().await?;
    ensure!(
        url.query().unwrap_or_default().contains("split=test"),
        "the grid opened on {url}"
    );
    b.wait_for("[data-testid=clip-card]").await?;
    for card in b
        .client
        .find_all(Locator::Css("[data-testid=clip-card]"))
        .await?
    {
        let verdict = card.attr("data-verdict").await?.unwrap_or_default();
        ensure!(verdict != "none", "the grid shows an unscored card");
    }
    shots(&b, "grid", None).await?;

    // A cell's link opens the grid with its filter, and the clip keeps it over a reload.
    b.client
        .goto(&format!("{}/?split=test", server.url))
        .await?;
    b.wait_for("[data-testid=metrics-row][data-scored=true] td[data-metric=acc50] a")
        .await?
        .click()
        .await?;
    b.wait_for("[data-testid=clip-card]").await?.click().await?;
    b.wait_for("[data-testid=frame-no]").await?;
    eventually!("the clip says where it is in the filter", {
        Ok(b.text_of(".clip-head").await?.contains(" in the filter"))
    })?;
    b.client.refresh().await?;
    eventually!("a reload keeps the filter context", {
        let head = b.text_of(".clip-head").await?;
        Ok(head.contains(" in the filter") && !head.contains("not in the current filter"))
    })?;
    b.close().await
}
