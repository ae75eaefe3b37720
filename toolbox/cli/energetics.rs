//! `idtool energetics` (being built; see its issue).

/// Arguments of `idtool energetics`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `idtool energetics`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("idtool energetics is not built yet")
}
