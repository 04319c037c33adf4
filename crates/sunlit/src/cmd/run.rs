//! `sunlit run`.

/// Options of `sunlit run`.
#[derive(clap::Args, Debug)]
pub struct Args {}

pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`sunlit run` is not implemented yet")
}
