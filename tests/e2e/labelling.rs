//! Labelling footage that has no ground truth, end to end: real headless Chromium against a
//! real `causeway serve` on a copy of the footage template (the simulated data set plus
//! [`FOOTAGE_DATASET`]: a few simulated clips' frames encoded as an H.264 MP4 and put through
//! the real `causeway ingest` without a speed log, so no ground truth; see the harness).
//! Screenshots go to `target/e2e-screenshots/` as in the other suite.
//!
//! Why one long test for the unlabelled clip: its steps are one reviewer's session — the
//! queue lists the clip, the reviewer labels it, the queue and the overview change — and each
//! step's check is only meaningful after the one before it.

use anyhow::{Context, Result, ensure};
use causeway_core::Scenario;
use causeway_core::api::{ClipDetail, ClipList, DatasetInfo, MetricsResponse};
use causeway_core::decision::DEFAULT_THRESHOLD;
use causeway_core::table::MethodKind;
use causeway_e2e::{Browser, FOOTAGE_CLIPS, FOOTAGE_DATASET, REVIEWER, Server, eventually, serial};
use fantoccini::Locator;
use fantoccini::actions::{InputSource, MOUSE_BUTTON_LEFT, MouseActions, PointerAction};

/// `data-testid=label-window`'s `data-start` / `data-end` (0-based frames), when it has one.
async fn window_shown(b: &Browser) -> Result<Option<(u32, u32)>> {
    let el = b.wait_for("[data-testid=label-window]").await?;
    let start = el.attr("data-start").await?.unwrap_or_default();
    let end = el.attr("data-end").await?.unwrap_or_default();
    if start.is_empty() || end.is_empty() {
        return Ok(None);
    }
    Ok(Some((start.parse()?, end.parse()?)))
}

/// The 0-based frame the player shows, from "frame 7 / 12".
async fn frame_shown(b: &Browser) -> Result<u32> {
    let text = b.text_of("[data-testid=frame-no]").await?;
    let n: u32 = text
        .trim_start_matches("frame ")
        .split(" /")
        .next()
        .unwrap_or_default()
        .parse()
        .with_context(|| format!("the frame number reads {text:?}"))?;
    Ok(n - 1)
}

/// Steps the player to `frame` with the keyboard (Home, then `.`), as a reviewer would.
async fn go_to_frame(b: &Browser, frame: u32) -> Result<()> {
    b.press("Home", "Home", false).await?;
    for _ in 0..frame {
        b.press(".", "Period", false).await?;
    }
    eventually!(format!("the player shows frame {}", frame + 1), {
        Ok(frame_shown(b).await? == frame)
    })
}

async fn label_version(b: &Browser) -> Result<String> {
    Ok(b.wait_for("[data-testid=label-status]")
        .await?
        .attr("data-version")
        .await?
        .unwrap_or_default())
}

/// The clip ids of the grid's cards, in order.
async fn cards(b: &Browser) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for c in b
        .client
        .find_all(Locator::Css("[data-testid=clip-card]"))
        .await?
    {
        out.push(c.attr("data-clip").await?.unwrap_or_default());
    }
    Ok(out)
}

async fn attr(b: &Browser, css: &str, name: &str) -> Result<String> {
    Ok(b.wait_for(css).await?.attr(name).await?.unwrap_or_default())
}

/// The intervention model's Acc@0.5 on the footage scenario, as the API computes it.
fn footage_acc50(m: &MetricsResponse) -> Option<f64> {
    m.table
        .methods
        .iter()
        .find(|r| r.kind == MethodKind::Intervention)
        .and_then(|r| r.scenarios.get(&Scenario::Footage))
        .and_then(|s| s.acc_50)
}

#[tokio::test]
async fn an_unlabelled_clip_is_labelled_in_the_browser_and_counts_from_then_on() -> Result<()> {
    let _one = serial().await;
    let server = Server::start_footage()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let name = FOOTAGE_DATASET;
    let total = FOOTAGE_CLIPS as u64;

    // The API's view before anyone labels: every footage clip waits, none has a verdict.
    let datasets: Vec<DatasetInfo> = b.get_json("/api/datasets").await?;
    let footage = datasets
        .iter()
        .find(|d| d.name == name)
        .with_context(|| format!("no data set {name} is imported"))?;
    ensure!(
        footage.source.is_some() && footage.labelled_clips == 0 && footage.clips == total,
        "the footage data set as the API lists it: {footage:?}"
    );
    let queue_api = format!("/api/clips?dataset={name}&labelled=false&sort=uncertain&limit=100");
    let queue: ClipList = b.get_json(&queue_api).await?;
    ensure!(
        queue.total == total
            && queue
                .items
                .iter()
                .all(|i| !i.labelled && i.cause.is_none() && i.verdict.is_none()),
        "the queue holds every footage clip, unlabelled and unjudged: {:?}",
        queue.items
    );
    ensure!(
        queue
            .facets
            .labelled
            .contains(&("needs_label".to_owned(), total)),
        "the facets count the clips that need a label: {:?}",
        queue.facets.labelled
    );
    // Least sure first: |factual P(go) − threshold| ascending, clips without results last.
    let distance = |p: Option<f32>| p.map(|p| (p - DEFAULT_THRESHOLD).abs());
    for pair in queue.items.windows(2) {
        let (a, c) = (
            distance(pair[0].factual_p_go),
            distance(pair[1].factual_p_go),
        );
        ensure!(
            match (a, c) {
                (Some(a), Some(c)) => a <= c + 1e-6,
                (None, Some(_)) => false,
                _ => true,
            },
            "sort=uncertain puts {} (P(go) {:?}) before {} (P(go) {:?})",
            pair[0].clip,
            pair[0].factual_p_go,
            pair[1].clip,
            pair[1].factual_p_go
        );
    }
    let labelled: ClipList = b
        .get_json(&format!("/api/clips?dataset={name}&labelled=true"))
        .await?;
    ensure!(
        labelled.total == 0,
        "labelled=true lists {}",
        labelled.total
    );
    let before: MetricsResponse = b
        .get_json(&format!("/api/metrics?dataset={name}&split=test"))
        .await?;
    ensure!(
        before.unlabelled_clips == total && footage_acc50(&before).is_none(),
        "before labelling no footage clip is counted: {} unlabelled, Acc@0.5 {:?}",
        before.unlabelled_clips,
        footage_acc50(&before)
    );

    // The clip to label: the queue's first with a scored window that has objects in it.
    let mut chosen = None;
    for item in &queue.items {
        let d: ClipDetail = b.get_json(&format!("/api/clips/{}", item.id)).await?;
        let window = d.results.as_ref().and_then(|r| {
            r.windows
                .iter()
                .filter(|w| !w.scores.is_empty() && w.window.end_frame >= 2)
                .max_by_key(|w| w.window.end_frame)
                .cloned()
        });
        if let Some(w) = window {
            chosen = Some((d, w));
            break;
        }
    }
    let (d, w) = chosen.context("no footage clip has a scored window with objects")?;
    ensure!(
        d.ground_truth.cause.is_none()
            && d.label.is_none()
            && d.labelled_window.is_none()
            && d.frames
                .iter()
                .all(|f| f.behaviour.is_none() && f.ego_speed_mps.is_none()),
        "the clip's detail carries no ground truth, go/stop or ego speed"
    );
    let clip = d.clip.to_string();
    let end = w.window.end_frame;
    let start = end - 2;
    let risk = w.scores[0].track;

    // The overview: labelling progress and the clips no metric counts.
    b.client
        .goto(&format!("{}/?dataset={name}&split=test", server.url))
        .await?;
    let progress = format!("[data-testid=labelled-progress][data-dataset='{name}']");
    ensure!(
        attr(&b, &progress, "data-labelled").await? == "0",
        "the overview's labelled count starts at 0"
    );
    let progress_text = b.text_of(&progress).await?;
    ensure!(
        progress_text.contains(&format!("0 of {total} labelled")),
        "the progress reads {progress_text:?}"
    );
    ensure!(
        attr(&b, "[data-testid=unlabelled-note]", "data-unlabelled").await? == total.to_string(),
        "the overview says {total} clips are counted in no metric"
    );
    b.screenshot("20-overview-unlabelled").await?;

    // The clips grid: the queue tab, in the URL, least sure first, with its count.
    b.client
        .goto(&format!("{}/clips?dataset={name}", server.url))
        .await?;
    b.wait_for("[data-testid=clip-card]").await?;
    b.wait_for("[data-testid=queue-needs-label]")
        .await?
        .click()
        .await?;
    eventually!("the URL carries the queue", {
        let url = b.client.current_url().await?;
        let q = url.query().unwrap_or_default().to_owned();
        Ok(q.contains("labelled=false") && q.contains("sort=uncertain"))
    })?;
    let order: Vec<String> = queue.items.iter().map(|i| i.clip.to_string()).collect();
    eventually!("the queue's cards come in the API's order", {
        Ok(cards(&b).await? == order)
    })?;
    ensure!(
        b.text_of("[data-testid=queue-needs-label-count]").await? == total.to_string(),
        "the tab counts {total} clips that need a label"
    );
    for badge in b
        .client
        .find_all(Locator::Css("[data-testid=clip-card]"))
        .await?
    {
        let text = badge.text().await?;
        ensure!(
            text.contains("needs a label") && text.contains("no ground truth"),
            "an unlabelled card reads {text:?}"
        );
    }
    b.screenshot("21-queue").await?;
    b.set_viewport(1920, 1080).await?;
    b.screenshot("21b-queue-1920").await?;
    b.set_viewport(800, 900).await?;
    b.screenshot("21c-queue-800").await?;
    b.set_viewport(1280, 720).await?;
    // Bookmarked, the queue is the same view.
    let url = b.client.current_url().await?;
    b.client.goto(url.as_str()).await?;
    b.wait_for("[data-testid=queue-needs-label].on").await?;
    b.wait_for(&format!("[data-testid=clip-card][data-clip='{clip}']"))
        .await?
        .click()
        .await?;

    // The clip view says there is no ground truth and shows nothing made up.
    b.wait_for("[data-testid=needs-label-badge]").await?;
    let status = b.text_of("[data-testid=label-status]").await?;
    ensure!(
        status.contains("none yet") && status.contains("needs a label"),
        "the label status reads {status:?}"
    );
    let says = b.text_of("[data-testid=dataset-says]").await?;
    ensure!(
        says.contains("no ground truth"),
        "the panel says what the data set has: {says:?}"
    );
    let speed = b.text_of("[data-testid=ego-speed]").await?;
    ensure!(
        speed.contains("not recorded"),
        "the ego speed reads {speed:?}"
    );
    for css in [
        "[data-testid=gostop-strip]",
        "[data-testid=window-band]",
        "[data-testid=frame-box][data-gt=true]",
    ] {
        ensure!(
            b.client.find_all(Locator::Css(css)).await?.is_empty(),
            "an unlabelled clip shows {css}"
        );
    }
    ensure!(
        frame_shown(&b).await? == 0,
        "a clip nobody has marked opens at its first frame"
    );
    b.screenshot("22-unlabelled-clip").await?;
    b.set_viewport(1920, 1080).await?;
    b.screenshot("22b-unlabelled-clip-1920").await?;
    b.set_viewport(800, 900).await?;
    b.screenshot("22c-unlabelled-clip-800").await?;
    b.set_viewport(1280, 720).await?;

    // The window with the keys: `[` at `start + 1`, `]` at `end`. Neither is a label yet (no
    // cause), so nothing is saved and the panel says what is missing.
    go_to_frame(&b, start + 1).await?;
    b.press("[", "BracketLeft", false).await?;
    eventually!("[ marks where the stop starts", {
        Ok(window_shown(&b).await? == Some((start + 1, start + 1)))
    })?;
    let incomplete = b.text_of("[data-testid=label-status]").await?;
    ensure!(
        incomplete.starts_with("Not saved yet") && incomplete.contains("name the cause"),
        "with a window and no cause the status reads {incomplete:?}"
    );
    for _ in start + 1..end {
        b.press(".", "Period", false).await?;
    }
    b.press("]", "BracketRight", false).await?;
    eventually!("] marks where it ends", {
        Ok(window_shown(&b).await? == Some((start + 1, end)))
    })?;
    b.wait_for("[data-testid=window-band].marked").await?;
    ensure!(
        b.get_json::<ClipDetail>(&format!("/api/clips/{}", d.id))
            .await?
            .label
            .is_none(),
        "an incomplete label is not sent"
    );

    // The start handle, dragged one frame back with the mouse.
    let geometry = b
        .client
        .execute(
            "const s = document.querySelector('.scrub').getBoundingClientRect(); return s.width;",
            vec![],
        )
        .await?;
    let width = geometry.as_f64().context("scrubber width")?;
    let cell = (width - 16.0) / (d.frames.len() as f64 - 1.0);
    let handle = b.wait_for("[data-testid=window-handle-start]").await?;
    let drag = MouseActions::new("mouse".into())
        .then(PointerAction::MoveToElement {
            element: handle,
            duration: None,
            x: 0.0,
            y: 0.0,
        })
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        })
        .then(PointerAction::MoveBy {
            duration: Some(std::time::Duration::from_millis(150)),
            x: -cell,
            y: 0.0,
        })
        .then(PointerAction::Up {
            button: MOUSE_BUTTON_LEFT,
        });
    b.client.perform_actions(drag).await?;
    eventually!("dragging the start handle moves the window's start", {
        Ok(window_shown(&b).await? == Some((start, end)))
    })?;
    b.screenshot("23-window-marked").await?;

    // The cause, by the risk object's chip at the window's last frame: now the label is
    // complete and saved as version 1.
    go_to_frame(&b, end).await?;
    // The model's numbers on footage: a bar per object and the no-intervention Go line, as
    // the server computed them for this window.
    let scored = w
        .scores
        .iter()
        .map(|s| s.track.0.to_string())
        .collect::<Vec<_>>();
    b.wait_for("[data-testid=risk-bar]").await?;
    let mut shown = Vec::new();
    for bar in b
        .client
        .find_all(Locator::Css("[data-testid=risk-bar]"))
        .await?
    {
        shown.push(bar.attr("data-track").await?.unwrap_or_default());
    }
    shown.sort();
    let mut expected = scored.clone();
    expected.sort();
    ensure!(shown == expected, "bars for {shown:?}, scored {expected:?}");
    let line: f32 = b
        .wait_for("[data-testid=go-line]")
        .await?
        .attr("data-p-go")
        .await?
        .context("a Go line without its P(go)")?
        .parse()?;
    ensure!(
        (line - w.factual_p_go).abs() < 1e-4,
        "the Go line is at {line}, the model said {}",
        w.factual_p_go
    );
    b.wait_for(&format!("[data-testid=risk-chip][data-track='{risk}']"))
        .await?
        .click()
        .await?;
    eventually!("the label is saved as version 1", {
        Ok(label_version(&b).await? == "1")
    })?;
    let saved = b
        .get_json::<ClipDetail>(&format!("/api/clips/{}", d.id))
        .await?
        .label
        .context("no label stored after saving")?;
    ensure!(
        saved.state.cause == causeway_core::Cause::Object
            && saved.state.risk_objects == [risk]
            && saved.state.window.map(|w| (w.start, w.end)) == Some((start, end)),
        "the stored label is {:?}",
        saved.state
    );

    // A reload shows the reviewer's label as the clip's ground truth.
    b.client.refresh().await?;
    eventually!("after a reload the label is version 1", {
        Ok(label_version(&b).await? == "1")
    })?;
    ensure!(
        window_shown(&b).await? == Some((start, end)),
        "the window survives the reload"
    );
    b.wait_for(&format!("[data-testid=risk-chip][data-track='{risk}'].on"))
        .await?;
    let status = b.text_of("[data-testid=label-status]").await?;
    ensure!(
        status.contains("version 1") && status.contains(REVIEWER),
        "after the reload the status reads {status:?}"
    );
    for css in ["[data-testid=needs-label-badge]"] {
        ensure!(
            b.client.find_all(Locator::Css(css)).await?.is_empty(),
            "a labelled clip still shows {css}"
        );
    }
    b.screenshot("24-labelled-footage").await?;

    // The queue no longer lists it; its count went down by one.
    b.client
        .goto(&format!(
            "{}/clips?dataset={name}&labelled=false&sort=uncertain",
            server.url
        ))
        .await?;
    b.wait_for("[data-testid=clip-card]").await?;
    let left: Vec<String> = order.iter().filter(|c| **c != clip).cloned().collect();
    eventually!(
        "the queue lists the other clips, without the labelled one",
        {
            let shown = cards(&b).await?;
            let mut sorted = shown.clone();
            sorted.sort();
            let mut want = left.clone();
            want.sort();
            Ok(sorted == want)
        }
    )?;
    ensure!(
        b.text_of("[data-testid=queue-needs-label-count]").await? == (total - 1).to_string(),
        "the tab counts one clip fewer"
    );

    // The overview counts it as labelled, and the metrics count it.
    let after: MetricsResponse = b
        .get_json(&format!("/api/metrics?dataset={name}&split=test"))
        .await?;
    let acc = footage_acc50(&after);
    ensure!(
        after.unlabelled_clips == total - 1 && acc.is_some(),
        "after labelling the metrics count the clip: {} unlabelled, Acc@0.5 {acc:?}",
        after.unlabelled_clips
    );
    b.client
        .goto(&format!("{}/?dataset={name}&split=test", server.url))
        .await?;
    eventually!("the overview's labelled count rose to 1", {
        Ok(attr(&b, &progress, "data-labelled").await? == "1")
    })?;
    ensure!(
        attr(&b, "[data-testid=unlabelled-note]", "data-unlabelled").await?
            == (total - 1).to_string(),
        "the overview says one clip fewer is counted in no metric"
    );
    let method = after
        .table
        .methods
        .iter()
        .find(|r| r.kind == MethodKind::Intervention)
        .context("an intervention method row")?;
    let cell = b
        .wait_for(&format!(
            "[data-testid=metrics-row][data-method='{}'] [data-metric=acc50]",
            method.method
        ))
        .await?;
    ensure!(
        cell.attr("data-value").await?.unwrap_or_default()
            == acc.map(|v| v.to_string()).unwrap_or_default(),
        "the overview's Acc@0.5 cell shows the API's {acc:?}"
    );
    b.screenshot("25-overview-after-labelling").await?;
    b.close().await
}

#[tokio::test]
async fn a_reviewer_corrects_the_data_sets_window_with_the_bracket_keys() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    // A simulated clip whose labelled window ends before the clip does.
    let list: ClipList = b.get_json("/api/clips?limit=100").await?;
    let mut found = None;
    for item in &list.items {
        let d: ClipDetail = b.get_json(&format!("/api/clips/{}", item.id)).await?;
        if let Some(w) = d.labelled_window
            && (w.end as usize) + 2 < d.frames.len()
        {
            found = Some((d, w));
            break;
        }
    }
    let (d, w) = found.context("no simulated clip has frames after its labelled window")?;
    b.client
        .goto(&format!(
            // `?frame=` counts from 1: the frame after the window.
            "{}/clips/{}?frame={}",
            server.url,
            d.id,
            w.end + 2
        ))
        .await?;
    eventually!("the data set's window is shown", {
        Ok(window_shown(&b).await? == Some((w.start, w.end)))
    })?;
    ensure!(
        b.client
            .find_all(Locator::Css("[data-testid=gostop-strip]"))
            .await?
            .len()
            == 1,
        "a labelled clip shows the data set's go/stop strip"
    );
    let speed = b.text_of("[data-testid=ego-speed]").await?;
    ensure!(
        speed.starts_with("ego ") && speed.ends_with("m/s"),
        "the ego speed reads {speed:?}"
    );
    // `]` one frame later: the label, the data set's otherwise, is saved with the new window.
    b.press("]", "BracketRight", false).await?;
    eventually!("the label is saved as version 1", {
        Ok(label_version(&b).await? == "1")
    })?;
    let label = b
        .get_json::<ClipDetail>(&format!("/api/clips/{}", d.id))
        .await?
        .label
        .context("no label stored")?;
    ensure!(
        label.state.window.map(|x| (x.start, x.end)) == Some((w.start, w.end + 1))
            && Some(label.state.cause) == d.ground_truth.cause
            && label.state.risk_objects == d.ground_truth.risk_objects,
        "the stored label is {:?}; the data set says {:?} {:?}",
        label.state,
        d.ground_truth.cause,
        d.ground_truth.risk_objects
    );
    let current = b.text_of("[data-testid=label-current]").await?;
    ensure!(
        current.contains(&format!("stops in frames {}–{}", w.start + 1, w.end + 2)),
        "the panel states the window counted from 1: {current:?}"
    );
    b.wait_for("[data-testid=window-band].marked").await?;
    b.screenshot("26-window-corrected").await?;
    // One frame further is version 2; U goes back to version 1's window as version 3, and the
    // history lists all three.
    b.press(".", "Period", false).await?;
    b.press("]", "BracketRight", false).await?;
    eventually!("the wider window is saved as version 2", {
        Ok(
            label_version(&b).await? == "2"
                && window_shown(&b).await? == Some((w.start, w.end + 2)),
        )
    })?;
    b.press("u", "KeyU", false).await?;
    eventually!("undo restores the window as version 3", {
        Ok(
            label_version(&b).await? == "3"
                && window_shown(&b).await? == Some((w.start, w.end + 1)),
        )
    })?;
    let undone = b
        .get_json::<ClipDetail>(&format!("/api/clips/{}", d.id))
        .await?
        .label
        .context("no label stored")?;
    ensure!(
        undone.version == 3
            && undone.state.window.map(|x| (x.start, x.end)) == Some((w.start, w.end + 1)),
        "after undo the stored label is {undone:?}"
    );
    b.press("h", "KeyH", false).await?;
    eventually!("the history lists the three versions with their windows", {
        let items = b
            .client
            .find_all(Locator::Css("[data-testid=history] li"))
            .await?;
        let mut text = Vec::new();
        for i in &items {
            text.push(i.text().await?);
        }
        Ok(text.len() == 3
            && text.iter().all(|t| t.contains("stops in frames"))
            && text[0].contains("undo"))
    })?;
    b.press("?", "Slash", true).await?;
    let help = b.text_of("[data-testid=help]").await?;
    ensure!(
        help.contains("[ / ]") && help.contains("the driver stops"),
        "the ? overlay lists the window keys: {help:?}"
    );
    b.close().await
}
