//! `gyrosurvey simulate` (stub: to be written).

#[derive(Debug, clap::Subcommand)]
pub enum Which {
    /// A point-mode survey log.
    Point(PointArgs),
}

#[derive(Debug, clap::Args)]
pub struct PointArgs {}

pub fn run(_w: Which) -> anyhow::Result<()> {
    anyhow::bail!("simulate: not implemented yet")
}
