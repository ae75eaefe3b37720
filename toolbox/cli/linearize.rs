//! `idtool linearize` (being built; see its issue).

/// Arguments of `idtool linearize`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `idtool linearize`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("idtool linearize is not built yet")
}
