//! A missing or wrong ONNX Runtime library is a clear error naming the file, never a crash.
//! Its own test binary: a process loads one ONNX Runtime at most, and these tests must see
//! the refusals, not "already loaded".

use std::path::Path;

use causeway::engine::{EngineError, Runtime};

fn refused(path: &Path) -> String {
    match Runtime::load(path) {
        Ok(rt) => panic!("{} loaded as ONNX Runtime: {rt:?}", path.display()),
        Err(err @ EngineError::Runtime { .. }) => err.to_string(),
        Err(other) => panic!("wrong error kind: {other}"),
    }
}

#[test]
fn a_missing_library_path_gives_a_clear_error_with_the_install_hint() {
    let message = refused(Path::new("/nonexistent/dir/libonnxruntime.so.1.31.1"));
    assert!(
        message.contains("/nonexistent/dir/libonnxruntime.so.1.31.1"),
        "{message}"
    );
    assert!(message.contains("does not exist"), "{message}");
    assert!(message.contains("scripts/setup runtime"), "{message}");
}

#[test]
fn a_text_file_is_refused_as_not_a_shared_library() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("libonnxruntime.so");
    std::fs::write(&path, "not a library, just text that is long enough\n").expect("write");
    let message = refused(&path);
    assert!(message.contains("libonnxruntime.so"), "{message}");
    assert!(message.contains("not a shared library"), "{message}");
}

#[test]
fn a_directory_is_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let message = refused(dir.path());
    assert!(message.contains("not a regular file"), "{message}");
}

#[test]
fn a_shared_library_that_is_not_onnx_runtime_is_refused() {
    // libc is a real shared library on every Linux machine, and it exports no OrtGetApiBase.
    let libc = [
        "/lib/x86_64-linux-gnu/libc.so.6",
        "/usr/lib/x86_64-linux-gnu/libc.so.6",
        "/lib64/libc.so.6",
        "/usr/lib64/libc.so.6",
        "/lib/aarch64-linux-gnu/libc.so.6",
    ]
    .into_iter()
    .map(Path::new)
    .find(|p| p.is_file())
    .expect("a libc.so.6 to use as a shared library that is not ONNX Runtime");
    let message = refused(libc);
    assert!(message.contains("libc.so.6"), "{message}");
    assert!(message.contains("not a usable ONNX Runtime"), "{message}");
}
