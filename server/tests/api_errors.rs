//! Every 4xx/5xx answer has the one error shape `{"error": {"code", "message"}}` with
//! `content-type: application/json`, including the ones axum's extractors and tower-http's
//! layers make; and the label rules that answer them (undo with no label, control
//! characters in a comment). A real `causeway serve` on loopback.

mod api_support;

use api_support::*;
use reqwest::Method;
use serde_json::{Value, json};

async fn local() -> (Store, Server, Session) {
    let store = Store::new();
    let server = Server::start(&store, &[]);
    let session = server.local_session().await;
    (store, server, session)
}

/// Asserts status, a JSON content type and the error shape; returns the body.
async fn assert_json_error(response: reqwest::Response, status: u16, code: &str) -> Value {
    let content_type = response
        .headers()
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_owned();
    assert_eq!(response.status(), status, "status");
    assert_eq!(content_type, "application/json", "content-type");
    assert_error(response, status, code).await
}

#[tokio::test]
async fn a_repeated_query_parameter_is_a_json_400() {
    let (_store, server, s) = local().await;
    let r = server
        .request(&s, Method::GET, "/api/clips?limit=1&limit=2")
        .send()
        .await
        .expect("send");
    let body = assert_json_error(r, 400, "bad_request").await;
    let message = body["error"]["message"].as_str().unwrap_or("");
    assert!(
        message.starts_with("query: ") && message.contains("limit"),
        "{body}"
    );
}

#[tokio::test]
async fn a_path_segment_that_is_not_utf8_is_a_json_400() {
    let (_store, server, s) = local().await;
    let r = server
        .request(&s, Method::GET, "/api/clips/1/frames/%ff")
        .send()
        .await
        .expect("send");
    let body = assert_json_error(r, 400, "bad_request").await;
    assert!(
        body["error"]["message"]
            .as_str()
            .is_some_and(|m| m.starts_with("path: ")),
        "{body}"
    );
}

#[tokio::test]
async fn a_too_long_uri_is_a_json_414() {
    let (_store, server, s) = local().await;
    let path = format!("/api/clips?dataset={}", "a".repeat(10_000));
    let r = server
        .request(&s, Method::GET, &path)
        .send()
        .await
        .expect("send");
    let body = assert_json_error(r, 414, "uri_too_long").await;
    assert!(
        body["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("8192")),
        "{body}"
    );
}

#[tokio::test]
async fn a_request_that_runs_past_the_timeout_is_a_json_503() {
    let store = Store::new();
    let server = Server::start_with_env(&store, &[], &[("CAUSEWAY_REQUEST_TIMEOUT_SECS", "1")]);
    let s = server.local_session().await;
    let id = server.clip_id(&s, "clip-a").await;
    // A body that stops short of its Content-Length keeps the handler waiting past 1 s.
    let head = format!(
        "PUT /api/clips/{id}/label HTTP/1.1\r\nHost: {host}\r\nOrigin: {}\r\n\
         Content-Type: application/json\r\nX-CSRF-Token: {}\r\nContent-Length: 100",
        server.base,
        s.csrf,
        host = server.base.trim_start_matches("http://"),
    );
    let started = std::time::Instant::now();
    let (status, headers, body) = raw_request(&server.base, &head, b"{\"risk_objects\": [");
    assert!(started.elapsed() >= std::time::Duration::from_millis(900));
    assert_eq!(status, 503, "{body}");
    let content_type = headers
        .iter()
        .find(|(k, _)| k == "content-type")
        .map(|(_, v)| v.as_str());
    assert_eq!(content_type, Some("application/json"), "{headers:?}");
    let body: Value = serde_json::from_str(&body).expect("a JSON body");
    assert_eq!(body["error"]["code"], "timeout", "{body}");
    assert!(
        body["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("1 s")),
        "{body}"
    );
}

#[tokio::test]
async fn undo_on_a_clip_with_no_label_is_a_404_that_says_so() {
    let (_store, server, s) = local().await;
    let id = server.clip_id(&s, "clip-a").await;
    for version in [0, 3] {
        let r = server
            .request(&s, Method::POST, &format!("/api/clips/{id}/label/undo"))
            .json(&json!({"version": version}))
            .send()
            .await
            .expect("send");
        let body = assert_json_error(r, 404, "not_found").await;
        let message = body["error"]["message"].as_str().unwrap_or("");
        assert!(
            message.contains("no label") && message.contains("nothing to undo"),
            "{body}"
        );
        assert!(!message.contains("someone else"), "{body}");
    }
}

#[tokio::test]
async fn control_characters_in_a_comment_are_refused_naming_the_field() {
    let (_store, server, s) = local().await;
    let id = server.clip_id(&s, "clip-a").await;
    let path = format!("/api/clips/{id}/label");
    for comment in [
        "a\u{0}b",
        "bell\u{7}",
        "esc\u{1b}[31m",
        "cr\r",
        "del\u{7f}",
        "c1\u{85}",
    ] {
        let r = server
            .request(&s, Method::PUT, &path)
            .json(
                &json!({"risk_objects": [1], "cause": "object", "comment": comment, "version": 0}),
            )
            .send()
            .await
            .expect("send");
        let body = assert_json_error(r, 400, "bad_request").await;
        assert!(
            body["error"]["message"]
                .as_str()
                .is_some_and(|m| m.starts_with("comment: ") && m.contains("U+")),
            "{comment:?}: {body}"
        );
    }
    // Newlines and tabs are text.
    let r = server
        .request(&s, Method::PUT, &path)
        .json(&json!({"risk_objects": [1], "cause": "object", "comment": "line one\n\tline two", "version": 0}))
        .send()
        .await
        .expect("send");
    assert_eq!(r.status(), 200, "{}", r.text().await.unwrap_or_default());
}
