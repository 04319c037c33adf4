//! `sunlit evaluate-model`.

/// Options of `sunlit evaluate-model`.
#[derive(clap::Args, Debug)]
pub struct Args {}

pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`sunlit evaluate-model` is not implemented yet")
}
