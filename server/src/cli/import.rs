//! `causeway import DIR [--db FILE] [--replace]`: validate a data set, then store it in one
//! transaction. The rules (validation first, identity by content hash, `--replace`) are in
//! [`crate::db::import`]; this module only parses arguments and reports. A spinner says which
//! of the two phases it is in (reading every frame's header can take a while on a large set);
//! it draws only on a terminal and is cleared before the summary line.

use std::path::PathBuf;

use anyhow::Context as _;

use crate::db::import::{self, ImportOutcome};
use crate::db::{self, Db};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The data set directory (the one holding dataset.json).
    pub dir: PathBuf,
    /// The database file [default: $CAUSEWAY_HOME/causeway.db, CAUSEWAY_HOME defaulting to .causeway].
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Replace an already imported data set of the same name whose content changed (deletes its
    /// stored inference results).
    #[arg(long)]
    pub replace: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let db_path = args.db.clone().unwrap_or_else(crate::paths::default_db);
    let started = std::time::Instant::now();
    let spinner = indicatif::ProgressBar::new_spinner();
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    spinner.set_message(format!(
        "import: validating {} (every clip, every frame's header)",
        args.dir.display()
    ));
    // Validate and read before the database is even opened: a rejected data set leaves the
    // database file exactly as it was (or absent).
    let prepared = import::prepare(&args.dir).inspect_err(|_| spinner.finish_and_clear())?;
    let name = prepared.manifest.name.clone();
    spinner.set_message(format!(
        "import: writing {} clips into {}",
        prepared.clips.len(),
        db_path.display()
    ));
    let outcome = db::block_on(async {
        let db = Db::open(&db_path).await?;
        let outcome = import::write(&db, &prepared, args.replace).await;
        db.close().await;
        outcome
    });
    spinner.finish_and_clear();
    let outcome = outcome?.with_context(|| {
        format!(
            "cannot import {} into {}",
            args.dir.display(),
            db_path.display()
        )
    })?;
    let elapsed = started.elapsed().as_secs_f64();
    let message = match outcome {
        ImportOutcome::Imported { clips, frames, .. } => {
            format!("imported {name:?}: {clips} clips, {frames} frames in {elapsed:.1} s")
        }
        ImportOutcome::Replaced { clips, frames, .. } => {
            format!("replaced {name:?}: {clips} clips, {frames} frames in {elapsed:.1} s")
        }
        ImportOutcome::Unchanged { .. } => {
            format!("{name:?} is already imported with the same content: nothing to do")
        }
        ImportOutcome::Moved { from, .. } => format!(
            "{name:?} is already imported with the same content; its root moved from {} to {}",
            from.display(),
            prepared.root.display()
        ),
    };
    println!("{message} ({})", db_path.display());
    Ok(())
}
