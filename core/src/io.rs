//! Reading and writing the dataset layout. The writer is what the simulator uses, so its
//! output is canonical: pretty JSON with a trailing newline, fields in declaration order, so
//! the same values give the same bytes. Readers here only parse; [`crate::validate`] is the
//! place that checks meaning and reports every problem.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::dataset::{Clip, DatasetManifest, Detections};
use crate::ids::ClipId;

pub const MANIFEST_FILE: &str = "dataset.json";
pub const CLIPS_DIR: &str = "clips";
pub const CLIP_FILE: &str = "clip.json";
pub const DETECTIONS_FILE: &str = "detections.json";
pub const FRAMES_DIR: &str = "frames";

/// Why a file of the layout could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{path}: cannot read: {source}")]
    Io { path: PathBuf, source: io::Error },
    #[error("{path}: invalid JSON for this format: {source}")]
    Json {
        path: PathBuf,
        source: serde_json::Error,
    },
}

pub fn manifest_path(root: &Path) -> PathBuf {
    root.join(MANIFEST_FILE)
}

pub fn clip_dir(root: &Path, id: &ClipId) -> PathBuf {
    root.join(CLIPS_DIR).join(id.as_str())
}

pub fn clip_path(root: &Path, id: &ClipId) -> PathBuf {
    clip_dir(root, id).join(CLIP_FILE)
}

/// The conventional relative image path of frame `index` (`frames/000007.jpg`).
pub fn frame_file_name(index: u32, extension: &str) -> String {
    format!("{FRAMES_DIR}/{index:06}.{extension}")
}

fn write_json(path: &Path, value: &impl Serialize) -> io::Result<()> {
    if let Some(parent) = path.parent() {
        fs::create_dir_all(parent)?;
    }
    let mut bytes = serde_json::to_vec_pretty(value).map_err(io::Error::other)?;
    bytes.push(b'\n');
    fs::write(path, bytes)
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ReadError> {
    let bytes = fs::read(path).map_err(|source| ReadError::Io {
        path: path.to_owned(),
        source,
    })?;
    serde_json::from_slice(&bytes).map_err(|source| ReadError::Json {
        path: path.to_owned(),
        source,
    })
}

pub fn write_manifest(root: &Path, manifest: &DatasetManifest) -> io::Result<()> {
    write_json(&manifest_path(root), manifest)
}

/// Writes `clips/<id>/clip.json` (frames are written by whoever renders them).
pub fn write_clip(root: &Path, clip: &Clip) -> io::Result<()> {
    write_json(&clip_path(root, &clip.id), clip)
}

pub fn write_detections(root: &Path, id: &ClipId, detections: &Detections) -> io::Result<()> {
    write_json(&clip_dir(root, id).join(DETECTIONS_FILE), detections)
}

pub fn read_manifest(root: &Path) -> Result<DatasetManifest, ReadError> {
    read_json(&manifest_path(root))
}

pub fn read_clip(root: &Path, id: &ClipId) -> Result<Clip, ReadError> {
    read_json(&clip_path(root, id))
}

pub fn read_detections(root: &Path, id: &ClipId) -> Result<Detections, ReadError> {
    read_json(&clip_dir(root, id).join(DETECTIONS_FILE))
}
