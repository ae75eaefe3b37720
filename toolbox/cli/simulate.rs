//! `idtool simulate` (being built; see its issue).

/// Arguments of `idtool simulate`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `idtool simulate`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("idtool simulate is not built yet")
}
