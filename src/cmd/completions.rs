//! `gyrosurvey completions SHELL`: the shell's completion script on stdout, generated from
//! the one command-line definition (`clap_complete`), so it knows every subcommand and
//! option there is (docs/CLI.md, README "Shell integration").
//!
//! ```text
//! gyrosurvey completions bash > ~/.local/share/bash-completion/completions/gyrosurvey
//! ```

use super::Cli;
use anyhow::Result;
use clap::CommandFactory;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The shell to complete in.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

pub fn run(args: Args) -> Result<()> {
    // Made whole first: the generator cannot report a failed write (a closed pipe), the
    // writer below can.
    let mut script = Vec::new();
    clap_complete::generate(args.shell, &mut Cli::command(), "gyrosurvey", &mut script);
    crate::io::output::emit(None, |w| Ok::<_, anyhow::Error>(w.write_all(&script)?))
}
