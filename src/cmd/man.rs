//! `gyrosurvey man [COMMAND]`: the manual page in roff on stdout, generated from the one
//! command-line definition (`clap_mangen`): the program's page (its synopsis, options and
//! subcommands), or a subcommand's (`gyrosurvey-COMMAND`).
//!
//! ```text
//! gyrosurvey man | man -l -
//! gyrosurvey man survey > gyrosurvey-survey.1
//! ```

use super::Cli;
use anyhow::Result;
use clap::CommandFactory;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A subcommand whose page to print (default: the program's page).
    #[arg(value_name = "COMMAND")]
    pub command: Option<String>,
}

pub fn run(args: Args) -> Result<()> {
    let mut top = Cli::command();
    top.build();
    let page = match &args.command {
        None => top,
        Some(name) => {
            let Some(sub) = top.find_subcommand(name) else {
                let names: Vec<&str> = top.get_subcommands().map(|c| c.get_name()).collect();
                return Err(super::values::usage(format!(
                    "man: `{}` is not a command (one of: {})",
                    crate::error::excerpt(name, 40),
                    names.join(", ")
                )));
            };
            // Built with the program: named `gyrosurvey-COMMAND`, its usage `gyrosurvey COMMAND`.
            sub.clone().version(env!("CARGO_PKG_VERSION"))
        }
    };
    let mut roff = Vec::new();
    clap_mangen::Man::new(page).render(&mut roff)?;
    let roff = title_first(&roff);
    crate::io::output::emit(None, |w| Ok::<_, anyhow::Error>(w.write_all(&roff)?))
}

/// The page with its `.TH` title line first: the requests the generator puts before it
/// (the definition of the apostrophe string) follow it instead, still before any text
/// that uses them, so that the page begins as a manual page does.
fn title_first(roff: &[u8]) -> Vec<u8> {
    let at = roff
        .windows(4)
        .enumerate()
        .find(|&(i, w)| w == b".TH " && (i == 0 || roff[i - 1] == b'\n'))
        .map(|(i, _)| i);
    let Some(at) = at else {
        return roff.to_vec();
    };
    let end = memchr::memchr(b'\n', &roff[at..]).map_or(roff.len(), |k| at + k + 1);
    let mut out = Vec::with_capacity(roff.len() + 1);
    out.extend_from_slice(&roff[at..end]);
    if !out.ends_with(b"\n") {
        out.push(b'\n');
    }
    out.extend_from_slice(&roff[..at]);
    out.extend_from_slice(&roff[end..]);
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_title_comes_first() {
        let page = b".ie a\n.el b\n.TH x 1\n.SH NAME\n";
        assert_eq!(super::title_first(page), b".TH x 1\n.ie a\n.el b\n.SH NAME\n".to_vec());
        assert_eq!(super::title_first(b".TH x\n.SH A\n"), b".TH x\n.SH A\n".to_vec());
    }
}
