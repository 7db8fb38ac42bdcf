//! `causeway user add|list|remove`: reviewer accounts of `causeway serve`. A password is read
//! from the terminal without echo, or as the first line of standard input when it is not a
//! terminal (for scripts).

use std::io::{BufRead as _, IsTerminal as _};
use std::path::PathBuf;

use anyhow::Context as _;
use causeway_core::api::Role;

use crate::db::{self, Db};
use crate::paths;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The database [default: $CAUSEWAY_HOME/causeway.db].
    #[arg(long, global = true)]
    pub db: Option<PathBuf>,
    #[command(subcommand)]
    pub action: Action,
}

#[derive(Debug, clap::Subcommand)]
pub enum Action {
    /// Add an account (the password comes from a prompt or standard input).
    Add {
        name: String,
        /// viewer, reviewer or admin.
        #[arg(long)]
        role: Role,
    },
    /// List the accounts.
    List,
    /// Remove an account and end its sessions.
    Remove { name: String },
}

fn read_password(name: &str) -> anyhow::Result<String> {
    if std::io::stdin().is_terminal() {
        let first = rpassword::prompt_password(format!("password for {name}: "))
            .context("cannot read the password")?;
        let again = rpassword::prompt_password("again: ").context("cannot read the password")?;
        anyhow::ensure!(first == again, "the two passwords differ");
        Ok(first)
    } else {
        let mut line = String::new();
        std::io::stdin()
            .lock()
            .read_line(&mut line)
            .context("cannot read the password from standard input")?;
        Ok(line.trim_end_matches(['\n', '\r']).to_owned())
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let path = args.db.clone().unwrap_or_else(paths::default_db);
    db::block_on(async {
        let db = Db::open_durable(&path).await?;
        match &args.action {
            Action::Add { name, role } => {
                db::users::check_name(name)?;
                let password = read_password(name)?;
                db::users::add_user(db.pool(), name, *role, &password).await?;
                println!("added {name} ({role})");
            }
            Action::List => {
                let users = db::users::list_users(db.pool()).await?;
                if users.is_empty() {
                    println!(
                        "no accounts (a loopback `causeway serve` runs in single-user local mode)"
                    );
                }
                for u in users {
                    println!("{}\t{}\t{}", u.name, u.role, u.created_at);
                }
            }
            Action::Remove { name } => {
                anyhow::ensure!(
                    db::users::remove_user(db.pool(), name).await?,
                    "there is no user called {name:?}"
                );
                println!("removed {name}");
            }
        }
        db.close().await;
        anyhow::Ok(())
    })?
}
