//! Accounts mode end to end: who may do what (the role matrix), sessions, logout, login rate
//! limits, and the refusal to listen beyond loopback without an admin.

mod api_support;

use api_support::*;
use reqwest::Method;
use serde_json::json;

const PASSWORD: &str = "correct horse battery";

async fn accounts() -> (Store, Server) {
    let store = Store::new();
    store.add_user("ada", "admin", PASSWORD);
    store.add_user("rey", "reviewer", PASSWORD);
    store.add_user("vic", "viewer", PASSWORD);
    let server = Server::start(&store, &[]);
    (store, server)
}

#[tokio::test]
async fn with_accounts_every_private_route_needs_a_session() {
    let (_store, server) = accounts().await;
    let anonymous = Session::default();
    let info = server.get_json(&anonymous, "/api/session").await;
    assert_eq!(info["user"], serde_json::Value::Null);
    assert_eq!(info["local_mode"], false);
    for (method, path) in [
        (Method::GET, "/api/clips"),
        (Method::GET, "/api/clips/1"),
        (Method::GET, "/api/metrics"),
        (Method::GET, "/api/export"),
        (Method::GET, "/api/clips/1/frames/0"),
        (Method::PUT, "/api/clips/1/label"),
        (Method::POST, "/api/clips/1/interventions"),
    ] {
        let r = server
            .http
            .request(method.clone(), server.url(path))
            .header("content-type", "application/json")
            .body("{}")
            .send()
            .await
            .expect("send");
        assert_error(r, 401, "unauthorized").await;
    }
}

/// What a role gets from a state-changing route: allowed (any answer but 401/403) or 403.
async fn attempt(server: &Server, session: &Session, route: &str, clip: i64) -> u16 {
    let (method, path, body) = match route {
        "intervene" => (
            Method::POST,
            format!("/api/clips/{clip}/interventions"),
            json!({"window_end": 4, "removed": [2]}),
        ),
        "label" => (
            Method::PUT,
            format!("/api/clips/{clip}/label"),
            json!({"risk_objects": [1], "cause": "object", "version": 0}),
        ),
        "undo" => (
            Method::POST,
            format!("/api/clips/{clip}/label/undo"),
            json!({"version": 1}),
        ),
        "add_user" => (
            Method::POST,
            "/api/users".to_owned(),
            json!({"name": format!("new-{}", session.csrf.get(..6).unwrap_or("x")), "role": "viewer", "password": "long enough pw"}),
        ),
        "remove_user" => (Method::DELETE, "/api/users/vic-spare".to_owned(), json!({})),
        other => panic!("unknown route {other}"),
    };
    let r = server
        .request(session, method, &path)
        .json(&body)
        .send()
        .await
        .expect("send");
    r.status().as_u16()
}

#[tokio::test]
async fn each_role_may_change_exactly_what_it_should() {
    let (store, server) = accounts().await;
    store.add_user("vic-spare", "viewer", PASSWORD);
    let admin = server.login("ada", PASSWORD).await;
    let clip = server.clip_id(&admin, "clip-a").await;
    let matrix = [
        // (user, route, allowed)
        ("vic", "intervene", false),
        ("vic", "label", false),
        ("vic", "undo", false),
        ("vic", "add_user", false),
        ("vic", "remove_user", false),
        ("rey", "intervene", true),
        ("rey", "label", true),
        ("rey", "undo", true),
        ("rey", "add_user", false),
        ("rey", "remove_user", false),
        ("ada", "intervene", true),
        ("ada", "label", true),
        ("ada", "undo", true),
        ("ada", "add_user", true),
        ("ada", "remove_user", true),
    ];
    for (user, route, allowed) in matrix {
        let session = server.login(user, PASSWORD).await;
        let status = attempt(&server, &session, route, clip).await;
        if allowed {
            assert!(
                status != 401 && status != 403,
                "{user} may {route}, got {status}"
            );
        } else {
            assert_eq!(status, 403, "{user} may not {route}");
        }
    }
    // Nothing a viewer tried was written.
    let history = server
        .get_json(&admin, &format!("/api/clips/{clip}/label/history"))
        .await;
    assert!(
        history
            .as_array()
            .expect("history")
            .iter()
            .all(|h| h["reviewer"] != "vic"),
        "{history}"
    );
    // Every role reads.
    let viewer = server.login("vic", PASSWORD).await;
    let clip_view = server
        .get_json(&viewer, &format!("/api/clips/{clip}"))
        .await;
    assert_eq!(clip_view["clip"], "clip-a");
    // Only the admin lists users.
    let r = server
        .request(&viewer, Method::GET, "/api/users")
        .send()
        .await
        .expect("send");
    assert_error(r, 403, "forbidden").await;
    let users = server.get_json(&admin, "/api/users").await;
    assert!(users.to_string().contains("\"rey\""));
}

#[tokio::test]
async fn a_session_has_its_own_csrf_token_and_logout_ends_it_on_the_server() {
    let (_store, server) = accounts().await;
    let rey = server.login("rey", PASSWORD).await;
    let clip = server.clip_id(&rey, "clip-b").await;
    let wrong = Session {
        cookie: rey.cookie.clone(),
        csrf: "f".repeat(64),
    };
    let r = server
        .request(&wrong, Method::PUT, &format!("/api/clips/{clip}/label"))
        .json(&json!({"risk_objects": [1], "cause": "object", "version": 0}))
        .send()
        .await
        .expect("send");
    assert_error(r, 403, "csrf").await;
    let r = server
        .request(&rey, Method::POST, "/api/logout")
        .send()
        .await
        .expect("send");
    assert_eq!(r.status(), 204);
    // The old cookie is dead even if a client keeps sending it.
    let r = server
        .request(&rey, Method::GET, "/api/clips")
        .send()
        .await
        .expect("send");
    assert_error(r, 401, "unauthorized").await;
}

#[tokio::test]
async fn repeated_wrong_passwords_are_rate_limited_per_account() {
    let (_store, server) = accounts().await;
    for _ in 0..5 {
        let r = server
            .http
            .post(server.url("/api/login"))
            .json(&json!({"username": "rey", "password": "wrong"}))
            .send()
            .await
            .expect("send");
        assert_error(r, 401, "bad_login").await;
    }
    let r = server
        .http
        .post(server.url("/api/login"))
        .json(&json!({"username": "rey", "password": PASSWORD}))
        .send()
        .await
        .expect("send");
    assert!(r.headers().contains_key("retry-after"));
    assert_error(r, 429, "rate_limited").await;
    // Another account is not locked by it.
    let ada = server.login("ada", PASSWORD).await;
    assert!(!ada.csrf.is_empty());
}

#[test]
fn a_server_beyond_loopback_without_an_admin_refuses_to_start() {
    let store = Store::new();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_causeway"))
        .arg("serve")
        .arg("--db")
        .arg(store.db())
        // Past the plain-HTTP check (api_tls.rs tests it), to the admin check; both refuse
        // before binding.
        .args(["--bind", "0.0.0.0:0", "--insecure-http"])
        .env("RUST_LOG", "warn")
        .output()
        .expect("run");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("admin account"), "{err}");
}

#[test]
fn user_accounts_are_added_listed_and_removed_from_the_command_line() {
    let store = Store::new();
    store.add_user("rey", "reviewer", PASSWORD);
    let list = std::process::Command::new(env!("CARGO_BIN_EXE_causeway"))
        .args(["user", "list", "--db"])
        .arg(store.db())
        .output()
        .expect("run");
    assert!(String::from_utf8_lossy(&list.stdout).contains("rey\treviewer"));
    let short = std::process::Command::new(env!("CARGO_BIN_EXE_causeway"))
        .args(["user", "add", "tim", "--role", "viewer", "--db"])
        .arg(store.db())
        .stdin(std::process::Stdio::null())
        .output()
        .expect("run");
    assert!(!short.status.success(), "an empty password is refused");
    assert!(String::from_utf8_lossy(&short.stderr).contains("at least 8"));
    let removed = std::process::Command::new(env!("CARGO_BIN_EXE_causeway"))
        .args(["user", "remove", "rey", "--db"])
        .arg(store.db())
        .output()
        .expect("run");
    assert!(removed.status.success());
}
