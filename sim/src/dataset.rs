//! Writing a whole data set in the `causeway_core::io` layout: scenario assignment, splits,
//! parallel clip generation, the manifest.
//!
//! Scenarios are dealt in shuffled blocks that each hold the configured mix, so clip `i`'s
//! scenario — and with its own RNG stream, the whole clip — is a function of (seed, config,
//! i): a small data set is a prefix of a large one. Splits are 70/15/15 within each scenario
//! (stratified), by the order of its clips (they depend on the clip count, clips do not). The
//! data set is reproducible byte for byte and clips can be generated in any order.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use causeway_core::{
    DatasetManifest, FORMAT_NAME, FORMAT_VERSION, Generator, ImageSize, Scenario, Splits,
};
use indicatif::{ProgressBar, ProgressStyle};
use rand::seq::SliceRandom;
use rayon::prelude::*;

use crate::camera::CameraModel;
use crate::clip::{self, ClipOptions};
use crate::config::SimConfig;

/// Options of [`generate`] besides seed, count and config.
#[derive(Debug, Clone, Default)]
pub struct GenerateOptions {
    /// The data set's name in its manifest; `None` gives [`dataset_name`]'s. A set drawn under
    /// another configuration needs its own name ([`dataset_name_under_config`]), or it would
    /// take the default set's and be refused beside it in one database.
    pub name: Option<String>,
    pub preview: bool,
    pub detections: bool,
    /// Show a progress bar on stderr (it hides itself when stderr is not a terminal).
    pub progress: bool,
    /// Put every clip in the `test` split: a set made only to be tested on, such as the sealed
    /// final test (`models/README.md`). Nothing trains on it, so holding clips back for train and
    /// val would only widen its intervals. The frames do not depend on it.
    pub test_only: bool,
}

/// What [`generate`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub clips: usize,
    pub frames: usize,
    pub stop_frames: usize,
    pub per_scenario: BTreeMap<Scenario, usize>,
    /// What the benchmark v2 goals count (issue 9, docs/scenarios.md).
    pub stops: StopStats,
    /// Proposals redrawn because their simulated labels disagreed with the intent.
    pub redraws: u32,
    pub seconds: f64,
}

/// How the labelled windows of a data set look: the shares the benchmark promises.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StopStats {
    /// Clips with a labelled window.
    pub stop_clips: usize,
    /// …in which the ego comes to a full stop (< 0.5 m/s) inside the window…
    pub full_stops: usize,
    /// …and of those, the ones in which it drives off again (> 1 m/s) before the clip ends.
    pub resumed: usize,
    /// Windows that end on the clip's last frame.
    pub end_on_last_frame: usize,
    /// Chain clips: the ego stops behind a lead that stops for the cause.
    pub chains: usize,
    pub cyclist_tracks: usize,
}

impl StopStats {
    /// The counts of one clip; `chain` says whether its simulation was a chain.
    pub fn of(clip: &causeway_core::Clip, chain: bool) -> Self {
        let cyclist_tracks = clip
            .tracks
            .iter()
            .filter(|t| t.category == causeway_core::Category::Cyclist)
            .count();
        let Some(w) = clip.labelled_window else {
            return Self {
                cyclist_tracks,
                ..Self::default()
            };
        };
        let speeds: Vec<f64> = clip
            .frames
            .iter()
            .map(|f| f.ego.map_or(0.0, |e| e.speed_mps))
            .collect();
        let (w0, w1) = (w.start as usize, (w.end as usize).min(speeds.len() - 1));
        let first_standstill = (w0..=w1).find(|&f| speeds[f] < 0.5);
        let resumed = first_standstill.is_some_and(|k| speeds[k..].iter().any(|v| *v > 1.0));
        Self {
            stop_clips: 1,
            full_stops: usize::from(first_standstill.is_some()),
            resumed: usize::from(resumed),
            end_on_last_frame: usize::from(w1 + 1 == speeds.len()),
            chains: usize::from(chain),
            cyclist_tracks,
        }
    }

    pub fn add(&mut self, other: Self) {
        self.stop_clips += other.stop_clips;
        self.full_stops += other.full_stops;
        self.resumed += other.resumed;
        self.end_on_last_frame += other.end_on_last_frame;
        self.chains += other.chains;
        self.cyclist_tracks += other.cyclist_tracks;
    }
}

impl std::fmt::Display for StopStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let pct = |n: usize| 100.0 * n as f64 / self.stop_clips.max(1) as f64;
        write!(
            f,
            "{} stop clips: {} ({:.1} %) with a full stop, {} of them resuming; {} ({:.1} %) \
             windows end on the last frame; {} chain clips; {} cyclist tracks",
            self.stop_clips,
            self.full_stops,
            pct(self.full_stops),
            self.resumed,
            self.end_on_last_frame,
            pct(self.end_on_last_frame),
            self.chains,
            self.cyclist_tracks
        )
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let per: Vec<String> = self
            .per_scenario
            .iter()
            .map(|(s, n)| format!("{}={n}", s.as_str()))
            .collect();
        write!(
            f,
            "{} clips ({}), {} frames ({} stop), {} redraws, {:.1} s",
            self.clips,
            per.join(" "),
            self.frames,
            self.stop_frames,
            self.redraws,
            self.seconds
        )?;
        write!(f, "\n{}", self.stops)
    }
}

/// The scenario of every clip index. Clips come in blocks of [`scenario_block_len`]: each
/// block holds every scenario in the configured proportion (largest remainder over the
/// block), shuffled with (seed, block index). Clip `i`'s scenario therefore depends on
/// (seed, config, i) only — never on the clip count — so a small data set is a prefix of a
/// large one, clip for clip.
pub fn assign_scenarios(clips: usize, seed: u64, config: &SimConfig) -> Vec<Scenario> {
    let weights: Vec<f64> = Scenario::SIMULATED
        .iter()
        .map(|s| config.scenario_mix.weight(*s))
        .collect();
    let block = scenario_block_len(&weights);
    let total: f64 = weights.iter().sum();
    let exact: Vec<f64> = weights.iter().map(|w| w / total * block as f64).collect();
    let mut counts: Vec<usize> = exact.iter().map(|e| (e + 1e-9).floor() as usize).collect();
    let mut order: Vec<usize> = (0..weights.len()).collect();
    // Largest remainder first; ties by scenario order (stable sort).
    order.sort_by(|&a, &b| (exact[b] - exact[b].floor()).total_cmp(&(exact[a] - exact[a].floor())));
    let mut left = block.saturating_sub(counts.iter().sum::<usize>());
    for &i in &order {
        if left == 0 {
            break;
        }
        if weights[i] > 0.0 {
            counts[i] += 1;
            left -= 1;
        }
    }
    let template: Vec<Scenario> = Scenario::SIMULATED
        .iter()
        .zip(&counts)
        .flat_map(|(s, &n)| std::iter::repeat_n(*s, n))
        .collect();
    let mut list = Vec::with_capacity(clips + block);
    let mut b = 0;
    while list.len() < clips {
        let mut this = template.clone();
        this.shuffle(&mut clip::clip_rng(seed, b, 2));
        list.extend(this);
        b += 1;
    }
    list.truncate(clips);
    list
}

/// The smallest block (≤ 60 clips) in which every scenario's share is a whole number of
/// clips; 60 when the weights have no such block.
pub fn scenario_block_len(weights: &[f64]) -> usize {
    let total: f64 = weights.iter().sum();
    (1..=60)
        .find(|&n| {
            weights.iter().all(|w| {
                let e = w / total * n as f64;
                (e - e.round()).abs() < 1e-6
            })
        })
        .unwrap_or(60)
}

/// 70/15/15 per scenario; with at least 3 clips of a scenario every split gets one.
pub fn split(scenarios: &[Scenario]) -> Splits {
    let mut splits = Splits::default();
    for s in Scenario::SIMULATED {
        let idx: Vec<usize> = (0..scenarios.len())
            .filter(|&i| scenarios[i] == s)
            .collect();
        let n = idx.len();
        let (n_val, n_test) = if n >= 3 {
            (
                ((n as f64) * 0.15).round().max(1.0) as usize,
                ((n as f64) * 0.15).round().max(1.0) as usize,
            )
        } else {
            (0, 0)
        };
        let n_train = n - n_val - n_test;
        for (j, &i) in idx.iter().enumerate() {
            let id = clip::clip_id(i);
            if j < n_train {
                splits.train.push(id);
            } else if j < n_train + n_val {
                splits.val.push(id);
            } else {
                splits.test.push(id);
            }
        }
    }
    splits.train.sort();
    splits.val.sort();
    splits.test.sort();
    splits
}

/// The benchmark generation of the default configuration: v2 is the perceptive planner with
/// reactive agents, real stops and scenarios that separate causal from collision risk (the
/// embedded default benchmark is made with it). v3 is chosen by `config.generation`.
pub const BENCHMARK: &str = "v2";

/// `generator.version` of `dataset.json` for the default configuration: the crate version and
/// the benchmark generation, e.g. `0.1.0+v2` (semver build metadata, so it still reads as the
/// crate version).
pub fn generator_version() -> String {
    generator_version_of(crate::config::Generation::default())
}

/// Revision of the v3 scenes, bumped whenever v3's draws change, so that two v3 data sets of
/// one seed that are not the same scenes never carry the same `generator.version`. Round 2
/// (issue 24: the corner cars no longer hide each other, the signaller turns only after the
/// clip, extra lit look-alikes) is `r2`; round 1 wrote a bare `+v3`.
pub const V3_REVISION: &str = "r2";

/// `generator.version` of a data set drawn by `generation`, e.g. `0.1.0+v2` or `0.1.0+v3.r2`.
pub fn generator_version_of(generation: crate::config::Generation) -> String {
    match generation {
        crate::config::Generation::V3 => format!(
            "{}+{}.{V3_REVISION}",
            env!("CARGO_PKG_VERSION"),
            generation.as_str()
        ),
        crate::config::Generation::V2 => {
            format!("{}+{}", env!("CARGO_PKG_VERSION"), generation.as_str())
        }
    }
}

/// The benchmark a data set's generator names, read back from the `"name version"` a card's
/// `training_data.generator` records ([`generator_version_of`] writes the version):
/// `causeway-sim 0.1.0+v3.r2` → `v3`, `causeway-sim 0.1.0+v2` → `v2`; `None` for anything the
/// simulator did not draw.
pub fn benchmark_of_generator(generator: &str) -> Option<&str> {
    let version = generator.strip_prefix("causeway-sim ")?;
    let (_, build) = version.split_once('+')?;
    let benchmark = build.split('.').next()?;
    (benchmark.len() > 1
        && benchmark.starts_with('v')
        && benchmark[1..].chars().all(|c| c.is_ascii_digit()))
    .then_some(benchmark)
}

/// A simulated data set's name: `causeway-sim-seed7` under benchmark v2 (as it always was),
/// `causeway-sim-v3-seed7` under v3. The two benchmarks of one seed are different clips, so they
/// need different names to sit in one database (a data set is found by its name, and importing
/// other content under a taken name is refused, to keep the reviewers' labels on it).
pub fn dataset_name(seed: u64, generation: crate::config::Generation) -> String {
    format!("{}-seed{seed}", name_prefix(generation))
}

/// What every simulated set's name starts with: the benchmark, which v2 never spelt out.
fn name_prefix(generation: crate::config::Generation) -> &'static str {
    match generation {
        crate::config::Generation::V2 => "causeway-sim",
        crate::config::Generation::V3 => "causeway-sim-v3",
    }
}

/// The name of a set drawn under a configuration other than the default, `label` naming that
/// configuration (the config file's stem): `causeway-sim-v3-shifted-seed99`. The seed-only name
/// belongs to the default camera's clips, so a shifted set simulated with the same seed would
/// otherwise share it: importing it beside those would be refused (another content under a
/// taken name), and an evaluation's `--dataset` could not tell the two apart. Characters a
/// name should not carry (anything but ASCII letters, digits, `-`, `_`) become `-`.
pub fn dataset_name_under_config(
    seed: u64,
    generation: crate::config::Generation,
    label: &str,
) -> String {
    let label: String = label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    let label = label.trim_matches('-');
    if label.is_empty() {
        return dataset_name(seed, generation);
    }
    format!("{}-{label}-seed{seed}", name_prefix(generation))
}

/// The same clips with every one of them in `test` (for [`GenerateOptions::test_only`]).
pub fn all_in_test(splits: Splits) -> Splits {
    let mut test: Vec<_> = splits
        .train
        .into_iter()
        .chain(splits.val)
        .chain(splits.test)
        .collect();
    test.sort();
    Splits {
        test,
        ..Splits::default()
    }
}

/// The manifest of a data set whose clip `i` has scenario `scenarios[i]`.
pub fn manifest(seed: u64, config: &SimConfig, scenarios: &[Scenario]) -> DatasetManifest {
    DatasetManifest {
        format: FORMAT_NAME.to_string(),
        version: FORMAT_VERSION,
        name: dataset_name(seed, config.generation),
        fps: config.clip.fps,
        image: ImageSize {
            width: config.camera.width,
            height: config.camera.height,
        },
        // Under a randomised camera no one calibration describes the clips: the contract's
        // "not calibrated" (each clip's camera is drawn from `generator.config.randomise`).
        camera: (!config.randomise.varies_camera())
            .then(|| CameraModel::from_config(&config.camera).contract()),
        splits: split(scenarios),
        generator: Some(Generator {
            name: "causeway-sim".to_string(),
            version: generator_version_of(config.generation),
            seed,
            config: config.to_json(),
        }),
        tracking: None,
        source: None,
    }
}

/// Generates `clips` clips into `out` (created if missing; it must not already hold files,
/// so two data sets can never mix).
pub fn generate(
    out: &Path,
    clips: usize,
    seed: u64,
    config: &SimConfig,
    opts: GenerateOptions,
) -> anyhow::Result<Summary> {
    config.check()?;
    if let Some(name) = &opts.name {
        anyhow::ensure!(
            !name.trim().is_empty() && name.trim() == name && !name.contains(['/', '\\']),
            "data set name {name:?}: must be non-empty, without surrounding spaces or slashes"
        );
    }
    anyhow::ensure!(clips > 0, "--clips must be at least 1");
    anyhow::ensure!(
        clips <= 99_999,
        "--clips must be at most 99999 (clip ids have 5 digits)"
    );
    if out.exists() {
        let mut entries = fs::read_dir(out)
            .with_context(|| format!("{}: cannot read directory", out.display()))?;
        anyhow::ensure!(
            entries.next().is_none(),
            "{}: output directory is not empty (choose a new one or remove it)",
            out.display()
        );
    }
    fs::create_dir_all(out)
        .with_context(|| format!("{}: cannot create directory", out.display()))?;
    let started = Instant::now();
    let scenarios = assign_scenarios(clips, seed, config);
    let bar = if opts.progress {
        ProgressBar::new(clips as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} clips {elapsed_precise} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let clip_opts = ClipOptions {
        detections: opts.detections,
        preview: opts.preview,
    };
    let results: Vec<anyhow::Result<Written>> = (0..clips)
        .into_par_iter()
        .map(|i| {
            let output = clip::generate_clip(config, seed, i, scenarios[i], clip_opts)?;
            let written = write_clip(out, &output)?;
            bar.inc(1);
            Ok(written)
        })
        .collect();
    bar.finish_and_clear();
    let mut summary = Summary {
        clips,
        frames: 0,
        stop_frames: 0,
        per_scenario: BTreeMap::new(),
        stops: StopStats::default(),
        redraws: 0,
        seconds: 0.0,
    };
    for (r, s) in results.into_iter().zip(&scenarios) {
        let w = r?;
        summary.frames += w.frames;
        summary.stop_frames += w.stop_frames;
        summary.redraws += w.attempts - 1;
        summary.stops.add(w.stats);
        *summary.per_scenario.entry(*s).or_default() += 1;
    }
    let mut manifest = manifest(seed, config, &scenarios);
    if let Some(name) = opts.name {
        manifest.name = name;
    }
    if opts.test_only {
        manifest.splits = all_in_test(manifest.splits);
    }
    causeway_core::io::write_manifest(out, &manifest)
        .with_context(|| format!("{}: cannot write manifest", out.display()))?;
    summary.seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}

/// What writing one clip contributes to the [`Summary`].
struct Written {
    frames: usize,
    stop_frames: usize,
    attempts: u32,
    stats: StopStats,
}

fn write_clip(out: &Path, output: &clip::ClipOutput) -> anyhow::Result<Written> {
    let clip = &output.clip;
    let dir = causeway_core::io::clip_dir(out, &clip.id);
    fs::create_dir_all(dir.join(causeway_core::io::FRAMES_DIR))
        .with_context(|| format!("{}: cannot create", dir.display()))?;
    for (frame, jpeg) in clip.frames.iter().zip(&output.jpegs) {
        let path = dir.join(&frame.image);
        fs::write(&path, jpeg).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    causeway_core::io::write_clip(out, clip)
        .with_context(|| format!("{}: cannot write clip", dir.display()))?;
    if let Some(d) = &output.detections {
        causeway_core::io::write_detections(out, &clip.id, d)
            .with_context(|| format!("{}: cannot write detections", dir.display()))?;
    }
    if let Some(png) = &output.preview_png {
        let pdir = out.join("preview");
        fs::create_dir_all(&pdir).with_context(|| format!("{}: cannot create", pdir.display()))?;
        let path = pdir.join(format!("{}.png", clip.id));
        fs::write(&path, png).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    let stops = clip
        .frames
        .iter()
        .filter(|f| f.behaviour == Some(causeway_core::Behaviour::Stop))
        .count();
    Ok(Written {
        frames: clip.frames.len(),
        stop_frames: stops,
        attempts: output.attempts,
        stats: StopStats::of(clip, output.chain),
    })
}

/// What `--bench` measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchReport {
    pub frames: usize,
    pub wall_s: f64,
    /// CPU time of the benchmarking thread, where the OS reports it (Linux); on a shared
    /// machine this, not wall time, is the per-core cost.
    pub cpu_s: Option<f64>,
}

/// Nanoseconds this thread has run on a CPU (Linux `schedstat`), if available.
fn thread_cpu_seconds() -> Option<f64> {
    let text = fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns / 1e9)
}

/// `--bench`: generates `clips` clips on the current thread without writing anything —
/// simulate + counterfactuals + render + encode, i.e. the per-core cost of a frame.
pub fn bench(clips: usize, seed: u64, config: &SimConfig) -> anyhow::Result<BenchReport> {
    config.check()?;
    let scenarios = assign_scenarios(clips, seed, config);
    let cpu0 = thread_cpu_seconds();
    let started = Instant::now();
    let mut frames = 0;
    for (i, s) in scenarios.iter().enumerate() {
        let out = clip::generate_clip(config, seed, i, *s, ClipOptions::default())?;
        frames += out.jpegs.len();
    }
    let wall_s = started.elapsed().as_secs_f64();
    let cpu_s = match (cpu0, thread_cpu_seconds()) {
        (Some(a), Some(b)) if b > a => Some(b - a),
        _ => None,
    };
    Ok(BenchReport {
        frames,
        wall_s,
        cpu_s,
    })
}
