//! The dataset validator: reads a dataset directory and reports *every* problem it finds, each
//! naming the file (relative to the dataset root), the JSON path of the field and the reason,
//! e.g. `clips/clip-00003/clip.json: tracks[3].boxes[7].bbox: x2 (331.0) is outside the image
//! width 320`. `docs/dataset-format.md` lists what is checked.
//!
//! Why it is shaped so:
//! - [`crate::io`] only parses and stops at the first error; a person fixing a data set wants the
//!   whole list at once, so here a file that does not parse is one problem and every other file is
//!   still checked.
//! - It never panics on input: nothing derived from a file is unwrapped or indexed unchecked.
//! - The work is split into [`plan`] (the manifest and the directory layout), [`check_clip_dir`]
//!   (one clip, independent of all others) and [`Plan::finish`], so a caller with threads (the
//!   `causeway validate` command, with rayon) can check clips in parallel while this crate stays
//!   free of threads for wasm. [`validate_dataset`] runs the three in sequence.
//! - Core does not decode images (it must stay light and compile to wasm). Image *sizes* are
//!   checked through an [`ImageProbe`] the caller supplies; `causeway validate` passes one built
//!   on the `image` crate that reads only the header. Without a probe, images are checked for
//!   existence only.
//! - [`clip_problems`] checks a clip in memory, so the simulator can check what it is about to
//!   write with the same rules.

mod clip;
mod detections;
mod geometry;
mod json;
mod labels;
mod layout;
mod manifest;

use std::collections::BTreeSet;
use std::fmt;
use std::path::{Path, PathBuf};

use crate::dataset::{Clip, DatasetManifest};
use crate::ids::ClipId;
use crate::io::{CLIP_FILE, CLIPS_DIR, DETECTIONS_FILE};

/// One thing wrong with a data set.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// The file (or directory), relative to the dataset root, e.g. `clips/clip-00003/clip.json`.
    pub file: PathBuf,
    /// JSON path of the offending value, e.g. `tracks[3].boxes[7].bbox`; empty when the problem
    /// is about the file as a whole.
    pub field: String,
    /// Why it is wrong, in words, with the offending value.
    pub reason: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Always `/`, whatever the platform: these lines are compared across machines.
        let file = self
            .file
            .components()
            .map(|c| c.as_os_str().to_string_lossy())
            .collect::<Vec<_>>()
            .join("/");
        if self.field.is_empty() {
            write!(f, "{file}: {}", self.reason)
        } else {
            write!(f, "{file}: {}: {}", self.field, self.reason)
        }
    }
}

/// Everything the validator found.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Report {
    /// Every problem, dataset-level ones first, then clip by clip in split order.
    pub problems: Vec<Problem>,
    /// Clips whose `clip.json` parsed (and so were checked in depth).
    pub clips: usize,
    /// Frames in those clips.
    pub frames: usize,
}

impl Report {
    pub fn is_ok(&self) -> bool {
        self.problems.is_empty()
    }

    /// How many distinct files have at least one problem.
    pub fn files_with_problems(&self) -> usize {
        self.problems
            .iter()
            .map(|p| &p.file)
            .collect::<BTreeSet<_>>()
            .len()
    }

    /// `ok: 700 clips, 8400 frames` or `3 problems in 2 files`.
    pub fn summary(&self) -> String {
        if self.is_ok() {
            return format!("ok: {} clips, {} frames", self.clips, self.frames);
        }
        let n = self.problems.len();
        let m = self.files_with_problems();
        format!(
            "{n} problem{} in {m} file{}",
            if n == 1 { "" } else { "s" },
            if m == 1 { "" } else { "s" }
        )
    }
}

/// Reads an image file's pixel size (width, height) without decoding the pixels. `Err` says in
/// words why it could not (not an image, truncated header, …).
pub trait ImageProbe: Sync {
    fn dimensions(&self, path: &Path) -> Result<(u32, u32), String>;
}

/// Validates the data set at `root`, images checked for existence only.
pub fn validate_dataset(root: &Path) -> Report {
    validate_dataset_with(root, None)
}

/// Validates the data set at `root`; with a probe, every frame image's size is checked against
/// the manifest's `image`.
pub fn validate_dataset_with(root: &Path, probe: Option<&dyn ImageProbe>) -> Report {
    let plan = plan(root);
    let outcomes = match plan.manifest() {
        Some(manifest) => plan
            .clips()
            .iter()
            .map(|id| check_clip_dir(root, manifest, id, probe))
            .collect(),
        None => Vec::new(),
    };
    plan.finish(outcomes)
}

/// The dataset-level half of validation: the manifest and the directory layout, and the list of
/// clips that are then worth checking one by one.
#[derive(Debug)]
pub struct Plan {
    manifest: Option<DatasetManifest>,
    problems: Vec<Problem>,
    clips: Vec<ClipId>,
}

impl Plan {
    /// The parsed manifest; `None` when it could not be read, in which case no clip can be judged
    /// (their meaning depends on its fps and image size) and [`Plan::clips`] is empty.
    pub fn manifest(&self) -> Option<&DatasetManifest> {
        self.manifest.as_ref()
    }

    /// Clips listed in the splits whose directory exists, each once, in split order.
    pub fn clips(&self) -> &[ClipId] {
        &self.clips
    }

    /// Joins the dataset-level problems with the outcomes of [`check_clip_dir`].
    pub fn finish(self, outcomes: Vec<ClipOutcome>) -> Report {
        let mut report = Report {
            problems: self.problems,
            clips: 0,
            frames: 0,
        };
        for outcome in outcomes {
            if let Some(frames) = outcome.frames {
                report.clips += 1;
                report.frames += frames;
            }
            report.problems.extend(outcome.problems);
        }
        report
    }
}

/// What checking one clip directory found.
#[derive(Debug, Clone, Default)]
pub struct ClipOutcome {
    pub problems: Vec<Problem>,
    /// The clip's frame count, when its `clip.json` parsed.
    pub frames: Option<usize>,
}

/// Checks the manifest and the layout of `root`.
pub fn plan(root: &Path) -> Plan {
    let mut problems = Vec::new();
    let Some(manifest) = manifest::read_and_check(root, &mut problems) else {
        return Plan {
            manifest: None,
            problems,
            clips: Vec::new(),
        };
    };
    let clips = layout::check(root, &manifest, &mut problems);
    Plan {
        manifest: Some(manifest),
        problems,
        clips,
    }
}

/// Checks one clip directory: `clip.json`, its frame images and `detections.json` if present.
pub fn check_clip_dir(
    root: &Path,
    manifest: &DatasetManifest,
    id: &ClipId,
    probe: Option<&dyn ImageProbe>,
) -> ClipOutcome {
    let rel_dir = Path::new(CLIPS_DIR).join(id.as_str());
    let dir = root.join(&rel_dir);
    let clip_file = rel_dir.join(CLIP_FILE);
    let mut outcome = ClipOutcome::default();

    let clip = match json::read_file::<Clip>(&dir.join(CLIP_FILE)) {
        Ok(clip) => Some(clip),
        Err(finding) => {
            outcome.problems.push(finding.into_problem(&clip_file));
            None
        }
    };
    if let Some(clip) = &clip {
        let mut findings = Findings::default();
        if &clip.id != id {
            findings.add(
                "id",
                format!(
                    "is {:?} but the directory is {CLIPS_DIR}/{id}",
                    clip.id.as_str()
                ),
            );
        }
        clip::check(clip, manifest, &mut findings);
        clip::check_images(clip, manifest, &dir, probe, &mut findings);
        outcome.problems.extend(findings.into_problems(&clip_file));
        outcome.frames = Some(clip.frames.len());
    }

    let detections_path = dir.join(DETECTIONS_FILE);
    if detections_path.exists() {
        let file = rel_dir.join(DETECTIONS_FILE);
        match json::read_file(&detections_path) {
            Ok(dets) => {
                let mut findings = Findings::default();
                let frame_count = clip.as_ref().map(|c| c.frames.len());
                detections::check(&dets, manifest, frame_count, &mut findings);
                outcome.problems.extend(findings.into_problems(&file));
            }
            Err(finding) => outcome.problems.push(finding.into_problem(&file)),
        }
    }
    outcome
}

/// Checks a clip in memory (everything but its files on disk), e.g. before writing it. Problems
/// name `clips/<id>/clip.json`, where the clip would be written.
pub fn clip_problems(clip: &Clip, manifest: &DatasetManifest) -> Vec<Problem> {
    let mut findings = Findings::default();
    clip::check(clip, manifest, &mut findings);
    let file = Path::new(CLIPS_DIR).join(clip.id.as_str()).join(CLIP_FILE);
    findings.into_problems(&file)
}

/// A problem not yet tied to a file: the checks of one JSON document collect these.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Finding {
    pub field: String,
    pub reason: String,
}

impl Finding {
    pub(crate) fn into_problem(self, file: &Path) -> Problem {
        Problem {
            file: file.to_owned(),
            field: self.field,
            reason: self.reason,
        }
    }
}

#[derive(Debug, Default)]
pub(crate) struct Findings(Vec<Finding>);

impl Findings {
    pub(crate) fn add(&mut self, field: impl Into<String>, reason: impl Into<String>) {
        self.0.push(Finding {
            field: field.into(),
            reason: reason.into(),
        });
    }

    fn into_problems(self, file: &Path) -> Vec<Problem> {
        self.0.into_iter().map(|f| f.into_problem(file)).collect()
    }
}
