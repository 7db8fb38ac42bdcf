//! The shipped explorer build (`frontend/prebuilt/`, issue 26 item 6) and its staleness check,
//! `scripts/build-frontend --check-prebuilt`: it must pass for a prebuilt copy that matches its
//! sources and fail, naming the command that refreshes it, when a source changed or a built file
//! differs; `--if-stale` must serve a matching copy without building anything.
//!
//! Why it is shaped so: the check is a shell script CI runs, so the test runs that very script
//! on a copy of its inputs in a temporary directory, with stand-in files for the built explorer —
//! the script compares bytes and never looks inside them, so no wasm build is needed and the
//! test does not depend on whether the working tree's own prebuilt copy is current (that is what
//! CI's run of the check is for).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use anyhow::{Context as _, Result, ensure};
use causeway_e2e::workspace;

/// The files a build serves (the script's `served_files`).
const SERVED: [&str; 5] = [
    "index.html",
    "start.js",
    "style.css",
    "frontend.js",
    "frontend_bg.wasm",
];

/// Copies `from` to `to`, directories recursively, skipping the build outputs.
fn copy_tree(from: &Path, to: &Path) -> Result<()> {
    if from.is_dir() {
        std::fs::create_dir_all(to)?;
        for entry in std::fs::read_dir(from)? {
            let entry = entry?;
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if name == "dist" || name == "prebuilt" || name.starts_with(".dist-") {
                continue;
            }
            copy_tree(&entry.path(), &to.join(&*name))?;
        }
    } else {
        std::fs::copy(from, to).with_context(|| format!("copy {}", from.display()))?;
    }
    Ok(())
}

/// A copy of the script and its inputs, with a prebuilt copy made of stand-in bytes whose
/// SOURCES records today's inputs, and a "fresh build" equal to it.
fn fixture() -> Result<(tempfile::TempDir, PathBuf)> {
    let root = tempfile::tempdir()?;
    let ws = workspace();
    for path in [
        "frontend",
        "core/Cargo.toml",
        "core/src",
        "Cargo.lock",
        "Cargo.toml",
        "scripts/build-frontend",
    ] {
        let to = root.path().join(path);
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent)?;
        }
        copy_tree(&ws.join(path), &to)?;
    }
    let prebuilt = root.path().join("frontend/prebuilt");
    let fresh = root.path().join("fresh-build");
    std::fs::create_dir_all(&prebuilt)?;
    std::fs::create_dir_all(&fresh)?;
    for name in SERVED {
        let bytes = format!("stand-in for {name}\n");
        std::fs::write(prebuilt.join(name), &bytes)?;
        std::fs::write(fresh.join(name), &bytes)?;
    }
    let sha = script(root.path(), &["--inputs-sha256"])?;
    ensure!(
        sha.status.success(),
        "--inputs-sha256 failed: {}",
        text(&sha)
    );
    let sha = String::from_utf8(sha.stdout)?.trim().to_owned();
    ensure!(sha.len() == 64, "not a sha256: {sha:?}");
    std::fs::write(
        prebuilt.join("SOURCES"),
        format!("inputs-sha256 {sha}\nbuilt-with rustc test\nbuilt-with wasm-bindgen test\n"),
    )?;
    Ok((root, fresh))
}

/// Runs the copied script through bash rather than executing the file: the copy was just
/// written, and a process another test forks meanwhile can inherit the write descriptor until
/// it execs, which makes executing the file fail with ETXTBSY ("Text file busy"). bash only
/// reads it.
fn script(root: &Path, args: &[&str]) -> Result<Output> {
    Command::new("bash")
        .arg(root.join("scripts/build-frontend"))
        .args(args)
        .current_dir(root)
        .output()
        .context("run scripts/build-frontend")
}

fn text(output: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

fn check(root: &Path, fresh: &Path) -> Result<Output> {
    script(
        root,
        &["--check-prebuilt", fresh.to_str().context("utf-8 path")?],
    )
}

#[test]
fn a_prebuilt_copy_that_matches_its_sources_and_its_build_passes() -> Result<()> {
    let (root, fresh) = fixture()?;
    let out = check(root.path(), &fresh)?;
    ensure!(out.status.success(), "check failed: {}", text(&out));
    ensure!(text(&out).contains("is current"), "{}", text(&out));
    Ok(())
}

#[test]
fn a_changed_source_makes_the_check_fail_naming_the_refresh_command() -> Result<()> {
    for source in [
        "frontend/src/main.rs",
        "frontend/style.css",
        "core/src/lib.rs",
        "Cargo.lock",
    ] {
        let (root, fresh) = fixture()?;
        let path = root.path().join(source);
        let mut bytes = std::fs::read(&path)?;
        bytes.extend_from_slice(b"\n");
        std::fs::write(&path, bytes)?;
        let out = check(root.path(), &fresh)?;
        ensure!(
            !out.status.success(),
            "check passed after {source} changed: {}",
            text(&out)
        );
        let said = text(&out);
        ensure!(
            said.contains("is stale") && said.contains("scripts/build-frontend --refresh-prebuilt"),
            "after {source} changed: {said}"
        );
    }
    // A new file among the sources counts too.
    let (root, fresh) = fixture()?;
    std::fs::write(root.path().join("frontend/src/new_module.rs"), "// new\n")?;
    let out = check(root.path(), &fresh)?;
    ensure!(
        !out.status.success(),
        "check passed with a new source: {}",
        text(&out)
    );
    Ok(())
}

#[test]
fn a_prebuilt_file_that_differs_from_the_build_makes_the_check_fail() -> Result<()> {
    let (root, fresh) = fixture()?;
    std::fs::write(fresh.join("frontend_bg.wasm"), "another build\n")?;
    let out = check(root.path(), &fresh)?;
    ensure!(
        !out.status.success(),
        "check passed with a differing wasm: {}",
        text(&out)
    );
    let said = text(&out);
    ensure!(
        said.contains("frontend_bg.wasm differs")
            && said.contains("scripts/build-frontend --refresh-prebuilt"),
        "{said}"
    );
    // And a missing SOURCES is not "current" either.
    let (root, fresh) = fixture()?;
    std::fs::remove_file(root.path().join("frontend/prebuilt/SOURCES"))?;
    let out = check(root.path(), &fresh)?;
    ensure!(
        !out.status.success() && text(&out).contains("SOURCES is missing"),
        "{}",
        text(&out)
    );
    Ok(())
}

#[test]
fn if_stale_serves_a_matching_prebuilt_copy_without_building() -> Result<()> {
    let (root, _fresh) = fixture()?;
    // No cargo, rustup or wasm-bindgen on PATH: any attempt to build would fail.
    // bash by its path, as `script` runs it (ETXTBSY); /bin/bash is on the PATH given below.
    let out = Command::new("/bin/bash")
        .arg(root.path().join("scripts/build-frontend"))
        .arg("--if-stale")
        .current_dir(root.path())
        .env("PATH", "/usr/bin:/bin")
        .env("CARGO_HOME", root.path().join("no-cargo"))
        .env("RUSTUP_HOME", root.path().join("no-rustup"))
        .output()?;
    ensure!(out.status.success(), "--if-stale failed: {}", text(&out));
    ensure!(
        text(&out).contains("serving the shipped build"),
        "{}",
        text(&out)
    );
    for name in SERVED {
        let served = std::fs::read(root.path().join("frontend/dist").join(name))?;
        let shipped = std::fs::read(root.path().join("frontend/prebuilt").join(name))?;
        ensure!(
            served == shipped,
            "frontend/dist/{name} is not the prebuilt copy"
        );
    }
    // Fresh now: a second call does nothing.
    let again = script(root.path(), &["--if-stale"])?;
    ensure!(
        again.status.success() && text(&again).is_empty(),
        "{}",
        text(&again)
    );
    Ok(())
}
