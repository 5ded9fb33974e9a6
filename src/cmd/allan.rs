//! `gyrosurvey allan LOG`: the Allan deviation (or one of its family) of one column, with
//! confidence intervals, the IEEE 952 noise terms and the per-position averaging time
//! that minimises a point station's azimuth sigma (docs/METHOD.md section 7).

use crate::cmd::Format;
use crate::core::allan::noise::{noise_terms, CurvePoint, NoiseTerms, Reading, Term};
use crate::core::allan::recommend::{recommend, Recommendation};
use crate::core::allan::{self, analyse, averaging_factors, ChiSquare, CiOptions, Gaps, Kind, Point, TauSpec};
use crate::io::column::{read_column_from, Column};
use crate::io::meta::Metadata;
use crate::io::number::{fixed, plain};
use crate::io::output::{emit, render_table};
use anyhow::{bail, Context, Result};
use schemars::JsonSchema;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Input: a raw log (CSV or JSON Lines) or any CSV with a header, lines of at most 1 MiB;
--column names a numeric column (default gyro_dph), its unit is the suffix of its name and
every deviation is in that unit. The sample interval tau0 comes from t_s (the median step),
else --rate, else the log's sample_rate_hz.

Rate input (the default) is integrated to phase as Stable32 does: x[0] = 0,
x[k] = tau0 (y[0] + ... + y[k-1]), so N samples give N + 1 phase points.

--taus: octave (m = 1, 2, 4, ...), decade, all (every m), N-per-decade, or seconds 1,10,100.
Every m of mdev, tdev, ohdev, totdev (and oadev with gaps) costs O(N^2): past 5e10 terms
(about 3 x 10^5 samples) it is refused; gap-free oadev does every m in O(N log^2 N).
Confidence: 68.3 % by default (--confidence), chi-square bounds on Greenhall's EDF with the
noise type identified at each tau (lag-1 autocorrelation) unless --alpha fixes it.

Gaps: an empty or NaN cell, or a step in t_s over 1.5 tau0, is a gap. They are reported and
refused unless --gaps split (the longest gap-free run) or --gaps fill (gaps kept as missing
samples; every term whose span touches one is left out).

Noise terms (IEEE 952) come from the overlapping Allan deviation at 10 taus a decade, read
by slope lines and by a weighted least-squares fit; a gyro column (gyro_dph, gyro_dps,
gyro_rps) also gets the averaging time per position that minimises the predicted azimuth
sigma of a point station within --station-budget-s.";

#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// A raw log or a CSV with a header line.
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// The column to analyse.
    #[arg(long, default_value = "gyro_dph")]
    pub column: String,
    /// The estimator.
    #[arg(long, value_enum, default_value_t = KindArg::Oadev)]
    pub kind: KindArg,
    /// octave, decade, all, N-per-decade, or a comma list of seconds.
    #[arg(long, default_value = "octave", value_parser = parse_taus)]
    pub taus: TauSpec,
    /// Whether the column is a rate (frequency) or its integral (phase).
    #[arg(long, value_enum, default_value_t = DataArg::Rate)]
    pub data: DataArg,
    /// Sample rate, Hz, where the file has no t_s column.
    #[arg(long, value_name = "HZ", value_parser = super::values::above(0.0, 1e6, "Hz"))]
    pub rate: Option<f64>,
    /// What to do with gaps.
    #[arg(long, value_enum, default_value_t = GapsArg::Refuse)]
    pub gaps: GapsArg,
    /// Noise exponent alpha (S_y ~ f^alpha) for the EDF instead of identifying it.
    #[arg(long, allow_hyphen_values = true, value_parser = clap::value_parser!(i32).range(-4..=2))]
    pub alpha: Option<i32>,
    /// Two-sided confidence level of the intervals.
    #[arg(long, default_value_t = 0.683, value_parser = super::values::level)]
    pub confidence: f64,
    /// Chi-square quantiles of the intervals: exact, or as Stable32 computes them (its
    /// large-EDF approximation above 100 degrees of freedom) to reproduce its tables.
    #[arg(long, value_enum, default_value_t = ChiSquareArg::Exact)]
    pub chi_square: ChiSquareArg,
    /// Time budget of one point station, s (all positions and turns).
    #[arg(long, default_value_t = 240.0, value_parser = super::values::above(0.0, 86_400.0, "s"))]
    pub station_budget_s: f64,
    /// Frame positions a station.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
    pub positions: u32,
    /// Time of one frame turn, s.
    #[arg(long, default_value_t = 5.0, value_parser = super::values::within(0.0, 3600.0, "s"))]
    pub turn_time_s: f64,
    /// Also draw the curve: FILE.svg or FILE.png.
    #[arg(long, value_name = "FILE", value_parser = super::values::file_output)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub common: super::Common,
}

/// `--kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum KindArg {
    Adev,
    Oadev,
    Mdev,
    Hdev,
    Ohdev,
    Tdev,
    Totdev,
}

impl From<KindArg> for Kind {
    fn from(k: KindArg) -> Kind {
        match k {
            KindArg::Adev => Kind::Adev,
            KindArg::Oadev => Kind::Oadev,
            KindArg::Mdev => Kind::Mdev,
            KindArg::Hdev => Kind::Hdev,
            KindArg::Ohdev => Kind::Ohdev,
            KindArg::Tdev => Kind::Tdev,
            KindArg::Totdev => Kind::Totdev,
        }
    }
}

/// `--data`; in JSON `rate` or `phase`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum DataArg {
    Rate,
    Phase,
}

/// `--chi-square`, named as on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ChiSquareArg {
    /// The exact quantiles.
    Exact,
    /// Stable32's (A&S 26.4.17 above 100 degrees of freedom).
    Stable32,
}

/// `--gaps`; in JSON `refuse`, `split` or `fill`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum GapsArg {
    /// Report them and stop.
    Refuse,
    /// Use the longest gap-free run.
    Split,
    /// Keep them as missing samples (gap-aware estimator).
    Fill,
}

fn parse_taus(s: &str) -> Result<TauSpec, String> {
    match s.trim() {
        "octave" => return Ok(TauSpec::Octave),
        "decade" => return Ok(TauSpec::Decade),
        "all" => return Ok(TauSpec::All),
        _ => {}
    }
    if let Some(k) = s.trim().strip_suffix("-per-decade") {
        return match k.parse::<u32>() {
            Ok(k) if k > 0 => Ok(TauSpec::PerDecade(k)),
            _ => Err(format!("`{s}`: expected N-per-decade with N a whole number > 0")),
        };
    }
    let taus = s
        .split(',')
        .map(super::values::positive)
        .collect::<Result<Vec<f64>, String>>()?;
    Ok(TauSpec::List(taus))
}

/// The record after gap handling, as phase.
struct Series {
    phase: Vec<f64>,
    gaps: Option<Gaps>,
    samples_in: usize,
    samples_used: usize,
    nan_samples: usize,
    missing_samples: usize,
    gap_count: usize,
}

/// Finds the sample interval: the median step of t_s, else --rate, else sample_rate_hz.
fn sample_interval(col: &Column, rate: Option<f64>, file: &str) -> Result<f64> {
    if let Some(hz) = rate {
        return Ok(1.0 / hz);
    }
    if let Some(t) = &col.t_s {
        // The median of up to 10001 leading steps: robust to a few gaps.
        let mut steps: Vec<f64> = t.windows(2).take(10_001).map(|w| w[1] - w[0]).collect();
        if steps.is_empty() {
            bail!("{file}: one sample has no sample interval (give --rate)");
        }
        let mid = steps.len() / 2;
        let (_, med, _) = steps.select_nth_unstable_by(mid, f64::total_cmp);
        let med = *med;
        // Without gaps the span over the count is the step with the rounding of the
        // printed times averaged away (0.01, not 0.009999999999999787).
        let (first, last) = (t[0], t[t.len() - 1]);
        let mean = (last - first) / (t.len() - 1) as f64;
        let regular = t.windows(2).all(|w| (w[1] - w[0]) < 1.5 * med);
        return Ok(if regular { mean } else { med });
    }
    match col.metadata.get_f64("sample_rate_hz", file)? {
        Some(hz) if hz > 0.0 => Ok(1.0 / hz),
        _ => bail!("{file}: no t_s column and no sample_rate_hz: give --rate HZ"),
    }
}

/// A sample slot: a value (NaN if missing in the file) or a run of samples missing from t_s.
fn build_series(col: Column, tau0_s: f64, data: DataArg, mode: GapsArg, file: &str, quiet: bool) -> Result<Series> {
    let Column {
        values,
        t_s,
        first_line,
        ..
    } = col;
    let samples_in = values.len();
    // Missing samples before row k, from steps of t_s over 1.5 tau0.
    let mut holes: Vec<(usize, usize)> = Vec::new();
    if let Some(t) = &t_s {
        for (k, w) in t.windows(2).enumerate() {
            let steps = ((w[1] - w[0]) / tau0_s).round();
            if (w[1] - w[0]) > 1.5 * tau0_s {
                holes.push((k + 1, steps as usize - 1));
            }
        }
    }
    drop(t_s);
    let nan_samples = values.iter().filter(|v| v.is_nan()).count();
    let missing_samples: usize = holes.iter().map(|h| h.1).sum();
    let nan_runs = values.windows(2).filter(|w| w[1].is_nan() && !w[0].is_nan()).count()
        + usize::from(values.first().is_some_and(|v| v.is_nan()));
    let gap_count = holes.len() + nan_runs;
    if gap_count > 0 {
        let first_nan = values.iter().position(|v| v.is_nan());
        let first_hole = holes.first().map(|h| h.0);
        let first = first_nan.into_iter().chain(first_hole).min().unwrap_or(0);
        let what = format!(
            "{file}: {gap_count} gap(s): {nan_samples} empty/NaN sample(s), {missing_samples} sample(s) missing from t_s; the first at line {}",
            first_line + first as u64
        );
        match mode {
            GapsArg::Refuse => bail!("{what}; use --gaps split (longest gap-free run) or --gaps fill (gap-aware)"),
            _ => super::note(quiet, &what),
        }
    }
    // The slots in time order: Some(v) or None (missing), without materialising twice.
    let mut slots: Vec<f64> = if holes.is_empty() {
        values
    } else {
        let mut out = Vec::with_capacity(samples_in + missing_samples.min(samples_in * 4));
        let mut h = holes.iter().peekable();
        for (k, v) in values.into_iter().enumerate() {
            if let Some(&&(at, n)) = h.peek() {
                if at == k {
                    out.extend(std::iter::repeat(f64::NAN).take(n));
                    h.next();
                }
            }
            out.push(v);
        }
        out
    };
    if mode == GapsArg::Split && gap_count > 0 {
        let (mut best, mut start) = ((0usize, 0usize), 0usize);
        for k in 0..=slots.len() {
            if k == slots.len() || slots[k].is_nan() {
                if k - start > best.1 - best.0 {
                    best = (start, k);
                }
                start = k + 1;
            }
        }
        slots.truncate(best.1);
        slots.drain(..best.0);
        super::note(
            quiet,
            format!("using the longest gap-free run: {} samples", slots.len()),
        );
    }
    let samples_used = slots.len();
    let bad: Vec<bool> = slots.iter().map(|v| v.is_nan()).collect::<Vec<_>>();
    let any_bad = bad.iter().any(|b| *b);
    let (phase, gaps) = match data {
        DataArg::Rate => {
            let gaps = if any_bad {
                Gaps::from_bad_intervals(bad.iter().copied())
            } else {
                None
            };
            for v in slots.iter_mut().filter(|v| v.is_nan()) {
                *v = 0.0;
            }
            allan::rate_to_phase_in_place(&mut slots, tau0_s);
            (slots, gaps)
        }
        DataArg::Phase => {
            let gaps = if any_bad { Gaps::from_bad_points(&bad) } else { None };
            // A missing phase point is held at the last one: every term touching it is out.
            let mut last = slots.iter().copied().find(|v| !v.is_nan()).unwrap_or(0.0);
            for v in slots.iter_mut() {
                if v.is_nan() {
                    *v = last;
                } else {
                    last = *v;
                }
            }
            (slots, gaps)
        }
    };
    Ok(Series {
        phase,
        gaps,
        samples_in,
        samples_used,
        nan_samples,
        missing_samples,
        gap_count,
    })
}

/// How the column's unit turns into rad/s, for a gyro column (for the recommendation).
fn rps_per_unit(column: &str) -> Option<f64> {
    if column.ends_with("_dph") {
        Some(crate::units::RPS_PER_DPH)
    } else if column.ends_with("_dps") {
        Some(std::f64::consts::PI / 180.0)
    } else if column.ends_with("_rps") {
        Some(1.0)
    } else {
        None
    }
}

/// The column's unit: the suffix after its last `_` (`gyro_dph` -> `dph`).
fn unit_of(column: &str) -> &str {
    column.rsplit_once('_').map_or("", |(_, u)| u)
}

/// Everything the outputs show.
pub struct Analysis {
    pub column: String,
    pub kind: Kind,
    pub data: DataArg,
    pub tau0_s: f64,
    pub points: Vec<Point>,
    pub noise: NoiseTerms,
    pub recommendation: Option<(Recommendation, f64)>,
}

pub fn run(args: Args) -> Result<()> {
    let common = &args.common;
    if let Some(p) = &args.plot {
        crate::io::plot::check_extension(p)?;
    }
    common
        .guard()
        .maybe_output(args.plot.as_ref(), "the --plot output of this command")
        .input(&args.log, "the log of this command")
        .check()?;
    let file = args.log.display().to_string();
    let reader = crate::io::text::open(&args.log).with_context(|| format!("cannot open {file}"))?;
    let mut col = read_column_from(
        std::io::BufReader::with_capacity(1 << 20, reader),
        &args.log,
        &file,
        &args.column,
    )?;
    let tau0_s = sample_interval(&col, args.rate, &file)?;
    let latitude_deg = match common.latitude {
        Some(l) => Some(l),
        None => col.metadata.latitude_deg(&file)?,
    };
    let input_metadata = std::mem::take(&mut col.metadata);
    let series = build_series(col, tau0_s, args.data, args.gaps, &file, common.quiet)?;
    let kind = Kind::from(args.kind);
    if kind == Kind::Totdev && series.gaps.is_some() {
        bail!("{file}: totdev needs a gap-free record: use --gaps split");
    }
    let n = series.phase.len();
    let ms = averaging_factors(&args.taus, kind, n, tau0_s).map_err(|e| anyhow::anyhow!("{file}: {e}"))?;
    allan::check_cost(kind, n, &ms, series.gaps.is_some()).map_err(|e| super::values::usage(format!("--taus: {e}")))?;
    let ci = CiOptions {
        level: args.confidence,
        alpha: args.alpha,
        chi_square: match args.chi_square {
            ChiSquareArg::Exact => ChiSquare::Exact,
            ChiSquareArg::Stable32 => ChiSquare::Stable32,
        },
    };
    let gaps = series.gaps.as_ref();
    let points = analyse(kind, &series.phase, gaps, tau0_s, &ms, ci);

    // Noise terms and the recommendation read the overlapping Allan deviation, 10 taus a
    // decade, plus the longest tau the station budget allows.
    let p = f64::from(args.positions);
    let tau_max_s = (args.station_budget_s - (p - 1.0) * args.turn_time_s) / p;
    let mut noise_ms = averaging_factors(&TauSpec::PerDecade(10), Kind::Oadev, n, tau0_s).unwrap_or_default();
    let m_budget = (tau_max_s / tau0_s).floor() as usize;
    if m_budget >= 1 && m_budget <= allan::max_factor(Kind::Oadev, n) {
        noise_ms.push(m_budget);
        noise_ms.sort_unstable();
        noise_ms.dedup();
    }
    let curve = analyse(Kind::Oadev, &series.phase, gaps, tau0_s, &noise_ms, ci);
    let noise_curve: Vec<CurvePoint> = curve.iter().map(CurvePoint::from).collect();
    let noise = noise_terms(&noise_curve);
    let recommendation = match (args.data, rps_per_unit(&args.column)) {
        (DataArg::Rate, Some(k)) => {
            let lat = latitude_deg.unwrap_or(0.0);
            if latitude_deg.is_none() {
                super::note(
                    common.quiet,
                    "no latitude: the azimuth sigma is for the equator (give --latitude)",
                );
            }
            let c: Vec<(f64, f64)> = curve.iter().map(|q| (q.tau_s, q.dev * k)).collect();
            recommend(
                &c,
                args.station_budget_s,
                args.positions,
                args.turn_time_s,
                lat.to_radians(),
            )
            .map(|r| (r, lat))
        }
        _ => None,
    };
    drop(series.phase);
    let analysis = Analysis {
        column: args.column.clone(),
        kind,
        data: args.data,
        tau0_s,
        points,
        noise,
        recommendation,
    };
    if let Some(p) = &args.plot {
        crate::io::plot::plot_allan(p, &analysis_plot(&analysis, &file, args.confidence))?;
    }
    let gaps = GapsRow {
        gaps: series.gap_count,
        nan_samples: series.nan_samples,
        missing_samples: series.missing_samples,
        samples: series.samples_in,
        samples_used: series.samples_used,
        mode: args.gaps,
    };
    let budget = (args.station_budget_s, args.positions, args.turn_time_s);
    let metadata = csv_metadata(&input_metadata, &analysis, args.confidence);
    emit(common.output.as_deref(), |w| match common.format {
        Format::Json => write_json(w, &file, &analysis, gaps, budget),
        Format::Csv => write_csv(w, &analysis, &metadata),
        Format::Table => write_table(w, &analysis),
    })
}

/// The plot's content in the column's units: the curve and its confidence intervals, the
/// fitted noise terms `allan` reports (values as its table gives them), titled with the
/// quantity and `file` as the user named it.
fn analysis_plot(a: &Analysis, file: &str, confidence: f64) -> crate::io::plot::AllanPlot {
    use crate::io::plot::{spelt_unit, NoiseLine};
    let unit = unit_of(&a.column);
    let noise_lines = if matches!(a.kind, Kind::Adev | Kind::Oadev | Kind::Totdev) {
        a.noise
            .fit
            .iter()
            .filter_map(|r| {
                let value = r.value?;
                let (u, k) = term_unit(r.term, unit);
                Some(NoiseLine {
                    term: r.term,
                    value,
                    reported: value * k,
                    unit: spelt_unit(&u),
                    resolved: r.resolved,
                })
            })
            .collect()
    } else {
        Vec::new()
    };
    let quantity = match a.kind {
        Kind::Adev => "Allan deviation",
        Kind::Oadev => "overlapping Allan deviation",
        Kind::Mdev => "modified Allan deviation",
        Kind::Hdev => "Hadamard deviation",
        Kind::Ohdev => "overlapping Hadamard deviation",
        Kind::Tdev => "time deviation",
        Kind::Totdev => "total deviation",
    };
    let spelt = spelt_unit(unit);
    let y_unit = match (a.kind, unit.is_empty()) {
        (Kind::Tdev, true) => "s".to_string(),
        (Kind::Tdev, false) => format!("({spelt}) s"),
        (_, _) => spelt,
    };
    crate::io::plot::AllanPlot {
        title: format!("{} ({}) of {}: {file}", quantity, a.kind.name(), a.column),
        y_label: if y_unit.is_empty() {
            quantity.to_string()
        } else {
            format!("{quantity} ({y_unit})")
        },
        points: a.points.iter().map(|p| (p.tau_s, p.dev, p.ci)).collect(),
        confidence,
        noise_lines,
    }
}

/// The unit of a term's value for a column in `unit`, and the factor from the core's
/// (unit x s^k) to it: deg/h columns report N in deg/sqrt(h) and K in deg/h/sqrt(h).
fn term_unit(t: Term, unit: &str) -> (String, f64) {
    // `u` joined to a suffix, or the suffix alone for a column without a unit.
    let with = |suffix: &str| match (unit.is_empty(), suffix.is_empty()) {
        (true, _) => suffix.to_string(),
        (false, true) => unit.to_string(),
        (false, false) => format!("{unit}_{suffix}"),
    };
    match (t, unit) {
        (Term::Quantization, "dph") => ("deg".into(), 1.0 / 3600.0),
        (Term::AngleRandomWalk, "dph") => ("dprh".into(), 1.0 / 60.0),
        (Term::RateRandomWalk, "dph") => ("dph_rh".into(), 60.0),
        (Term::RateRamp, "dph") => ("dph_per_h".into(), 3600.0),
        // An accelerometer's white noise: g sqrt(s) is g/sqrt(Hz).
        (Term::AngleRandomWalk, "g") => ("g_per_rhz".into(), 1.0),
        (Term::Quantization, _) => (with("s"), 1.0),
        (Term::AngleRandomWalk, _) => (with("rs"), 1.0),
        (Term::BiasInstability, _) => (with(""), 1.0),
        (Term::RateRandomWalk, _) => (with("per_rs"), 1.0),
        (Term::RateRamp, _) => (with("per_s"), 1.0),
    }
}

/// `allan --format json` (docs/schema/allan.schema.json): the curve first (a `--taus all`
/// curve has N/2 points, written as they are serialized), then the record and the readings.
#[derive(Debug, Serialize, JsonSchema)]
pub struct AllanDoc<'a> {
    /// The curve asked for (`--kind`, `--taus`), in increasing tau.
    #[serde(serialize_with = "point_rows")]
    #[schemars(with = "Vec<PointRow>")]
    pub points: &'a [Point],
    /// The input as named on the command line.
    pub file: &'a str,
    /// The column analysed; its unit is the suffix of its name.
    pub column: &'a str,
    /// The estimator: `adev`, `oadev`, `mdev`, `hdev`, `ohdev`, `tdev`, `totdev`.
    pub kind: &'static str,
    pub data: DataArg,
    /// The sample interval, s.
    pub tau0_s: f64,
    pub gaps: GapsRow,
    pub noise: Noise,
    pub noise_terms: NoiseTermsDoc,
    /// The averaging time per position that minimises a point station's azimuth sigma;
    /// null for a column that is not a gyro rate, for `--data phase`, or where no tau fits
    /// the budget.
    pub recommendation: Option<RecommendationRow>,
}

/// One tau of the curve, deviations in the column's unit (`tdev`: that unit times s).
#[derive(Debug, Serialize, JsonSchema)]
pub struct PointRow {
    /// Averaging time, s.
    pub tau_s: f64,
    /// The deviation; null where it is not a number.
    pub dev: Option<f64>,
    /// The confidence interval's bounds (`--confidence`); null where the EDF is undefined.
    pub ci_low: Option<f64>,
    pub ci_high: Option<f64>,
    /// Number of terms in the sum.
    pub n: usize,
    /// Equivalent degrees of freedom; null where undefined.
    pub edf: Option<f64>,
    /// The noise exponent used for the EDF (S_y ~ f^alpha), identified or `--alpha`.
    pub alpha: i32,
}

impl From<&Point> for PointRow {
    fn from(p: &Point) -> PointRow {
        PointRow {
            tau_s: p.tau_s,
            dev: finite(p.dev),
            ci_low: p.ci.and_then(|c| finite(c.0)),
            ci_high: p.ci.and_then(|c| finite(c.1)),
            n: p.n,
            edf: finite(p.edf),
            alpha: p.alpha,
        }
    }
}

/// The points as [`PointRow`]s, one at a time (the curve is never copied).
fn point_rows<S: serde::Serializer>(points: &&[Point], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(points.iter().map(PointRow::from))
}

/// The record's gaps and what was done with them (`--gaps`).
#[derive(Debug, Serialize, JsonSchema)]
pub struct GapsRow {
    /// Gaps found: runs of empty/NaN samples and steps in t_s over 1.5 tau0.
    pub gaps: usize,
    /// Empty or NaN samples.
    pub nan_samples: usize,
    /// Samples missing from t_s.
    pub missing_samples: usize,
    /// Samples read.
    pub samples: usize,
    /// Sample slots analysed (`split`: the longest gap-free run; `fill`: with the missing).
    pub samples_used: usize,
    pub mode: GapsArg,
}

/// A slope reading of one noise term as `noise` gives it: the value where the reading
/// resolves the term; otherwise no value, the highest line still touching the curve as an
/// upper bound (where there is one) and the reason.
struct TermReport {
    value: Option<f64>,
    upper_bound: Option<f64>,
    note: Option<String>,
}

impl TermReport {
    fn of(a: &Analysis, t: Term, unit: &str) -> TermReport {
        let r = a.noise.slope.iter().find(|r| r.term == t);
        let v = r.and_then(|r| r.value).map(|v| v * term_unit(t, unit).1);
        if r.is_some_and(|r| r.resolved) {
            TermReport {
                value: v,
                upper_bound: None,
                note: None,
            }
        } else {
            TermReport {
                value: None,
                upper_bound: v,
                note: Some(r.and_then(|r| r.note.clone()).unwrap_or_else(|| "not resolved".into())),
            }
        }
    }
}

/// The `noise` object of one key set: each term's value (null where the slope reading does
/// not resolve it), its `<key>_upper_bound` only where it is not resolved and a line still
/// touches the curve, and `notes` (why, for each term not resolved).
macro_rules! noise_object {
    ($(#[$doc:meta])* $name:ident {
        $arw:ident, $arw_ub:ident, $bi:ident, $bi_ub:ident, $rrw:ident, $rrw_ub:ident
    }) => {
        $(#[$doc])*
        #[derive(Debug, Serialize, JsonSchema)]
        // In the schema: no other key (the two key sets are told apart).
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// Angle random walk (null: not resolved).
            pub $arw: Option<f64>,
            /// Angle random walk, upper bound (only where not resolved).
            #[serde(skip_serializing_if = "Option::is_none")]
            pub $arw_ub: Option<f64>,
            /// Bias instability (null: not resolved).
            pub $bi: Option<f64>,
            /// Bias instability, upper bound (only where not resolved).
            #[serde(skip_serializing_if = "Option::is_none")]
            pub $bi_ub: Option<f64>,
            /// Rate random walk (null: not resolved).
            pub $rrw: Option<f64>,
            /// Rate random walk, upper bound (only where not resolved).
            #[serde(skip_serializing_if = "Option::is_none")]
            pub $rrw_ub: Option<f64>,
            /// Quantization noise (null: not resolved).
            pub quantization: Option<f64>,
            /// Quantization noise, upper bound (only where not resolved).
            #[serde(skip_serializing_if = "Option::is_none")]
            pub quantization_upper_bound: Option<f64>,
            /// Rate ramp (null: not resolved).
            pub rate_ramp: Option<f64>,
            /// Rate ramp, upper bound (only where not resolved).
            #[serde(skip_serializing_if = "Option::is_none")]
            pub rate_ramp_upper_bound: Option<f64>,
            /// Why each term that is not resolved is not, by its key.
            pub notes: BTreeMap<&'static str, String>,
        }

        impl $name {
            /// From the reports of angle random walk, bias instability, rate random walk,
            /// quantization and rate ramp, in that order.
            fn new(t: [TermReport; 5]) -> $name {
                let [arw, bi, rrw, q, rr] = t;
                let keys = [stringify!($arw), stringify!($bi), stringify!($rrw), "quantization", "rate_ramp"];
                let notes = keys
                    .iter()
                    .zip([&arw, &bi, &rrw, &q, &rr])
                    .filter_map(|(k, r)| r.note.clone().map(|n| (*k, n)))
                    .collect();
                $name {
                    $arw: arw.value,
                    $arw_ub: arw.upper_bound,
                    $bi: bi.value,
                    $bi_ub: bi.upper_bound,
                    $rrw: rrw.value,
                    $rrw_ub: rrw.upper_bound,
                    quantization: q.value,
                    quantization_upper_bound: q.upper_bound,
                    rate_ramp: rr.value,
                    rate_ramp_upper_bound: rr.upper_bound,
                    notes,
                }
            }
        }
    };
}

noise_object! {
    /// `noise` of a `_dph` column: `arw_dprh` deg/sqrt(h), `bias_instability_dph` deg/h,
    /// `rrw_dph_rh` deg/h/sqrt(h), `quantization` deg, `rate_ramp` deg/h/h.
    NoiseDph { arw_dprh, arw_dprh_upper_bound, bias_instability_dph, bias_instability_dph_upper_bound,
               rrw_dph_rh, rrw_dph_rh_upper_bound }
}

noise_object! {
    /// `noise` of any other column, in its unit u: `arw` u sqrt(s), `bias_instability` u,
    /// `rrw` u/sqrt(s), `quantization` u s, `rate_ramp` u/s.
    NoiseOther { arw, arw_upper_bound, bias_instability, bias_instability_upper_bound, rrw, rrw_upper_bound }
}

/// The IEEE 952 noise terms from the slope readings (`noise_terms.slope`), keyed by the
/// column's unit.
#[derive(Debug, Serialize, JsonSchema)]
#[serde(untagged)]
pub enum Noise {
    Dph(NoiseDph),
    Other(NoiseOther),
}

/// Every reading of the noise terms: by slope lines and by the weighted least-squares fit.
#[derive(Debug, Serialize, JsonSchema)]
pub struct NoiseTermsDoc {
    pub slope: Vec<ReadingRow>,
    pub fit: Vec<ReadingRow>,
}

/// One reading of one noise term.
#[derive(Debug, Serialize, JsonSchema)]
pub struct ReadingRow {
    /// The term's name.
    pub term: &'static str,
    /// In `unit`; null where the reading gives none.
    pub value: Option<f64>,
    /// The value's unit (`dprh`, `dph`, `dph_rh`, `deg`, `dph_per_h`; another column's
    /// unit with a suffix).
    pub unit: String,
    /// The taus the reading used, s (null: none).
    pub tau_min_s: Option<f64>,
    pub tau_max_s: Option<f64>,
    pub resolved: bool,
    /// Why it is not resolved, or what limits it.
    pub note: Option<String>,
}

impl ReadingRow {
    fn new(r: &Reading, unit: &str) -> ReadingRow {
        let (u, k) = term_unit(r.term, unit);
        ReadingRow {
            term: r.term.name(),
            value: r.value.map(|v| v * k),
            unit: u,
            tau_min_s: r.tau_range_s.map(|t| t.0),
            tau_max_s: r.tau_range_s.map(|t| t.1),
            resolved: r.resolved,
            note: r.note.clone(),
        }
    }
}

/// The recommended averaging time per position and what it gives.
#[derive(Debug, Serialize, JsonSchema)]
pub struct RecommendationRow {
    /// Averaging time per position, s.
    pub tau_s: f64,
    /// The longest the station budget allows, s.
    pub tau_max_s: f64,
    /// The predicted sigma of one position's reading, in the column's unit.
    pub sigma_reading: f64,
    /// The predicted azimuth sigma of the station, deg.
    pub sigma_azimuth_deg: f64,
    /// The latitude it is for, deg (`--latitude`, `latitude_deg`, else 0).
    pub latitude_deg: f64,
    /// `--station-budget-s`, `--positions`, `--turn-time-s`.
    pub station_budget_s: f64,
    pub positions: u32,
    pub turn_time_s: f64,
}

fn write_json(w: &mut dyn Write, file: &str, a: &Analysis, gaps: GapsRow, budget: (f64, u32, f64)) -> Result<()> {
    let unit = unit_of(&a.column);
    let reports = [
        Term::AngleRandomWalk,
        Term::BiasInstability,
        Term::RateRandomWalk,
        Term::Quantization,
        Term::RateRamp,
    ]
    .map(|t| TermReport::of(a, t, unit));
    let noise = if unit == "dph" {
        Noise::Dph(NoiseDph::new(reports))
    } else {
        Noise::Other(NoiseOther::new(reports))
    };
    let doc = AllanDoc {
        points: &a.points,
        file,
        column: &a.column,
        kind: a.kind.name(),
        data: a.data,
        tau0_s: a.tau0_s,
        gaps,
        noise,
        noise_terms: NoiseTermsDoc {
            slope: a.noise.slope.iter().map(|r| ReadingRow::new(r, unit)).collect(),
            fit: a.noise.fit.iter().map(|r| ReadingRow::new(r, unit)).collect(),
        },
        recommendation: a.recommendation.map(|(r, lat)| RecommendationRow {
            tau_s: r.tau_s,
            tau_max_s: r.tau_max_s,
            sigma_reading: r.sigma_reading_rps / rps_per_unit(&a.column).unwrap_or(1.0),
            sigma_azimuth_deg: r.sigma_azimuth_rad.to_degrees(),
            latitude_deg: lat,
            station_budget_s: budget.0,
            positions: budget.1,
            turn_time_s: budget.2,
        }),
    };
    Ok(crate::io::json::write(w, &doc)?)
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// `x` to 7 significant digits (`1.234568e-3`; `+ 0.0`: never `-0.000000e0`), empty for
/// none.
fn fmt_g(x: Option<f64>) -> String {
    x.map_or_else(String::new, |v| format!("{:.6e}", v + 0.0))
}

fn point_row(p: &Point) -> Vec<String> {
    vec![
        plain(p.tau_s),
        fmt_g(finite(p.dev)),
        fmt_g(p.ci.map(|c| c.0)),
        fmt_g(p.ci.map(|c| c.1)),
        p.n.to_string(),
        finite(p.edf).map_or_else(String::new, |e| fixed(e, 1)),
        p.alpha.to_string(),
    ]
}

const POINT_HEADERS: [&str; 7] = ["tau_s", "dev", "ci_low", "ci_high", "n", "edf", "alpha"];

/// The block the CSV opens with: the input's metadata, then what the columns are and how
/// they are rounded ([`point_row`]).
fn csv_metadata(input: &Metadata, a: &Analysis, confidence: f64) -> Metadata {
    let unit = unit_of(&a.column);
    let dev_unit = if a.kind == Kind::Tdev {
        format!("{unit} s").trim().to_string()
    } else {
        unit.to_string()
    };
    input.for_output(&[
        ("column", a.column.clone()),
        ("kind", a.kind.name().to_string()),
        (
            "data",
            match a.data {
                DataArg::Rate => "rate",
                DataArg::Phase => "phase",
            }
            .to_string(),
        ),
        ("tau0_s", plain(a.tau0_s)),
        ("dev_unit", dev_unit),
        ("confidence", plain(confidence)),
        (
            "rounded",
            "dev, ci_low and ci_high to 7 significant digits, edf to 1 decimal".to_string(),
        ),
    ])
}

fn write_csv(w: &mut dyn Write, a: &Analysis, metadata: &Metadata) -> Result<()> {
    metadata.write_to(w)?;
    writeln!(w, "{}", POINT_HEADERS.join(","))?;
    for p in &a.points {
        writeln!(w, "{}", point_row(p).join(","))?;
    }
    Ok(())
}

/// The rows as [`render_table`] renders them, written a row at a time: `rows` is walked
/// twice (the widths, then the text), so a curve of every tau is never held as text.
fn stream_table<'a>(
    w: &mut dyn Write,
    headers: &[&str],
    rows: &dyn Fn() -> Box<dyn Iterator<Item = Vec<String>> + 'a>,
) -> std::io::Result<()> {
    let mut widths: Vec<usize> = headers.iter().map(|h| h.len()).collect();
    for r in rows() {
        for (wi, c) in widths.iter_mut().zip(&r) {
            *wi = (*wi).max(c.chars().count());
        }
    }
    let line = |w: &mut dyn Write, cells: &mut dyn Iterator<Item = &str>| -> std::io::Result<()> {
        let mut s = String::new();
        for (i, c) in cells.enumerate() {
            if i > 0 {
                s.push_str("  ");
            }
            let wd = widths.get(i).copied().unwrap_or(0);
            if c.parse::<f64>().is_ok() || c == "-" {
                s.push_str(&format!("{c:>wd$}"));
            } else {
                s.push_str(&format!("{c:<wd$}"));
            }
        }
        writeln!(w, "{}", s.trim_end_matches(' '))
    };
    line(w, &mut headers.iter().copied())?;
    let total: usize = widths.iter().sum::<usize>() + 2 * widths.len().saturating_sub(1);
    writeln!(w, "{}", "-".repeat(total))?;
    for r in rows() {
        line(w, &mut r.iter().map(String::as_str))?;
    }
    Ok(())
}

fn write_table(w: &mut dyn Write, a: &Analysis) -> Result<()> {
    let unit = unit_of(&a.column);
    let shown = if unit.is_empty() {
        String::new()
    } else {
        format!(" ({unit})")
    };
    writeln!(
        w,
        "{} of {}{shown}, tau0 = {} s",
        a.kind.name(),
        a.column,
        plain(a.tau0_s)
    )?;
    stream_table(w, &POINT_HEADERS, &|| Box::new(a.points.iter().map(point_row)))?;
    writeln!(w)?;
    writeln!(w, "noise terms (IEEE 952) from the overlapping Allan deviation")?;
    let mut rows = Vec::new();
    for (how, readings) in [("slope", &a.noise.slope), ("fit", &a.noise.fit)] {
        for r in readings.iter() {
            let (u, k) = term_unit(r.term, unit);
            rows.push(vec![
                how.to_string(),
                r.term.name().to_string(),
                fmt_g(r.value.map(|v| v * k)),
                u,
                r.tau_range_s
                    .map_or_else(String::new, |t| format!("{}-{}", fixed(t.0, 4), fixed(t.1, 4))),
                r.note.clone().unwrap_or_else(|| "resolved".into()),
            ]);
        }
    }
    write!(
        w,
        "{}",
        render_table(&["reading", "term", "value", "unit", "tau_range_s", "status"], &rows)
    )?;
    writeln!(
        w,
        "(rounded for reading: deviations and values to 7 significant digits, edf to 1 decimal, tau ranges to 4 decimals; --format json has full precision)"
    )?;
    if let Some((r, lat)) = a.recommendation {
        writeln!(w)?;
        writeln!(
            w,
            "averaging time per position: {} s (longest the budget allows: {} s); predicted azimuth sigma {} deg at latitude {} deg",
            fixed(r.tau_s, 4),
            fixed(r.tau_max_s, 4),
            fixed(r.sigma_azimuth_rad.to_degrees(), 4),
            plain(lat)
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_streamed_table_is_the_rendered_one() {
        let rows = vec![
            vec!["0.01".to_string(), "5.9e0".into(), "".into(), "x y".into()],
            vec!["100".to_string(), "-".into(), "7".into(), "long text here".into()],
        ];
        let headers = ["tau_s", "dev", "n", "note"];
        let mut out = Vec::new();
        stream_table(&mut out, &headers, &|| Box::new(rows.iter().cloned())).unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), render_table(&headers, &rows));
    }
}
