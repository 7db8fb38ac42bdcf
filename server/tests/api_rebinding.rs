//! Local mode (loopback, no accounts) against DNS rebinding and cross-site writes, on the real
//! binary: a request naming another host is refused before anything is read or written, a
//! state-changing request must come from the server's own origin, and the server's own page
//! still works.

mod api_support;

use api_support::*;
use reqwest::Method;
use serde_json::json;

const REBOUND: &str = "rebind.attacker.example";

fn port(server: &Server) -> &str {
    server
        .base
        .rsplit(':')
        .next()
        .expect("the base URL has a port")
}

#[tokio::test]
async fn a_rebound_host_gets_no_token_and_writes_nothing() {
    let store = Store::new();
    let server = Server::start(&store, &[]);
    let own = server.local_session().await;
    let id = server.clip_id(&own, "clip-a").await;

    // Under the attacker's name the session route hands out no CSRF token.
    let session = server
        .http
        .get(server.url("/api/session"))
        .header("host", format!("{REBOUND}:{}", port(&server)))
        .send()
        .await
        .expect("GET /api/session");
    let body = assert_error(session, 403, "forbidden").await;
    assert!(
        body["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("DNS rebinding")),
        "{body}"
    );

    // Even with the real token, a write under the attacker's name and origin is refused.
    let put = server
        .http
        .put(server.url(&format!("/api/clips/{id}/label")))
        .header("host", format!("{REBOUND}:{}", port(&server)))
        .header("origin", format!("http://{REBOUND}:{}", port(&server)))
        .header("x-csrf-token", &own.csrf)
        .json(&json!({"risk_objects": [1], "cause": "object", "version": 0}))
        .send()
        .await
        .expect("PUT a label");
    assert_error(put, 403, "forbidden").await;
    let export = server
        .http
        .get(server.url("/api/export?format=json"))
        .header("host", format!("{REBOUND}:{}", port(&server)))
        .send()
        .await
        .expect("GET the export");
    assert_error(export, 403, "forbidden").await;

    let detail = server.get_json(&own, &format!("/api/clips/{id}")).await;
    assert!(detail["label"].is_null(), "no label was written: {detail}");
}

#[tokio::test]
async fn a_write_needs_the_servers_own_origin_and_the_own_page_still_works() {
    let store = Store::new();
    let server = Server::start(&store, &[]);
    let s = server.local_session().await;
    let id = server.clip_id(&s, "clip-a").await;
    let path = format!("/api/clips/{id}/label");
    let label = json!({"risk_objects": [1], "cause": "object", "version": 0});

    // A foreign page (right host, right token, its own Origin) is refused, and so is a write
    // that says nowhere where it comes from.
    let foreign = server
        .http
        .put(server.url(&path))
        .header("origin", "http://evil.example")
        .header("x-csrf-token", &s.csrf)
        .json(&label)
        .send()
        .await
        .expect("PUT from another origin");
    let body = assert_error(foreign, 403, "forbidden").await;
    assert!(
        body["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("http://evil.example")),
        "{body}"
    );
    let anonymous = server
        .http
        .put(server.url(&path))
        .header("x-csrf-token", &s.csrf)
        .json(&label)
        .send()
        .await
        .expect("PUT without Origin or Referer");
    assert_error(anonymous, 403, "forbidden").await;

    // The server's own page: by Origin, by Referer alone, and under `localhost`.
    let own = server
        .request(&s, Method::PUT, &path)
        .json(&label)
        .send()
        .await
        .expect("PUT from the own origin");
    assert_eq!(own.status(), 200);
    let referer = server
        .http
        .put(server.url(&path))
        .header("referer", format!("{}/clips/{id}", server.base))
        .header("x-csrf-token", &s.csrf)
        .json(&json!({"risk_objects": [2], "cause": "object", "version": 1}))
        .send()
        .await
        .expect("PUT with a Referer of the own page");
    assert_eq!(referer.status(), 200);
    let localhost = server
        .http
        .get(server.url("/api/session"))
        .header("host", format!("localhost:{}", port(&server)))
        .send()
        .await
        .expect("GET /api/session as localhost");
    assert_eq!(localhost.status(), 200);
}
