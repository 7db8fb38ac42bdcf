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
    /// The imported data set to evaluate on [default: the only one imported]. Repeat it for the
    /// same clips tracked from other sources (`causeway track`): each table, then one table
    /// of them side by side (JSON: an array of tables).
    #[arg(long = "dataset")]
    pub datasets: Vec<String>,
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
    /// Fit the rule baselines' and the ego-motion rule's thresholds on this data set's train
    /// split (by name) [default: the evaluated data set's own]. For a set made only to be tested
    /// on (`simulate --test-only`), which has none.
    #[arg(long, value_name = "DATASET")]
    pub fit_on: Option<String>,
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
    let datasets: Vec<Option<String>> = if args.datasets.is_empty() {
        vec![None]
    } else {
        args.datasets.iter().cloned().map(Some).collect()
    };
    let tables = db::block_on(async {
        let db = Db::open(&db_path).await?;
        let mut tables = Vec::new();
        for dataset in &datasets {
            let options = Options {
                dataset: dataset.clone(),
                model: args.model.clone(),
                operators: args.operators.clone(),
                split: args.split,
                threshold: args.threshold,
                window_len: args.window,
                fit_on: args.fit_on.clone(),
            };
            match evaluation::evaluate(&db, &options).await {
                Ok(table) => tables.push(table),
                Err(e) => {
                    db.close().await;
                    return Err(e);
                }
            }
        }
        db.close().await;
        Ok(tables)
    })??;
    let several = tables.len() > 1;
    if args.json {
        match tables.as_slice() {
            [table] => println!("{}", serde_json::to_string_pretty(table)?),
            _ => println!("{}", serde_json::to_string_pretty(&tables)?),
        }
    } else {
        for table in &tables {
            print!("{}", render::text(table));
            if several {
                println!();
            }
        }
        if several {
            print!("{}", render::comparison_text(&tables));
        }
    }
    if let Some(path) = &args.markdown {
        let mut text: Vec<String> = tables.iter().map(render::markdown).collect();
        if several {
            text.push(render::comparison_markdown(&tables));
        }
        std::fs::write(path, text.join("\n"))
            .with_context(|| format!("cannot write the markdown table to {}", path.display()))?;
    }
    for method in tables.iter().flat_map(|t| &t.methods) {
        let short: Vec<String> = method
            .scenarios
            .iter()
            .filter_map(|(s, m)| {
                m.results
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
