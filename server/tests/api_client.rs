//! A client generated from the served OpenAPI document works: `openapi-python-client` (PyPI,
//! pinned in models/requirements.txt — a standard generator that reads OpenAPI 3.1, which
//! utoipa writes) generates a Python package from `GET /api/openapi.json` of a real
//! `causeway serve` on loopback, and that package calls three routes (the session, the data
//! sets, the clip list) and decodes their answers into its own typed models. The values it
//! returns are checked against the fixture store, so a document that describes the answers
//! wrongly fails here even where a validator would pass it. A missing environment fails the
//! test; it never skips.
//!
//! Why Python and not a Rust generator: the Rust ones on crates.io (progenitor and those built
//! on the `openapiv3` crate) read only OpenAPI 3.0.

mod api_support;

use std::path::PathBuf;
use std::process::Command;

use api_support::*;

/// `models/.venv/bin/NAME`, which must exist (`scripts/setup` makes it).
fn venv_bin(name: &str) -> PathBuf {
    let bin = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../models/.venv/bin")
        .join(name);
    assert!(
        bin.is_file(),
        "{} is missing: create models/.venv and `pip install -r models/requirements.txt` \
         (this test needs openapi-python-client and does not skip without it)",
        bin.display()
    );
    bin
}

#[tokio::test]
async fn a_client_generated_from_the_openapi_document_calls_three_routes() {
    let python = venv_bin("python");
    let generator = venv_bin("openapi-python-client");
    let store = Store::new();
    let server = Server::start(&store, &[]);
    let document = server
        .http
        .get(server.url("/api/openapi.json"))
        .send()
        .await
        .expect("GET /api/openapi.json")
        .text()
        .await
        .expect("the document");
    let work = store.dir.path().join("generated");
    std::fs::create_dir_all(&work).expect("mkdir");
    let spec = work.join("openapi.json");
    std::fs::write(&spec, &document).expect("write the document");

    // The generator formats its output with ruff, which sits beside it in the venv.
    let venv_path = generator.parent().expect("the venv's bin").to_owned();
    let path = std::env::join_paths(std::iter::once(venv_path).chain(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    )))
    .expect("PATH");
    let out = Command::new(&generator)
        .args(["generate", "--meta", "none", "--path"])
        .arg(&spec)
        .arg("--output-path")
        .arg(work.join("causeway_client"))
        .env("PATH", &path)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", generator.display()));
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "openapi-python-client refused GET /api/openapi.json:\n{said}"
    );
    // What it leaves out are the binary answers — the frame route's JPEG and the narrated
    // export's GIF and MP4 (it generates JSON decoders only); any other warning is a defect of
    // the document.
    let binary_answers = [
        ("/api/clips/{id}/frames/{n}", "image/jpeg"),
        ("/api/clips/{id}/export.gif", "image/gif"),
        ("/api/clips/{id}/export.mp4", "video/mp4"),
    ];
    for warning in said.split("WARNING").skip(1) {
        assert!(
            binary_answers
                .iter()
                .any(|(route, kind)| warning.contains(route)
                    && warning.contains(&format!("Unsupported content_type {kind}"))),
            "openapi-python-client warned about the document:\n{said}"
        );
    }

    let script = r#"
import json, sys
sys.path.insert(0, sys.argv[1])
from causeway_client import Client
from causeway_client.api.session import session
from causeway_client.api.catalogue import datasets
from causeway_client.api.clips import list_clips
from causeway_client.models import ClipList, DatasetInfo, SessionInfo

client = Client(base_url=sys.argv[2], raise_on_unexpected_status=True)
me = session.sync(client=client)
assert isinstance(me, SessionInfo), type(me)
sets = datasets.sync(client=client)
assert all(isinstance(d, DatasetInfo) for d in sets), sets
page = list_clips.sync(client=client, dataset="fixture", limit="100")
assert isinstance(page, ClipList), type(page)
print(json.dumps({
    "user": me.user,
    "local_mode": me.local_mode,
    "role": str(me.role.value),
    "csrf_token": me.csrf_token,
    "datasets": [[d.name, d.clips] for d in sets],
    "total": page.total,
    "clips": sorted(item.clip for item in page.items),
    "scenarios": sorted({str(item.scenario.value) for item in page.items}),
    "operator": str(page.operator.value),
}))
"#;
    let out = Command::new(&python)
        .arg("-c")
        .arg(script)
        .arg(&work)
        .arg(&server.base)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the generated client failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: serde_json::Value =
        serde_json::from_str(stdout.trim()).expect("the script prints one JSON line");

    // What the server says over plain HTTP, to compare the client's decoding with.
    let session: serde_json::Value = server
        .http
        .get(server.url("/api/session"))
        .send()
        .await
        .expect("GET /api/session")
        .json()
        .await
        .expect("JSON");
    assert_eq!(got["user"], "local", "{got}");
    assert_eq!(got["local_mode"], true, "{got}");
    assert_eq!(got["role"], "reviewer", "{got}");
    // Local mode's token is one per server run: the client read the same one.
    assert_eq!(got["csrf_token"], session["csrf_token"], "{got}");
    assert_eq!(
        got["datasets"],
        serde_json::json!([["fixture", 7]]),
        "{got}"
    );
    assert_eq!(got["total"], 7, "{got}");
    let mut expected: Vec<&str> = CROSSING.to_vec();
    expected.push("cruise-a");
    expected.sort_unstable();
    assert_eq!(got["clips"], serde_json::json!(expected), "{got}");
    assert_eq!(got["operator"], "conv-mask", "{got}");
    assert!(
        got["scenarios"]
            .as_array()
            .is_some_and(|s| s.iter().any(|v| v == "crossing_vehicle")),
        "{got}"
    );
}
