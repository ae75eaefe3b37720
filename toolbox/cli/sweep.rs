//! `idtool sweep` (being built; see its issue).

/// Arguments of `idtool sweep`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `idtool sweep`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("idtool sweep is not built yet")
}
