//! Building the evaluation table: every method × scenario on one split of one data set,
//! against the data set's ground truth, with [`causeway_core::metrics`]' definitions.
//!
//! Methods:
//! * the intervention model under each operator whose results are stored (one row per model ×
//!   operator, scores = P(go | k removed), [`FlagRule::Intervention`]);
//! * the attention selector, for each attention-variant model with stored results;
//! * the baselines of [`BASELINES`], computed here on the fly from the clips (they are cheap and
//!   pure, so they are never cached); the box-geometry ones name their top box above a
//!   threshold fitted on the train split ([`fit`]);
//! * the ego-motion go/stop rule ([`crate::baselines::ego_motion`]), read from the frames, with
//!   its threshold fitted on a bounded sample of the train split: only its go/stop accuracy
//!   counts. Its per-frame motion is computed once per data set and kept in the store
//!   ([`db::motion`]): decoding every frame is the one costly step of a table.
//!
//! Every method is scored by one rule (docs/metrics.md): ranked by its scores for Acc, flagged
//! by its named object for F1/FA, with coverage for its abstentions; every cell carries a
//! clip-bootstrap 95 % interval and its clip count ([`bootstrap`]).
//!
//! Shape: [`evaluate`] gathers a [`Table`] (plain data, serialisable as the `--json` output);
//! [`render`] turns it into the aligned text and markdown tables. Keeping the numbers apart from
//! their layout is what lets the API serve the same table to the browser later.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use anyhow::Context as _;
use causeway_core::api::{LabelCause, LabelState};
use causeway_core::metrics::{self, FlagRule, Metrics};
use causeway_core::supervision::Supervision;
pub use causeway_core::table::{MethodKind, MethodRow, Table, TrackingSection};
use causeway_core::tracking_metrics::{TrackingOptions, TrackingTally};
use causeway_core::{Clip, ClipId, ImageSize, Operator, Scenario, Split, WindowRef, WindowResult};
use sha2::{Digest, Sha256};

use crate::baselines::ego_motion;
use crate::db::{self, Db, results::StoredMethod};

pub mod bootstrap;
pub mod fit;
pub mod render;

/// A baseline: a pure function of a clip, its image size and a window.
pub type BaselineFn = fn(&Clip, ImageSize, WindowRef) -> WindowResult;

/// When a baseline names (flags) its top-ranked object: the one flag rule, per baseline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Naming {
    /// Its own documented rule decides (its `predicted`), said in words.
    Own(&'static str),
    /// When its top score is above a threshold fitted on the train split (balanced accuracy of
    /// naming exactly in the ground-truth samples, [`fit::Objective::BalancedAccuracy`]).
    FittedOnTrain,
}

/// A baseline of the table.
#[derive(Debug, Clone, Copy)]
pub struct Baseline {
    pub name: &'static str,
    pub run: BaselineFn,
    /// Reads the simulator's exact bird's-eye state (positions, velocities), which a real
    /// system would have to estimate: an upper bound for a perception stack, not a peer.
    pub oracle_state: bool,
    pub naming: Naming,
}

/// The baselines every table shows. Adding one is one line here.
pub const BASELINES: &[Baseline] = &[
    Baseline {
        name: "random",
        run: |clip, _, window| crate::baselines::random(clip, window),
        oracle_state: false,
        naming: Naming::Own("names its top candidate on a fair coin (p = 0.5)"),
    },
    Baseline {
        name: "largest",
        run: crate::baselines::largest,
        oracle_state: false,
        naming: Naming::FittedOnTrain,
    },
    Baseline {
        name: "centre",
        run: crate::baselines::centre,
        oracle_state: false,
        naming: Naming::FittedOnTrain,
    },
    Baseline {
        name: "lowest",
        run: crate::baselines::lowest,
        oracle_state: false,
        naming: Naming::FittedOnTrain,
    },
    Baseline {
        name: "middle-largest",
        run: crate::baselines::middle_largest,
        oracle_state: false,
        naming: Naming::FittedOnTrain,
    },
    Baseline {
        name: "range",
        run: |clip, _, window| crate::baselines::range(clip, window),
        oracle_state: true,
        naming: Naming::FittedOnTrain,
    },
    Baseline {
        name: "ttc",
        run: |clip, _, window| crate::baselines::ttc(clip, window),
        oracle_state: true,
        naming: Naming::Own("names its top candidate when it collides within the 4 s horizon"),
    },
    Baseline {
        name: "position",
        run: |clip, _, window| crate::baselines::position(clip, window),
        oracle_state: true,
        naming: Naming::Own("names its top candidate when one of its position rules picks it"),
    },
];

/// The ego-motion go/stop rule's row name.
pub const EGO_MOTION: &str = "ego-motion go/stop";

/// What to evaluate.
#[derive(Debug, Clone)]
pub struct Options {
    /// Data set name; `None` = the only imported one.
    pub dataset: Option<String>,
    /// Restrict to one model: an `.onnx` path (identified by its sha256), a registered model
    /// name, or a sha256 prefix. `None` = every model with stored results.
    pub model: Option<String>,
    /// Restrict to these operators; empty = every operator with stored results.
    pub operators: Vec<Operator>,
    pub split: Split,
    /// The go/stop threshold on P(go).
    pub threshold: f32,
    /// Window length; `None` = the stored results' (or 3, the paper's T, without any).
    pub window_len: Option<u32>,
    /// Fit the rule baselines' and the ego-motion rule's thresholds on this data set's train
    /// split (its stored ground truth) instead of the evaluated data set's own: for a set made
    /// only to be tested on (`simulate --test-only`, the sealed final test), which has no train
    /// split, so every method is fitted on the data the learned models were trained on.
    pub fit_on: Option<String>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            dataset: None,
            model: None,
            operators: Vec::new(),
            split: Split::Test,
            threshold: metrics::DEFAULT_THRESHOLD,
            window_len: None,
            fit_on: None,
        }
    }
}

/// What the tracking metrics count: per category; ground-truth boxes under 12 px high are
/// distractors (neither a miss nor, when matched, a false positive), the size below which the
/// shipped detector is not asked to see (docs/detector-contract.md).
pub const TRACKING_OPTIONS: TrackingOptions = TrackingOptions {
    class_agnostic: false,
    min_gt_height: Some(12.0),
    min_gt_visibility: None,
};

/// Makes a reviewer's label the clip's ground truth: its cause, risk objects and (when it
/// marks one) window. On a clip that had no go/stop at all (footage nobody labelled), the
/// label's window also gives each frame's behaviour: `stop` inside it, `go` outside.
pub fn apply_label(clip: &mut causeway_core::Clip, label: &LabelState) {
    clip.risk_objects = label.risk_objects.clone();
    // A reviewer labels the tracks the explorer shows, so on a tracked clip the label
    // names the tracker's tracks: they become the label tracks (scored by their boxes,
    // like any ground truth); the data set's counterfactuals no longer apply.
    if !clip.tracks_are_labelled() {
        clip.ground_truth = Some(causeway_core::GroundTruthTracks {
            tracks: clip.tracks.clone(),
        });
        clip.counterfactuals.clear();
    }
    clip.cause = Some(label.cause);
    if label.cause == LabelCause::None {
        clip.labelled_window = None;
    } else if let Some(window) = label.window {
        clip.labelled_window = Some(window);
    }
    if clip.frames.iter().any(|f| f.behaviour.is_none()) {
        let window = clip.labelled_window;
        for f in &mut clip.frames {
            let stops = window.is_some_and(|w| w.contains(f.index));
            f.behaviour = Some(if stops {
                causeway_core::Behaviour::Stop
            } else {
                causeway_core::Behaviour::Go
            });
        }
    }
}

/// Said under a tracked data set's table, where the oracle-state baselines are not run.
pub const ORACLE_LEFT_OUT_TRACKED: &str = "range, ttc and position are left out: they read the \
    simulator's exact state by track id, and a tracker's ids are not the simulator's";
/// Said under footage's table: nothing measured the ego or the world in bird's-eye view.
pub const ORACLE_LEFT_OUT_FOOTAGE: &str = "range, ttc and position are left out: they read the \
    ego's state and a bird's-eye view, and this footage has neither";

/// The paper's window length.
pub const DEFAULT_WINDOW_LEN: u32 = 3;

/// Builds the table from the store (see the module doc).
pub async fn evaluate(db: &Db, options: &Options) -> anyhow::Result<Table> {
    evaluate_with(db, options, &HashMap::new()).await
}

/// [`evaluate`] with some clips' ground truth replaced (reviewers' labels, by clip id): their
/// risk object set and cause are the label's.
pub async fn evaluate_with(
    db: &Db,
    options: &Options,
    overrides: &HashMap<ClipId, LabelState>,
) -> anyhow::Result<Table> {
    let pool = db.pool();
    let dataset = db::datasets::resolve(pool, options.dataset.as_deref()).await?;
    let summaries = db::clips::list(pool, Some(dataset.id), Some(options.split)).await?;
    anyhow::ensure!(
        !summaries.is_empty(),
        "data set {:?} has no clips in the {} split",
        dataset.name,
        db::enum_text(&options.split)?
    );
    let mut clips = Vec::with_capacity(summaries.len());
    let mut tracking: BTreeMap<Scenario, TrackingTally> = BTreeMap::new();
    for summary in &summaries {
        let loaded = db::clips::load_clip(pool, summary.key)
            .await?
            .with_context(|| format!("clip {} vanished while evaluating", summary.id))?;
        let mut clip = loaded.clip;
        // Tracking is judged against the data set's own tracks, before any reviewer label.
        if let Some(truth) = &clip.ground_truth {
            tracking.entry(clip.scenario).or_default().add_clip(
                &truth.tracks,
                &clip.tracks,
                &TRACKING_OPTIONS,
            );
        }
        if let Some(label) = overrides.get(&clip.id) {
            apply_label(&mut clip, label);
        }
        // A clip nobody has labelled (footage) has no ground truth to be scored against.
        if clip.is_labelled() {
            clips.push(clip);
        }
    }
    anyhow::ensure!(
        !clips.is_empty(),
        "data set {:?} has no labelled clips in the {} split (label some in the explorer first)",
        dataset.name,
        db::enum_text(&options.split)?
    );
    // The train split, where the rule baselines' thresholds are fitted (never on the split
    // they are judged on, unless that is the train split itself: then the note says so), of
    // this data set or of `fit_on`'s.
    let fit_dataset = match &options.fit_on {
        Some(name) => {
            let fit = db::datasets::resolve(pool, Some(name))
                .await
                .with_context(|| format!("--fit-on {name:?}"))?;
            anyhow::ensure!(
                fit.id != dataset.id,
                "--fit-on {name:?} is the data set being evaluated (leave it out to fit on its own train split)"
            );
            fit
        }
        None => dataset.clone(),
    };
    let fitted_elsewhere = fit_dataset.id != dataset.id;
    let train = if options.split == Split::Train && !fitted_elsewhere {
        clips.clone()
    } else {
        let mut train = Vec::new();
        for summary in db::clips::list(pool, Some(fit_dataset.id), Some(Split::Train)).await? {
            let loaded = db::clips::load_clip(pool, summary.key)
                .await?
                .with_context(|| format!("clip {} vanished while evaluating", summary.id))?;
            let mut clip = loaded.clip;
            // Reviewers' labels are the evaluated data set's, keyed by clip id; another data
            // set's clips share those ids, so they keep their own ground truth.
            if !fitted_elsewhere && let Some(label) = overrides.get(&clip.id) {
                apply_label(&mut clip, label);
            }
            if clip.is_labelled() {
                train.push(clip);
            }
        }
        if fitted_elsewhere {
            anyhow::ensure!(
                !train.is_empty(),
                "--fit-on {:?} has no labelled clips in its train split",
                fit_dataset.name
            );
        }
        train
    };
    let train_split = if fitted_elsewhere {
        format!("the train split of data set {:?}", fit_dataset.name)
    } else {
        "the train split".to_owned()
    };

    let mut stored = db::results::stored_methods(pool, dataset.id).await?;
    if let Some(selector) = &options.model {
        let sha = resolve_model(db, selector).await?;
        stored.retain(|m| m.model_sha256 == sha);
        anyhow::ensure!(
            !stored.is_empty(),
            "no results of model {selector} are stored for data set {:?}",
            dataset.name
        );
    }
    if !options.operators.is_empty() {
        stored.retain(|m| m.has_attention || options.operators.contains(&m.operator));
    }
    let window_len = match options.window_len {
        Some(len) => len,
        None => stored_window_len(db, &stored)
            .await?
            .unwrap_or(DEFAULT_WINDOW_LEN),
    };

    // Each learned row names what its model was trained with, read from its registered card
    // (issue 28): a model stored without a card is "supervision not recorded", never guessed.
    let supervision_of: HashMap<String, Supervision> = db::runs::list_models(pool)
        .await?
        .into_iter()
        .map(|m| (m.sha256, Supervision::from_card(&m.card)))
        .collect();
    let supervision = |sha: &str| supervision_of.get(sha).cloned().unwrap_or_default();
    let mut methods = Vec::new();
    let mut attention_done: Vec<String> = Vec::new();
    // A retrained model keeps its name but not its sha256: when one name has results from
    // several graphs, every such row carries a sha prefix so the rows can be told apart.
    let shas_of = |name: &str| {
        let mut shas: Vec<&str> = stored
            .iter()
            .filter(|m| m.model_name.as_deref() == Some(name))
            .map(|m| m.model_sha256.as_str())
            .collect();
        shas.sort_unstable();
        shas.dedup();
        shas.len()
    };
    for method in &stored {
        let short_sha = method
            .model_sha256
            .get(..12)
            .unwrap_or(&method.model_sha256)
            .to_owned();
        let label = match &method.model_name {
            Some(name) if shas_of(name) > 1 => format!("{name}@{short_sha}"),
            Some(name) => name.clone(),
            None => short_sha,
        };
        if method.has_attention
            || method
                .variant
                .as_deref()
                .is_some_and(db::runs::is_attention_selector)
        {
            if attention_done.contains(&method.model_sha256) {
                continue;
            }
            attention_done.push(method.model_sha256.clone());
            let results = db::results::attention_results(
                pool,
                dataset.id,
                &method.model_sha256,
                Some(options.split),
                options.threshold,
            )
            .await?;
            methods.push(MethodRow {
                method: format!("attention ({label})"),
                kind: MethodKind::Attention,
                oracle_state: false,
                model_sha256: Some(method.model_sha256.clone()),
                operator: None,
                flag_rule: "names its most attended object where its model says stop".to_owned(),
                fitted_threshold: None,
                supervision: supervision(&method.model_sha256),
                scenarios: scored(&clips, &results, window_len, FlagRule::Predicted),
            });
        } else {
            let results = db::results::window_results(
                pool,
                dataset.id,
                &method.model_sha256,
                method.operator,
                Some(options.split),
                options.threshold,
            )
            .await?;
            methods.push(MethodRow {
                method: format!("{label} {}", method.operator.as_str()),
                kind: MethodKind::Intervention,
                oracle_state: false,
                model_sha256: Some(method.model_sha256.clone()),
                operator: Some(method.operator),
                flag_rule: format!(
                    "names its top removal where factual P(go) <= {t} and that removal's P(go) > {t}",
                    t = options.threshold
                ),
                fitted_threshold: None,
                supervision: supervision(&method.model_sha256),
                scenarios: scored(
                    &clips,
                    &results,
                    window_len,
                    FlagRule::Intervention {
                        threshold: options.threshold,
                    },
                ),
            });
        }
    }
    // The oracle-state baselines look tracks up in the simulator's bird's-eye view by id; a
    // tracker's ids are not its ids, so on a tracked data set they could only abstain (or, for
    // range, guess from image geometry under a name that promises exact state): left out.
    // Footage (no ego, no bird's-eye view) has no state for them to read at all.
    let tracked = clips.iter().any(|c| !c.tracks_are_labelled());
    let stateless = clips
        .iter()
        .any(|c| c.frames.iter().any(|f| f.ego.is_none()));
    let mut notes = Vec::new();
    if tracked {
        notes.push(ORACLE_LEFT_OUT_TRACKED.to_owned());
    } else if stateless {
        notes.push(ORACLE_LEFT_OUT_FOOTAGE.to_owned());
    }
    let skip_oracle = tracked || stateless;
    let image = dataset.manifest.image;
    let in_sample = options.split == Split::Train && !fitted_elsewhere;
    let mut fitted: Vec<String> = Vec::new();
    for baseline in BASELINES
        .iter()
        .filter(|b| !(skip_oracle && b.oracle_state))
    {
        let mut results: Vec<WindowResult> = clips
            .iter()
            .flat_map(|clip| {
                metrics::windows(clip, window_len).map(|w| (baseline.run)(clip, image, w))
            })
            .collect();
        let (flag_rule, fitted_threshold) = match baseline.naming {
            Naming::Own(rule) => (rule.to_owned(), None),
            Naming::FittedOnTrain => {
                let pairs = naming_pairs(&train, window_len, image, baseline.run);
                match fit::fit_threshold(&pairs, fit::Objective::BalancedAccuracy) {
                    Some(threshold) => {
                        for r in &mut results {
                            crate::baselines::name_above(r, threshold);
                        }
                        fitted.push(format!("{} {threshold:.3}", baseline.name));
                        (
                            format!(
                                "names its top box when its score is above {threshold:.3} (fitted on {train_split}, {} windows)",
                                pairs.len()
                            ),
                            Some(threshold),
                        )
                    }
                    None => (
                        "names its top box in every window (no train split with ground-truth samples to fit a threshold on)".to_owned(),
                        None,
                    ),
                }
            }
        };
        methods.push(MethodRow {
            method: baseline.name.to_owned(),
            oracle_state: baseline.oracle_state,
            kind: MethodKind::Baseline,
            model_sha256: None,
            operator: None,
            flag_rule,
            fitted_threshold,
            supervision: Supervision::Rule,
            scenarios: scored(&clips, &results, window_len, FlagRule::Predicted),
        });
    }
    if !fitted.is_empty() {
        notes.push(format!(
            "box rules name their top box above a score threshold fitted on {train_split}{}: {}",
            if in_sample {
                " (the split evaluated here: in-sample)"
            } else {
                ""
            },
            fitted.join(", ")
        ));
    }
    match ego_motion_row(
        db,
        &dataset,
        &clips,
        &fit_dataset,
        &train_split,
        &train,
        window_len,
    )
    .await
    {
        Ok((row, note)) => {
            notes.push(note);
            methods.push(row);
        }
        Err(e) => notes.push(format!("{EGO_MOTION} left out: {e:#}")),
    }

    let mut per_scenario: BTreeMap<Scenario, usize> = BTreeMap::new();
    for clip in &clips {
        *per_scenario.entry(clip.scenario).or_default() += 1;
    }
    Ok(Table {
        dataset: dataset.name,
        split: options.split,
        window_len,
        threshold: options.threshold,
        scenarios: Scenario::ALL
            .into_iter()
            .filter(|s| per_scenario.contains_key(s))
            .collect(),
        clips: per_scenario,
        methods,
        notes,
        // Tracking is scored against ground-truth tracks; footage has none to score against.
        tracking: dataset
            .manifest
            .tracking
            .clone()
            .filter(|_| !tracking.is_empty())
            .map(|provenance| {
                let mut all = TrackingTally::default();
                for tally in tracking.values() {
                    all.merge(tally);
                }
                TrackingSection {
                    provenance,
                    options: TRACKING_OPTIONS,
                    scenarios: tracking.iter().map(|(s, t)| (*s, t.summary())).collect(),
                    all: all.summary(),
                }
            }),
    })
}

/// One method's metrics per scenario, each with its clip-bootstrap intervals.
fn scored(
    clips: &[Clip],
    results: &[WindowResult],
    window_len: u32,
    rule: FlagRule,
) -> BTreeMap<Scenario, Metrics> {
    metrics::evaluate_per_clip(clips, results, window_len, rule)
        .into_iter()
        .map(|(scenario, per_clip)| {
            (
                scenario,
                bootstrap::with_intervals(&per_clip, bootstrap::RESAMPLES, bootstrap::SEED),
            )
        })
        .collect()
}

/// Is this window a ground-truth sample (docs/metrics.md, "Sample")?
fn is_sample(clip: &Clip, window: WindowRef) -> bool {
    !clip.risk_objects.is_empty()
        && metrics::is_stop_window(clip, window)
        && !clip.risk_boxes_at(window.end_frame).is_empty()
}

/// `(top score, is a ground-truth sample)` for every window of `clips` with a candidate: what
/// a box rule's naming threshold is fitted on.
fn naming_pairs(
    clips: &[Clip],
    window_len: u32,
    image: ImageSize,
    run: BaselineFn,
) -> Vec<(f64, bool)> {
    clips
        .iter()
        .flat_map(|clip| {
            metrics::windows(clip, window_len).filter_map(move |w| {
                let result = run(clip, image, w);
                let top = result
                    .scores
                    .iter()
                    .map(|s| f64::from(s.p_go_removed))
                    .fold(None, |best: Option<f64>, s| {
                        Some(best.map_or(s, |b| b.max(s)))
                    })?;
                Some((top, is_sample(clip, w)))
            })
        })
        .collect()
}

/// Motion profiles already read or computed in this process, by (data set content hash,
/// clip): the API recomputes its table whenever a label changes, and this spares even the
/// store's read. Behind it, the store ([`db::motion`]) keeps them across processes.
type MotionKey = (String, ClipId);
static MOTION_PROFILES: std::sync::LazyLock<
    moka::sync::Cache<MotionKey, std::sync::Arc<db::motion::Profile>>,
> = std::sync::LazyLock::new(|| moka::sync::Cache::new(20_000));

/// The motion profile of every clip, by clip id: from this process's cache, else from the
/// store, else computed (in parallel, off the async runtime) and then stored, all computed
/// ones in one transaction. A stored profile whose length is not the clip's frame count is
/// computed again.
async fn motion_profiles(
    db: &Db,
    dataset: &db::datasets::DatasetRow,
    clips: &[&Clip],
) -> anyhow::Result<HashMap<ClipId, std::sync::Arc<db::motion::Profile>>> {
    let key = |clip: &Clip| (dataset.content_hash.clone(), clip.id.clone());
    let mut found = HashMap::new();
    let mut missing: Vec<&Clip> = Vec::new();
    for clip in clips {
        match MOTION_PROFILES.get(&key(clip)) {
            Some(profile) => {
                found.insert(clip.id.clone(), profile);
            }
            None => missing.push(clip),
        }
    }
    if missing.is_empty() {
        return Ok(found);
    }
    let algorithm = ego_motion::algorithm();
    let mut stored = db::motion::profiles(db.pool(), &dataset.content_hash, &algorithm).await?;
    let mut jobs: Vec<(ClipId, Vec<std::path::PathBuf>)> = Vec::new();
    for clip in missing {
        match stored.remove(&clip.id) {
            Some(profile) if profile.len() == clip.frames.len() => {
                let profile = std::sync::Arc::new(profile);
                MOTION_PROFILES.insert(key(clip), profile.clone());
                found.insert(clip.id.clone(), profile);
            }
            _ => {
                let dir = causeway_core::io::clip_dir(&dataset.root, &clip.id);
                jobs.push((
                    clip.id.clone(),
                    clip.frames.iter().map(|f| dir.join(&f.image)).collect(),
                ));
            }
        }
    }
    if jobs.is_empty() {
        return Ok(found);
    }
    let computed: Vec<(ClipId, db::motion::Profile)> = tokio::task::spawn_blocking(move || {
        use rayon::prelude::*;
        jobs.into_par_iter()
            .map(|(id, paths)| Ok((id, ego_motion::motion_profile_of(&paths)?)))
            .collect::<anyhow::Result<Vec<_>>>()
    })
    .await
    .context("the ego-motion worker failed")??;
    // A store that cannot be written (read-only, full) costs the next process the same
    // computation again, but this table is still right: said, not fatal.
    if let Err(e) = db::motion::store(db.pool(), &dataset.content_hash, &algorithm, &computed).await
    {
        tracing::warn!("ego-motion profiles not stored: {e:#}");
    }
    for (id, profile) in computed {
        let profile = std::sync::Arc::new(profile);
        MOTION_PROFILES.insert((dataset.content_hash.clone(), id.clone()), profile.clone());
        found.insert(id, profile);
    }
    Ok(found)
}

/// The ego-motion go/stop rule's row and the note that says its fitted threshold.
async fn ego_motion_row(
    db: &Db,
    dataset: &db::datasets::DatasetRow,
    clips: &[Clip],
    fit_dataset: &db::datasets::DatasetRow,
    // Where `train` is from, as the notes say it ("the train split [of data set …]").
    split: &str,
    train: &[Clip],
    window_len: u32,
) -> anyhow::Result<(MethodRow, String)> {
    anyhow::ensure!(
        !train.is_empty(),
        "no labelled train split to fit its threshold on (a set made only to be tested on: \
         `evaluate --fit-on` names the data set to fit on)"
    );
    let sample = ego_motion::fit_sample(train);
    let elsewhere = fit_dataset.id != dataset.id;
    // One read (and at most one write) of the store for both sets of clips when they are of
    // one data set; two when the threshold is fitted on another (their clip ids overlap).
    let mut wanted: Vec<&Clip> = if elsewhere {
        Vec::new()
    } else {
        sample.clone()
    };
    wanted.extend(
        clips
            .iter()
            .filter(|c| elsewhere || !sample.iter().any(|s| s.id == c.id)),
    );
    let profiles = motion_profiles(db, dataset, &wanted).await?;
    let fit_profiles = if elsewhere {
        motion_profiles(db, fit_dataset, &sample).await?
    } else {
        HashMap::new()
    };
    let profile_of = |clip: &Clip| {
        profiles
            .get(&clip.id)
            .cloned()
            .with_context(|| format!("no motion profile of clip {}", clip.id))
    };
    let fit_profile_of = |clip: &Clip| {
        if elsewhere { &fit_profiles } else { &profiles }
            .get(&clip.id)
            .cloned()
            .with_context(|| format!("no motion profile of train clip {}", clip.id))
    };
    let mut pairs = Vec::new();
    for clip in &sample {
        let profile = fit_profile_of(clip)?;
        for w in metrics::windows(clip, window_len) {
            let behaviour = clip
                .frames
                .get(w.end_frame as usize)
                .and_then(|f| f.behaviour);
            if let (Some(m), Some(b)) = (ego_motion::window_motion(&profile, w), behaviour) {
                pairs.push((f64::from(m), b == causeway_core::Behaviour::Go));
            }
        }
    }
    let threshold = fit::fit_threshold(&pairs, fit::Objective::Accuracy)
        .context("the train split has no window with go/stop and two frames to compare")?
        as f32;
    let train_accuracy = pairs
        .iter()
        .filter(|(m, go)| (*m > f64::from(threshold)) == *go)
        .count() as f64
        / pairs.len() as f64;
    let mut results: Vec<WindowResult> = Vec::new();
    for clip in clips {
        let profile = profile_of(clip)?;
        results.extend(metrics::windows(clip, window_len).filter_map(|w| {
            ego_motion::go_stop(clip, w, ego_motion::window_motion(&profile, w), threshold)
        }));
    }
    let fitted_on = if sample.len() == train.len() {
        format!("{split}, {} windows", pairs.len())
    } else {
        format!(
            "{} of {split}'s {} clips, {} windows",
            sample.len(),
            train.len(),
            pairs.len()
        )
    };
    let flag_rule = format!(
        "names no object; says go when the horizon band expands by more than {threshold:.3} from the previous frame (fitted on {fitted_on})"
    );
    let note = format!(
        "{EGO_MOTION}: go when the frame's expansion from the previous one in rows {:.0}-{:.0} % of the image is above {threshold:.3}, fitted on {fitted_on} ({:.1} % right there); frames only, no object, no speed",
        ego_motion::BAND.0 * 100.0,
        ego_motion::BAND.1 * 100.0,
        train_accuracy * 100.0
    );
    Ok((
        MethodRow {
            method: EGO_MOTION.to_owned(),
            kind: MethodKind::Baseline,
            oracle_state: false,
            model_sha256: None,
            operator: None,
            flag_rule,
            fitted_threshold: Some(f64::from(threshold)),
            supervision: Supervision::Rule,
            scenarios: scored(
                clips,
                &results,
                window_len,
                FlagRule::GoStop {
                    threshold: ego_motion::P_GO_THRESHOLD,
                },
            ),
        },
        note,
    ))
}

/// The window length of the selected stored results: the only one there is, or an error
/// asking for `--window` when they disagree.
async fn stored_window_len(db: &Db, stored: &[StoredMethod]) -> anyhow::Result<Option<u32>> {
    let mut lens: Vec<i64> = Vec::new();
    for method in stored {
        let found: Vec<i64> = sqlx::query_scalar(
            "SELECT DISTINCT window_len FROM results WHERE model_sha256 = ? AND operator = ?",
        )
        .bind(&method.model_sha256)
        .bind(method.operator.as_str())
        .fetch_all(db.pool())
        .await
        .context("cannot read window lengths")?;
        lens.extend(found);
    }
    lens.sort_unstable();
    lens.dedup();
    match lens.as_slice() {
        [] => Ok(None),
        [len] => Ok(Some(db::to_u32(*len, "results.window_len")?)),
        _ => anyhow::bail!(
            "the stored results use several window lengths ({lens:?}); choose one with --window"
        ),
    }
}

/// The sha256 a `--model` argument means: a file's hash, or a registered model's by name or
/// by sha256 prefix.
pub async fn resolve_model(db: &Db, selector: &str) -> anyhow::Result<String> {
    let path = Path::new(selector);
    if path.is_file() {
        return sha256_file(path);
    }
    let models = db::runs::list_models(db.pool()).await?;
    let lower = selector.to_ascii_lowercase();
    let matches: Vec<_> = models
        .iter()
        .filter(|m| m.name == selector || (lower.len() >= 6 && m.sha256.starts_with(&lower)))
        .collect();
    match matches.as_slice() {
        [one] => Ok(one.sha256.clone()),
        [] => anyhow::bail!(
            "--model {selector}: no such file, and no registered model has that name or sha256 prefix (registered: {})",
            models
                .iter()
                .map(|m| m.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        _ => anyhow::bail!(
            "--model {selector} matches several registered models; give more of the sha256"
        ),
    }
}

/// sha256 (lower-case hex) of a file, the identity of a model graph.
pub fn sha256_file(path: &Path) -> anyhow::Result<String> {
    let mut file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let mut hasher = Sha256::new();
    std::io::copy(&mut file, &mut hasher)
        .with_context(|| format!("cannot read {}", path.display()))?;
    Ok(format!("{:x}", hasher.finalize()))
}
