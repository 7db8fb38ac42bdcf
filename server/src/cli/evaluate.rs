//! `causeway evaluate`: the side-by-side table of every method × scenario on a split, against
//! the data set's ground truth. The numbers come from [`crate::evaluation`]; this module parses
//! arguments and chooses the output.

use std::path::PathBuf;

use anyhow::Context as _;
use causeway_core::{Operator, Split};

use crate::db::{self, Db};
use crate::evaluation::{self, Options, render};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The database file [default: $CAUSEWAY_HOME/causeway.db, CAUSEWAY_HOME defaulting to .causeway].
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// The imported data set to evaluate on [default: the only one imported].
    #[arg(long)]
    pub dataset: Option<String>,
    /// Only this model: an .onnx file, a registered model name or a sha256 prefix [default: every model with stored results].
    #[arg(long)]
    pub model: Option<String>,
    /// Only these operators (repeatable) [default: every operator with stored results].
    #[arg(long = "operator")]
    pub operators: Vec<Operator>,
    /// The split to evaluate on.
    #[arg(long, default_value = "test")]
    pub split: Split,
    /// The go/stop threshold on P(go).
    #[arg(long, default_value_t = causeway_core::metrics::DEFAULT_THRESHOLD)]
    pub threshold: f32,
    /// Window length in frames [default: that of the stored results, else 3].
    #[arg(long)]
    pub window: Option<u32>,
    /// Print the table as JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write the table as markdown to this file.
    #[arg(long)]
    pub markdown: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.threshold.is_finite() && (0.0..=1.0).contains(&args.threshold),
        "--threshold must be between 0 and 1, got {}",
        args.threshold
    );
    anyhow::ensure!(args.window != Some(0), "--window must be at least 1");
    let db_path = args.db.clone().unwrap_or_else(crate::paths::default_db);
    anyhow::ensure!(
        db_path.is_file(),
        "no database at {}: import a data set first (`causeway import DIR`)",
        db_path.display()
    );
    let options = Options {
        dataset: args.dataset.clone(),
        model: args.model.clone(),
        operators: args.operators.clone(),
        split: args.split,
        threshold: args.threshold,
        window_len: args.window,
    };
    let table = db::block_on(async {
        let db = Db::open(&db_path).await?;
        let table = evaluation::evaluate(&db, &options).await;
        db.close().await;
        table
    })??;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&table)?);
    } else {
        print!("{}", render::text(&table));
    }
    if let Some(path) = &args.markdown {
        std::fs::write(path, render::markdown(&table))
            .with_context(|| format!("cannot write the markdown table to {}", path.display()))?;
    }
    for method in &table.methods {
        let short: Vec<String> = method
            .scenarios
            .iter()
            .filter_map(|(s, m)| {
                m.coverage
                    .filter(|c| *c < 1.0)
                    .map(|c| format!("{} {:.0}%", s.as_str(), c * 100.0))
            })
            .collect();
        if !short.is_empty() {
            tracing::warn!(
                "{}: results cover only part of the ground-truth samples ({}); missing ones count as wrong",
                method.method,
                short.join(", ")
            );
        }
    }
    Ok(())
}
