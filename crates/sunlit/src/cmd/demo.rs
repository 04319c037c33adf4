//! `sunlit demo`.

/// Options of `sunlit demo`.
#[derive(clap::Args, Debug)]
pub struct Args {}

pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("`sunlit demo` is not implemented yet")
}
