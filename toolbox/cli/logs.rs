//! `idtool logs` (being built; see its issue).

/// Arguments of `idtool logs`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `idtool logs`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("idtool logs is not built yet")
}
