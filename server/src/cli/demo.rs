//! `causeway demo`: the whole chain on the embedded default — what `scripts/demo` runs.
//!
//! simulate (once: the default benchmark is deterministic, so an existing complete copy is
//! reused) → import (a no-op when already imported) → infer on the test split with the shipped
//! reference model and the shipped attention baselines (cached results are never recomputed) →
//! evaluate, printing the table and writing it as markdown → serve the explorer (unless
//! `--no-serve`). Each step is the very subcommand a user would run by hand, called with the
//! arguments spelled out here.
//!
//! **The train and val splits' frames are removed after the table** (unless `--keep-frames`):
//! they are 85 % of the benchmark's frame bytes, and once the table is made nothing the demo
//! shows reads them — inference and the table are the test split's, and the ego-motion rule,
//! the only reader of train frames, keeps its per-frame motion in the database. Only what can be made again is
//! removed: the default benchmark is deterministic, so [`restore_frames`] re-renders the
//! very bytes (for `--keep-frames`, or when the database that held the motion is gone).
//! A marker file in the data set ([`FRAMES_REMOVED`]) says so to anyone looking there, and
//! while it is present the import step (whose validator would miss the frames) is skipped for a
//! data set already in the database.
//!
//! Each step announces itself (`demo: [2/5] import …`) and says how long it took, so a first run
//! (issue 26: ≤ 10 minutes on two cores) shows where its time goes; the long ones draw their own
//! progress bars on a terminal (simulate, import and infer, from their subcommands).

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use causeway_core::{Operator, Split};

use crate::db::{self, Db};
use crate::paths;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The database [default: $CAUSEWAY_HOME/causeway.db].
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Where the default benchmark is simulated [default: $CAUSEWAY_HOME/default-dataset-v3].
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// Clips in the default benchmark.
    #[arg(long, default_value_t = DEFAULT_CLIPS)]
    pub clips: usize,
    /// Seed of the default benchmark.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Removal operators to run and compare (repeatable).
    #[arg(long = "operator", default_values_t = [Operator::ConvMask])]
    pub operators: Vec<Operator>,
    /// Where the markdown table is written [default: $CAUSEWAY_HOME/results.md].
    #[arg(long)]
    pub markdown: Option<PathBuf>,
    /// Also write a preview contact sheet per clip when simulating (the explorer shows the
    /// clips, so they are off by default).
    #[arg(long)]
    pub preview: bool,
    /// Print the table and stop, without serving the explorer (for scripts and CI).
    #[arg(long)]
    pub no_serve: bool,
    /// Where the explorer listens.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub bind: std::net::SocketAddr,
    /// Keep the train and val splits' frames on disk (~285 of the default benchmark's ~340 MB
    /// of frames); by default they are removed once the table is made. Restores them if an
    /// earlier run removed them.
    #[arg(long)]
    pub keep_frames: bool,
}

/// The splits whose frames the demo removes: every split but the test split it infers on.
pub const SPLITS_WITHOUT_FRAMES: [Split; 2] = [Split::Train, Split::Val];

/// The clip ids of [`SPLITS_WITHOUT_FRAMES`].
fn unshown_clips(manifest: &causeway_core::DatasetManifest) -> Vec<causeway_core::ClipId> {
    manifest
        .splits
        .train
        .iter()
        .chain(&manifest.splits.val)
        .cloned()
        .collect()
}

/// The file a data set gets when the demo removed its train and val splits' frames: what was
/// removed, why, and how to get it back.
pub const FRAMES_REMOVED: &str = crate::paths::FRAMES_REMOVED;

/// The benchmark the demo's reference model was trained on (`models/README.md`): benchmark v3
/// (issue 24), the scenes where a box's place does not give the cause away, seed 7, 700 clips.
pub const DEFAULT_CLIPS: usize = 700;
pub const DEFAULT_SEED: u64 = 7;

/// The default benchmark's simulator config: today's defaults, drawn as benchmark v3.
pub fn benchmark_config() -> causeway_sim::SimConfig {
    causeway_sim::SimConfig {
        generation: causeway_sim::Generation::V3,
        ..causeway_sim::SimConfig::default()
    }
}

/// The models trained on the default benchmark, with the operators the demo runs them under:
/// the reference (`causeway-synth-v3`, the operators asked for) and the box-only learned model
/// a sceptic tries first (`causeway-synth-v3-boxes`, list removal). Both read
/// `models/` beside the shipped v2 reference. The v2 models were trained on benchmark v2, whose
/// box geometry gives the cause away; scoring them here would mix a distribution shift into
/// every comparison, so the demo leaves them to `causeway infer --model`.
pub fn benchmark_models(operators: &[Operator]) -> Vec<(PathBuf, Vec<Operator>)> {
    let beside = paths::default_model();
    vec![
        (
            beside.with_file_name(BENCHMARK_REFERENCE),
            operators.to_vec(),
        ),
        (
            beside.with_file_name(BENCHMARK_BOXES),
            vec![Operator::ConvMask],
        ),
    ]
}

/// The default benchmark's reference model, in `models/`.
pub const BENCHMARK_REFERENCE: &str = "causeway-synth-v3.onnx";
/// The box-only learned model trained on the default benchmark, in `models/`.
pub const BENCHMARK_BOXES: &str = "causeway-synth-v3-boxes.onnx";

/// The demo's steps, in order, for the `[k/n]` headers.
const STEPS: usize = 5;

/// Announces step `number` of [`STEPS`]; the returned clock says how long it took.
fn step(number: usize, what: &str) -> Step {
    eprintln!("demo: [{number}/{STEPS}] {what}");
    Step {
        number,
        started: std::time::Instant::now(),
    }
}

struct Step {
    number: usize,
    started: std::time::Instant,
}

impl Step {
    fn done(self) {
        eprintln!(
            "demo: [{}/{STEPS}] done in {:.1} s",
            self.number,
            self.started.elapsed().as_secs_f64()
        );
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let dataset = args.dataset.unwrap_or_else(paths::default_dataset_dir);
    let db = Some(args.db.unwrap_or_else(paths::default_db));

    let simulate = step(1, "simulate the default benchmark");
    let mut skip_import = false;
    if causeway_core::io::manifest_path(&dataset).is_file() {
        eprintln!(
            "demo: reusing the simulated benchmark in {}",
            dataset.display()
        );
        if dataset.join(FRAMES_REMOVED).is_file() {
            let db_path = db.clone().unwrap_or_else(paths::default_db);
            if args.keep_frames || !already_imported(&dataset, &db_path)? {
                let why = if args.keep_frames {
                    "--keep-frames"
                } else {
                    "the database does not hold it, and validating it needs every frame"
                };
                eprintln!(
                    "demo: an earlier run removed the train and val splits' frames; rendering them again ({why})"
                );
                restore_frames(&dataset)?;
            } else {
                eprintln!(
                    "demo: its train and val splits' frames were removed after the first run ({FRAMES_REMOVED}); it is already imported"
                );
                skip_import = true;
            }
        }
        // Not regenerated automatically: the database may hold reviewers' labels on these
        // clips, and re-importing changed clips would replace them. Say so instead.
        if let Some(reason) = stale_benchmark(&dataset, args.clips, args.seed) {
            eprintln!(
                "demo: warning: {} is not today's default benchmark ({reason}); its numbers are not \
                 comparable with the docs. Move it away (and export any labels first) to simulate it afresh.",
                dataset.display()
            );
        }
    } else {
        eprintln!(
            "demo: simulating the default benchmark ({} clips, seed {}) into {}",
            args.clips,
            args.seed,
            dataset.display()
        );
        // A half-written directory from an interrupted run has no dataset.json (it is written
        // last); start it afresh.
        if dataset.exists() {
            std::fs::remove_dir_all(&dataset)
                .with_context(|| format!("remove incomplete {}", dataset.display()))?;
        }
        super::simulate::run(super::simulate::Args {
            out: Some(dataset.clone()),
            clips: args.clips,
            seed: args.seed,
            config: None,
            preview: args.preview,
            detections: false,
            print_config: false,
            bench: false,
            generator: Some(causeway_sim::Generation::V3),
            test_only: false,
            name: None,
        })?;
    }
    simulate.done();

    let import = step(
        2,
        "import it into the database (validates every clip and frame first)",
    );
    if skip_import {
        eprintln!("demo: nothing to import");
    } else {
        super::import::run(super::import::Args {
            dir: dataset.clone(),
            db: db.clone(),
            replace: false,
        })?;
    }
    import.done();

    let runs = benchmark_models(&args.operators);
    let models: Vec<PathBuf> = runs.iter().map(|(path, _)| path.clone()).collect();
    let passes: usize = runs.iter().map(|(_, operators)| operators.len()).sum();
    let infer = step(
        3,
        &format!(
            "infer on the test split: {passes} model × operator runs (stored results are reused)"
        ),
    );
    let mut run_number = 0;
    for (model, operators) in &runs {
        for &operator in operators {
            run_number += 1;
            eprintln!(
                "demo:       run {run_number}/{passes}: {} ({})",
                model.display(),
                operator.as_str()
            );
            super::infer::run(super::infer::Args {
                db: db.clone(),
                model: Some(model.clone()),
                operator,
                clips: Vec::new(),
                split: Some(Split::Test),
                threshold: causeway_core::metrics::DEFAULT_THRESHOLD,
            })?;
        }
    }
    infer.done();

    let evaluate = step(
        4,
        "evaluate every method × scenario (the first time, the ego-motion rule reads the frames)",
    );
    let markdown = args
        .markdown
        .unwrap_or_else(|| paths::causeway_home().join("results.md"));
    super::evaluate::run(super::evaluate::Args {
        db: db.clone(),
        datasets: Vec::new(),
        model: None,
        operators: Vec::new(),
        split: Split::Test,
        threshold: causeway_core::metrics::DEFAULT_THRESHOLD,
        window: None,
        fit_on: None,
        json: false,
        markdown: Some(markdown.clone()),
    })
    .with_context(|| {
        if dataset.join(FRAMES_REMOVED).is_file() {
            format!(
                "the table needs frames an earlier run removed ({}); `scripts/demo --keep-frames` renders them again",
                dataset.join(FRAMES_REMOVED).display()
            )
        } else {
            "cannot make the table".to_owned()
        }
    })?;
    eprintln!("demo: table written to {}", markdown.display());
    evaluate.done();
    // Every run (it is idempotent): a data set whose frames were removed by an older demo that
    // kept other splits loses those too.
    if !args.keep_frames {
        let db_path = db.clone().unwrap_or_else(paths::default_db);
        match remove_unshown_frames(&dataset, &db_path, args.clips, args.seed)? {
            Removal::Removed { frames: 0, .. } => {}
            Removal::Removed { frames, bytes } => eprintln!(
                "demo: removed the train and val splits' {frames} frames ({:.0} MB): nothing shown \
                 reads them (the ego-motion rule's motion is stored); --keep-frames keeps them",
                bytes as f64 / 1e6
            ),
            Removal::Kept(reason) => {
                eprintln!("demo: kept the train and val splits' frames: {reason}")
            }
        }
    }
    if args.no_serve {
        return Ok(());
    }
    step(5, "serve the explorer (Ctrl-C stops it)");
    super::serve::run(super::serve::Args {
        db,
        bind: args.bind,
        static_dir: None,
        models,
        queue: 8,
        threshold: causeway_core::metrics::DEFAULT_THRESHOLD,
        max_upload_bytes: None,
        limits: super::serve::Limits::default(),
        transport: super::serve::Transport::default(),
    })
}

/// Whether the database at `db_path` holds the data set in `dir` (its name, imported from this
/// very directory). Manifests are not compared: one parsed back from the database need not
/// equal the file's to the last bit of a float, and the demo never rewrites its own data set.
fn already_imported(dir: &Path, db_path: &Path) -> anyhow::Result<bool> {
    if !db_path.is_file() {
        return Ok(false);
    }
    let manifest = causeway_core::io::read_manifest(dir)?;
    let root = dir
        .canonicalize()
        .with_context(|| format!("cannot resolve {}", dir.display()))?;
    let found = db::block_on(async {
        let db = Db::open(db_path).await?;
        let found = db::datasets::find(db.pool(), &manifest.name).await;
        db.close().await;
        found
    })??;
    Ok(found.is_some_and(|row| row.root == root))
}

/// What [`remove_unshown_frames`] did.
#[derive(Debug, PartialEq, Eq)]
pub enum Removal {
    Removed {
        frames: usize,
        bytes: u64,
    },
    /// Nothing was removed, for this reason.
    Kept(String),
}

/// Removes the frames of [`SPLITS_WITHOUT_FRAMES`] of the default benchmark in `dir` and leaves
/// [`FRAMES_REMOVED`] there — only when they can be rendered again (it is today's default
/// benchmark of `clips` clips and `seed`) and the database at `db_path` holds the motion of
/// every clip the ego-motion rule is fitted on (so no later table reads them).
pub fn remove_unshown_frames(
    dir: &Path,
    db_path: &Path,
    clips: usize,
    seed: u64,
) -> anyhow::Result<Removal> {
    if let Some(reason) = stale_benchmark(dir, clips, seed) {
        return Ok(Removal::Kept(format!(
            "they could not be rendered again ({reason})"
        )));
    }
    let manifest = causeway_core::io::read_manifest(dir)?;
    let train: Vec<causeway_core::Clip> = manifest
        .splits
        .train
        .iter()
        .map(|id| causeway_core::io::read_clip(dir, id))
        .collect::<Result<_, _>>()?;
    let sample = crate::baselines::ego_motion::fit_sample(&train);
    let stored = db::block_on(async {
        let db = Db::open(db_path).await?;
        let row = db::datasets::find(db.pool(), &manifest.name).await;
        let profiles = match &row {
            Ok(Some(row)) => {
                db::motion::profiles(
                    db.pool(),
                    &row.content_hash,
                    &crate::baselines::ego_motion::algorithm(),
                )
                .await
            }
            Ok(None) => Ok(Default::default()),
            Err(_) => Ok(Default::default()),
        };
        db.close().await;
        row.and(profiles)
    })??;
    if let Some(clip) = sample.iter().find(|clip| {
        stored
            .get(&clip.id)
            .is_none_or(|profile| profile.len() != clip.frames.len())
    }) {
        return Ok(Removal::Kept(format!(
            "the database holds no ego-motion profile of train clip {}",
            clip.id
        )));
    }
    // The marker first: an interrupted removal still says that frames may be missing.
    std::fs::write(
        dir.join(FRAMES_REMOVED),
        format!(
            "`causeway demo` removed the frames of this data set's train and val splits ({} and {} \
             clips) to keep the first run small: nothing it shows reads them, and the ego-motion\n\
             rule's motion of its fit sample is stored in the database. The explorer shows these \
             clips without pictures. `scripts/demo --keep-frames` renders them again, byte for\n\
             byte (the benchmark is deterministic), and keeps them.\n",
            manifest.splits.train.len(),
            manifest.splits.val.len()
        ),
    )
    .with_context(|| format!("cannot write {}", dir.join(FRAMES_REMOVED).display()))?;
    let mut unshown: Vec<causeway_core::Clip> = train;
    for id in &manifest.splits.val {
        unshown.push(causeway_core::io::read_clip(dir, id)?);
    }
    let (mut frames, mut bytes) = (0, 0);
    for clip in &unshown {
        let clip_dir = causeway_core::io::clip_dir(dir, &clip.id);
        for frame in &clip.frames {
            let path = clip_dir.join(&frame.image);
            match std::fs::metadata(&path) {
                Ok(meta) => {
                    std::fs::remove_file(&path)
                        .with_context(|| format!("cannot remove {}", path.display()))?;
                    frames += 1;
                    bytes += meta.len();
                }
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
            }
        }
    }
    Ok(Removal::Removed { frames, bytes })
}

/// Renders the frames of [`SPLITS_WITHOUT_FRAMES`] of the default benchmark in `dir` again (every clip is a
/// function of seed, config and index, so these are the bytes first written), then removes
/// [`FRAMES_REMOVED`]. A clip whose regenerated `clip.json` is not the one on disk is an
/// error: the data set is then not the benchmark it claims to be.
pub fn restore_frames(dir: &Path) -> anyhow::Result<()> {
    use rayon::prelude::*;
    let manifest = causeway_core::io::read_manifest(dir)?;
    let generator = manifest.generator.as_ref().context(
        "the data set was not made by the simulator, so its frames cannot be rendered again",
    )?;
    let config = benchmark_config();
    anyhow::ensure!(
        generator.config == config.to_json(),
        "{} was simulated with another config than the default benchmark's, so its frames cannot be rendered again; simulate it afresh",
        dir.display()
    );
    let clips = manifest.splits.all().count();
    let scenarios = causeway_sim::dataset::assign_scenarios(clips, generator.seed, &config);
    let ids = unshown_clips(&manifest);
    let bar = indicatif::ProgressBar::new(ids.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "render frames again [{bar:30}] {pos}/{len} clips, {elapsed} ({eta} left)",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let restored: anyhow::Result<()> = ids.par_iter().try_for_each(|id| {
        let index: usize = id
            .as_str()
            .strip_prefix("clip-")
            .and_then(|n| n.parse().ok())
            .filter(|&i: &usize| i < clips)
            .with_context(|| format!("{id} is not a simulator's clip id"))?;
        let output = causeway_sim::clip::generate_clip(
            &config,
            generator.seed,
            index,
            scenarios[index],
            causeway_sim::clip::ClipOptions {
                detections: false,
                preview: false,
            },
        )?;
        // Compared as the bytes `causeway_core::io::write_clip` writes, not as parsed values:
        // exact, whatever JSON does to a float's last digit.
        let path = causeway_core::io::clip_path(dir, id);
        let on_disk =
            std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        let mut rendered = serde_json::to_vec_pretty(&output.clip)?;
        rendered.push(b'\n');
        anyhow::ensure!(
            rendered == on_disk,
            "clip {id} renders differently today than the {} on disk; simulate the data set afresh",
            causeway_core::io::CLIP_FILE
        );
        let clip_dir = causeway_core::io::clip_dir(dir, id);
        for (frame, jpeg) in output.clip.frames.iter().zip(&output.jpegs) {
            let path = clip_dir.join(&frame.image);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent)
                    .with_context(|| format!("cannot create {}", parent.display()))?;
            }
            std::fs::write(&path, jpeg)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        bar.inc(1);
        Ok(())
    });
    bar.finish_and_clear();
    restored?;
    std::fs::remove_file(dir.join(FRAMES_REMOVED))
        .with_context(|| format!("cannot remove {}", dir.join(FRAMES_REMOVED).display()))?;
    Ok(())
}

/// Why the data set in `dir` is not what `causeway simulate --generator v3 --clips CLIPS --seed
/// SEED` with the default config would write today, or `None` when it is (or cannot be read:
/// import reports that).
fn stale_benchmark(dir: &std::path::Path, clips: usize, seed: u64) -> Option<String> {
    let manifest = causeway_core::io::read_manifest(dir).ok()?;
    let Some(generator) = &manifest.generator else {
        return Some("it was not made by the simulator".into());
    };
    let config = benchmark_config();
    let version = causeway_sim::dataset::generator_version_of(config.generation);
    let made = manifest.splits.all().count();
    if generator.name != "causeway-sim" || generator.version != version {
        Some(format!(
            "made by {} {}, today's simulator is causeway-sim {version}",
            generator.name, generator.version
        ))
    } else if generator.seed != seed || made != clips {
        Some(format!(
            "{made} clips of seed {}, the default is {clips} of seed {seed}",
            generator.seed
        ))
    } else if generator.config != config.to_json() {
        Some("its simulator config differs from the default benchmark's".into())
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use causeway_core::Scenario;
    use causeway_sim::SimConfig;

    /// Every train and val frame's bytes, by path.
    fn unshown_frames(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
        let manifest = causeway_core::io::read_manifest(dir).expect("manifest");
        let mut frames = Vec::new();
        for id in &unshown_clips(&manifest) {
            let clip = causeway_core::io::read_clip(dir, id).expect("clip");
            for frame in &clip.frames {
                let path = causeway_core::io::clip_dir(dir, id).join(&frame.image);
                let bytes = std::fs::read(&path).unwrap_or_default();
                frames.push((path, bytes));
            }
        }
        frames
    }

    fn manifest_of(dir: &Path) -> causeway_core::DatasetManifest {
        causeway_core::io::read_manifest(dir).expect("manifest")
    }

    #[test]
    fn unshown_frames_are_removed_only_once_their_motion_is_stored_and_come_back_byte_for_byte() {
        // The fewest clips of the default benchmark with a test split (three congestion clips).
        const CLIPS: usize = 14;
        let home = tempfile::tempdir().expect("tempdir");
        let dir = home.path().join("bench");
        let db_path = home.path().join("causeway.db");
        causeway_sim::generate(
            &dir,
            CLIPS,
            DEFAULT_SEED,
            &benchmark_config(),
            causeway_sim::GenerateOptions::default(),
        )
        .expect("simulate");
        let before = unshown_frames(&dir);
        assert!(
            !before.is_empty() && !manifest_of(&dir).splits.val.is_empty(),
            "the test needs a train and a val split"
        );
        let manifest = causeway_core::io::read_manifest(&dir).expect("manifest");
        let test_clip = &manifest.splits.test[0];
        let test_frame = causeway_core::io::clip_dir(&dir, test_clip).join("frames");

        db::block_on(async {
            let db = Db::open(&db_path).await.expect("open db");
            crate::db::import::import_dataset(&db, &dir, false)
                .await
                .expect("import");
            db.close().await;
        })
        .expect("runtime");
        // Imported, but no motion stored yet: nothing may go.
        let kept = remove_unshown_frames(&dir, &db_path, CLIPS, DEFAULT_SEED).expect("remove");
        let Removal::Kept(reason) = kept else {
            panic!("removed frames whose motion is not stored: {kept:?}")
        };
        assert!(reason.contains("ego-motion profile"), "{reason}");
        // Not the benchmark it claims to be: it could not be rendered again.
        let kept = remove_unshown_frames(&dir, &db_path, CLIPS + 1, DEFAULT_SEED).expect("remove");
        assert!(
            matches!(kept, Removal::Kept(ref r) if r.contains("rendered again")),
            "{kept:?}"
        );
        assert_eq!(unshown_frames(&dir), before);

        // Store the motion as the evaluation does, then remove.
        db::block_on(async {
            let db = Db::open(&db_path).await.expect("open db");
            let row = db::datasets::find(db.pool(), &manifest.name)
                .await
                .expect("find")
                .expect("imported");
            let train: Vec<causeway_core::Clip> = manifest
                .splits
                .train
                .iter()
                .map(|id| causeway_core::io::read_clip(&dir, id).expect("clip"))
                .collect();
            let computed: Vec<_> = train
                .iter()
                .map(|clip| {
                    let profile =
                        crate::baselines::ego_motion::motion_profile(&dir, clip).expect("motion");
                    (clip.id.clone(), profile)
                })
                .collect();
            db::motion::store(
                db.pool(),
                &row.content_hash,
                &crate::baselines::ego_motion::algorithm(),
                &computed,
            )
            .await
            .expect("store");
            db.close().await;
        })
        .expect("runtime");
        assert!(already_imported(&dir, &db_path).expect("look up"));
        let removed = remove_unshown_frames(&dir, &db_path, CLIPS, DEFAULT_SEED).expect("remove");
        let bytes: u64 = before.iter().map(|(_, b)| b.len() as u64).sum();
        assert_eq!(
            removed,
            Removal::Removed {
                frames: before.len(),
                bytes
            }
        );
        assert!(before.iter().all(|(path, _)| !path.exists()));
        assert!(dir.join(FRAMES_REMOVED).is_file());
        assert!(
            std::fs::read_dir(&test_frame).expect("test frames").count() > 0,
            "the test split's frames stay"
        );

        restore_frames(&dir).expect("restore");
        assert_eq!(unshown_frames(&dir), before, "restored frames differ");
        assert!(!dir.join(FRAMES_REMOVED).exists());
        // Whole again: it validates, image headers included.
        assert!(crate::cli::validate::validate(&dir, true).is_ok());
    }

    fn write(dir: &std::path::Path, seed: u64, config: &SimConfig, clips: usize) {
        let scenarios = vec![Scenario::Go; clips];
        let manifest = causeway_sim::dataset::manifest(seed, config, &scenarios);
        causeway_core::io::write_manifest(dir, &manifest).expect("write manifest");
    }

    #[test]
    fn the_default_benchmark_is_not_reported_stale_and_any_other_is_with_the_reason() {
        let dir = tempfile::tempdir().expect("tempdir");
        write(dir.path(), 7, &benchmark_config(), 10);
        assert_eq!(stale_benchmark(dir.path(), 10, 7), None);

        let reason = stale_benchmark(dir.path(), 700, 7).expect("fewer clips is stale");
        assert!(reason.contains("10 clips of seed 7"), "{reason}");
        assert!(stale_benchmark(dir.path(), 10, 8).is_some());

        let mut config = benchmark_config();
        config.clip.fps += 1.0;
        write(dir.path(), 7, &config, 10);
        let reason = stale_benchmark(dir.path(), 10, 7).expect("another config is stale");
        assert!(reason.contains("config"), "{reason}");

        // A default data set made before the default became benchmark v3 (issue 24) is kept,
        // with its labels, and said to be another benchmark.
        write(dir.path(), 7, &SimConfig::default(), 10);
        let reason = stale_benchmark(dir.path(), 10, 7).expect("benchmark v2 is stale");
        assert!(
            reason.contains("0.1.0+v2") && reason.contains("0.1.0+v3"),
            "{reason}"
        );
    }

    /// The demo scores the models trained on its benchmark, and both are shipped.
    #[test]
    fn the_demo_runs_the_models_trained_on_the_default_benchmark() {
        let runs = benchmark_models(&[Operator::ConvMask, Operator::RgbMask]);
        let names: Vec<String> = runs
            .iter()
            .map(|(path, _)| {
                path.file_name()
                    .expect("a file name")
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        assert_eq!(names, [BENCHMARK_REFERENCE, BENCHMARK_BOXES]);
        assert_eq!(runs[0].1, [Operator::ConvMask, Operator::RgbMask]);
        assert_eq!(runs[1].1, [Operator::ConvMask]);
        for (path, _) in &runs {
            let card = crate::engine::card::card_path_for(path);
            let card: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&card).expect("a shipped card"))
                    .expect("card JSON");
            let trained_on = card["training_data"]["generator"].as_str().unwrap_or("");
            assert!(
                trained_on.starts_with("causeway-sim 0.1.0+v3")
                    && card["training_data"]["seed"] == DEFAULT_SEED
                    && card["training_data"]["clips"] == DEFAULT_CLIPS,
                "{} was not trained on the default benchmark: {}",
                path.display(),
                card["training_data"]
            );
        }
    }
}
