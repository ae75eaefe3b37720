//! `idtool trim` (being built; see its issue).

/// Arguments of `idtool trim`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `idtool trim`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("idtool trim is not built yet")
}
