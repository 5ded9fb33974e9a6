//! `gyrosurvey schema [NAME]`: the JSON Schema of a command's `--format json` document,
//! generated from the Rust type that writes it ([`crate::io::json::schema_of`]); without a
//! name, the list of names. docs/schema/NAME.schema.json holds each (tests/schema.rs checks
//! they are current and that the outputs validate against them).

use anyhow::Result;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The document: a command, or `budget-covariance`-style for a command with several
    /// (`gyrosurvey schema` lists them).
    pub name: Option<String>,
}

/// A document's name, what writes it, and the function that makes its schema.
pub type Entry = (&'static str, &'static str, fn() -> serde_json::Value);

pub const DOCUMENTS: &[Entry] = &[
    (
        "budget-covariance",
        "gyrosurvey budget --stations FILE --model MODEL --format json",
        || {
            crate::io::json::schema_of::<super::budget::CovarianceDoc>(
                "gyrosurvey budget --stations FILE --model MODEL --format json",
            )
        },
    ),
    (
        "budget-monte-carlo",
        "gyrosurvey budget --monte-carlo N --stations FILE --format json",
        || {
            crate::io::json::schema_of::<super::budget::MonteCarloDoc>(
                "gyrosurvey budget --monte-carlo N --stations FILE --format json",
            )
        },
    ),
    (
        "budget-station",
        "gyrosurvey budget LOG|--stations FILE --format json",
        || {
            crate::io::json::schema_of::<super::budget::StationDoc>(
                "gyrosurvey budget LOG|--stations FILE --format json",
            )
        },
    ),
    ("budget-sweep", "gyrosurvey budget --sweep --format json", || {
        crate::io::json::schema_of::<super::budget::SweepDoc>("gyrosurvey budget --sweep --format json")
    }),
    ("compare", "gyrosurvey compare --format json", || {
        crate::io::json::schema_of::<super::compare::CompareDoc<'static>>("gyrosurvey compare --format json")
    }),
    ("compass", "gyrosurvey compass --format json", || {
        crate::io::json::schema_of::<super::compass::CompassDoc>("gyrosurvey compass --format json")
    }),
    ("survey", "gyrosurvey survey --format json", || {
        crate::io::json::schema_of::<super::survey::SurveysDoc>("gyrosurvey survey --format json")
    }),
    ("trajectory", "gyrosurvey trajectory --format json", || {
        crate::io::json::schema_of::<super::trajectory::TrajectoryDoc>("gyrosurvey trajectory --format json")
    }),
    ("allan", "gyrosurvey allan --format json", || {
        crate::io::json::schema_of::<super::allan::AllanDoc<'static>>("gyrosurvey allan --format json")
    }),
    ("ingest", "gyrosurvey ingest --format json", || {
        crate::io::json::schema_of::<super::ingest::IngestDoc<'static>>("gyrosurvey ingest --format json")
    }),
    ("device-info", "gyrosurvey device info --format json", || {
        crate::io::json::schema_of::<super::device::DeviceInfoDoc>("gyrosurvey device info --format json")
    }),
];

pub fn run(args: Args) -> Result<()> {
    let text = match args.name {
        None => DOCUMENTS
            .iter()
            .map(|(name, what, _)| format!("{name}\t{what}\n"))
            .collect::<String>(),
        Some(name) => {
            let Some((_, _, schema)) = DOCUMENTS.iter().find(|(n, _, _)| *n == name) else {
                let names: Vec<&str> = DOCUMENTS.iter().map(|d| d.0).collect();
                return Err(super::values::usage(format!(
                    "no document named `{name}` (one of: {})",
                    names.join(", ")
                )));
            };
            serde_json::to_string_pretty(&schema())? + "\n"
        }
    };
    crate::io::output::emit(None, |w| Ok::<_, anyhow::Error>(w.write_all(text.as_bytes())?))
}
