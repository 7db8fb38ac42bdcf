//! Bookmarkable URLs: which page a path is, and the query string as ordered key/value pairs.
//!
//! Why hand-written: five pages and a filter that lives in the query string. The current URL
//! is one signal ([`Location`]); [`navigate`] pushes a history entry, [`replace_query`]
//! rewrites the query in place (the frame number while scrubbing), and the browser's back
//! button comes in through `popstate`. The parsing is pure and tested natively.

use causeway_core::api::ClipKey;
use leptos::prelude::*;

/// The page a path shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Page {
    Overview,
    Clips,
    Clip(ClipKey),
    Present(ClipKey),
    Login,
    NotFound,
}

pub fn parse_page(path: &str) -> Page {
    let path = path.trim_end_matches('/');
    match path {
        "" => Page::Overview,
        "/clips" => Page::Clips,
        "/login" => Page::Login,
        _ => {
            if let Some(id) = path.strip_prefix("/clips/").and_then(ClipKey::parse) {
                Page::Clip(id)
            } else if let Some(id) = path.strip_prefix("/present/").and_then(ClipKey::parse) {
                Page::Present(id)
            } else {
                Page::NotFound
            }
        }
    }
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
        assert_eq!(parse_page("/clips/12"), Page::Clip(ClipKey(12)));
        assert_eq!(parse_page("/present/3/"), Page::Present(ClipKey(3)));
        assert_eq!(parse_page("/login"), Page::Login);
        assert_eq!(parse_page("/clips/../etc"), Page::NotFound);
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
