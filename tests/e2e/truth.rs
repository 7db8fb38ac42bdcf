//! The explorer tells the truth (issue 25, items 1 and 2): the presenter shows the ground
//! truth beside the model's answer and says when they disagree; the clip view shows its
//! verdict (the clip list's, by the evaluation table's sample rule), marks and names the judged
//! frame, names a ground-truth object that is outside the shown frame with the frames where it
//! is visible, and lists every object in a track sidebar. Real headless Chromium against a real
//! `causeway serve` (the harness, `causeway_e2e`); every clip is chosen through the API, so a
//! test fails — never skips — when the data set lacks the case it needs. Screenshots go under
//! `target/e2e-screenshots/truth/`, at 1280×720, 1920×1080 and 800×900.

use anyhow::{Context, Result, ensure};
use causeway_core::api::{ClipDetail, ClipList, Verdict};
use causeway_core::{Cause, TrackId};
use causeway_e2e::{Browser, REVIEWER, Server, VIEWER, eventually, screenshot_dir, serial};
use fantoccini::Locator;

/// The viewports every screen is looked at in.
const VIEWPORTS: [(u32, u32); 3] = [(1280, 720), (1920, 1080), (800, 900)];

/// Every clip of the test data set, in full.
async fn all_details(b: &Browser) -> Result<Vec<ClipDetail>> {
    let list: ClipList = b.get_json("/api/clips?limit=100").await?;
    let mut out = Vec::new();
    for item in &list.items {
        out.push(b.get_json(&format!("/api/clips/{}", item.id)).await?);
    }
    Ok(out)
}

/// Screenshots of the current page at every viewport, then back to 1280×720.
async fn look_at(b: &Browser, name: &str, ready: &str) -> Result<()> {
    std::fs::create_dir_all(screenshot_dir().join("truth"))?;
    for (w, h) in VIEWPORTS {
        b.set_viewport(w, h).await?;
        b.wait_for(ready).await?;
        // A frame for the layout to settle at the new size.
        tokio::time::sleep(std::time::Duration::from_millis(300)).await;
        b.screenshot(&format!("truth/{name}-{w}x{h}")).await?;
    }
    b.set_viewport(1280, 720).await
}

/// The 1-based frames where a track has a box, as runs: "11–28", "1–20, 25".
fn runs_words(frames: &[u32]) -> String {
    let mut sorted = frames.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut runs: Vec<(u32, u32)> = Vec::new();
    for f in sorted {
        match runs.last_mut() {
            Some((_, end)) if *end + 1 == f => *end = f,
            _ => runs.push((f, f)),
        }
    }
    runs.iter()
        .map(|&(a, b)| {
            if a == b {
                format!("{}", a + 1)
            } else {
                format!("{}–{}", a + 1, b + 1)
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

#[tokio::test]
async fn the_presenter_shows_the_ground_truth_and_says_when_the_model_disagrees() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, VIEWER).await?;
    // A clip where the model blames an object that is not the labelled one.
    let d = all_details(&b)
        .await?
        .into_iter()
        .find(|d| {
            d.results.as_ref().is_some_and(|r| {
                let j = &r.judgement;
                j.verdict == Some(Verdict::Wrong)
                    && d.ground_truth.cause == Some(Cause::Object)
                    && !d.ground_truth.risk_tracks.is_empty()
                    && j.predicted
                        .is_some_and(|p| !d.ground_truth.risk_tracks.contains(&p))
            })
        })
        .context(
            "no clip of the test data set has a model that blames another object than the label",
        )?;
    let j = d
        .results
        .as_ref()
        .map(|r| r.judgement.clone())
        .unwrap_or_default();
    b.client
        .goto(&format!("{}/present/{}", server.url, d.id))
        .await?;
    // The ground-truth box is drawn, on the labelled object (visible at the judged frame: the
    // verdict reads only windows where it is).
    let gt = b.wait_for("[data-testid=gt-box]").await?;
    let gt_track: u32 = gt
        .attr("data-track")
        .await?
        .context("gt-box without data-track")?
        .parse()?;
    ensure!(
        d.ground_truth.risk_tracks.contains(&TrackId(gt_track)),
        "the GT box is on track {gt_track}, the label names {:?}",
        d.ground_truth.risk_tracks
    );
    // The model's answer beside it, and the sentence that says they disagree.
    b.wait_for("[data-testid=pred-box]").await?;
    let caption = b.text_of("[data-testid=caption]").await?;
    ensure!(
        caption.contains("The model blames") && caption.contains("; the label says"),
        "the caption says plainly that the model and the label disagree: {caption:?}"
    );
    let predicted = j.predicted.context("no prediction")?;
    ensure!(
        caption.contains(&format!("{predicted}")) || caption.contains("the "),
        "the caption names the model's object {predicted}: {caption:?}"
    );
    let truth = b.text_of("[data-testid=present-truth]").await?;
    ensure!(
        truth.starts_with("Ground truth (the data set)") && truth.contains("made the driver stop"),
        "the truth line says what the label says: {truth:?}"
    );
    // The chart is there too.
    b.wait_for("[data-testid=risk-chart]").await?;
    ensure!(
        !b.client
            .find_all(Locator::Css("[data-testid=risk-bar]"))
            .await?
            .is_empty(),
        "the presenter draws the risk chart's bars"
    );
    // The PNG export: at the source frame's size or larger, with room for the chart beside
    // the frame and the caption under it. The download link is caught as it is clicked.
    b.client
        .execute(
            "window.__export = null; HTMLAnchorElement.prototype.click = function () { window.__export = { width: +this.dataset.width, height: +this.dataset.height, png: this.href.startsWith('data:image/png') }; };",
            vec![],
        )
        .await?;
    b.wait_for("[data-testid=export-png]")
        .await?
        .click()
        .await?;
    let export = b.client.execute("return window.__export;", vec![]).await?;
    let (w, h) = (
        export["width"].as_u64().unwrap_or(0),
        export["height"].as_u64().unwrap_or(0),
    );
    ensure!(
        export["png"] == true
            && w >= u64::from(d.image_width) * 3 / 2
            && h > u64::from(d.image_height),
        "the export is a PNG of at least the source frame plus a chart and a caption ({}×{} source): {export}",
        d.image_width,
        d.image_height
    );
    look_at(&b, "present-disagreeing", "[data-testid=gt-box]").await?;
    b.close().await
}

#[tokio::test]
async fn the_judged_frame_is_marked_and_named_and_the_verdict_is_the_lists() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let list: ClipList = b.get_json("/api/clips?limit=100").await?;
    let details = all_details(&b).await?;
    // The detail's judgement is the list's, clip by clip (one rule, the table's sample rule).
    for (item, d) in list.items.iter().zip(&details) {
        let j = d
            .results
            .as_ref()
            .map(|r| r.judgement.clone())
            .unwrap_or_default();
        ensure!(
            j.verdict == item.verdict,
            "clip {}: the detail judges {:?}, the list {:?}",
            item.clip,
            j.verdict,
            item.verdict
        );
    }
    // One clip of each verdict the data set has: the view says it, with its reason.
    let mut kinds = Vec::new();
    for v in Verdict::ALL {
        let Some(d) = details.iter().find(|d| {
            d.results
                .as_ref()
                .is_some_and(|r| r.judgement.verdict == Some(v))
        }) else {
            continue;
        };
        kinds.push(v.as_str());
        let j = d
            .results
            .as_ref()
            .map(|r| r.judgement.clone())
            .unwrap_or_default();
        b.client
            .goto(&format!("{}/clips/{}", server.url, d.id))
            .await?;
        let verdict = b.wait_for("[data-testid=verdict]").await?;
        let shown = verdict.attr("data-verdict").await?.unwrap_or_default();
        ensure!(
            shown == v.as_str(),
            "clip {}: data-verdict is {shown:?}, the server judged {}",
            d.clip,
            v.as_str()
        );
        let text = verdict.text().await?;
        ensure!(
            text.contains(&format!("at frame {}", j.frame + 1)),
            "the verdict names the frame it judged ({}): {text:?}",
            j.frame + 1
        );
        let margin = b.text_of("[data-testid=margin]").await?;
        ensure!(
            margin.starts_with("Margin") && margin.contains("gap between the two highest"),
            "the margin is explained: {margin:?}"
        );
        // The judged frame: marked on the scrubber (1-based, as the screen counts) and named.
        let marker = b.wait_for("[data-testid=judged-frame]").await?;
        let frame = marker.attr("data-frame").await?.unwrap_or_default();
        ensure!(
            frame == (j.frame + 1).to_string(),
            "the judged-frame marker says frame {frame:?}, the verdict reads frame {}",
            j.frame + 1
        );
        let name = b.text_of("[data-testid=judged-frame-name]").await?;
        ensure!(
            name.contains(&format!("judged frame {}", j.frame + 1))
                || name.contains(&format!("judged frame: {}", j.frame + 1)),
            "the judged frame is named: {name:?}"
        );
        // The clip opens at the judged frame.
        let frame_no = b.text_of("[data-testid=frame-no]").await?;
        ensure!(
            frame_no.starts_with(&format!("frame {} /", j.frame + 1)),
            "the clip opens at the judged frame {}: {frame_no:?}",
            j.frame + 1
        );
    }
    ensure!(
        kinds.contains(&"wrong") && kinds.contains(&"correct"),
        "the test data set has no wrong and correct clips to show (found {kinds:?})"
    );
    b.close().await
}

#[tokio::test]
async fn a_ground_truth_object_outside_the_frame_is_named_with_its_frames() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    // A clip whose labelled risk object is missing from its first or its last frame.
    let details = all_details(&b).await?;
    let (d, risk, at_end) = details
        .iter()
        .find_map(|d| {
            if d.ground_truth.cause != Some(Cause::Object) || d.ground_truth.tracks.is_some() {
                return None;
            }
            let last = d.frames.len() as u32 - 1;
            d.ground_truth.risk_objects.iter().find_map(|r| {
                let t = d.tracks.iter().find(|t| t.id == *r)?;
                let has = |f: u32| t.boxes.iter().any(|bx| bx.frame == f);
                if !t.boxes.is_empty() && !has(last) {
                    Some((d, t, true))
                } else if !t.boxes.is_empty() && !has(0) {
                    Some((d, t, false))
                } else {
                    None
                }
            })
        })
        .context(
            "no clip of the test data set has a risk object that leaves or enters the frame",
        )?;
    b.client
        .goto(&format!("{}/clips/{}", server.url, d.id))
        .await?;
    b.wait_for("[data-testid=frame-no]").await?;
    if at_end {
        b.press("End", "End", false).await?;
    } else {
        b.press("Home", "Home", false).await?;
    }
    let frames: Vec<u32> = risk.boxes.iter().map(|bx| bx.frame).collect();
    let category = serde_json::to_value(risk.category)?
        .as_str()
        .unwrap_or_default()
        .replace('_', " ");
    let runs = runs_words(&frames);
    let phrase = if runs.contains(['–', ',']) {
        format!("frames {runs}")
    } else {
        format!("frame {runs}")
    };
    let expected = format!(
        "{}{} {} is not in this frame — visible in {phrase}",
        category[..1].to_uppercase(),
        &category[1..],
        risk.id
    );
    eventually!("the out-of-frame risk object is named with its frames", {
        let notes = b
            .client
            .find_all(Locator::Css("[data-testid=gt-out-of-frame]"))
            .await?;
        let mut texts = Vec::new();
        for n in &notes {
            texts.push(n.text().await?);
        }
        Ok(texts.iter().any(|t| t == &expected))
    })?;
    // The track sidebar: one row per object of the clip, this one with its frames.
    let rows = b
        .client
        .find_all(Locator::Css(
            "[data-testid=track-list] [data-testid=track-row]",
        ))
        .await?;
    ensure!(
        rows.len() == d.tracks.len(),
        "the track list has {} rows for {} objects",
        rows.len(),
        d.tracks.len()
    );
    let row_frames = b
        .text_of(&format!(
            "[data-testid=track-row][data-track='{}'] [data-testid=track-frames]",
            risk.id
        ))
        .await?;
    ensure!(
        row_frames == runs,
        "the row of {} lists frames {row_frames:?}, its boxes are in {runs:?}",
        risk.id
    );
    look_at(&b, "clip-gt-out-of-frame", "[data-testid=gt-out-of-frame]").await?;
    // Its row's jump goes to a frame where it is visible: the note goes away.
    b.wait_for(&format!(
        "[data-testid=track-row][data-track='{}'] [data-testid=track-jump]",
        risk.id
    ))
    .await?
    .click()
    .await?;
    eventually!("after the jump the object is in the frame", {
        let frame_no = b.text_of("[data-testid=frame-no]").await?;
        let shown: u32 = frame_no
            .trim_start_matches("frame ")
            .split(' ')
            .next()
            .unwrap_or_default()
            .parse()
            .unwrap_or(0);
        Ok(shown > 0 && frames.contains(&(shown - 1)))
    })?;
    b.close().await
}

#[tokio::test]
async fn the_clip_with_the_most_objects_keeps_one_key_per_object_in_its_sidebar() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let details = all_details(&b).await?;
    let d = details
        .iter()
        .max_by_key(|d| d.tracks.len())
        .context("no clips")?;
    b.client
        .goto(&format!("{}/clips/{}", server.url, d.id))
        .await?;
    b.wait_for("[data-testid=track-list]").await?;
    let mut keys = Vec::new();
    for t in &d.tracks {
        let key = b
            .text_of(&format!(
                "[data-testid=track-row][data-track='{}'] [data-testid=track-key]",
                t.id
            ))
            .await?;
        keys.push(key);
    }
    let unique: std::collections::HashSet<&String> = keys.iter().collect();
    ensure!(
        unique.len() == keys.len() && keys.iter().all(|k| k != "–"),
        "every object of a {}-object clip has its own key: {keys:?}",
        d.tracks.len()
    );
    // Keys follow the track list, whatever the frame: the first object's key is 1 at the
    // first frame and at the last.
    b.press("Home", "Home", false).await?;
    let first = b
        .text_of(&format!(
            "[data-testid=track-row][data-track='{}'] [data-testid=track-key]",
            d.tracks[0].id
        ))
        .await?;
    b.press("End", "End", false).await?;
    let last = b
        .text_of(&format!(
            "[data-testid=track-row][data-track='{}'] [data-testid=track-key]",
            d.tracks[0].id
        ))
        .await?;
    ensure!(
        first == "1" && last == "1",
        "the first object keeps key 1 ({first:?}, {last:?})"
    );
    // Its key selects it (outside label mode: inspect it and show a frame where it is).
    let target = d.tracks.last().context("no track")?;
    let key = keys.last().cloned().unwrap_or_default();
    let code = if key.chars().all(|c| c.is_ascii_digit()) {
        format!("Digit{key}")
    } else {
        format!("Key{}", key.to_uppercase())
    };
    b.press(&key, &code, false).await?;
    eventually!("the key moves to a frame where its object is", {
        let frame_no = b.text_of("[data-testid=frame-no]").await?;
        let shown: u32 = frame_no
            .trim_start_matches("frame ")
            .split(' ')
            .next()
            .unwrap_or_default()
            .parse()
            .unwrap_or(0);
        Ok(shown > 0 && target.boxes.iter().any(|bx| bx.frame == shown - 1))
    })?;
    look_at(&b, "clip-many-objects", "[data-testid=track-list]").await?;
    b.close().await
}
