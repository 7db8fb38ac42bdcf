//! `GET/PUT/DELETE /api/preferences/keys` against a real `causeway serve` with accounts: each
//! user's key map is their own, a bad map is refused naming the reason and saves nothing, a
//! reset brings back the defaults, and without a session there is nothing to read.

mod api_support;

use api_support::*;
use reqwest::Method;
use serde_json::{Value, json};

const PASSWORD: &str = "correct horse battery";

async fn accounts() -> (Store, Server) {
    let store = Store::new();
    store.add_user("rey", "reviewer", PASSWORD);
    store.add_user("vic", "viewer", PASSWORD);
    let server = Server::start(&store, &[]);
    (store, server)
}

async fn put(server: &Server, session: &Session, body: Value) -> reqwest::Response {
    server
        .request(session, Method::PUT, "/api/preferences/keys")
        .json(&body)
        .send()
        .await
        .expect("send")
}

fn keys_of(map: &Value, action: &str) -> Vec<String> {
    map["bindings"][action]
        .as_array()
        .unwrap_or_else(|| panic!("{action} in {map}"))
        .iter()
        .map(|k| k.as_str().expect("a key name").to_owned())
        .collect()
}

#[tokio::test]
async fn a_users_remapped_keys_are_theirs_alone_and_survive_a_new_session() {
    let (_store, server) = accounts().await;
    let rey = server.login("rey", PASSWORD).await;
    let vic = server.login("vic", PASSWORD).await;

    let before = server.get_json(&rey, "/api/preferences/keys").await;
    assert_eq!(keys_of(&before, "play-pause"), ["Space"]);
    assert_eq!(keys_of(&before, "next-flip"), ["n"]);
    assert_eq!(keys_of(&before, "object-11"), ["b"]);
    assert_eq!(before["customised"], json!([]));

    // Swap play / pause and the stop-sign cause (P), and give object 1 a second key. A viewer
    // keeps a map too: presenting and stepping through clips use keys.
    let r = put(
        &server,
        &rey,
        json!({"bindings": {"play-pause": ["P"], "cause-stop-sign": [" "], "object-1": ["1", "Insert"]}}),
    )
    .await;
    assert_eq!(r.status(), 200);
    let saved: Value = r.json().await.expect("json");
    assert_eq!(keys_of(&saved, "play-pause"), ["p"], "keys are normalised");
    assert_eq!(keys_of(&saved, "cause-stop-sign"), ["Space"]);
    assert_eq!(
        saved["customised"],
        json!(["cause-stop-sign", "object-1", "play-pause"])
    );

    // Read back in a fresh session of the same user; the other user still has the defaults.
    let rey_again = server.login("rey", PASSWORD).await;
    let read = server.get_json(&rey_again, "/api/preferences/keys").await;
    assert_eq!(read, saved);
    let other = server.get_json(&vic, "/api/preferences/keys").await;
    assert_eq!(keys_of(&other, "play-pause"), ["Space"]);
    assert_eq!(other["customised"], json!([]));

    // A viewer may remap too.
    let r = put(
        &server,
        &vic,
        json!({"bindings": {"next-flip": ["ArrowDown"]}}),
    )
    .await;
    assert_eq!(r.status(), 200);
    let vic_map = server.get_json(&vic, "/api/preferences/keys").await;
    assert_eq!(keys_of(&vic_map, "next-flip"), ["ArrowDown"]);
    assert_eq!(
        keys_of(
            &server.get_json(&rey, "/api/preferences/keys").await,
            "next-flip"
        ),
        ["n"]
    );

    // A reset is the defaults, for this user only.
    let r = server
        .request(&rey, Method::DELETE, "/api/preferences/keys")
        .send()
        .await
        .expect("send");
    assert_eq!(r.status(), 200);
    let reset: Value = r.json().await.expect("json");
    assert_eq!(reset, before);
    assert_eq!(server.get_json(&rey, "/api/preferences/keys").await, before);
    assert_eq!(
        keys_of(
            &server.get_json(&vic, "/api/preferences/keys").await,
            "next-flip"
        ),
        ["ArrowDown"]
    );
}

#[tokio::test]
async fn a_bad_map_is_refused_with_its_reason_and_saves_nothing() {
    let (_store, server) = accounts().await;
    let rey = server.login("rey", PASSWORD).await;
    // A valid change first, so "nothing saved" below means the change is kept.
    let r = put(
        &server,
        &rey,
        json!({"bindings": {"next-flip": ["ArrowDown"]}}),
    )
    .await;
    assert_eq!(r.status(), 200);
    // Q is object 15's key by default: next-flip on it is a conflict too.
    let r = put(&server, &rey, json!({"bindings": {"next-flip": ["q"]}})).await;
    let err = assert_error(r, 400, "bad_request").await;
    assert!(
        err["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("next-flip") && m.contains("object-15")),
        "{err}"
    );

    for (body, needle) in [
        // P is the stop-sign cause: one key, two actions.
        (
            json!({"bindings": {"play-pause": ["p"]}}),
            "\"p\" is bound to both \"play-pause\" and \"cause-stop-sign\"",
        ),
        (
            json!({"bindings": {"jump": ["z"]}}),
            "unknown action \"jump\"",
        ),
        (
            json!({"bindings": {"help": ["Escape"]}}),
            "Escape closes the overlay",
        ),
        (
            json!({"bindings": {"help": ["Ctrl+S"]}}),
            "\"Ctrl+S\" is not a key name",
        ),
        (
            json!({"bindings": {"object-22": ["1"]}}),
            "unknown action \"object-22\"",
        ),
    ] {
        let before = server.get_json(&rey, "/api/preferences/keys").await;
        let r = put(&server, &rey, body.clone()).await;
        let err = assert_error(r, 400, "bad_request").await;
        let message = err["error"]["message"].as_str().unwrap_or_default();
        assert!(
            message.contains("bindings") && message.contains(needle),
            "{body}: {message}"
        );
        assert_eq!(
            server.get_json(&rey, "/api/preferences/keys").await,
            before,
            "a refused map saves nothing ({body})"
        );
    }
    // A body that is not the shape at all is refused by the extractor.
    let r = put(&server, &rey, json!({"bindings": {"help": "h"}})).await;
    assert_error(r, 400, "bad_request").await;
    let r = put(&server, &rey, json!({"keys": {}})).await;
    assert_error(r, 400, "bad_request").await;
}

#[tokio::test]
async fn without_a_session_there_is_no_key_map() {
    let (_store, server) = accounts().await;
    for method in [Method::GET, Method::PUT, Method::DELETE] {
        let r = server
            .http
            .request(method.clone(), server.url("/api/preferences/keys"))
            .header("content-type", "application/json")
            .body(r#"{"bindings": {}}"#)
            .send()
            .await
            .expect("send");
        assert_error(r, 401, "unauthorized").await;
    }
    // And a logged-in user without the CSRF token cannot change it.
    let rey = server.login("rey", PASSWORD).await;
    let r = server
        .http
        .put(server.url("/api/preferences/keys"))
        .header("cookie", rey.cookie.clone().unwrap_or_default())
        .json(&json!({"bindings": {"help": ["h"]}}))
        .send()
        .await
        .expect("send");
    assert_eq!(r.status(), 403);
}

#[tokio::test]
async fn the_routes_are_in_the_openapi_document() {
    let (_store, server) = accounts().await;
    let doc = server
        .get_json(&Session::default(), "/api/openapi.json")
        .await;
    let path = &doc["paths"]["/api/preferences/keys"];
    for method in ["get", "put", "delete"] {
        assert!(path[method].is_object(), "{method} documented: {path}");
    }
    assert!(doc["components"]["schemas"]["KeyBindings"].is_object());
    assert!(doc["components"]["schemas"]["KeyBindingsUpdate"].is_object());
}
