//! Security headers on every answer of the real binary: pages, API, frames and errors carry the
//! Content-Security-Policy (no other site may frame the explorer, scripts only from this
//! origin), `X-Frame-Options`, `X-Content-Type-Options` and `Referrer-Policy`; API answers that
//! say nothing of caching are `no-store`. The explorer itself running under this policy is the
//! e2e suite's job (tests/e2e), which serves the real build.

mod api_support;

use api_support::*;

#[track_caller]
fn assert_security_headers(response: &reqwest::Response, what: &str) {
    let h = response.headers();
    let get = |name: &str| {
        h.get(name)
            .and_then(|v| v.to_str().ok())
            .unwrap_or_else(|| panic!("{what}: no {name} header"))
            .to_owned()
    };
    let csp = get("content-security-policy");
    for directive in [
        "frame-ancestors 'none'",
        "script-src 'self' 'wasm-unsafe-eval'",
        "object-src 'none'",
    ] {
        assert!(
            csp.contains(directive),
            "{what}: the CSP {csp:?} lacks {directive}"
        );
    }
    assert!(
        !csp.contains("script-src 'self' 'unsafe-inline'"),
        "{what}: inline scripts are allowed: {csp:?}"
    );
    assert_eq!(get("x-frame-options"), "DENY", "{what}");
    assert_eq!(get("x-content-type-options"), "nosniff", "{what}");
    assert_eq!(get("referrer-policy"), "no-referrer", "{what}");
}

#[tokio::test]
async fn every_answer_carries_the_security_headers_and_api_answers_are_not_stored() {
    let store = Store::new();
    let server = Server::start(&store, &[]);
    let session = server.local_session().await;

    let api = server
        .request(&session, reqwest::Method::GET, "/api/datasets")
        .send()
        .await
        .expect("GET /api/datasets");
    assert_eq!(api.status(), 200);
    assert_security_headers(&api, "an API answer");
    assert_eq!(
        api.headers()
            .get("cache-control")
            .and_then(|v| v.to_str().ok()),
        Some("no-store")
    );

    let export = server
        .request(&session, reqwest::Method::GET, "/api/export?format=csv")
        .send()
        .await
        .expect("GET /api/export");
    assert_eq!(export.status(), 200);
    assert_security_headers(&export, "an export");
    assert_eq!(
        export
            .headers()
            .get("cache-control")
            .and_then(|v| v.to_str().ok()),
        Some("no-store")
    );

    let error = server
        .http
        .get(server.url("/api/no-such-route"))
        .send()
        .await
        .expect("GET an unknown route");
    assert_eq!(error.status(), 404);
    assert_security_headers(&error, "an error");

    // The page (here the server's "no frontend built" page: the store has none).
    let page = server
        .http
        .get(server.url("/clips"))
        .send()
        .await
        .expect("GET a page");
    assert_security_headers(&page, "a page");

    let clip = server.clip_id(&session, "clip-a").await;
    let frame = server
        .request(
            &session,
            reqwest::Method::GET,
            &format!("/api/clips/{clip}/frames/0"),
        )
        .send()
        .await
        .expect("GET a frame");
    assert_eq!(frame.status(), 200);
    assert_security_headers(&frame, "a frame");
    // Frames never change: they keep their own caching.
    assert_ne!(
        frame
            .headers()
            .get("cache-control")
            .and_then(|v| v.to_str().ok()),
        Some("no-store")
    );
}
