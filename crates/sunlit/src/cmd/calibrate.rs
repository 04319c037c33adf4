//! `sunlit calibrate`.

/// Options of `sunlit calibrate`.
#[derive(clap::Args, Debug)]
pub struct Args {}

pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`sunlit calibrate` is not implemented yet")
}
