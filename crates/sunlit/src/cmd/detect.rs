//! `sunlit detect`.

/// Options of `sunlit detect`.
#[derive(clap::Args, Debug)]
pub struct Args {}

pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`sunlit detect` is not implemented yet")
}
