//! `adhesion-cli analyze`: being written (see issue 5); this placeholder only refuses.

use clap::Args;

/// Arguments of `analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {}

/// Runs the command.
pub fn run(_args: &AnalyzeArgs) -> anyhow::Result<()> {
    anyhow::bail!("analyze is not available yet")
}
