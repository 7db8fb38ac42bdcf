//! `GET /api/datasets/{dataset}/clips/{name}` (issue 25): the explorer's URLs name a clip by
//! its data set and name, and this route says which store key that is. Unknown names are the
//! one JSON error shape, a 404 that names what is missing. A real `causeway serve` on loopback.

mod api_support;

use api_support::*;
use reqwest::Method;

async fn local() -> (Store, Server, Session) {
    let store = Store::new();
    let server = Server::start(&store, &[]);
    let session = server.local_session().await;
    (store, server, session)
}

#[tokio::test]
async fn a_clip_name_resolves_to_the_key_the_clip_list_gives() {
    let (_store, server, s) = local().await;
    for name in ["clip-a", "clip-f", "cruise-a"] {
        let id = server.clip_id(&s, name).await;
        let body = server
            .get_json(&s, &format!("/api/datasets/fixture/clips/{name}"))
            .await;
        assert_eq!(body["id"].as_i64(), Some(id), "{body}");
        assert_eq!(body["dataset"], "fixture", "{body}");
        assert_eq!(body["clip"], name, "{body}");
        // And the key opens that clip.
        let detail = server.get_json(&s, &format!("/api/clips/{id}")).await;
        assert_eq!(detail["clip"], name);
    }
}

#[tokio::test]
async fn an_unknown_clip_or_data_set_is_a_json_404_naming_it() {
    let (_store, server, s) = local().await;
    for (path, names) in [
        (
            "/api/datasets/fixture/clips/clip-zz",
            ["fixture", "clip-zz"],
        ),
        // A name that is no valid clip id can name no clip: the same 404.
        (
            "/api/datasets/fixture/clips/clip%20a",
            ["fixture", "clip a"],
        ),
        ("/api/datasets/fixture/clips/clip.a", ["fixture", "clip.a"]),
        (
            "/api/datasets/no-such-set/clips/clip-a",
            ["no-such-set", "no-such-set"],
        ),
        ("/api/datasets/Fixture/clips/clip-a", ["Fixture", "Fixture"]),
    ] {
        let r = server
            .request(&s, Method::GET, path)
            .send()
            .await
            .expect("send");
        let content_type = r
            .headers()
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_owned();
        let body = assert_error(r, 404, "not_found").await;
        assert_eq!(content_type, "application/json", "{path}");
        let message = body["error"]["message"].as_str().unwrap_or("");
        for name in names {
            assert!(message.contains(name), "{path}: {message}");
        }
    }
}

#[tokio::test]
async fn the_route_is_in_the_openapi_document() {
    let (_store, server, s) = local().await;
    let doc = server.get_json(&s, "/api/openapi.json").await;
    let route = &doc["paths"]["/api/datasets/{dataset}/clips/{name}"]["get"];
    assert!(route.is_object(), "the route is documented");
    assert!(route["responses"]["404"].is_object(), "{route}");
    let schema = &doc["components"]["schemas"]["ClipRef"]["properties"];
    for field in ["id", "dataset", "clip"] {
        assert!(schema[field].is_object(), "ClipRef.{field} in {schema}");
    }
}
