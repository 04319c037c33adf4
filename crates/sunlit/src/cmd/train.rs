//! `sunlit train`.

/// Options of `sunlit train`.
#[derive(clap::Args, Debug)]
pub struct Args {}

pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`sunlit train` is not implemented yet")
}
