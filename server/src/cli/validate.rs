//! `causeway validate DIR` (owned by the dataset-contract work; placeholder).

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("validate is not implemented yet")
}
