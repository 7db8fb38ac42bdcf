//! The flip lane and the keys (issue 26 items 4 and 5), in real headless Chromium against a
//! real `causeway serve`:
//! * the flip lane's marks (`data-frame`, 1-based, and `data-track`) are exactly the (frame,
//!   object) pairs where the API's own numbers — factual P(go) and P(go | object removed) of
//!   each window — lie on opposite sides of 0.5, computed here from the JSON and sharing no
//!   code with the explorer; `N` lands on the first of them, `N` again on the next, `Shift+N`
//!   back;
//! * Space plays and pauses, ←/→ and D/F step one frame, Shift steps 10, J/K go to the next /
//!   previous clip, `?` shows the overlay with the map in effect;
//! * a key remapped in the settings panel works at once, after a reload, and for the same
//!   user in a second browser (a fresh WebDriver session with its own profile); a key another
//!   action holds is refused and named; a reset brings the defaults back.
//!
//! Screenshots go under `target/e2e-screenshots/keys/` at 1280×720, 1920×1080 and 800×900.

use std::collections::BTreeSet;

use anyhow::{Context, Result, ensure};
use causeway_core::api::{ClipDetail, ClipList};
use causeway_e2e::{Browser, REVIEWER, Server, eventually, screenshot_dir, serial};
use fantoccini::Locator;

const VIEWPORTS: [(u32, u32); 3] = [(1280, 720), (1920, 1080), (800, 900)];

async fn look_at(b: &Browser, name: &str, ready: &str) -> Result<()> {
    std::fs::create_dir_all(screenshot_dir().join("keys"))?;
    for (w, h) in VIEWPORTS {
        b.set_viewport(w, h).await?;
        b.wait_for(ready).await?;
        tokio::time::sleep(std::time::Duration::from_millis(300)).await;
        b.screenshot(&format!("keys/{name}-{w}x{h}")).await?;
    }
    b.set_viewport(1280, 720).await
}

/// (1-based frame, track) where the clip's numbers cross 0.5: the factual P(go) above it and
/// the removal's not, or the other way round. Read from the API's JSON only.
fn crossings(d: &ClipDetail) -> BTreeSet<(u32, u32)> {
    let Some(r) = d.results.as_ref().filter(|r| !r.attention) else {
        return BTreeSet::new();
    };
    let mut out = BTreeSet::new();
    for w in &r.windows {
        for s in &w.scores {
            if (w.factual_p_go > 0.5) != (s.p_go_removed > 0.5)
                && w.factual_p_go.is_finite()
                && s.p_go_removed.is_finite()
            {
                out.insert((w.window.end_frame + 1, s.track.0));
            }
        }
    }
    out
}

/// A clip with flips at two frames at least, and its crossings.
async fn clip_with_flips(b: &Browser) -> Result<(ClipDetail, BTreeSet<(u32, u32)>)> {
    let list: ClipList = b.get_json("/api/clips?limit=100").await?;
    for item in &list.items {
        let d: ClipDetail = b.get_json(&format!("/api/clips/{}", item.id)).await?;
        let c = crossings(&d);
        let frames: BTreeSet<u32> = c.iter().map(|(f, _)| *f).collect();
        if frames.len() >= 2 {
            return Ok((d, c));
        }
    }
    anyhow::bail!(
        "no clip of the test data set has flips at two frames: the lane cannot be checked"
    )
}

/// The 1-based frame the player shows ("frame 7 / 30").
async fn shown_frame(b: &Browser) -> Result<u32> {
    let t = b.text_of("[data-testid=frame-no]").await?;
    t.trim_start_matches("frame ")
        .split(' ')
        .next()
        .unwrap_or_default()
        .parse()
        .with_context(|| format!("frame-no {t:?}"))
}

async fn frame_is(b: &Browser, want: u32, what: &str) -> Result<()> {
    eventually!(
        format!("{what}: frame {want}"),
        Ok(shown_frame(b).await? == want)
    )
}

async fn open_clip(b: &Browser, server: &Server, d: &ClipDetail, frame: u32) -> Result<()> {
    b.client
        .goto(&format!("{}/clips/{}?frame={frame}", server.url, d.id))
        .await?;
    b.wait_for("[data-testid=flip-lanes]").await?;
    frame_is(b, frame, "the clip opens where the URL says").await
}

#[tokio::test]
async fn the_flip_lanes_marks_are_where_the_apis_numbers_cross_one_half_and_n_jumps_to_them()
-> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let (d, expected) = clip_with_flips(&b).await?;
    open_clip(&b, &server, &d, 1).await?;
    let mut marks = BTreeSet::new();
    for m in b
        .client
        .find_all(Locator::Css("[data-testid=flip-mark]"))
        .await?
    {
        let frame: u32 = m.attr("data-frame").await?.context("data-frame")?.parse()?;
        let track: u32 = m.attr("data-track").await?.context("data-track")?.parse()?;
        marks.insert((frame, track));
    }
    ensure!(
        marks == expected,
        "the lane's marks {marks:?} are not the frames where the API's numbers cross 0.5 {expected:?}"
    );
    // One lane per scored object, in its own colour.
    let lanes = b
        .client
        .find_all(Locator::Css("[data-testid=flip-lane]"))
        .await?;
    ensure!(!lanes.is_empty(), "no lane");

    let frames: Vec<u32> = expected
        .iter()
        .map(|(f, _)| *f)
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    b.press("n", "KeyN", false).await?;
    frame_is(&b, frames[0], "N lands on the first flip").await?;
    b.press("n", "KeyN", false).await?;
    frame_is(&b, frames[1], "N again lands on the second flip").await?;
    b.press("N", "KeyN", true).await?;
    frame_is(&b, frames[0], "Shift+N goes back to the first").await?;
    let legend = b.text_of("[data-testid=flip-legend]").await?;
    ensure!(
        legend.contains("N / Shift+N") && legend.contains("any object"),
        "the legend names the keys: {legend:?}"
    );
    look_at(&b, "flip-lane", "[data-testid=flip-lanes]").await?;
    b.close().await
}

#[tokio::test]
async fn space_arrows_d_f_shift_j_k_and_the_overlay_behave() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let (d, _) = clip_with_flips(&b).await?;
    let n = d.frames.len() as u32;
    ensure!(n >= 12, "the clip has {n} frames: too few to step 10");
    open_clip(&b, &server, &d, 1).await?;
    b.press("ArrowRight", "ArrowRight", false).await?;
    frame_is(&b, 2, "→ steps one frame").await?;
    b.press("f", "KeyF", false).await?;
    frame_is(&b, 3, "F steps one frame").await?;
    b.press("d", "KeyD", false).await?;
    frame_is(&b, 2, "D steps one back").await?;
    b.press("ArrowLeft", "ArrowLeft", false).await?;
    frame_is(&b, 1, "← steps one back").await?;
    b.press("ArrowRight", "ArrowRight", true).await?;
    frame_is(&b, 11, "Shift+→ steps 10").await?;
    b.press("F", "KeyF", true).await?;
    frame_is(&b, 21.min(n), "Shift+F steps 10").await?;
    b.press("ArrowLeft", "ArrowLeft", true).await?;
    frame_is(&b, 21.min(n) - 10, "Shift+← steps 10 back").await?;

    // Space plays (the button says pause) and pauses again.
    b.press("Home", "Home", false).await?;
    b.press(" ", "Space", false).await?;
    eventually!(
        "Space plays",
        Ok(b.text_of("[data-testid=play]").await?.contains("pause"))
    )?;
    b.press(" ", "Space", false).await?;
    eventually!(
        "Space pauses",
        Ok(b.text_of("[data-testid=play]").await?.contains("play"))
    )?;

    // J / K: the next clip of the list and back.
    eventually!("the clip knows its place in the list", {
        Ok(b.client
            .find(Locator::XPath(
                "//span[contains(@class,'meta') and contains(., ' in the filter')]",
            ))
            .await
            .is_ok())
    })?;
    // Compared by the clip's name in the heading: the URL turns from the key to the name.
    let here = b.text_of(".clip-head h1").await?;
    b.press("j", "KeyJ", false).await?;
    eventually!(
        "J opens another clip",
        Ok(b.text_of(".clip-head h1").await? != here)
    )?;
    b.press("k", "KeyK", false).await?;
    eventually!(
        "K comes back",
        Ok(b.text_of(".clip-head h1").await? == here)
    )?;

    // ? shows the map in effect.
    b.press("?", "Slash", true).await?;
    let help = b.text_of("[data-testid=help]").await?;
    for needle in [
        "Space",
        "← / D / ,",
        "with Shift: 10 frames",
        "next flip frame",
        "any object",
        "J",
        "K",
        "[ / ]",
    ] {
        ensure!(
            help.contains(needle),
            "the overlay lists {needle:?}: {help:?}"
        );
    }
    look_at(&b, "overlay", "[data-testid=help]").await?;
    b.press("Escape", "Escape", false).await?;
    b.close().await
}

/// The keys the settings page shows for next-flip (its row's `data-keys`).
async fn next_flip_keys(b: &Browser) -> Result<Option<String>> {
    Ok(
        b.wait_for("[data-testid=binding-row][data-action=next-flip] [data-testid=binding-keys]")
            .await?
            .attr("data-keys")
            .await?,
    )
}

/// Remaps next-flip to `;` on the settings page of `b`.
async fn remap_next_flip(b: &Browser, server: &Server) -> Result<()> {
    b.client.goto(&format!("{}/settings", server.url)).await?;
    let row = "[data-testid=binding-row][data-action=next-flip]";
    b.wait_for(row).await?;
    eventually!(
        "the defaults are loaded",
        Ok(next_flip_keys(b).await?.as_deref() == Some("n"))
    )?;
    // P is the stop sign's: refused, and named.
    b.wait_for(&format!("{row} [data-testid=binding-change]"))
        .await?
        .click()
        .await?;
    b.press("p", "KeyP", false).await?;
    let conflict = b
        .text_of(&format!("{row} [data-testid=binding-conflict]"))
        .await?;
    ensure!(
        conflict.contains("cause-stop-sign") && conflict.contains("P "),
        "the conflict names the action that has P: {conflict:?}"
    );
    ensure!(
        next_flip_keys(b).await?.as_deref() == Some("n"),
        "a refused key changes nothing"
    );
    ensure!(
        b.wait_for("[data-testid=keys-save]")
            .await?
            .attr("disabled")
            .await?
            .is_some(),
        "nothing to save after a refusal"
    );
    b.wait_for(&format!("{row} [data-testid=binding-change]"))
        .await?
        .click()
        .await?;
    b.press(";", "Semicolon", false).await?;
    eventually!(
        "; is next-flip's key in the draft",
        Ok(next_flip_keys(b).await?.as_deref() == Some(";"))
    )?;
    look_at(b, "settings", "[data-testid=settings]").await?;
    b.wait_for("[data-testid=keys-save]").await?.click().await?;
    eventually!("saved", {
        Ok(b.text_of("[data-testid=keys-status]")
            .await?
            .starts_with("Saved"))
    })?;
    Ok(())
}

#[tokio::test]
async fn a_remapped_key_works_after_a_reload_and_for_the_same_user_in_another_browser() -> Result<()>
{
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, REVIEWER).await?;
    let (d, expected) = clip_with_flips(&b).await?;
    let first = expected.iter().map(|(f, _)| *f).min().context("a flip")?;
    remap_next_flip(&b, &server).await?;

    // At once, in the same page session: ; jumps, N does nothing now.
    b.client
        .goto(&format!("{}/clips/{}?frame=1", server.url, d.id))
        .await?;
    b.wait_for("[data-testid=flip-lanes]").await?;
    frame_is(&b, 1, "the clip opens at frame 1").await?;
    // A new page load fetches the map after the session: wait until the legend names it.
    eventually!("the page has the remapped key", {
        Ok(b.text_of("[data-testid=flip-legend]")
            .await?
            .contains("; / Shift+;"))
    })?;
    b.press("n", "KeyN", false).await?;
    tokio::time::sleep(std::time::Duration::from_millis(300)).await;
    ensure!(shown_frame(&b).await? == 1, "N is no longer bound");
    b.press(";", "Semicolon", false).await?;
    frame_is(&b, first, "; lands on the first flip").await?;

    // After a reload.
    b.client.refresh().await?;
    b.wait_for("[data-testid=flip-lanes]").await?;
    b.press("Home", "Home", false).await?;
    frame_is(&b, 1, "Home").await?;
    // The map is fetched after the session: wait until the legend names the new key.
    eventually!("the reloaded page has the remapped key", {
        Ok(b.text_of("[data-testid=flip-legend]")
            .await?
            .contains("; / Shift+;"))
    })?;
    b.press(";", "Semicolon", false).await?;
    frame_is(&b, first, "; still lands on the first flip after a reload").await?;
    b.press("?", "Slash", true).await?;
    let help = b.text_of("[data-testid=help]").await?;
    let row = help
        .lines()
        .find(|l| l.contains("next flip frame"))
        .unwrap_or_default()
        .to_owned();
    ensure!(
        row.starts_with(';'),
        "the overlay shows the map in effect: {row:?}"
    );
    b.press("Escape", "Escape", false).await?;

    // The same user in a second browser (its own profile, no shared cookies or storage).
    let other = Browser::start().await?;
    other.log_in(&server, REVIEWER).await?;
    other
        .client
        .goto(&format!("{}/clips/{}?frame=1", server.url, d.id))
        .await?;
    other.wait_for("[data-testid=flip-lanes]").await?;
    eventually!("the other browser has the remapped key", {
        Ok(other
            .text_of("[data-testid=flip-legend]")
            .await?
            .contains("; / Shift+;"))
    })?;
    other.press(";", "Semicolon", false).await?;
    frame_is(&other, first, "; works in the other browser").await?;

    // Reset there: N is back, in this browser too after a reload.
    other
        .client
        .goto(&format!("{}/settings", server.url))
        .await?;
    other
        .wait_for("[data-testid=keys-reset]")
        .await?
        .click()
        .await?;
    eventually!("reset", {
        Ok(other
            .text_of("[data-testid=keys-status]")
            .await?
            .starts_with("Reset"))
    })?;
    other.close().await?;
    b.client.refresh().await?;
    b.wait_for("[data-testid=flip-lanes]").await?;
    b.press("Home", "Home", false).await?;
    frame_is(&b, 1, "Home").await?;
    eventually!("the reset map is loaded", {
        Ok(b.text_of("[data-testid=flip-legend]")
            .await?
            .contains("N / Shift+N"))
    })?;
    b.press("n", "KeyN", false).await?;
    frame_is(&b, first, "N is next-flip again after the reset").await?;
    b.close().await
}
