//! `causeway demo`: the whole chain on the embedded default — what `scripts/demo` runs.
//!
//! simulate (once: the default benchmark is deterministic, so an existing complete copy is
//! reused) → import (a no-op when already imported) → infer on the test split with the shipped
//! reference model and its attention variant (cached results are never recomputed) →
//! evaluate, printing the table and writing it as markdown → serve the explorer (unless
//! `--no-serve`). Each step is the very subcommand a user would run by hand, called with the
//! arguments spelled out here.

use std::path::PathBuf;

use anyhow::Context as _;
use causeway_core::{Operator, Split};

use crate::paths;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The database [default: $CAUSEWAY_HOME/causeway.db].
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Where the default benchmark is simulated [default: $CAUSEWAY_HOME/default-dataset].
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
}

/// The benchmark the reference model was trained on (`models/README.md`).
pub const DEFAULT_CLIPS: usize = 700;
pub const DEFAULT_SEED: u64 = 7;
/// The attention variant shipped beside the reference model (the attention-selector baseline).
pub const ATTENTION_MODEL: &str = "models/causeway-synth-v1-attention.onnx";

pub fn run(args: Args) -> anyhow::Result<()> {
    let dataset = args.dataset.unwrap_or_else(paths::default_dataset_dir);
    let db = Some(args.db.unwrap_or_else(paths::default_db));

    if causeway_core::io::manifest_path(&dataset).is_file() {
        eprintln!(
            "demo: reusing the simulated benchmark in {}",
            dataset.display()
        );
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
        })?;
    }

    super::import::run(super::import::Args {
        dir: dataset,
        db: db.clone(),
        replace: false,
    })?;

    let mut models = vec![paths::default_model()];
    let attention = paths::default_model().with_file_name(
        PathBuf::from(ATTENTION_MODEL)
            .file_name()
            .context("attention model path has a file name")?,
    );
    if attention.is_file() {
        models.push(attention);
    }
    for model in &models {
        let operators: &[Operator] = if model == &models[0] {
            &args.operators
        } else {
            // The attention selector reads the factual pass's weights; one operator suffices.
            &[Operator::ConvMask]
        };
        for &operator in operators {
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

    let markdown = args
        .markdown
        .unwrap_or_else(|| paths::causeway_home().join("results.md"));
    super::evaluate::run(super::evaluate::Args {
        db: db.clone(),
        dataset: None,
        model: None,
        operators: Vec::new(),
        split: Split::Test,
        threshold: causeway_core::metrics::DEFAULT_THRESHOLD,
        window: None,
        json: false,
        markdown: Some(markdown.clone()),
    })?;
    eprintln!("demo: table written to {}", markdown.display());
    if args.no_serve {
        return Ok(());
    }
    super::serve::run(super::serve::Args {
        db,
        bind: args.bind,
        static_dir: None,
        models,
        queue: 8,
        threshold: causeway_core::metrics::DEFAULT_THRESHOLD,
    })
}
