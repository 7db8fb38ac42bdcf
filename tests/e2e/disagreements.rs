//! Issue 26 item 3 in real headless Chromium against a real `causeway serve` (the harness,
//! `causeway_e2e`): an admin asks for every clip to be labelled twice; two reviewers label a
//! clip differently through the clip view (the second one blind: the first label is hidden and
//! the page says it is a blind second label); the clip shows in the disagreement queue; the
//! admin adjudicates with a click, which makes the second label the ground truth; and the
//! overview's Cohen's κ changes exactly as computed here by hand from the labels this test
//! made (the formula below, independent of `causeway_core::agreement`). Screenshots go under
//! `target/e2e-screenshots/disagreements/` at 1280×720, 1920×1080 and 800×900.

use anyhow::{Context, Result, ensure};
use causeway_core::api::{ClipDetail, ClipList, SessionInfo};
use causeway_core::{Cause, TrackId};
use causeway_e2e::{
    ADMIN, Browser, REVIEWER, REVIEWER2, Server, eventually, screenshot_dir, serial,
};
use fantoccini::Locator;
use serde_json::json;

const VIEWPORTS: [(u32, u32); 3] = [(1280, 720), (1920, 1080), (800, 900)];

async fn look_at(b: &Browser, name: &str, ready: &str, scroll_to: Option<&str>) -> Result<()> {
    std::fs::create_dir_all(screenshot_dir().join("disagreements"))?;
    for (w, h) in VIEWPORTS {
        b.set_viewport(w, h).await?;
        b.wait_for(ready).await?;
        if let Some(css) = scroll_to {
            b.client
                .execute(
                    "document.querySelector(arguments[0]).scrollIntoView()",
                    vec![css.into()],
                )
                .await?;
        }
        tokio::time::sleep(std::time::Duration::from_millis(300)).await;
        b.screenshot(&format!("disagreements/{name}-{w}x{h}"))
            .await?;
    }
    b.set_viewport(1280, 720).await
}

/// Cohen's κ of paired categories, by the textbook formula: κ = (p_o − p_e) / (1 − p_e),
/// p_e = Σ_c p_A(c) p_B(c). Written out here so the test does not trust the code it checks.
fn kappa_by_hand(pairs: &[(String, String)]) -> Option<f64> {
    let n = pairs.len() as f64;
    let p_o = pairs.iter().filter(|(a, b)| a == b).count() as f64 / n;
    let mut categories: Vec<&String> = pairs.iter().flat_map(|(a, b)| [a, b]).collect();
    categories.sort();
    categories.dedup();
    let p_e: f64 = categories
        .iter()
        .map(|c| {
            let a = pairs.iter().filter(|(x, _)| x == *c).count() as f64 / n;
            let b = pairs.iter().filter(|(_, y)| y == *c).count() as f64 / n;
            a * b
        })
        .sum();
    (p_e < 1.0 - 1e-12).then(|| (p_o - p_e) / (1.0 - p_e))
}

/// Saves a label through the API as the browser's user (the background pairs; the pair the
/// test is about is labelled through the clip view).
async fn put_label(b: &Browser, clip: i64, track: TrackId) -> Result<()> {
    let session: SessionInfo = b.get_json("/api/session").await?;
    let (status, body) = b
        .fetch(
            &format!("/api/clips/{clip}/label"),
            json!({"method": "PUT", "headers": {"Content-Type": "application/json", "X-CSRF-Token": session.csrf_token},
                   "body": json!({"risk_objects": [track.0], "cause": "object", "version": 0}).to_string()}),
        )
        .await?;
    ensure!(status == 200, "PUT label of {clip}: {status} {body}");
    Ok(())
}

/// Logs the browser out (if anyone is in) and in as `user`.
async fn switch_to(b: &Browser, server: &Server, user: &str) -> Result<()> {
    let session: SessionInfo = b.get_json("/api/session").await?;
    if session.user.is_some() {
        let (status, body) = b
            .fetch(
                "/api/logout",
                json!({"method": "POST", "headers": {"Content-Type": "application/json", "X-CSRF-Token": session.csrf_token}, "body": "{}"}),
            )
            .await?;
        ensure!(status < 300, "logout answered {status}: {body}");
    }
    b.log_in(server, user).await
}

async fn kappa_shown(b: &Browser, server: &Server) -> Result<(String, Option<f64>)> {
    b.client.goto(&format!("{}/", server.url)).await?;
    let n = b
        .wait_for("[data-testid=agreement-n]")
        .await?
        .attr("data-n")
        .await?
        .unwrap_or_default();
    let kappa = match b
        .client
        .find_all(Locator::Css("[data-testid=kappa-risk]"))
        .await?
        .first()
    {
        Some(el) => el
            .attr("data-kappa")
            .await?
            .filter(|k| !k.is_empty())
            .map(|k| k.parse::<f64>())
            .transpose()?,
        None => None,
    };
    Ok((n, kappa))
}

async fn label_version(b: &Browser) -> Result<String> {
    Ok(b.wait_for("[data-testid=label-status]")
        .await?
        .attr("data-version")
        .await?
        .unwrap_or_default())
}

#[tokio::test]
async fn two_reviewers_disagree_an_admin_adjudicates_and_kappa_follows() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;

    // The admin asks for every clip to be labelled twice, on the queue page's admin panel.
    b.log_in(&server, ADMIN).await?;
    b.client.goto(&format!("{}/queue", server.url)).await?;
    let input = b.wait_for("[data-testid=share-input]").await?;
    input.clear().await?;
    input.send_keys("100").await?;
    b.wait_for("[data-testid=share-save]")
        .await?
        .click()
        .await?;
    eventually!("the share is saved", {
        Ok(b.text_of("[data-testid=share-status]")
            .await?
            .contains("Now 100.0 %"))
    })?;

    // Three clips where an object made the driver stop and there are several objects.
    let list: ClipList = b.get_json("/api/clips?limit=100").await?;
    let mut candidates: Vec<ClipDetail> = Vec::new();
    for item in &list.items {
        let d: ClipDetail = b.get_json(&format!("/api/clips/{}", item.id)).await?;
        if d.ground_truth.cause == Some(Cause::Object) && d.tracks.len() >= 2 {
            candidates.push(d);
        }
    }
    ensure!(
        candidates.len() >= 4,
        "the test data set has {} object clips with two tracks",
        candidates.len()
    );
    let (q1, q2, p) = (&candidates[0], &candidates[1], &candidates[2]);
    let x = q1.tracks[0].id;
    let y = q2
        .tracks
        .iter()
        .map(|t| t.id)
        .find(|t| *t != x)
        .context("a second track id")?;
    let (p_first, p_second) = (p.tracks[0].id, p.tracks[1].id);

    // Background pairs (agreeing) through the API: rita first, rob second.
    switch_to(&b, &server, REVIEWER).await?;
    put_label(&b, q1.id.0, x).await?;
    put_label(&b, q2.id.0, y).await?;
    switch_to(&b, &server, REVIEWER2).await?;
    put_label(&b, q1.id.0, x).await?;
    put_label(&b, q2.id.0, y).await?;

    switch_to(&b, &server, ADMIN).await?;
    let mut pairs = vec![
        (x.0.to_string(), x.0.to_string()),
        (y.0.to_string(), y.0.to_string()),
    ];
    let before = kappa_by_hand(&pairs);
    let (n, shown) = kappa_shown(&b, &server).await?;
    ensure!(n == "2", "two doubly-labelled clips, the overview says {n}");
    ensure!(
        matches!((shown, before), (Some(s), Some(h)) if (s - h).abs() < 1e-6),
        "κ before: shown {shown:?}, by hand {before:?}"
    );

    // rita labels clip P in the clip view: the first label.
    switch_to(&b, &server, REVIEWER).await?;
    b.client
        .goto(&format!("{}/clips/{}", server.url, p.id))
        .await?;
    b.wait_for(&format!(
        "[data-testid=risk-chip][data-track='{}']",
        p_first.0
    ))
    .await?
    .click()
    .await?;
    eventually!("rita's label is saved as version 1", {
        Ok(label_version(&b).await? == "1")
    })?;

    // rob opens P: a blind second label, rita's label hidden.
    switch_to(&b, &server, REVIEWER2).await?;
    b.client
        .goto(&format!("{}/clips/{}", server.url, p.id))
        .await?;
    let banner = b.text_of("[data-testid=blind-banner]").await?;
    ensure!(
        banner.contains("Blind second label"),
        "the clip view says so: {banner:?}"
    );
    ensure!(
        label_version(&b).await? == "0",
        "rob sees no label before saving his"
    );
    let status = b.text_of("[data-testid=label-status]").await?;
    ensure!(
        !status.contains(REVIEWER),
        "rita's name is not shown to rob: {status:?}"
    );
    look_at(&b, "blind-second-label", "[data-testid=blind-banner]", None).await?;
    b.wait_for(&format!(
        "[data-testid=risk-chip][data-track='{}']",
        p_second.0
    ))
    .await?
    .click()
    .await?;
    eventually!("rob's second label is saved as version 1", {
        Ok(label_version(&b).await? == "1")
    })?;

    // The ground truth is still rita's; the queue shows both side by side.
    switch_to(&b, &server, ADMIN).await?;
    let truth: ClipDetail = b.get_json(&format!("/api/clips/{}", p.id)).await?;
    let label = truth.label.context("P has a label")?;
    ensure!(
        label.reviewer == REVIEWER && label.state.risk_objects == [p_first],
        "the truth is rita's: {label:?}"
    );
    b.client.goto(&format!("{}/queue", server.url)).await?;
    let row_css = format!("[data-testid=reviewer-row][data-clip='{}']", p.clip);
    let row = b.text_of(&row_css).await?;
    ensure!(
        row.contains(REVIEWER)
            && row.contains(REVIEWER2)
            && row.contains(&format!("#{}", p_first.0))
            && row.contains(&format!("#{}", p_second.0)),
        "the row shows both labels: {row:?}"
    );
    b.wait_for("[data-testid=model-list]").await?;
    look_at(&b, "queue-admin", &row_css, None).await?;

    // κ with P's disagreeing pair, before any adjudication.
    pairs.push((p_first.0.to_string(), p_second.0.to_string()));
    let after = kappa_by_hand(&pairs);
    ensure!(
        after != before,
        "the hand computation changes: {before:?} → {after:?}"
    );

    // The admin picks rob's label: it becomes the ground truth.
    b.client.goto(&format!("{}/queue", server.url)).await?;
    b.wait_for(&format!("{row_css} [data-testid=pick-second]"))
        .await?
        .click()
        .await?;
    let notice = b.text_of("[data-testid=queue-notice]").await?;
    ensure!(
        notice.contains("ground truth") && notice.contains(REVIEWER2),
        "the page says what happened: {notice:?}"
    );
    eventually!("the row leaves the open list", {
        Ok(b.client.find_all(Locator::Css(&row_css)).await?.is_empty())
    })?;
    let truth: ClipDetail = b.get_json(&format!("/api/clips/{}", p.id)).await?;
    let label = truth.label.context("P has a label")?;
    ensure!(
        label.reviewer == ADMIN && label.state.risk_objects == [p_second] && label.version == 2,
        "the adjudicated truth: {label:?}"
    );

    // The overview: three doubly-labelled clips, κ as computed by hand.
    let (n, shown) = kappa_shown(&b, &server).await?;
    ensure!(
        n == "3",
        "three doubly-labelled clips, the overview says {n}"
    );
    ensure!(
        matches!((shown, after), (Some(s), Some(h)) if (s - h).abs() < 1e-6),
        "κ after: shown {shown:?}, by hand {after:?}"
    );
    let go_stop = b.text_of("[data-testid=kappa-go-stop]").await?;
    ensure!(
        go_stop == "undefined",
        "every label is a stop: κ on go/stop is undefined, shown {go_stop:?}"
    );
    look_at(
        &b,
        "overview-agreement",
        "[data-testid=kappa-risk]",
        Some("[data-testid=agreement]"),
    )
    .await?;

    // A fourth clip the two reviewers label differently: the admin writes a new label (both
    // objects, a comment, marked ambiguous) and it becomes the ground truth with all of it.
    let w = &candidates[3];
    let (w_first, w_second) = (w.tracks[0].id, w.tracks[1].id);
    switch_to(&b, &server, REVIEWER).await?;
    put_label(&b, w.id.0, w_first).await?;
    switch_to(&b, &server, REVIEWER2).await?;
    put_label(&b, w.id.0, w_second).await?;
    switch_to(&b, &server, ADMIN).await?;
    b.client.goto(&format!("{}/queue", server.url)).await?;
    let w_row = format!("[data-testid=reviewer-row][data-clip='{}']", w.clip);
    b.wait_for(&format!("{w_row} [data-testid=pick-new]"))
        .await?
        .click()
        .await?;
    b.wait_for(&format!("{w_row} [data-testid=new-objects]"))
        .await?
        .send_keys(&format!("{} {}", w_first.0, w_second.0))
        .await?;
    b.wait_for(&format!("{w_row} [data-testid=new-comment]"))
        .await?
        .send_keys("both stood in the lane")
        .await?;
    b.wait_for(&format!("{w_row} [data-testid=new-ambiguous]"))
        .await?
        .click()
        .await?;
    look_at(&b, "queue-new-label", &w_row, None).await?;
    b.wait_for(&format!("{w_row} [data-testid=save-new]"))
        .await?
        .click()
        .await?;
    eventually!("the new label is the ground truth", {
        let d: ClipDetail = b.get_json(&format!("/api/clips/{}", w.id)).await?;
        Ok(d.label.is_some_and(|l| {
            let mut want = vec![w_first, w_second];
            want.sort();
            l.reviewer == ADMIN
                && l.state.risk_objects == want
                && l.state.comment == "both stood in the lane"
                && l.state.ambiguous
        }))
    })?;
    b.close().await
}
