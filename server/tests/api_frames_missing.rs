//! A clip whose frame files are not on disk (the demo removes the train and val splits' frames
//! after its first run, leaving `FRAMES-REMOVED.txt` in the data set) still opens: the detail
//! says why in `frames_missing`, in the marker's words, instead of failing on the missing
//! pictures, and a clip whose frames are there says nothing. A real `causeway serve`.

mod api_support;

use api_support::*;

fn remove_frames(clip_dir: &std::path::Path) -> usize {
    let mut removed = 0;
    for entry in walk(clip_dir) {
        if entry.extension().is_some_and(|e| e == "jpg" || e == "png") {
            std::fs::remove_file(&entry).expect("remove frame");
            removed += 1;
        }
    }
    removed
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).expect("read dir").flatten() {
        let path = entry.path();
        if path.is_dir() {
            out.extend(walk(&path));
        } else {
            out.push(path);
        }
    }
    out
}

#[tokio::test]
async fn a_clip_without_its_frames_opens_and_says_why() {
    let store = Store::new();
    let removed = remove_frames(&store.data().join("clips/clip-b"));
    assert!(removed > 0, "the fixture clip has frame files to remove");
    std::fs::write(
        store.data().join("FRAMES-REMOVED.txt"),
        "`causeway demo` removed the frames of this data set's train and val splits.\n",
    )
    .expect("write marker");
    let model = reference_model();
    let server = Server::start(&store, &["--model", model.to_str().expect("utf-8 path")]);
    let s = server.local_session().await;

    let without = server.clip_id(&s, "clip-b").await;
    let detail = server.get_json(&s, &format!("/api/clips/{without}")).await;
    let why = detail["frames_missing"]
        .as_str()
        .unwrap_or_else(|| panic!("{detail}"));
    assert!(why.contains("not on disk"), "{why}");
    assert!(
        why.contains("removed the frames"),
        "the marker's words: {why}"
    );
    // The boxes are still there to show.
    assert!(!detail["tracks"].as_array().expect("tracks").is_empty());

    let with = server.clip_id(&s, "clip-a").await;
    let detail = server.get_json(&s, &format!("/api/clips/{with}")).await;
    assert!(detail["frames_missing"].is_null(), "{detail}");
    assert!(
        !detail["results"].is_null(),
        "clip-a is scored on demand: {detail}"
    );
}

#[tokio::test]
async fn without_the_demos_marker_the_missing_file_is_named() {
    let store = Store::new();
    remove_frames(&store.data().join("clips/clip-c"));
    let server = Server::start(&store, &[]);
    let s = server.local_session().await;
    let id = server.clip_id(&s, "clip-c").await;
    let detail = server.get_json(&s, &format!("/api/clips/{id}")).await;
    let why = detail["frames_missing"]
        .as_str()
        .unwrap_or_else(|| panic!("{detail}"));
    assert!(
        why.contains("clip-c") && why.contains("is missing"),
        "{why}"
    );
}
