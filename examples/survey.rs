//! The whole survey of one log through the library, no command line parser: open the log
//! (or `-` for standard input), run the survey with the default settings, print the
//! station listing with coordinates and the QC counts.
//!
//! `cargo run --release --example survey -- data/demo-point.csv`

use gyrosurvey::survey::{self, Input, Settings};
use std::io::Write;
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    match listing() {
        // A closed pipe (`... | head`) is the reader's choice, not a failure.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            Ok(())
        }
        other => other,
    }
}

fn listing() -> anyhow::Result<()> {
    let Some(path) = std::env::args_os().nth(1).map(PathBuf::from) else {
        eprintln!("usage: survey LOG   (a raw probe log or a position summary; - for standard input)");
        std::process::exit(2);
    };
    let input = Input::open(&path)?;
    let s = survey::run(input, &Settings::default(), &mut |_| {})?;
    let c = &s.compassed;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{}: {} stations, method {}, latitude {:.4} deg",
        c.file,
        c.solutions.len(),
        c.method.name(),
        c.site.latitude_rad.to_degrees()
    )?;
    writeln!(
        out,
        "{:>4} {:>9} {:>8} {:>8} {:>9} {:>9} {:>9}  qc",
        "stn", "md_m", "inc_deg", "azi_deg", "north_m", "east_m", "tvd_m"
    )?;
    // `+ 0.0` prints a negative zero as 0.
    let cell = |x: Option<f64>, d: usize| x.map_or("-".to_string(), |v| format!("{:.d$}", v + 0.0));
    for (sol, p) in c.solutions.iter().zip(&s.points) {
        writeln!(
            out,
            "{:>4} {:>9.2} {:>8} {:>8} {:>9} {:>9} {:>9}  {}",
            sol.station,
            sol.md_m,
            cell(sol.inclination_rad.map(f64::to_degrees), 3),
            cell(sol.azimuth_rad.map(|a| a.to_degrees().rem_euclid(360.0)), 2),
            cell(p.map(|p| p.north_m), 2),
            cell(p.map(|p| p.east_m), 2),
            cell(p.map(|p| p.tvd_m), 2),
            if sol.qc.is_empty() {
                "ok".to_string()
            } else {
                gyrosurvey::core::qc::flag::join(&sol.qc, ",")
            }
        )?;
    }
    let q = survey::qc_summary(c);
    writeln!(out, "QC: {} of {} stations pass every check", q.passed, q.stations)?;
    for n in &c.facts.notes {
        eprintln!("note: {n}");
    }
    Ok(())
}
