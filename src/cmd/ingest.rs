//! `gyrosurvey ingest` (stub: to be written).

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: super::Common,
}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("ingest: not implemented yet")
}
