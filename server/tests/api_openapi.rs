//! The served OpenAPI document is valid OpenAPI 3.1 according to an independent validator
//! (openapi-spec-validator from PyPI, pinned in models/requirements.txt), run from the
//! project's Python environment. A missing environment fails the test; it never skips.

mod api_support;

use std::path::PathBuf;
use std::process::Command;

use api_support::*;

/// `models/.venv/bin/python`, which must exist (`scripts/setup` makes it).
fn venv_python() -> PathBuf {
    let python = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/.venv/bin/python");
    assert!(
        python.is_file(),
        "{} is missing: create models/.venv and `pip install -r models/requirements.txt` \
         (this test needs openapi-spec-validator and does not skip without it)",
        python.display()
    );
    python
}

#[tokio::test]
async fn the_openapi_document_passes_an_independent_openapi_3_1_validator() {
    let python = venv_python();
    let store = Store::new();
    let server = Server::start(&store, &[]);
    let response = server
        .http
        .get(server.url("/api/openapi.json"))
        .send()
        .await
        .expect("GET /api/openapi.json");
    assert_eq!(response.status(), 200);
    let text = response.text().await.expect("the document");
    let doc: serde_json::Value = serde_json::from_str(&text).expect("the document is JSON");
    assert!(
        doc["openapi"]
            .as_str()
            .is_some_and(|v| v.starts_with("3.1")),
        "an OpenAPI 3.1 document: {}",
        doc["openapi"]
    );
    let file = store.dir.path().join("openapi.json");
    std::fs::write(&file, &text).expect("write the document");

    let script = r#"
import json, sys
from openapi_spec_validator import OpenAPIV31SpecValidator, validate
with open(sys.argv[1]) as f:
    spec = json.load(f)
errors = list(OpenAPIV31SpecValidator(spec).iter_errors())
for e in errors:
    print("-", "/".join(str(p) for p in e.absolute_path) + ":", e.message)
if errors:
    sys.exit(f"{len(errors)} problem(s)")
validate(spec, cls=OpenAPIV31SpecValidator)
print("valid")
"#;
    let out = Command::new(&python)
        .arg("-c")
        .arg(script)
        .arg(&file)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && stdout.trim_end().ends_with("valid"),
        "openapi-spec-validator refused GET /api/openapi.json \
         (is it installed? models/.venv/bin/pip install -r models/requirements.txt):\n{stdout}\n{stderr}"
    );
}
