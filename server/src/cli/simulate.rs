//! `causeway simulate` (owned by the simulator work; placeholder).

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("simulate is not implemented yet")
}
