//! `sunlit register`.

/// Options of `sunlit register`.
#[derive(clap::Args, Debug)]
pub struct Args {}

pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`sunlit register` is not implemented yet")
}
