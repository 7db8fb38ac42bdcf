//! Shared helpers for the simulator's integration tests.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use causeway_sim::SimConfig;

/// The test configuration: the default (at smaller sizes distant pedestrians fall under the
/// 4 px presence limit and some scenarios can no longer show their cause).
pub fn small_config() -> SimConfig {
    SimConfig::default()
}

/// Every file under `root`, relative path → bytes, in sorted order.
pub fn all_files(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("readable output directory") {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(root).expect("under root").to_path_buf();
                out.insert(rel, std::fs::read(&path).expect("readable file"));
            }
        }
    }
    out
}
