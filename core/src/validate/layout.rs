//! The directory layout: the splits and `clips/` must name the same set of clips, one to one,
//! so that a consumer walking either sees the same data set.

use std::collections::HashSet;
use std::path::Path;

use crate::dataset::DatasetManifest;
use crate::ids::ClipId;
use crate::io::{CLIPS_DIR, MANIFEST_FILE};

use super::Problem;

/// Appends layout problems; returns the listed clips whose directory exists, each once.
pub(super) fn check(
    root: &Path,
    manifest: &DatasetManifest,
    problems: &mut Vec<Problem>,
) -> Vec<ClipId> {
    let clips_dir = root.join(CLIPS_DIR);
    let listed: Vec<(String, &ClipId)> = [
        ("train", &manifest.splits.train),
        ("val", &manifest.splits.val),
        ("test", &manifest.splits.test),
    ]
    .into_iter()
    .flat_map(|(split, ids)| {
        ids.iter()
            .enumerate()
            .map(move |(i, id)| (format!("splits.{split}[{i}]"), id))
    })
    .collect();

    let entries = match std::fs::read_dir(&clips_dir) {
        Ok(entries) => entries,
        Err(err) => {
            let reason = if err.kind() == std::io::ErrorKind::NotFound {
                format!(
                    "directory is missing; dataset.json lists {} clips",
                    listed.len()
                )
            } else {
                format!("cannot read directory: {err}")
            };
            problems.push(Problem {
                file: CLIPS_DIR.into(),
                field: String::new(),
                reason,
            });
            return Vec::new();
        }
    };

    let listed_names: HashSet<&str> = listed.iter().map(|(_, id)| id.as_str()).collect();
    let mut stray = Vec::new();
    for entry in entries {
        let entry = match entry {
            Ok(entry) => entry,
            Err(err) => {
                problems.push(Problem {
                    file: CLIPS_DIR.into(),
                    field: String::new(),
                    reason: format!("cannot read directory: {err}"),
                });
                continue;
            }
        };
        let name = entry.file_name().to_string_lossy().into_owned();
        // Hidden files (.DS_Store, editors' locks) are not part of the layout.
        if name.starts_with('.') {
            continue;
        }
        // Follows symbolic links: a linked clip directory is a clip directory.
        let is_dir = entry.path().is_dir();
        let reason = if !is_dir {
            Some("is not a directory; clips/ holds only clip directories".to_owned())
        } else if let Err(err) = ClipId::parse(name.as_str()) {
            Some(format!("is not a valid clip directory name: {err}"))
        } else if !listed_names.contains(name.as_str()) {
            Some("is not listed in any split of dataset.json".to_owned())
        } else {
            None
        };
        if let Some(reason) = reason {
            stray.push(Problem {
                file: Path::new(CLIPS_DIR).join(&name),
                field: String::new(),
                reason,
            });
        }
    }
    // read_dir's order is the file system's; sort so reports are reproducible.
    stray.sort_by(|a, b| a.file.cmp(&b.file));

    let mut present = Vec::new();
    let mut seen = HashSet::new();
    for (field, id) in listed {
        if !seen.insert(id.as_str()) {
            continue; // reported by the manifest checks
        }
        if clips_dir.join(id.as_str()).is_dir() {
            present.push(id.clone());
        } else {
            problems.push(Problem {
                file: MANIFEST_FILE.into(),
                field,
                reason: format!("clip {:?} has no directory {CLIPS_DIR}/{id}", id.as_str()),
            });
        }
    }
    problems.extend(stray);
    present
}
