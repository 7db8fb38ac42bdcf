//! The narrated export (issue 26, item 1) through the real binary: `causeway simulate` makes
//! 10 s benchmark clips (30 frames at 3 fps), `causeway import` stores them, `causeway serve`
//! scores them with the shipped reference model (real ONNX Runtime) and renders them; Debian's
//! ffprobe and ffmpeg check what comes back. Every clip's GIF and MP4 decode, have the
//! documented frame count and size, and stay under the caps; a second request is the cache's;
//! a label change renders again; bad input gets a clear JSON error.

mod api_support;

use std::path::Path;
use std::process::Command;

use api_support::*;
use causeway_core::api::{ClipDetail, ClipList};
use causeway_core::decision::window_for_frame;
use reqwest::Method;
use serde_json::json;

/// The caps of issue 26 for a 10 s clip.
const GIF_CAP: usize = 5 * 1024 * 1024;
const MP4_CAP: usize = 1024 * 1024;
/// The documented layout (server/src/narrate): 640 px frame + 320 px chart.
const WIDTH: u64 = 960;
const TITLE: u64 = 30;
/// Each step of the judged window is held 2 s: 6 ticks at 3 fps.
const HOLD_TICKS: u64 = 6;

/// A store with `clips` simulated benchmark clips (seed 7, the default benchmark's first),
/// imported, not yet scored (the server scores a clip on its first request).
fn simulated_store(clips: usize) -> Store {
    let dir = tempfile::tempdir().expect("tempdir");
    let bin = env!("CARGO_BIN_EXE_causeway");
    let data = dir.path().join("data");
    let run = |args: &[&str]| {
        let out = Command::new(bin)
            .args(args)
            .env("RUST_LOG", "warn")
            .output()
            .expect("run causeway");
        assert!(
            out.status.success(),
            "causeway {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let data_arg = data.to_string_lossy().into_owned();
    let db_arg = dir
        .path()
        .join("causeway.db")
        .to_string_lossy()
        .into_owned();
    run(&[
        "simulate",
        "--out",
        &data_arg,
        "--clips",
        &clips.to_string(),
        "--seed",
        "7",
    ]);
    run(&["import", &data_arg, "--db", &db_arg]);
    Store { dir }
}

/// `ffprobe`'s stream facts of a file: (codec, width, height, decoded frames, pixel format).
fn probe(path: &Path) -> (String, u64, u64, u64, String) {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=codec_name,width,height,nb_read_frames,pix_fmt",
        ])
        .args(["-of", "json"])
        .arg(path)
        .output()
        .expect("ffprobe (Debian's ffmpeg package) is installed");
    assert!(
        out.status.success(),
        "ffprobe {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("ffprobe json");
    let s = &v["streams"][0];
    let n = |k: &str| {
        s[k].as_u64()
            .or_else(|| s[k].as_str().and_then(|t| t.parse().ok()))
            .unwrap_or_else(|| panic!("ffprobe gave no {k}: {v}"))
    };
    (
        s["codec_name"].as_str().unwrap_or_default().to_owned(),
        n("width"),
        n("height"),
        n("nb_read_frames"),
        s["pix_fmt"].as_str().unwrap_or_default().to_owned(),
    )
}

/// ffmpeg decodes every frame without an error.
fn decodes(path: &Path) {
    let out = Command::new("ffmpeg")
        .args(["-v", "error", "-xerror", "-i"])
        .arg(path)
        .args(["-f", "null", "-"])
        .output()
        .expect("ffmpeg is installed");
    assert!(
        out.status.success() && out.stderr.is_empty(),
        "ffmpeg cannot decode {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

async fn get(server: &Server, path: &str) -> reqwest::Response {
    server
        .http
        .get(server.url(path))
        .send()
        .await
        .unwrap_or_else(|e| panic!("GET {path}: {e}"))
}

/// The steps of a clip's judged window: no removal, then one per scored object.
fn judged_steps(d: &ClipDetail) -> u64 {
    let r = d.results.as_ref().expect("results");
    let frame = r.judgement.frame.min(d.frames.len() as u32 - 1);
    let w = window_for_frame(&r.windows, |w| w.window.end_frame, frame).expect("a window");
    1 + w.scores.len() as u64
}

#[tokio::test]
async fn every_clip_exports_as_a_gif_and_an_mp4_that_decode_and_fit_the_caps() {
    let store = simulated_store(4);
    let server = Server::start(&store, &[]);
    let out = tempfile::tempdir().expect("tempdir");
    let list: ClipList = get(&server, "/api/clips?limit=10")
        .await
        .json()
        .await
        .expect("list");
    assert_eq!(list.items.len(), 4);
    let mut largest = (0usize, 0usize);
    for item in &list.items {
        let detail: ClipDetail = get(&server, &format!("/api/clips/{}", item.id))
            .await
            .json()
            .await
            .expect("detail");
        assert_eq!(detail.frames.len(), 30, "a 10 s clip at 3 fps");
        let frame_height = u64::from(detail.image_height) * 640 / u64::from(detail.image_width);
        let steps = judged_steps(&detail);
        for (ext, content_type, cap) in
            [("gif", "image/gif", GIF_CAP), ("mp4", "video/mp4", MP4_CAP)]
        {
            let path = format!("/api/clips/{}/export.{ext}", item.id);
            let r = get(&server, &path).await;
            assert_eq!(r.status(), 200, "GET {path}");
            assert_eq!(r.headers()["content-type"], content_type);
            assert_eq!(r.headers()["x-causeway-cache"], "miss");
            let disposition = r.headers()["content-disposition"]
                .to_str()
                .expect("ascii")
                .to_owned();
            assert!(
                disposition.contains(&format!("causeway-{}-", item.clip))
                    && disposition.ends_with(&format!(".{ext}\"")),
                "{disposition}"
            );
            let bytes = r.bytes().await.expect("body");
            assert!(
                bytes.len() <= cap,
                "{path}: {} bytes, over the cap of {cap}",
                bytes.len()
            );
            let file = out.path().join(format!("{}.{ext}", item.clip));
            std::fs::write(&file, &bytes).expect("write");
            decodes(&file);
            let (codec, width, height, frames, pix_fmt) = probe(&file);
            assert_eq!(width, WIDTH, "{path}");
            assert_eq!(height % 2, 0, "{path}: an even height for yuv420p");
            let band = height - TITLE - frame_height;
            assert!(
                (80..=260).contains(&band),
                "{path}: a caption band of {band} px"
            );
            if ext == "gif" {
                assert_eq!(codec, "gif");
                // One picture per frame of the clip, then one per step (held by its delay).
                assert_eq!(frames, 30 + steps, "{path}");
                largest.0 = largest.0.max(bytes.len());
            } else {
                assert_eq!((codec.as_str(), pix_fmt.as_str()), ("h264", "yuv420p"));
                // Constant 3 fps: a held step is its 6 ticks.
                assert_eq!(frames, 30 + steps * HOLD_TICKS, "{path}");
                // +faststart: the index (moov) before the media (mdat).
                let moov = bytes.windows(4).position(|w| w == b"moov").expect("moov");
                let mdat = bytes.windows(4).position(|w| w == b"mdat").expect("mdat");
                assert!(moov < mdat, "{path}: moov after mdat, not +faststart");
                largest.1 = largest.1.max(bytes.len());
            }
        }
    }
    eprintln!(
        "largest export of the 4 clips: GIF {} bytes, MP4 {} bytes",
        largest.0, largest.1
    );
}

#[tokio::test]
async fn a_second_request_is_served_from_the_cache_until_the_label_changes() {
    let store = simulated_store(2);
    let server = Server::start(&store, &[]);
    let list: ClipList = get(&server, "/api/clips?limit=10")
        .await
        .json()
        .await
        .expect("list");
    let id = list.items[0].id;
    // The other clip's file, asked for three times at once, is rendered once: one miss.
    let other = format!("/api/clips/{}/export.gif", list.items[1].id);
    let (x, y, z) = tokio::join!(
        get(&server, &other),
        get(&server, &other),
        get(&server, &other)
    );
    let together = [x, y, z];
    let mut misses = 0;
    let mut bodies = Vec::new();
    for r in together {
        assert_eq!(r.status(), 200);
        misses += usize::from(r.headers()["x-causeway-cache"] == "miss");
        bodies.push(r.bytes().await.expect("body"));
    }
    assert_eq!(misses, 1, "identical requests at once render the file once");
    assert!(bodies.iter().all(|b| *b == bodies[0]));
    let path = format!("/api/clips/{id}/export.gif");
    let first = get(&server, &path).await;
    assert_eq!(first.headers()["x-causeway-cache"], "miss");
    let first = first.bytes().await.expect("body");
    let again = get(&server, &path).await;
    assert_eq!(again.headers()["x-causeway-cache"], "hit");
    assert_eq!(again.bytes().await.expect("body"), first);
    // A spelling of the same model and operator shares the entry.
    let named = get(
        &server,
        &format!("{path}?model=causeway-synth-v2&operator=conv-mask"),
    )
    .await;
    assert_eq!(named.status(), 200);
    assert_eq!(named.headers()["x-causeway-cache"], "hit");
    // A reviewer's label changes what the pictures say: rendered again.
    let session = server.local_session().await;
    let r = server
        .request(&session, Method::PUT, &format!("/api/clips/{id}/label"))
        .json(&json!({"risk_objects": [], "cause": "traffic_light", "version": 0}))
        .send()
        .await
        .expect("label");
    assert_eq!(r.status(), 200, "{:?}", r.text().await);
    let relabelled = get(&server, &path).await;
    assert_eq!(relabelled.headers()["x-causeway-cache"], "miss");
    assert_ne!(relabelled.bytes().await.expect("body"), first);
}

#[tokio::test]
async fn bad_requests_get_a_clear_json_error() {
    let store = simulated_store(1);
    let server = Server::start(&store, &[]);
    let list: ClipList = get(&server, "/api/clips?limit=10")
        .await
        .json()
        .await
        .expect("list");
    let id = list.items[0].id;
    for (path, status, needle) in [
        ("/api/clips/999999/export.gif".to_owned(), 404, "999999"),
        (
            "/api/clips/not-a-clip/export.mp4".to_owned(),
            404,
            "not-a-clip",
        ),
        (
            format!("/api/clips/{id}/export.gif?model=no-such-model"),
            400,
            "no-such-model",
        ),
        (
            format!("/api/clips/{id}/export.mp4?operator=paint"),
            400,
            "operator",
        ),
    ] {
        let r = get(&server, &path).await;
        assert_eq!(r.status(), status, "GET {path}");
        assert!(
            r.headers()["content-type"]
                .to_str()
                .unwrap_or("")
                .starts_with("application/json"),
            "GET {path}"
        );
        let body: serde_json::Value = r.json().await.expect("json error");
        let message = body["error"]["message"].as_str().unwrap_or_default();
        assert!(message.contains(needle), "GET {path}: {body}");
    }
}

#[tokio::test]
async fn without_ffmpeg_the_mp4_is_a_503_naming_it_and_the_gif_still_works() {
    // The fixture's small clips; a PATH with nothing on it, so `ffmpeg` cannot be found (the
    // server itself is started by its full path and finds ONNX Runtime by ORT_DYLIB_PATH).
    let store = Store::new();
    let empty = tempfile::tempdir().expect("tempdir");
    let path = empty.path().to_str().expect("utf-8 path");
    let server = Server::start_with_env(&store, &[], &[("PATH", path)]);
    let session = server.local_session().await;
    let clip = server.clip_id(&session, "clip-a").await;
    let r = server
        .request(
            &session,
            Method::GET,
            &format!("/api/clips/{clip}/export.mp4"),
        )
        .send()
        .await
        .expect("mp4");
    let body = assert_error(r, 503, "tool_missing").await;
    let message = body["error"]["message"].as_str().unwrap_or_default();
    assert!(
        message.contains("ffmpeg") && message.contains("GIF"),
        "the message names what is missing and what still works: {body}"
    );
    let gif = server
        .request(
            &session,
            Method::GET,
            &format!("/api/clips/{clip}/export.gif"),
        )
        .send()
        .await
        .expect("gif");
    assert_eq!(gif.status(), 200);
    let bytes = gif.bytes().await.expect("gif bytes");
    assert!(bytes.starts_with(b"GIF89a"), "a GIF file");
}
