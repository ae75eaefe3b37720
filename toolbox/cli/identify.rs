//! `idtool identify` (being built; see its issue).

/// Arguments of `idtool identify`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `idtool identify`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("idtool identify is not built yet")
}
