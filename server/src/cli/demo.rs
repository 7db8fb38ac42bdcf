//! `causeway demo`: the whole chain on the embedded default — what `scripts/demo` runs.
//!
//! simulate (once: the default benchmark is deterministic, so an existing complete copy is
//! reused) → import (a no-op when already imported) → infer on the test split with the shipped
//! reference model and the shipped attention baselines (cached results are never recomputed) →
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

pub fn run(args: Args) -> anyhow::Result<()> {
    let dataset = args.dataset.unwrap_or_else(paths::default_dataset_dir);
    let db = Some(args.db.unwrap_or_else(paths::default_db));

    if causeway_core::io::manifest_path(&dataset).is_file() {
        eprintln!(
            "demo: reusing the simulated benchmark in {}",
            dataset.display()
        );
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
            generator: None,
        })?;
    }

    super::import::run(super::import::Args {
        dir: dataset,
        db: db.clone(),
        replace: false,
    })?;

    let runs: Vec<(PathBuf, Vec<Operator>)> =
        std::iter::once((paths::default_model(), args.operators.clone()))
            .chain(
                super::serve::shipped_baselines()
                    .into_iter()
                    .map(|(path, operator)| (path, vec![operator])),
            )
            .collect();
    let models: Vec<PathBuf> = runs.iter().map(|(path, _)| path.clone()).collect();
    for (model, operators) in &runs {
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
        datasets: Vec::new(),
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
        max_upload_bytes: None,
        limits: super::serve::Limits::default(),
        transport: super::serve::Transport::default(),
    })
}

/// Why the data set in `dir` is not what `causeway simulate --clips CLIPS --seed SEED` with the
/// default config would write today, or `None` when it is (or cannot be read: import reports that).
fn stale_benchmark(dir: &std::path::Path, clips: usize, seed: u64) -> Option<String> {
    let manifest = causeway_core::io::read_manifest(dir).ok()?;
    let Some(generator) = &manifest.generator else {
        return Some("it was not made by the simulator".into());
    };
    let version = causeway_sim::dataset::generator_version();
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
    } else if generator.config != causeway_sim::SimConfig::default().to_json() {
        Some("its simulator config differs from today's default".into())
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use causeway_core::Scenario;
    use causeway_sim::SimConfig;

    fn write(dir: &std::path::Path, seed: u64, config: &SimConfig, clips: usize) {
        let scenarios = vec![Scenario::Go; clips];
        let manifest = causeway_sim::dataset::manifest(seed, config, &scenarios);
        causeway_core::io::write_manifest(dir, &manifest).expect("write manifest");
    }

    #[test]
    fn the_default_benchmark_is_not_reported_stale_and_any_other_is_with_the_reason() {
        let dir = tempfile::tempdir().expect("tempdir");
        write(dir.path(), 7, &SimConfig::default(), 10);
        assert_eq!(stale_benchmark(dir.path(), 10, 7), None);

        let reason = stale_benchmark(dir.path(), 700, 7).expect("fewer clips is stale");
        assert!(reason.contains("10 clips of seed 7"), "{reason}");
        assert!(stale_benchmark(dir.path(), 10, 8).is_some());

        let mut config = SimConfig::default();
        config.clip.fps += 1.0;
        write(dir.path(), 7, &config, 10);
        let reason = stale_benchmark(dir.path(), 10, 7).expect("another config is stale");
        assert!(reason.contains("config"), "{reason}");
    }
}
