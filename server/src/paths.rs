//! Where Causeway keeps things by default — in one place, so every command agrees.
//!
//! Everything lives under `CAUSEWAY_HOME` (default: `.causeway` in the current directory), so a
//! checkout is self-contained and a test can point a whole run elsewhere with one variable.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};

/// The environment variable naming Causeway's home directory.
pub const HOME_ENV: &str = "CAUSEWAY_HOME";
/// The environment variable the `ort` crate itself reads for the ONNX Runtime library.
pub const ORT_DYLIB_ENV: &str = "ORT_DYLIB_PATH";
/// The reference model, relative to the repository root.
pub const DEFAULT_MODEL: &str = "models/causeway-synth-v2.onnx";
/// The file `causeway demo` leaves in a data set whose train and val frames it removed; its
/// text says why and how to get them back (the service shows it in place of the pictures).
pub const FRAMES_REMOVED: &str = "FRAMES-REMOVED.txt";
/// The shipped detector (docs/detector-contract.md), relative to the repository root.
pub const DEFAULT_DETECTOR: &str = "models/causeway-detector-v1.onnx";
/// Where `pip install onnxruntime==1.31.1 --target $CAUSEWAY_HOME/onnxruntime` puts the library.
pub const ONNXRUNTIME_UNDER_HOME: &str = "onnxruntime/onnxruntime/capi/libonnxruntime.so.1.31.1";

/// `$CAUSEWAY_HOME`, or `.causeway` in the current directory.
pub fn causeway_home() -> PathBuf {
    match std::env::var_os(HOME_ENV) {
        Some(home) if !home.is_empty() => PathBuf::from(home),
        _ => PathBuf::from(".causeway"),
    }
}

/// The database every command uses unless given `--db`: `$CAUSEWAY_HOME/causeway.db`.
pub fn default_db() -> PathBuf {
    causeway_home().join("causeway.db")
}

/// The embedded default data set's directory: `$CAUSEWAY_HOME/default-dataset-v3` (benchmark v3,
/// issue 24). Benchmark v2's, `default-dataset`, is left where an earlier demo made it: its clips
/// are other clips, and its reviewers' labels stay with it in the database.
pub fn default_dataset_dir() -> PathBuf {
    causeway_home().join("default-dataset-v3")
}

/// The reference model: `models/causeway-synth-v2.onnx` found from the current directory
/// upwards (so it works from the repository root and from inside a crate directory); if no
/// ancestor has it, the relative path itself, which then fails with a clear "not found".
pub fn default_model() -> PathBuf {
    find_upwards(DEFAULT_MODEL)
}

/// The shipped detector, `models/causeway-detector-v1.onnx`, found as [`default_model`] is.
pub fn default_detector() -> PathBuf {
    find_upwards(DEFAULT_DETECTOR)
}

fn find_upwards(relative: &str) -> PathBuf {
    let relative = Path::new(relative);
    if let Ok(cwd) = std::env::current_dir() {
        for dir in cwd.ancestors() {
            let candidate = dir.join(relative);
            if candidate.is_file() {
                return candidate;
            }
        }
    }
    relative.to_path_buf()
}

/// The ONNX Runtime shared library: `$ORT_DYLIB_PATH` if set, else the copy under
/// `$CAUSEWAY_HOME/onnxruntime` that `scripts/setup` installs from PyPI.
pub fn onnxruntime_dylib() -> PathBuf {
    match std::env::var_os(ORT_DYLIB_ENV) {
        Some(path) if !path.is_empty() => PathBuf::from(path),
        _ => causeway_home().join(ONNXRUNTIME_UNDER_HOME),
    }
}

/// The built frontend, `frontend/dist` found from the current directory upwards (like the
/// shipped model), if it has an `index.html`.
pub fn default_frontend_dir() -> Option<PathBuf> {
    let relative = Path::new("frontend/dist");
    let cwd = std::env::current_dir().ok()?;
    cwd.ancestors()
        .map(|dir| dir.join(relative))
        .find(|candidate| candidate.join("index.html").is_file())
}

// Writing a derived data set next to its source (`causeway track`, `causeway export`): staged
// in a hidden sibling, renamed into place when complete.

/// `--out` may be missing or an empty directory (the final rename replaces an empty one);
/// anything else would mix two data sets, so it is refused and nothing is written over.
pub fn check_out_dir(out: &Path) -> anyhow::Result<()> {
    if out.exists() {
        let empty = std::fs::read_dir(out)
            .with_context(|| format!("--out {}: cannot read", out.display()))?
            .next()
            .is_none();
        if !empty {
            bail!(
                "--out {} exists and is not empty; nothing was written",
                out.display()
            );
        }
    }
    Ok(())
}

/// A hidden sibling of `out` (same file system, so the final rename is atomic).
pub fn staging_dir(out: &Path, default_stem: &str) -> anyhow::Result<PathBuf> {
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&parent)
        .with_context(|| format!("cannot create {}", parent.display()))?;
    let stem = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| default_stem.into());
    let staging = parent.join(format!(".{stem}.partial-{}", std::process::id()));
    if staging.exists() {
        std::fs::remove_dir_all(&staging)
            .with_context(|| format!("cannot clear {}", staging.display()))?;
    }
    std::fs::create_dir_all(&staging)
        .with_context(|| format!("cannot create {}", staging.display()))?;
    Ok(staging)
}

/// Hard-links `from` to `to` where the file system allows, else copies (creating `to`'s
/// directory).
pub fn link_or_copy(from: &Path, to: &Path) -> anyhow::Result<()> {
    if let Some(parent) = to.parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
    }
    if std::fs::hard_link(from, to).is_ok() {
        return Ok(());
    }
    std::fs::copy(from, to)
        .map(|_| ())
        .with_context(|| format!("cannot copy {} to {}", from.display(), to.display()))
}
