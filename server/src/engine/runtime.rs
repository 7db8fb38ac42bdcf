//! Finding and loading the ONNX Runtime shared library (`ort`'s `load-dynamic` mode: the
//! library comes from the PyPI wheel, see `docs`/environment notes, never from a download at
//! build time).
//!
//! Why the checks before `ort`: `ort::init_from` hands the path to `dlopen` and, on some
//! failures, panics instead of returning an error; a process can also load only one ONNX
//! Runtime, and `ort` silently keeps the first. So this module checks that the file exists and
//! is an ELF shared object, catches any panic from `ort`, and refuses a second, different
//! library in the same process — every failure is an [`EngineError::Runtime`] naming the file.

use std::io::Read;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use ort::environment::Environment;

use super::error::{EngineError, Result};
use crate::paths;

/// The ONNX Runtime release the engine is built and tested against (ort 2.0.0-rc.15, API 31).
pub const ORT_VERSION: &str = "1.31.1";
/// Environment variable naming the library file explicitly.
pub const ORT_DYLIB_ENV: &str = paths::ORT_DYLIB_ENV;

/// How to get the library, for error messages.
pub const INSTALL_HINT: &str = "install it with `scripts/setup runtime` (or `pip install --target .causeway/onnxruntime onnxruntime==1.31.1`), or point ORT_DYLIB_PATH at libonnxruntime.so";

/// A loaded ONNX Runtime: the library and one environment shared by every session.
#[derive(Clone)]
pub struct Runtime {
    env: Environment,
    library: PathBuf,
}

impl std::fmt::Debug for Runtime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runtime")
            .field("library", &self.library)
            .finish_non_exhaustive()
    }
}

static LOADED: Mutex<Option<Runtime>> = Mutex::new(None);

impl Runtime {
    /// Loads the library [`locate`] finds.
    pub fn load_default() -> Result<Self> {
        Self::load(&locate()?)
    }

    /// Loads ONNX Runtime from `path`. Loading the same file again returns the same runtime.
    pub fn load(path: &Path) -> Result<Self> {
        let fail = |reason: String| EngineError::Runtime {
            path: path.to_owned(),
            reason,
        };
        check_shared_object(path).map_err(fail)?;
        let canonical = path
            .canonicalize()
            .map_err(|e| fail(format!("cannot resolve the path: {e}")))?;

        let mut loaded = LOADED
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        if let Some(runtime) = loaded.as_ref() {
            if runtime.library == canonical {
                return Ok(runtime.clone());
            }
            return Err(fail(format!(
                "this process already loaded ONNX Runtime from {}; only one library can be loaded per process",
                runtime.library.display()
            )));
        }

        let built = catch_unwind(AssertUnwindSafe(|| {
            let builder = ort::init_from(&canonical).map_err(|e| e.to_string())?;
            builder
                .with_name("causeway")
                .build()
                .map_err(|e| e.to_string())
        }));
        let env = match built {
            Ok(Ok(env)) => env,
            Ok(Err(reason)) => {
                return Err(fail(format!(
                    "not a usable ONNX Runtime {ORT_VERSION} library: {reason}"
                )));
            }
            Err(panic) => {
                return Err(fail(format!(
                    "ONNX Runtime panicked while loading: {}",
                    panic_message(&panic)
                )));
            }
        };
        let runtime = Runtime {
            env,
            library: canonical,
        };
        *loaded = Some(runtime.clone());
        Ok(runtime)
    }

    pub fn environment(&self) -> &Environment {
        &self.env
    }

    /// The library file this runtime was loaded from (canonical path).
    pub fn library(&self) -> &Path {
        &self.library
    }
}

/// Where the library is: `$ORT_DYLIB_PATH` if set, else the first existing of
/// `$CAUSEWAY_HOME/onnxruntime/…` (default `.causeway`, relative to the working directory) and
/// the same under this source tree's root. An explicit `ORT_DYLIB_PATH` is returned even when
/// the file is missing, so that loading names the file the user asked for.
pub fn locate() -> Result<PathBuf> {
    if let Some(path) = std::env::var_os(ORT_DYLIB_ENV).filter(|p| !p.is_empty()) {
        return Ok(PathBuf::from(path));
    }
    let candidates = default_candidates();
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .ok_or_else(|| EngineError::Runtime {
            path: candidates.first().cloned().unwrap_or_default(),
            reason: format!(
                "not found (looked in {}); {INSTALL_HINT}",
                candidates
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })
}

/// [`paths::onnxruntime_dylib`]'s place, then the same under this source tree's root (so tests
/// and `cargo run` from a crate directory find the checkout's install).
fn default_candidates() -> Vec<PathBuf> {
    let source_root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(".causeway");
    let mut candidates = vec![paths::causeway_home().join(paths::ONNXRUNTIME_UNDER_HOME)];
    let in_tree = source_root.join(paths::ONNXRUNTIME_UNDER_HOME);
    if !candidates.contains(&in_tree) {
        candidates.push(in_tree);
    }
    candidates
}

/// Reads the ELF header by hand: four fields at fixed offsets are not worth a parser crate,
/// and it turns "dlopen: invalid ELF header" (or worse) into a reason a user understands.
fn check_shared_object(path: &Path) -> std::result::Result<(), String> {
    let mut file = std::fs::File::open(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => format!("file does not exist; {INSTALL_HINT}"),
        _ => format!("cannot open: {e}"),
    })?;
    if !file.metadata().map(|m| m.is_file()).unwrap_or(false) {
        return Err("not a regular file".into());
    }
    let mut header = [0u8; 20];
    file.read_exact(&mut header)
        .map_err(|_| "too short to be a shared library".to_string())?;
    if &header[..4] != b"\x7fELF" {
        return Err("not a shared library (no ELF header)".into());
    }
    let e_type = match header[5] {
        1 => u16::from_le_bytes([header[16], header[17]]),
        2 => u16::from_be_bytes([header[16], header[17]]),
        _ => return Err("not a shared library (bad ELF data encoding)".into()),
    };
    const ET_DYN: u16 = 3;
    if e_type != ET_DYN {
        return Err(format!(
            "an ELF file but not a shared library (e_type {e_type})"
        ));
    }
    Ok(())
}

pub(crate) fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
        .unwrap_or_else(|| "unknown panic".into())
}
