//! `gyrosurvey`: parse, dispatch, print the error chain, exit (0 ok, 1 data or device
//! failure, 2 usage error: clap's, a command's `cmd::values::UsageError`, or two inputs or
//! two outputs that are both `-`).

mod cmd;

// The library's modules under the names the command files use (`crate::core`, ...).
use gyrosurvey::{core, device, error, io, report, survey, units};

use clap::Parser;
use cmd::{run, Cli};

fn main() {
    let cli = Cli::parse();
    // Before any output is begun: a signal removes the temporaries (`cmd::signal`).
    cmd::signal::install();
    if let Err(e) = run(cli) {
        // A closed pipe on stdout (`gyrosurvey ... | head`) is success, not an error.
        if e.chain().any(|c| {
            c.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
        }) {
            std::process::exit(0);
        }
        // A usage error the command found after parsing: clap's form and status (2). Two
        // inputs (outputs) that are both `-` are one too, wherever the guard found them.
        let streams = e.chain().find_map(|c| match c.downcast_ref::<io::output::Error>() {
            Some(io::output::Error::Streams(m)) => Some(m.as_str()),
            _ => None,
        });
        if let Some(u) = e
            .downcast_ref::<cmd::values::UsageError>()
            .map(|u| u.0.as_str())
            .or(streams)
        {
            use clap::CommandFactory;
            Cli::command().error(clap::error::ErrorKind::ValueValidation, u).exit()
        }
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
