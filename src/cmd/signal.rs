//! The process's one handler of Ctrl-C, SIGTERM and SIGHUP (`ctrlc` allows one handler per
//! process, so every command shares this one), installed by `main` before any command runs.
//!
//! By default a signal removes every temporary the process has alive (the outputs being
//! written, `--through-log`'s folder: [`crate::io::output::exit_removing_temporaries`]) and
//! exits with status 130, whichever of the three signals it was (the handler is not told
//! which). A command that stops itself cleanly instead (the `device` commands: stop the
//! probe's sampling, sync the log) asks for [`stop_flag`]: from then on a signal only sets
//! that flag.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// The exit status after a signal: 128 + SIGINT, what a shell reports for Ctrl-C.
pub const INTERRUPTED: i32 = 130;

/// The flag of [`stop_flag`], once a command asked for it.
static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Installs the handler. Without one (the platform refused) a signal ends the process as
/// it would anyway, and temporaries may stay behind: said on stderr, not an error.
pub fn install() {
    let installed = ctrlc::set_handler(|| match STOP.get() {
        Some(flag) => flag.store(true, Ordering::SeqCst),
        None => crate::io::output::exit_removing_temporaries(INTERRUPTED),
    });
    if let Err(e) = installed {
        eprintln!("note: cannot catch Ctrl-C ({e}): an interrupted output may leave its temporary file");
    }
}

/// The flag a signal sets from now on, instead of ending the process (for a command that
/// polls it and stops by itself).
pub fn stop_flag() -> Arc<AtomicBool> {
    STOP.get_or_init(|| Arc::new(AtomicBool::new(false))).clone()
}
