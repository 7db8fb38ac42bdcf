//! The whole path on a real video file (issue 23, "done when"), everything but the browser
//! (tests/e2e/ drives that part in Chromium): a simulated clip encoded to H.264 with Debian's
//! ffmpeg inside the test, its ego speed as a CSV → `causeway ingest --ego-speed` → `import`
//! → `infer` with the shipped model → `serve`: the clip is listed, scored, in the needs-a-label
//! queue until a reviewer names the cause → its label is ground truth for the metrics →
//! `export --format dataset` → `validate`.

mod api_support;

use std::path::Path;
use std::process::Command;

use api_support::import_fixtures::run_ok;
use api_support::*;
use causeway_core::{Behaviour, Cause, io};
use causeway_sim::{GenerateOptions, SimConfig};
use reqwest::Method;
use serde_json::{Value, json};

/// A simulated clip whose ego stops (its frames, speeds and own go/stop labels).
fn a_stopping_clip(root: &Path) -> causeway_core::Clip {
    causeway_sim::generate(
        root,
        6,
        2_026,
        &SimConfig::default(),
        GenerateOptions {
            name: None,
            preview: false,
            detections: false,
            progress: false,
            test_only: false,
        },
    )
    .expect("simulate");
    let manifest = io::read_manifest(root).expect("manifest");
    manifest
        .splits
        .all()
        .map(|id| io::read_clip(root, id).expect("a clip"))
        .find(|c| c.cause == Some(Cause::Object) && c.labelled_window.is_some())
        .expect("a clip whose ego stops for an object")
}

/// Its frames as a 30 fps H.264 MP4 (each 3 fps frame held for ten video frames) and its
/// speeds as `time_s,speed_mps`.
fn encode(sim_root: &Path, clip: &causeway_core::Clip, video: &Path, csv: &Path) {
    let frames = io::clip_dir(sim_root, &clip.id).join("frames/%06d.jpg");
    let out = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-framerate", "3", "-i"])
        .arg(&frames)
        .args(["-r", "30", "-c:v", "libx264", "-pix_fmt", "yuv420p"])
        .arg(video)
        .output()
        .expect("run ffmpeg (scripts/setup dev installs Debian's)");
    assert!(
        out.status.success(),
        "ffmpeg failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut text = String::from("time_s,speed_mps\n");
    for f in &clip.frames {
        let speed = f.ego.expect("simulated frames have an ego").speed_mps;
        text.push_str(&format!("{},{}\n", f.timestamp_s, speed));
    }
    std::fs::write(csv, text).expect("write the speed log");
}

#[tokio::test]
async fn a_video_with_its_speed_log_goes_from_ingest_to_a_reviewed_export() {
    let store = Store::new();
    let home = store.dir.path();
    let sim = home.join("sim");
    let clip = a_stopping_clip(&sim);
    let (video, csv) = (home.join("drive.mp4"), home.join("drive.csv"));
    encode(&sim, &clip, &video, &csv);

    let ingested = home.join("drive");
    let printed = run_ok(
        home,
        &[
            "ingest",
            video.to_str().expect("utf-8 path"),
            "--ego-speed",
            csv.to_str().expect("utf-8 path"),
            "--out",
            ingested.to_str().expect("utf-8 path"),
        ],
    );
    assert!(
        printed.contains("1 clips written (1 with go/stop labels)"),
        "{printed}"
    );
    run_ok(home, &["validate", ingested.to_str().expect("utf-8 path")]);
    let manifest = io::read_manifest(&ingested).expect("the ingested manifest");
    let id = manifest.splits.all().next().expect("one clip").clone();
    let footage = io::read_clip(&ingested, &id).expect("the ingested clip");
    assert_eq!(
        footage.cause, None,
        "speed says that the driver stopped, not why"
    );
    let window = footage.labelled_window.expect("the ego stops: a window");
    let agree = footage
        .frames
        .iter()
        .zip(&clip.frames)
        .filter(|(a, b)| a.behaviour == b.behaviour)
        .count();
    assert!(
        agree * 10 >= clip.frames.len() * 9,
        "speed labels agree with the simulator on {agree} of {} frames",
        clip.frames.len()
    );
    assert!(
        !footage.tracks.is_empty(),
        "the detector and tracker found objects"
    );

    let db = store.db();
    let db = db.to_str().expect("utf-8 path");
    run_ok(
        home,
        &["import", ingested.to_str().expect("utf-8 path"), "--db", db],
    );
    let model = reference_model();
    run_ok(
        home,
        &[
            "infer",
            "--db",
            db,
            "--clips",
            id.as_str(),
            "--model",
            model.to_str().expect("utf-8 path"),
        ],
    );

    let server = Server::start(&store, &[]);
    let s = server.local_session().await;
    let queue = server
        .get_json(&s, "/api/clips?dataset=drive&labelled=false&sort=uncertain")
        .await;
    let item = &queue["items"][0];
    assert_eq!(item["clip"], id.as_str(), "{queue}");
    assert!(item["factual_p_go"].is_number(), "scored by infer: {item}");
    assert_eq!(item["verdict"], Value::Null);
    let key = item["id"].as_i64().expect("a key");
    let detail = server.get_json(&s, &format!("/api/clips/{key}")).await;
    let windows = detail["results"]["windows"].as_array().expect("windows");
    assert!(!windows.is_empty());
    let stop_frames = detail["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .filter(|f| f["behaviour"] == "stop")
        .count();
    assert!(stop_frames > 0, "the speed log's stop frames are shown");

    // The reviewer names the cause and the object (the speed log gave the window).
    let judged = windows
        .iter()
        .rev()
        .find(|w| w["window"]["end_frame"].as_u64() <= Some(u64::from(window.end)))
        .expect("a window inside the stop");
    let blamed = judged["scores"][0]["track"]
        .as_u64()
        .expect("a scored track");
    let saved = server
        .request(&s, Method::PUT, &format!("/api/clips/{key}/label"))
        .json(&json!({"risk_objects": [blamed], "cause": "object", "version": 0}))
        .send()
        .await
        .expect("put");
    assert_eq!(
        saved.status(),
        200,
        "{}",
        saved.text().await.unwrap_or_default()
    );
    let labelled = server
        .get_json(&s, "/api/clips?dataset=drive&labelled=true")
        .await;
    assert!(labelled["items"][0]["verdict"].is_string(), "{labelled}");
    let metrics = server
        .get_json(&s, "/api/metrics?dataset=drive&split=test")
        .await;
    assert_eq!(metrics["unlabelled_clips"], 0);
    assert_eq!(metrics["table"]["clips"]["footage"], 1, "{metrics}");

    let out = home.join("reviewed");
    run_ok(
        home,
        &[
            "export",
            "--dataset",
            "drive",
            "--out",
            out.to_str().expect("utf-8 path"),
            "--db",
            db,
        ],
    );
    run_ok(home, &["validate", out.to_str().expect("utf-8 path")]);
    let exported = io::read_clip(&out, &id).expect("the exported clip");
    assert_eq!(exported.cause, Some(Cause::Object));
    assert_eq!(exported.risk_objects.len(), 1);
    assert_eq!(exported.labelled_window, Some(window));
    assert_eq!(
        exported
            .frames
            .iter()
            .map(|f| f.behaviour)
            .collect::<Vec<_>>(),
        footage
            .frames
            .iter()
            .map(|f| f.behaviour)
            .collect::<Vec<_>>(),
        "the speed log's go/stop is kept"
    );
    assert!(
        exported
            .frames
            .iter()
            .any(|f| f.behaviour == Some(Behaviour::Stop))
    );
}
