//! `causeway infer`: the intervention procedure over imported clips, results into the store.
//!
//! Shaped around the store's result cache: one row per forward pass (clip × window × model
//! sha256 × operator × removal set). A clip whose every planned pass is already stored is
//! skipped without decoding a frame; otherwise its whole timeline is computed with reuse (the
//! cheapest way to get any of its windows) and only missing rows are inserted — the store
//! keeps the first result of a key, so nothing is ever recomputed into a different number.
//! The attention variant stores its factual pass with the attention weights, under
//! `conv-mask`, which is what the attention-selector baseline reads.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, bail};
use causeway_core::{ClipId, Operator, Split};
use indicatif::{ProgressBar, ProgressStyle};

use crate::db::{self, Db, runs};
use crate::engine::{ENGINE_VERSION, Engine, EngineOptions, PreparedClip, Runtime};
use crate::paths;
use crate::service::scoring;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The database (default: $CAUSEWAY_HOME/causeway.db).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// The model's monolithic graph or its card (default: models/causeway-synth-v2.onnx).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// How objects are removed: conv-mask (the paper), rgb-mask or feature.
    #[arg(long, default_value = "conv-mask")]
    pub operator: Operator,
    /// Only these clip ids (default: every imported clip, or every clip of --split).
    #[arg(long, num_args = 1..)]
    pub clips: Vec<String>,
    /// Only clips of this split: train, val or test.
    #[arg(long)]
    pub split: Option<Split>,
    /// P(go) above this counts as `go`.
    #[arg(long, default_value_t = 0.5)]
    pub threshold: f32,
}

/// What one invocation did.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Summary {
    pub clips: u64,
    pub clips_skipped: u64,
    pub windows: u64,
    pub passes_computed: u64,
    pub passes_cached: u64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let summary = infer(&args)?;
    let seconds = started.elapsed().as_secs_f64();
    println!(
        "infer: {} clips ({} already stored), {} windows, {} forward passes computed, {} cached, {:.1} s{}",
        summary.clips,
        summary.clips_skipped,
        summary.windows,
        summary.passes_computed,
        summary.passes_cached,
        seconds,
        if summary.windows > 0 {
            format!(
                ", {:.1} ms per window",
                seconds * 1000.0 / summary.windows as f64
            )
        } else {
            String::new()
        }
    );
    Ok(())
}

/// The whole command, returning counts (the tests call this).
pub fn infer(args: &Args) -> anyhow::Result<Summary> {
    let db_path = args.db.clone().unwrap_or_else(paths::default_db);
    let model_path = args.model.clone().unwrap_or_else(paths::default_model);
    let runtime = Runtime::load_default()?;
    let options = EngineOptions {
        threshold: args.threshold,
        ..EngineOptions::default()
    };
    let mut engine = Engine::load(&runtime, &model_path, options)?;
    let operator = if engine.model().has_attention() {
        if args.operator != Operator::ConvMask {
            tracing::info!(
                "{} is the attention variant: its factual pass and attention weights are stored under conv-mask",
                engine.model().name()
            );
        }
        Operator::ConvMask
    } else {
        args.operator
    };
    let sha = engine.model().sha256().to_owned();
    let card = engine.model().card().clone();

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    let db = rt.block_on(Db::open(&db_path))?;

    let card_json: serde_json::Value = serde_json::from_slice(
        &std::fs::read(engine.model().card_path())
            .with_context(|| format!("cannot read {}", engine.model().card_path().display()))?,
    )
    .with_context(|| format!("{}: invalid JSON", engine.model().card_path().display()))?;
    rt.block_on(runs::register_model(
        db.pool(),
        &runs::ModelRow {
            sha256: sha.clone(),
            name: card.name.clone(),
            variant: card.variant.clone().unwrap_or_default(),
            card: card_json,
            path: engine.model().monolithic_path().display().to_string(),
        },
    ))?;

    let mut clips = rt.block_on(db::clips::list(db.pool(), None, args.split))?;
    if !args.clips.is_empty() {
        let wanted: Vec<ClipId> = args
            .clips
            .iter()
            .map(|c| ClipId::parse(c.as_str()).with_context(|| format!("--clips {c:?}")))
            .collect::<anyhow::Result<_>>()?;
        for id in &wanted {
            if !clips.iter().any(|c| &c.id == id) {
                bail!(
                    "clip {id} is not in {} (import its data set first)",
                    db_path.display()
                );
            }
        }
        clips.retain(|c| wanted.contains(&c.id));
    }
    if clips.is_empty() {
        bail!(
            "no clips to run on in {} (import a data set with `causeway import`)",
            db_path.display()
        );
    }

    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let run_id = rt.block_on(runs::start_run(
        db.pool(),
        &runs::NewRun {
            command,
            model_sha256: Some(sha.clone()),
            operator: Some(operator),
            engine_version: ENGINE_VERSION.to_owned(),
        },
    ))?;

    let bar = ProgressBar::new(clips.len() as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} clips, {elapsed} ({eta} left) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("infer {} {}", card.name, operator.as_str()));

    let mut summary = Summary::default();
    for summary_row in &clips {
        bar.set_message(summary_row.id.to_string());
        let loaded = rt
            .block_on(db::clips::load_clip(db.pool(), summary_row.key))?
            .with_context(|| format!("clip {} vanished from the database", summary_row.id))?;
        scoring::check_fps(&card, &loaded)?;
        summary.clips += 1;

        let planned = engine.planned_removals(&loaded.clip);
        summary.windows += planned.len() as u64;
        let status = rt.block_on(scoring::missing_passes(
            &db, loaded.key, &sha, operator, &planned,
        ))?;
        summary.passes_cached += status.present;
        if status.missing == 0 {
            summary.clips_skipped += 1;
            bar.inc(1);
            continue;
        }

        let prepared = PreparedClip::from_dataset(
            &loaded.root,
            loaded.clip.clone(),
            loaded.image_size,
            &card,
        )?;
        let windows = engine.timeline_passes(&prepared, operator)?;
        let computed = rt.block_on(scoring::store_passes(
            &db,
            loaded.key,
            &sha,
            operator,
            &scoring::passes_of(&windows),
            Some(run_id),
        ))?;
        summary.passes_computed += computed;
        bar.inc(1);
    }
    bar.finish_and_clear();
    rt.block_on(runs::finish_run(
        db.pool(),
        run_id,
        summary.passes_computed,
        summary.passes_cached,
    ))?;
    rt.block_on(db.close());
    Ok(summary)
}
