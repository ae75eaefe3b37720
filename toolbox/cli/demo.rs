//! `idtool demo` (being built; see its issue).

/// Arguments of `idtool demo`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `idtool demo`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("idtool demo is not built yet")
}
