//! Bookmarkable URLs: which page a path is, and the query string as ordered key/value pairs.
//!
//! Why hand-written: five pages and a filter that lives in the query string. The current URL
//! is one signal ([`Location`]); [`navigate`] pushes a history entry, [`replace_query`]
//! rewrites the query in place (the frame number while scrubbing), and the browser's back
//! button comes in through `popstate`. The parsing is pure and tested natively.
//!
//! Clip URLs name the clip (issue 25): `/clips/{dataset}/{clip}` and `/present/{dataset}/{clip}`,
//! the data set's name percent-encoded as one segment and the clip's id as it is (a [`ClipId`]
//! is a safe segment already). The API still speaks [`ClipKey`]s, so a named URL is resolved
//! once (`GET /api/datasets/{dataset}/clips/{clip}`) and every name → key pair the explorer
//! learns (from a clip list, a clip's detail, a resolution) is remembered for the session
//! ([`remember_clip`]), so [`resolve_known`] maps the named page to the keyed one and J / K or a
//! card's link opens without a second request. The old integer URLs (`/clips/617`) still open;
//! once the clip's detail says its name, [`show_clip_name`] replaces the URL with the named one
//! (no history entry, the query kept), and because both forms resolve to the same page the
//! page is not rebuilt.

use std::cell::RefCell;
use std::collections::HashMap;

use causeway_core::ClipId;
use causeway_core::api::ClipKey;
use leptos::prelude::*;

/// Which clip a clip path names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClipRoute {
    /// The store's key: the old integer URLs, kept working.
    Key(ClipKey),
    /// The clip's name within its data set: what the explorer's links say.
    Named { dataset: String, clip: ClipId },
}

/// The page a path shows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Page {
    Overview,
    Clips,
    Clip(ClipRoute),
    Present(ClipRoute),
    Login,
    /// The user's settings: the key map (issue 26).
    Settings,
    /// The disagreement queue and adjudication (issue 26 item 3).
    Queue,
    NotFound,
}

pub fn parse_page(path: &str) -> Page {
    let path = path.trim_end_matches('/');
    match path {
        "" => Page::Overview,
        "/clips" => Page::Clips,
        "/login" => Page::Login,
        "/settings" => Page::Settings,
        "/queue" => Page::Queue,
        _ => {
            if let Some(r) = path.strip_prefix("/clips/").and_then(parse_clip_route) {
                Page::Clip(r)
            } else if let Some(r) = path.strip_prefix("/present/").and_then(parse_clip_route) {
                Page::Present(r)
            } else {
                Page::NotFound
            }
        }
    }
}

/// `617` or `{dataset}/{clip}`; anything else (more segments, `..`, an empty segment, a
/// segment that decodes to a slash or to invalid UTF-8) names no clip.
fn parse_clip_route(rest: &str) -> Option<ClipRoute> {
    match rest.split('/').collect::<Vec<_>>()[..] {
        [key] => ClipKey::parse(key).map(ClipRoute::Key),
        [dataset, clip] => {
            let dataset = decode_segment(dataset).filter(|d| nameable(d))?;
            let clip = ClipId::parse(decode_segment(clip)?).ok()?;
            Some(ClipRoute::Named { dataset, clip })
        }
        _ => None,
    }
}

/// Can a URL name data set `dataset`? Manifest names are free text; one that is empty, a dot
/// segment, holds a slash or a control character gets the integer URL instead (it would
/// not survive a browser's path normalisation or a copy-paste).
fn nameable(dataset: &str) -> bool {
    !dataset.trim().is_empty()
        && dataset != "."
        && dataset != ".."
        && !dataset.contains('/')
        && !dataset.contains('\\')
        && !dataset.chars().any(char::is_control)
}

/// The clip page's path: `/clips/{dataset}/{clip}`, or `/clips/{key}` where the data set's
/// name cannot be a path segment.
pub fn clip_path(key: ClipKey, dataset: &str, clip: &ClipId) -> String {
    named_path("clips", key, dataset, clip)
}

/// The presenter's path, named the same way as [`clip_path`].
pub fn present_path(key: ClipKey, dataset: &str, clip: &ClipId) -> String {
    named_path("present", key, dataset, clip)
}

fn named_path(page: &str, key: ClipKey, dataset: &str, clip: &ClipId) -> String {
    if nameable(dataset) {
        format!("/{page}/{}/{clip}", encode(dataset))
    } else {
        format!("/{page}/{key}")
    }
}

/// The API route that resolves a named clip to its key.
pub fn clip_name_api(dataset: &str, clip: &ClipId) -> String {
    format!("/api/datasets/{}/clips/{clip}", encode(dataset))
}

thread_local! {
    // Name → key pairs learnt this session. Not a signal: learning a pair never changes what a
    // page shows by itself; the resolver re-reads the path after it learns one.
    static KNOWN: RefCell<HashMap<(String, ClipId), ClipKey>> = RefCell::new(HashMap::new());
}

/// Remembers that clip `clip` of data set `dataset` is key `key` in this store.
pub fn remember_clip(key: ClipKey, dataset: &str, clip: &ClipId) {
    KNOWN.with(|k| {
        k.borrow_mut()
            .insert((dataset.to_owned(), clip.clone()), key)
    });
}

/// `page` with a named clip replaced by its key where the key is known: the named and the
/// integer URL of one clip are then the same page, and switching between them rebuilds
/// nothing.
pub fn resolve_known(page: Page) -> Page {
    let known = |r: ClipRoute| match r {
        ClipRoute::Named { dataset, clip } => {
            match KNOWN.with(|k| k.borrow().get(&(dataset.clone(), clip.clone())).copied()) {
                Some(key) => ClipRoute::Key(key),
                None => ClipRoute::Named { dataset, clip },
            }
        }
        key => key,
    };
    match page {
        Page::Clip(r) => Page::Clip(known(r)),
        Page::Present(r) => Page::Present(known(r)),
        other => other,
    }
}

/// The named path the current path should be, when it is the integer URL of clip `key`.
fn renamed(path: &str, key: ClipKey, dataset: &str, clip: &ClipId) -> Option<String> {
    let named = match parse_page(path) {
        Page::Clip(ClipRoute::Key(k)) if k == key => clip_path(key, dataset, clip),
        Page::Present(ClipRoute::Key(k)) if k == key => present_path(key, dataset, clip),
        _ => return None,
    };
    (named.trim_end_matches('/') != path.trim_end_matches('/')).then_some(named)
}

/// Called once a clip page knows its clip's name: remembers it and, on an old integer URL,
/// replaces the URL with the named one, the query kept and no history entry added.
pub fn show_clip_name(key: ClipKey, dataset: &str, clip: &ClipId) {
    remember_clip(key, dataset, clip);
    let loc = location();
    let Some(path) = renamed(&loc.path.get_untracked(), key, dataset, clip) else {
        return;
    };
    let query = loc.query.get_untracked();
    let url = if query.is_empty() {
        path.clone()
    } else {
        format!("{path}?{query}")
    };
    if let Ok(history) = window().history() {
        let _ = history.replace_state_with_url(&wasm_bindgen::JsValue::NULL, "", Some(&url));
    }
    loc.path.set(path);
}

/// Called when a named clip has been resolved (and [`remember_clip`]ed): the page re-reads
/// the path, which now resolves to the keyed page.
pub fn reread_path() {
    let loc = location();
    loc.path.set(loc.path.get_untracked());
}

/// `a=1&b=x%20y` → `[("a","1"),("b","x y")]`; empty values are kept, empty keys dropped.
pub fn parse_query(query: &str) -> Vec<(String, String)> {
    query
        .trim_start_matches('?')
        .split('&')
        .filter(|p| !p.is_empty())
        .filter_map(|pair| {
            let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
            let k = decode(k);
            (!k.is_empty()).then(|| (k, decode(v)))
        })
        .collect()
}

/// The inverse of [`parse_query`], skipping pairs with an empty value.
pub fn encode_query(pairs: &[(String, String)]) -> String {
    pairs
        .iter()
        .filter(|(_, v)| !v.is_empty())
        .map(|(k, v)| format!("{}={}", encode(k), encode(v)))
        .collect::<Vec<_>>()
        .join("&")
}

/// The value of `key`, if present.
pub fn get<'a>(pairs: &'a [(String, String)], key: &str) -> Option<&'a str> {
    pairs
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

/// `pairs` with `key` set to `value` (removed when `value` is empty), order kept.
pub fn with(pairs: &[(String, String)], key: &str, value: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = pairs.iter().filter(|(k, _)| k != key).cloned().collect();
    if !value.is_empty() {
        let at = pairs
            .iter()
            .position(|(k, _)| k == key)
            .unwrap_or(out.len());
        out.insert(at.min(out.len()), (key.to_owned(), value.to_owned()));
    }
    out
}

/// A path segment, percent-decoded (`+` is literal in a path); `None` for a malformed escape
/// or bytes that are not UTF-8.
fn decode_segment(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hi = bytes.get(i + 1).copied().and_then(hex)?;
            let lo = bytes.get(i + 2).copied().and_then(hex)?;
            out.push(hi * 16 + lo);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'+' => out.push(b' '),
            b'%' if i + 2 < bytes.len() => match (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                (Some(hi), Some(lo)) => {
                    out.push(hi * 16 + lo);
                    i += 2;
                }
                _ => out.push(b'%'),
            },
            b => out.push(b),
        }
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn hex(b: u8) -> Option<u8> {
    (b as char).to_digit(16).map(|d| d as u8)
}

fn encode(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// The current URL, as a signal every page reads.
#[derive(Debug, Clone, Copy)]
pub struct Location {
    pub path: RwSignal<String>,
    pub query: RwSignal<String>,
}

impl Location {
    pub fn pairs(&self) -> Vec<(String, String)> {
        parse_query(&self.query.get())
    }
    /// The same, read without subscribing (for handlers and one-off reads).
    pub fn pairs_untracked(&self) -> Vec<(String, String)> {
        parse_query(&self.query.get_untracked())
    }
}

fn current() -> (String, String) {
    let loc = window().location();
    let path = loc.pathname().unwrap_or_else(|_| "/".into());
    let query = loc.search().unwrap_or_default();
    (path, query.trim_start_matches('?').to_owned())
}

/// Creates the location signal, follows the back button, and turns clicks on same-origin
/// links into history entries instead of page loads.
pub fn provide_location() -> Location {
    let (path, query) = current();
    let loc = Location {
        path: RwSignal::new(path),
        query: RwSignal::new(query),
    };
    LOCATION.with(|l| l.set(Some(loc)));
    let _ = window_event_listener(leptos::ev::popstate, move |_| {
        let (p, q) = current();
        loc.path.set(p);
        loc.query.set(q);
    });
    let _ = window_event_listener(leptos::ev::click, move |ev| {
        use wasm_bindgen::JsCast;
        if ev.default_prevented()
            || ev.button() != 0
            || ev.ctrl_key()
            || ev.meta_key()
            || ev.shift_key()
        {
            return;
        }
        let Some(el) = ev
            .target()
            .and_then(|t| t.dyn_into::<web_sys::Element>().ok())
        else {
            return;
        };
        let Ok(Some(a)) = el.closest("a[href]") else {
            return;
        };
        let Some(href) = a.get_attribute("href") else {
            return;
        };
        if href.starts_with('/')
            && !href.starts_with("//")
            && !href.starts_with("/api/")
            && a.get_attribute("download").is_none()
        {
            ev.prevent_default();
            navigate(&href);
        }
    });
    loc
}

thread_local! {
    // Not a context: handlers and async tasks run without an owner, and the URL is global anyway.
    static LOCATION: std::cell::Cell<Option<Location>> = const { std::cell::Cell::new(None) };
}

pub fn location() -> Location {
    LOCATION
        .with(|l| l.get())
        .expect("provide_location runs before any page")
}

/// Goes to `url` (a path with an optional query), adding a history entry.
pub fn navigate(url: &str) {
    if let Ok(history) = window().history() {
        let _ = history.push_state_with_url(&wasm_bindgen::JsValue::NULL, "", Some(url));
    }
    let loc = location();
    let (path, query) = url.split_once('?').unwrap_or((url, ""));
    loc.path.set(path.to_owned());
    loc.query.set(query.to_owned());
    window().scroll_to_with_x_and_y(0.0, 0.0);
}

/// Rewrites the query of the current page without a history entry.
pub fn replace_query(pairs: &[(String, String)]) {
    let loc = location();
    let query = encode_query(pairs);
    if query == loc.query.get_untracked() {
        return;
    }
    let path = loc.path.get_untracked();
    let url = if query.is_empty() {
        path
    } else {
        format!("{path}?{query}")
    };
    if let Ok(history) = window().history() {
        let _ = history.replace_state_with_url(&wasm_bindgen::JsValue::NULL, "", Some(&url));
    }
    loc.query.set(query);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bookmarkable_path_names_its_page() {
        assert_eq!(parse_page("/"), Page::Overview);
        assert_eq!(parse_page("/clips"), Page::Clips);
        assert_eq!(
            parse_page("/clips/12"),
            Page::Clip(ClipRoute::Key(ClipKey(12)))
        );
        assert_eq!(
            parse_page("/present/3/"),
            Page::Present(ClipRoute::Key(ClipKey(3)))
        );
        assert_eq!(parse_page("/login"), Page::Login);
        assert_eq!(parse_page("/settings/"), Page::Settings);
        assert_eq!(parse_page("/clips/../etc"), Page::NotFound);
    }

    fn named(dataset: &str, clip: &str) -> ClipRoute {
        ClipRoute::Named {
            dataset: dataset.into(),
            clip: ClipId::parse(clip).expect("a clip id"),
        }
    }

    #[test]
    fn a_clip_path_names_the_clip_by_data_set_and_name() {
        assert_eq!(
            parse_page("/clips/synth-bench-seed7/clip-00616"),
            Page::Clip(named("synth-bench-seed7", "clip-00616"))
        );
        assert_eq!(
            parse_page("/present/synth-bench-seed7/clip-00616/"),
            Page::Present(named("synth-bench-seed7", "clip-00616"))
        );
        // A data set's name is free text: encoded as one segment, decoded back, `+` literal.
        assert_eq!(
            parse_page("/clips/my%20set+v2%C3%BC/c1"),
            Page::Clip(named("my set+v2ü", "c1"))
        );
        let clip = ClipId::parse("clip-00616").expect("id");
        for dataset in ["synth-bench-seed7", "my set+v2ü", "50% of it?#&"] {
            let path = clip_path(ClipKey(617), dataset, &clip);
            assert_eq!(
                parse_page(&path),
                Page::Clip(named(dataset, "clip-00616")),
                "{path}"
            );
            let path = present_path(ClipKey(617), dataset, &clip);
            assert_eq!(
                parse_page(&path),
                Page::Present(named(dataset, "clip-00616")),
                "{path}"
            );
        }
        // A name no path can carry falls back to the store's key.
        for dataset in ["", "..", ".", "a/b", "tab\there"] {
            assert_eq!(clip_path(ClipKey(617), dataset, &clip), "/clips/617");
        }
        assert_eq!(
            clip_name_api("my set", &clip),
            "/api/datasets/my%20set/clips/clip-00616"
        );
    }

    #[test]
    fn hostile_clip_paths_name_no_page() {
        for path in [
            "/clips/..",
            "/clips/../clip-1",
            "/clips/ds/..",
            "/clips/./clip-1",
            "/clips/%2E%2E/clip-1",
            "/clips//clip-1",
            "/clips/ds/",
            "/clips/ds//",
            "/clips/a%2Fb/clip-1",
            "/clips/a%2fb/clip-1",
            "/clips/ds/a%2Fb",
            "/clips/ds/clip%201",
            "/clips/ds/clip-1/extra",
            "/clips/ds/clip-1/frames/3",
            "/clips/%zz/clip-1",
            "/clips/%/clip-1",
            "/clips/%FF/clip-1",
            "/clips/%00/clip-1",
            "/clips/0",
            "/clips/-3",
            "/clips/12abc",
            "/present/",
            "/present/ds",
            "/presentx/ds/clip-1",
        ] {
            assert_eq!(parse_page(path), Page::NotFound, "{path}");
        }
    }

    #[test]
    fn an_integer_url_is_renamed_and_a_known_name_is_the_keyed_page() {
        let clip = ClipId::parse("clip-00616").expect("id");
        let key = ClipKey(617);
        assert_eq!(
            renamed("/clips/617", key, "seed 7", &clip).as_deref(),
            Some("/clips/seed%207/clip-00616")
        );
        assert_eq!(
            renamed("/present/617/", key, "seed 7", &clip).as_deref(),
            Some("/present/seed%207/clip-00616")
        );
        // Already named, another clip's URL, or a name no URL can carry: left alone.
        assert_eq!(
            renamed("/clips/seed%207/clip-00616", key, "seed 7", &clip),
            None
        );
        assert_eq!(renamed("/clips/618", key, "seed 7", &clip), None);
        assert_eq!(renamed("/clips/617", key, "a/b", &clip), None);
        assert_eq!(renamed("/clips", key, "seed 7", &clip), None);

        let page = parse_page("/clips/seed%207/clip-00616");
        assert_eq!(resolve_known(page.clone()), page, "unknown: stays named");
        remember_clip(key, "seed 7", &clip);
        assert_eq!(
            resolve_known(page),
            Page::Clip(ClipRoute::Key(key)),
            "known: the same page as /clips/617"
        );
        assert_eq!(
            resolve_known(parse_page("/present/seed%207/clip-00616")),
            resolve_known(parse_page("/present/617"))
        );
    }

    #[test]
    fn a_query_round_trips_through_parse_and_encode() {
        let pairs = parse_query("?verdict=wrong&scenario=crossing_pedestrian&comment=a%20b+c");
        assert_eq!(get(&pairs, "verdict"), Some("wrong"));
        assert_eq!(get(&pairs, "comment"), Some("a b c"));
        assert_eq!(
            encode_query(&pairs),
            "verdict=wrong&scenario=crossing_pedestrian&comment=a%20b%20c"
        );
        assert_eq!(
            parse_query("a=%zz&=x&b"),
            vec![("a".into(), "%zz".into()), ("b".into(), "".into())]
        );
    }

    #[test]
    fn setting_a_key_keeps_its_place_and_an_empty_value_removes_it() {
        let pairs = parse_query("a=1&b=2");
        assert_eq!(encode_query(&with(&pairs, "a", "9")), "a=9&b=2");
        assert_eq!(encode_query(&with(&pairs, "a", "")), "b=2");
        assert_eq!(encode_query(&with(&pairs, "c", "3")), "a=1&b=2&c=3");
    }
}
