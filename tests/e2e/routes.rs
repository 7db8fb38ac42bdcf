//! The explorer's URLs name a clip by its data set and name (issue 25, "the frontend's
//! shape"): `/clips/{dataset}/{clip}` and `/present/{dataset}/{clip}` open directly; the old
//! integer URLs (`/clips/617`, the store's key) still open and end on the named URL, their
//! query kept; the explorer's own links (a card, J / K, the presenter's back link) are named;
//! an unknown name says which clip it could not find; a hostile path names no page. Real
//! headless Chromium against a real `causeway serve` (the harness, `causeway_e2e`).

use anyhow::{Context, Result, ensure};
use causeway_core::api::{ClipList, ClipListItem};
use causeway_e2e::{Browser, Server, VIEWER, eventually, serial};

/// A path segment as the explorer writes it: every byte but `A–Z a–z 0–9 - _ . ~`
/// percent-encoded (written out here so that the test does not share the code it checks).
fn segment(s: &str) -> String {
    s.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

fn clip_path(item: &ClipListItem) -> String {
    format!("/clips/{}/{}", segment(&item.dataset), item.clip)
}

fn present_path(item: &ClipListItem) -> String {
    format!("/present/{}/{}", segment(&item.dataset), item.clip)
}

/// The clip view's path and query, once the page shows clip `item` (its title).
async fn shown_clip(b: &Browser, item: &ClipListItem) -> Result<(String, String)> {
    b.wait_for("[data-testid=risk-chart]").await?;
    let title = b.text_of(".clip-head h1").await?;
    ensure!(
        title == item.clip.as_str(),
        "the page shows clip {title:?}, not {}",
        item.clip
    );
    let url = b.client.current_url().await?;
    Ok((
        url.path().to_owned(),
        url.query().unwrap_or_default().to_owned(),
    ))
}

async fn history_length(b: &Browser) -> Result<u64> {
    b.client
        .execute("return window.history.length", vec![])
        .await?
        .as_u64()
        .context("history.length is a number")
}

/// Clips the explorer's J / K walk with no filter, in their order.
async fn unfiltered(b: &Browser) -> Result<Vec<ClipListItem>> {
    let list: ClipList = b.get_json("/api/clips?limit=1000").await?;
    ensure!(
        list.items.len() >= 3,
        "the test data set has {} clips; this test needs 3",
        list.items.len()
    );
    Ok(list.items)
}

#[tokio::test]
async fn an_old_integer_url_ends_on_the_named_url_with_its_query() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, VIEWER).await?;
    let items = unfiltered(&b).await?;
    // Any clip: key and name are unrelated numbers (the issue's `/clips/617` is clip-00616).
    let item = &items[1];
    let named = clip_path(item);
    let entries_before = history_length(&b).await?;
    b.client
        .goto(&format!("{}/clips/{}?frame=2", server.url, item.id))
        .await?;
    eventually!("the URL becomes the clip's named one", {
        Ok(b.client.current_url().await?.path() == named)
    })?;
    let (path, query) = shown_clip(&b, item).await?;
    ensure!(path == named, "{path}");
    ensure!(
        query.split('&').any(|p| p == "frame=2"),
        "the old URL's query is kept: {query:?}"
    );
    // Renaming the URL did not rebuild the page: the clip was fetched once.
    let fetches = b
        .client
        .execute(
            "return performance.getEntriesByType('resource').filter(e => { const u = new URL(e.name); return u.pathname === arguments[0]; }).length",
            vec![format!("/api/clips/{}", item.id).into()],
        )
        .await?;
    ensure!(
        fetches.as_u64() == Some(1),
        "the clip's detail was fetched {fetches} times"
    );
    let frame_no = b.text_of("[data-testid=frame-no]").await?;
    ensure!(
        frame_no.starts_with("frame 2 /"),
        "the clip opens at the frame the old URL asked for: {frame_no:?}"
    );
    // Replaced, not pushed: the visit added one history entry, so Back leaves the clip
    // instead of returning to its integer URL (which would send it forward again).
    let entries = history_length(&b).await?;
    ensure!(
        entries == entries_before + 1,
        "one history entry for the visit: {entries_before} before, {entries} after"
    );

    // The presenter's old URL too, and its back link is the named clip URL.
    b.client
        .goto(&format!("{}/present/{}", server.url, item.id))
        .await?;
    let present = present_path(item);
    eventually!("the presenter's URL becomes the named one", {
        Ok(b.client.current_url().await?.path() == present)
    })?;
    b.wait_for("[data-testid=presenter] .present-top").await?;
    let back = b
        .wait_for(".present-top a")
        .await?
        .attr("href")
        .await?
        .unwrap_or_default();
    ensure!(back == named, "the presenter's back link is {back:?}");
    b.close().await
}

#[tokio::test]
async fn a_named_url_opens_directly_and_the_explorers_links_are_named() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, VIEWER).await?;
    let items = unfiltered(&b).await?;
    let (first, second) = (&items[0], &items[1]);
    b.client
        .goto(&format!("{}{}?frame=1", server.url, clip_path(first)))
        .await?;
    let (path, _) = shown_clip(&b, first).await?;
    ensure!(
        path == clip_path(first),
        "a named URL stays as it is: {path}"
    );
    // The presenter link names the clip too.
    let present = b
        .wait_for(".clip-head a.button")
        .await?
        .attr("href")
        .await?
        .unwrap_or_default();
    ensure!(
        present.starts_with(&present_path(first)),
        "the Present link is {present:?}"
    );
    // J goes to the next clip of the list by its name.
    eventually!("the clip knows its place in the list", {
        Ok(b.client
            .find(fantoccini::Locator::XPath(
                "//span[contains(@class,'meta') and contains(., ' in the filter')]",
            ))
            .await
            .is_ok())
    })?;
    b.press("j", "KeyJ", false).await?;
    eventually!("J opens the next clip's named URL", {
        Ok(b.client.current_url().await?.path() == clip_path(second))
    })?;
    shown_clip(&b, second).await?;
    b.press("k", "KeyK", false).await?;
    eventually!("K goes back to the first clip's named URL", {
        Ok(b.client.current_url().await?.path() == clip_path(first))
    })?;
    shown_clip(&b, first).await?;

    // The presenter opens from its named URL directly.
    b.client
        .goto(&format!("{}{}", server.url, present_path(first)))
        .await?;
    b.wait_for("[data-testid=presenter] .present-top").await?;
    let title = b.text_of(".present-title").await?;
    ensure!(
        title.contains(first.clip.as_str()),
        "the presenter shows {title:?}, not {}",
        first.clip
    );
    ensure!(
        b.client.current_url().await?.path() == present_path(first),
        "the presenter's named URL stays"
    );

    // A card of the grid links to the named URL.
    b.client.goto(&format!("{}/clips", server.url)).await?;
    let href = b
        .wait_for("[data-testid=clip-card]")
        .await?
        .attr("href")
        .await?
        .unwrap_or_default();
    ensure!(
        href.starts_with("/clips/")
            && items
                .iter()
                .any(|i| href.split('?').next() == Some(clip_path(i).as_str())),
        "a card links to a named clip URL: {href:?}"
    );
    b.close().await
}

#[tokio::test]
async fn an_unknown_name_says_so_and_a_hostile_path_names_no_page() -> Result<()> {
    let _one = serial().await;
    let server = Server::start()?;
    let b = Browser::start().await?;
    b.log_in(&server, VIEWER).await?;
    let items = unfiltered(&b).await?;
    let dataset = segment(&items[0].dataset);
    b.client
        .goto(&format!("{}/clips/{dataset}/clip-not-there", server.url))
        .await?;
    let message = b.text_of("[data-testid=clip-not-found]").await?;
    ensure!(
        message.contains("clip-not-there") && message.contains(&items[0].dataset),
        "the page names the clip it could not find: {message:?}"
    );
    b.client
        .goto(&format!(
            "{}/present/no-such-set/{}",
            server.url, items[0].clip
        ))
        .await?;
    let message = b.text_of("[data-testid=clip-not-found]").await?;
    ensure!(
        message.contains("no-such-set"),
        "the page names the data set it could not find: {message:?}"
    );
    for hostile in [
        format!("/clips/{dataset}/{}/extra", items[0].clip),
        format!("/clips/a%2Fb/{}", items[0].clip),
        // (A bare `%2E%2E` segment never gets here: the browser resolves it as `..`.)
        format!("/clips/%2E%2E%2Fetc/{}", items[0].clip),
        format!("/present/{dataset}/clip%2Fa"),
    ] {
        b.client.goto(&format!("{}{hostile}", server.url)).await?;
        // The page's own error paragraph, not `main.page` itself: that exists from the first
        // paint, while it still says "Connecting to the server…" (read then, under load, the
        // text was the loading line).
        let text = b.text_of("main.page p.error").await?;
        ensure!(
            text.contains("There is no such page"),
            "{hostile}: the page says {text:?}"
        );
    }
    b.close().await
}
