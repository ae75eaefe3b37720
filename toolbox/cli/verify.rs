//! `idtool verify` (being built; see its issue).

/// Arguments of `idtool verify`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `idtool verify`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("idtool verify is not built yet")
}
