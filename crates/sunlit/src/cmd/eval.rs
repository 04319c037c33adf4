//! `sunlit eval`.

/// Options of `sunlit eval`.
#[derive(clap::Args, Debug)]
pub struct Args {}

pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`sunlit eval` is not implemented yet")
}
