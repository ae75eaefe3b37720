//! `idtool analyze` (being built; see its issue).

/// Arguments of `idtool analyze`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `idtool analyze`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("idtool analyze is not built yet")
}
