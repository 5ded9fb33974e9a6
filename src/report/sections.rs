//! One function per item of the report ([`super::ITEMS`]), and the page that puts them in
//! order: a summary of every log, a table of contents, then each log's part.

use super::html::{esc, facts, figure, num, section, Table};
use super::plots::{self, ELLIPSE_CONFIDENCE};
use super::Result;
use super::{checks, failed_checks, item_id, Ellipses, LogReport, Mode, Report, ITEMS};
use crate::core::budget::ipm::{confidence_scale_2d, sigma_of_variance};
use crate::core::compass::{earth_rate_tolerance_rps, gravity_tolerance_mps2, StationSolution};
use crate::core::qc::flag::{join as join_flags, Flag};
use crate::core::trajectory;
use crate::units::{rps_to_dph, wrap_360, STANDARD_GRAVITY_MPS2};
use std::fmt::Write;

/// Metadata keys that identify the well and the run, with their labels, in the order shown.
const IDENTITY_KEYS: [(&str, &str); 12] = [
    ("well", "Well"),
    ("wellbore", "Wellbore"),
    ("field", "Field"),
    ("company", "Company"),
    ("client", "Client"),
    ("operator", "Operator"),
    ("contractor", "Survey contractor"),
    ("rig", "Rig"),
    ("job", "Job"),
    ("run", "Run"),
    ("date", "Survey date"),
    ("surveyor", "Surveyor"),
];

/// Metadata keys that identify the probe.
const PROBE_KEYS: [(&str, &str); 4] = [
    ("probe", "Probe"),
    ("probe_serial", "Probe serial number"),
    ("serial", "Serial number"),
    ("firmware", "Firmware"),
];

/// Metadata keys that state the depth reference.
const DEPTH_KEYS: [(&str, &str); 5] = [
    ("depth_reference", "Depth reference"),
    ("datum", "Datum"),
    ("elevation_m", "Elevation of the depth reference above the datum (m)"),
    ("ground_elevation_m", "Ground elevation (m)"),
    ("water_depth_m", "Water depth (m)"),
];

/// A number the tests (and other programs) can find: `<span data-key="KEY">x</span>`.
fn value(key: &str, x: f64, digits: usize) -> String {
    format!("<span data-key=\"{key}\">{}</span>", fixed_or_undefined(x, digits))
}

/// `x` with `digits` decimals, or `undefined` where it is not a finite number (an
/// undefined covariance has undefined sigmas, never 0 or `NaN`).
fn fixed_or_undefined(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "undefined".into()
    }
}

fn not_stated() -> String {
    "<span class=\"note\">not stated in the log's metadata</span>".into()
}

/// `(label, value)` of the metadata keys present; every key of `always` is shown, as
/// "not stated" when absent.
fn meta_facts(r: &LogReport, keys: &[(&str, &'static str)], always: &[&str]) -> Vec<(&'static str, String)> {
    keys.iter()
        .filter_map(|&(k, label)| match r.metadata.get(k) {
            Some(v) => Some((label, esc(v))),
            None if always.contains(&k) => Some((label, not_stated())),
            None => None,
        })
        .collect()
}

fn file_id(f: &super::FileId) -> String {
    format!(
        "<code>{}</code> ({} bytes, CRC-32 <code>{}</code>{})",
        esc(&f.path),
        f.bytes,
        f.crc32,
        f.modified_utc
            .as_deref()
            .map(|m| format!(", modified {m}"))
            .unwrap_or_default()
    )
}

/// Keys and values as written in a file, two pairs a row.
fn kv_table(values: &[(String, String)]) -> String {
    let mut t = Table::new(&["key", "value", "key", "value"]);
    for pair in values.chunks(2) {
        let mut cells = Vec::new();
        for (k, v) in pair {
            cells.push(format!("<code>{}</code>", esc(k)));
            cells.push(esc(v));
        }
        cells.resize(4, String::new());
        t.row(cells);
    }
    t.html()
}

fn deg(x: Option<f64>, digits: usize) -> String {
    num(x.map(f64::to_degrees), digits)
}

fn azimuth_cell(s: &StationSolution) -> String {
    match (s.azimuth_rad, s.heading_rad) {
        (Some(a), _) => format!("{:.2}", wrap_360(a.to_degrees())),
        (None, Some(h)) => format!("H{:.2}", wrap_360(h.to_degrees())),
        _ => num(None, 0),
    }
}

fn qc_cell(s: &StationSolution) -> String {
    if s.qc.is_empty() {
        "ok".into()
    } else {
        esc(&join_flags(&s.qc, ", "))
    }
}

fn is_failed(s: &StationSolution) -> bool {
    failed_checks(s).next().is_some()
}

fn verdict(pass: bool) -> String {
    if pass {
        "<span class=\"pass\">pass</span>".into()
    } else {
        "<span class=\"failed\">FAIL</span>".into()
    }
}

fn identification(r: &LogReport, report: &Report) -> String {
    let mut f = meta_facts(r, &IDENTITY_KEYS, &["well", "run"]);
    f.push(("Log file", file_id(&r.log)));
    if let Some(n) = r.records {
        f.push((
            "Records",
            format!("{n} samples read, {} rows rejected (skipped)", r.rejected_rows),
        ));
    }
    if let Some((t0, t1)) = r.time_span_s {
        f.push((
            "Time span of the log",
            format!("{t0:.2} s to {t1:.2} s ({:.1} min)", (t1 - t0) / 60.0),
        ));
    }
    if let Some(hz) = r.sample_rate_hz {
        f.push(("Sample rate (from the time stamps)", format!("{hz:.3} Hz")));
    }
    f.push(("Report made", esc(&report.generated_utc)));
    f.push((
        "Made by",
        format!(
            "gyrosurvey {}: <code>{}</code>",
            env!("CARGO_PKG_VERSION"),
            esc(&report.command_line)
        ),
    ));
    let mut body = facts(&f);
    let entries: Vec<(String, String)> = r.metadata.entries.clone();
    let _ = write!(
        body,
        "<p>The log's metadata as written{}:</p>\n{}",
        r.metadata
            .kind
            .as_deref()
            .map(|k| format!(" (<code>{}</code>)", esc(k)))
            .unwrap_or_default(),
        kv_table(&entries)
    );
    body
}

fn probe(r: &LogReport) -> String {
    let mut f = meta_facts(r, &PROBE_KEYS, &["probe"]);
    f.push((
        "Sensor specification",
        match &r.sensor.file {
            Some(id) => format!("{} (<code>--sensor</code>)", file_id(id)),
            None => {
                "the built-in default specification (a realistic MEMS probe; no <code>--sensor</code> given)".into()
            }
        },
    ));
    f.push((
        "Calibration",
        match &r.calibration {
            Some(c) => format!("{}, from {}", file_id(&c.file), esc(&c.source)),
            None => esc(&r.calibration_note),
        },
    ));
    if let Some(c) = &r.calibration {
        f.push((
            "Calibration id",
            format!("CRC-32 <code>{}</code> of the file's bytes", c.file.crc32),
        ));
    }
    let mut body = facts(&f);
    let _ = write!(
        body,
        "<p>Sensor specification used for the predicted sigmas, the QC tolerances and the error model \
         (data-sheet units, 1 sigma):</p>\n{}",
        kv_table(&r.sensor.values)
    );
    if let Some(c) = &r.calibration {
        let _ = write!(
            body,
            "<p>Calibration constants applied to every sample before processing, as written in <code>{}</code>:</p>\n{}",
            esc(&c.file.path),
            kv_table(&c.values)
        );
    }
    body
}

fn mode(r: &LogReport) -> String {
    let what = match r.mode {
        Mode::Point => {
            "<b>point</b>: the probe at rest at each station, the frame turned through 0, 90, 180, 270 and back to \
             0 deg; each station compassed from its five positions (docs/METHOD.md sections 3-4)"
        }
        Mode::Continuous => {
            "<b>continuous</b>: a five-position start station, then the probe running with the gyro held in the \
             apsidal plane and the azimuth rate integrated (docs/METHOD.md section 5)"
        }
    };
    let mut f = vec![("Survey mode", what.to_string())];
    for (k, v) in &r.settings {
        f.push((k.as_str(), esc(v)));
    }
    let f: Vec<(&str, String)> = f;
    facts(&f)
}

fn latitude(r: &LogReport) -> String {
    let lat = r.site.latitude_rad.to_degrees();
    facts(&[
        (
            "Latitude",
            format!(
                "{:.4} deg {} ({})",
                lat.abs(),
                if lat < 0.0 { "S" } else { "N" },
                esc(&r.latitude_source)
            ),
        ),
        (
            "Horizontal earth rate expected, Omega cos(latitude)",
            format!("{:.4} deg/h", rps_to_dph(r.site.horizontal_earth_rate_rps())),
        ),
        (
            "Gravity expected",
            format!(
                "{:.6} m/s<sup>2</sup> = {:.6} g ({})",
                r.site.gravity_mps2,
                r.site.gravity_mps2 / STANDARD_GRAVITY_MPS2,
                esc(&r.gravity_source)
            ),
        ),
    ])
}

fn depth_reference(r: &LogReport) -> String {
    let mut f = meta_facts(r, &DEPTH_KEYS, &["depth_reference"]);
    f.push((
        "Measured depth",
        "the log's cable depth (<code>depth_m</code>, or <code>md_ft</code> converted), as recorded; \
         the same zero as the depth reference"
            .into(),
    ));
    f.push((
        "Tie-in",
        match &r.tie_in {
            Some(t) => match t.direction_rad {
                Some((inc, azi)) => format!(
                    "MD {:.2} m, inclination {:.2} deg, azimuth {:.2} deg, TVD {:.2} m, N {:.2} m, E {:.2} m \
                     (<code>--tie-in</code>, a full tie-on: the first course runs from its direction by minimum \
                     curvature)",
                    t.md_m,
                    inc.to_degrees(),
                    wrap_360(azi.to_degrees()),
                    t.tvd_m,
                    t.north_m,
                    t.east_m
                ),
                None => format!(
                    "MD {:.2} m, N {:.2} m, E {:.2} m, TVD {:.2} m (<code>--tie-in</code>), joined to the first \
                     station along its direction",
                    t.md_m, t.north_m, t.east_m, t.tvd_m
                ),
            },
            None => "none given: the hole is taken as vertical from MD 0 at the origin (N = E = TVD = 0) down to \
                     the first station"
                .into(),
        },
    ));
    f.push((
        "Vertical section azimuth",
        format!("{:.2} deg", wrap_360(r.vs_azimuth_rad.to_degrees())),
    ));
    facts(&f)
}

fn running_speed(r: &LogReport) -> String {
    match (&r.mode, &r.running) {
        (Mode::Point, _) => "<p>Not applicable: in point mode the probe is at rest at every station.</p>\n".into(),
        (Mode::Continuous, None) => "<p>The log shows no run: the depth never changed faster than \
                                     2 cm/s.</p>\n"
            .into(),
        (Mode::Continuous, Some(v)) => facts(&[
            (
                "Mean running speed",
                format!(
                    "{} m/s ({:.0} m/h)",
                    value("mean-speed-mps", v.mean_mps, 3),
                    v.mean_mps * 3600.0
                ),
            ),
            ("Fastest 2-s window", format!("{:.3} m/s", v.max_mps)),
            (
                "Time moving",
                format!("{:.1} s ({:.1} min)", v.moving_s, v.moving_s / 60.0),
            ),
            ("Depth travelled", format!("{:.1} m", v.distance_m)),
            ("Run began", format!("at t = {:.1} s of the log", v.start_t_s)),
            (
                "Measured",
                "from the log's depth against time over 2-s windows, counting the windows faster than 2 cm/s".into(),
            ),
        ]),
    }
}

fn averaging_time(r: &LogReport) -> String {
    let a = &r.averaging;
    let whose = match r.mode {
        Mode::Point => "each frame position of every station",
        Mode::Continuous => "each frame position of the run's point stations (the start station and any others)",
    };
    let mut f = vec![(
        "Averaging time required",
        format!("{:.1} s per position ({})", a.nominal_tau_s, esc(&a.source)),
    )];
    if a.windows_s.is_empty() {
        f.push((
            "Measured",
            "<span class=\"note\">the input gives no window lengths</span>".into(),
        ));
    } else {
        let mut w = a.windows_s.clone();
        w.sort_by(f64::total_cmp);
        let median = w[w.len() / 2];
        f.push((
            "Measured windows",
            format!(
                "{} positions: shortest {:.1} s, median {median:.1} s, longest {:.1} s ({whose}; samples while the \
                 frame turns and 0.5 s after each stop are not averaged)",
                w.len(),
                w[0],
                w[w.len() - 1]
            ),
        ));
    }
    let short = checks(r).iter().filter(|s| s.qc.contains(&Flag::ShortPosition)).count();
    f.push((
        "Stations with a position shorter than required",
        format!("{short} (flagged <code>short_position</code>)"),
    ));
    facts(&f)
}

fn stations(r: &LogReport) -> String {
    let mut t = Table::listing(&[
        "stn",
        "MD (m)",
        "inclination (deg)",
        "azimuth (deg)",
        "toolface (deg)",
        "&sigma; inc (deg)",
        "&sigma; azi (deg)",
        "QC",
    ]);
    for s in &r.solutions {
        let cells = vec![
            s.station.to_string(),
            format!("{:.2}", s.md_m),
            deg(s.inclination_rad, 3),
            azimuth_cell(s),
            num(s.toolface_rad.map(|x| wrap_360(x.to_degrees())), 1),
            deg(s.sigma_inclination_rad, 4),
            deg(s.sigma_azimuth_rad.or(s.sigma_heading_rad), 3),
            qc_cell(s),
        ];
        t.row_marked(is_failed(s).then_some("fail"), cells);
    }
    format!(
        "<p>{} stations. Azimuth of the down-hole direction clockwise from north in [0, 360); <code>H</code> marks a \
         vertical station (inclination below the vertical threshold), which has no azimuth and shows the frame heading \
         of docs/METHOD.md eq. 13 instead. Toolface: the frame's angle, 0 = +y on the high side. Sigmas are 1-sigma \
         predictions from the sensor specification. QC lists the failed checks by name (see the QC summary).</p>\n\
         <div class=\"scroll\">{}</div>\n",
        r.solutions.len(),
        t.html()
    )
}

fn trajectory_listing(r: &LogReport) -> String {
    let mut t = Table::listing(&[
        "stn",
        "MD (m)",
        "inclination (deg)",
        "azimuth (deg)",
        "N (m)",
        "E (m)",
        "TVD (m)",
        "DLS (deg/30 m)",
        "VS (m)",
    ]);
    if let Some(ti) = &r.tie_in {
        let (inc, azi) = match ti.direction_rad {
            Some((i, a)) => (Some(i.to_degrees()), Some(wrap_360(a.to_degrees()))),
            None => (None, None),
        };
        t.row(vec![
            "tie-in".into(),
            format!("{:.2}", ti.md_m),
            num(inc, 2),
            num(azi, 2),
            format!("{:.2}", ti.north_m),
            format!("{:.2}", ti.east_m),
            format!("{:.2}", ti.tvd_m),
            num(None, 0),
            num(None, 0),
        ]);
    }
    let last = r.points.iter().rposition(Option::is_some);
    for (i, (s, p)) in r.solutions.iter().zip(&r.points).enumerate() {
        let Some(p) = p else { continue };
        let cells = vec![
            s.station.to_string(),
            format!("{:.2}", p.md_m),
            format!("{:.3}", p.inclination_rad.to_degrees()),
            format!("{:.2}", wrap_360(p.azimuth_rad.to_degrees())),
            format!("{:.2}", p.north_m),
            format!("{:.2}", p.east_m),
            format!("{:.2}", p.tvd_m),
            format!("{:.2}", p.dls_rad_per_m.to_degrees() * 30.0),
            format!("{:.2}", p.vsec_m),
        ];
        t.row_marked((Some(i) == last).then_some("td"), cells);
    }
    let closure = match r.points.iter().rev().flatten().next() {
        Some(p) => {
            let (d, a) = trajectory::closure(p);
            format!(
                "<p><b>At TD</b>, MD {} m: TVD {} m, N {} m, E {} m; closure {:.2} m toward {:.2} deg; \
                 vertical section {:.2} m.</p>\n",
                value("td-md-m", p.md_m, 2),
                value("td-tvd-m", p.tvd_m, 2),
                value("td-north-m", p.north_m, 2),
                value("td-east-m", p.east_m, 2),
                d,
                a.to_degrees(),
                p.vsec_m
            )
        }
        None => "<p>No station was solved: there is no trajectory.</p>\n".into(),
    };
    format!(
        "<p>Minimum curvature through the solved stations (unsolved ones are left out). A vertical station takes the \
         nearest solved azimuth above it (the first one, above that). DLS in deg per 30 m; VS along {:.2} deg.</p>\n\
         {closure}<div class=\"scroll\">{}</div>\n",
        wrap_360(r.vs_azimuth_rad.to_degrees()),
        t.html()
    )
}

fn ellipses(r: &LogReport) -> String {
    let (model, acq, covs) = match &r.ellipses {
        Ellipses::Computed {
            model,
            acquisition,
            covariances,
        } => (model, acquisition, covariances),
        Ellipses::Unavailable(why) => {
            return format!("<p>No error ellipses: {}.</p>\n", esc(why));
        }
    };
    let k95 = confidence_scale_2d(ELLIPSE_CONFIDENCE).unwrap_or(1.0);
    let meta = |k: &str| model.metadata.get(k).and_then(|v| v.as_str()).unwrap_or("").to_string();
    let tau_what = if r.averaging.windows_s.is_empty() {
        "the required averaging time: the input gives no windows"
    } else {
        "the stations' median window"
    };
    let run = match (r.mode, &r.running) {
        (Mode::Continuous, Some(v)) => format!(", the run at its mean speed of {:.3} m/s", v.mean_mps),
        _ => String::new(),
    };
    let mut body =
        format!(
        "<p>The position covariance of every station by the ISCWSA method (SPE 67616; the gyro terms of SPE 90408) \
         under <b>{}</b> (<code>{}</code>; {}), with magnitudes derived from the sensor specification above at an \
         averaging time of {} s per position ({tau_what}) and {:.1} s per frame turn{run}; {} terms, \
         the SPE 90408 wireline depth terms (DRE, DSR, DSC, DST) included. The covariance starts at the {} with no \
         error. Semi-axes at 1 sigma and at {:.0} % confidence ({k95:.4} sigma, 2-D normal); azimuth of the major \
         axis clockwise from north.</p>\n",
        esc(&meta("long_name")),
        esc(&meta("short_name")),
        esc(&meta("source")),
        value("model-tau-s", acq.tau_s, 3),
        acq.turn_time_s,
        model.terms.len(),
        if r.tie_in.is_some() { "tie-in point" } else { "origin (MD 0)" },
        100.0 * ELLIPSE_CONFIDENCE,
    );
    let mut t = Table::listing(&[
        "stn",
        "MD (m)",
        "&sigma; N (m)",
        "&sigma; E (m)",
        "&sigma; TVD (m)",
        "&sigma; lateral (m)",
        "&sigma; high side (m)",
        "semi-major 1&sigma; (m)",
        "semi-minor 1&sigma; (m)",
        "major axis (deg)",
        "semi-major 95 % (m)",
        "semi-minor 95 % (m)",
    ]);
    let last = covs.iter().rposition(Option::is_some);
    for (i, (s, c)) in r.solutions.iter().zip(covs).enumerate() {
        let Some(c) = c else { continue };
        let e = c.ellipse(1.0);
        let m = &c.cov_nev_m2;
        let (sn, se) = if c.is_defined() {
            (sigma_of_variance(m[(0, 0)]), sigma_of_variance(m[(1, 1)]))
        } else {
            (f64::NAN, f64::NAN)
        };
        let f3 = |x: f64| fixed_or_undefined(x, 3);
        let cells = vec![
            s.station.to_string(),
            format!("{:.2}", c.md_m),
            f3(sn),
            f3(se),
            f3(c.sigma_tvd_m()),
            f3(c.sigma_lateral_m()),
            f3(c.sigma_highside_m()),
            f3(e.semi_major_m),
            f3(e.semi_minor_m),
            fixed_or_undefined(e.azimuth_major_rad.to_degrees(), 1),
            f3(k95 * e.semi_major_m),
            f3(k95 * e.semi_minor_m),
        ];
        t.row_marked((Some(i) == last).then_some("td"), cells);
    }
    if let Some(c) = last.and_then(|i| covs[i].as_ref()) {
        let e = c.ellipse(1.0);
        let _ = writeln!(
            body,
            "<p><b>At TD</b> (MD {:.2} m): semi-major {} m, semi-minor {} m at 1 sigma ({} m and \
             {} m at {:.0} %), major axis toward {} deg; sigma TVD {} m.</p>",
            c.md_m,
            value("td-semi-major-m", e.semi_major_m, 3),
            value("td-semi-minor-m", e.semi_minor_m, 3),
            fixed_or_undefined(k95 * e.semi_major_m, 3),
            fixed_or_undefined(k95 * e.semi_minor_m, 3),
            100.0 * ELLIPSE_CONFIDENCE,
            fixed_or_undefined(e.azimuth_major_rad.to_degrees(), 1),
            value("td-sigma-tvd-m", c.sigma_tvd_m(), 3)
        );
    }
    let _ = writeln!(body, "<div class=\"scroll\">{}</div>", t.html());
    let mut terms = Table::new(&["term", "value", "units", "propagation"]);
    for term in &model.terms {
        terms.row(vec![
            format!("<code>{}</code>", esc(&term.name)),
            format!("{:.6e}", term.value),
            esc(&term.units),
            format!("{:?}", term.propagation_mode),
        ]);
    }
    let _ = write!(
        body,
        "<details><summary>The model's {} terms</summary>\n{}</details>\n",
        model.terms.len(),
        terms.html()
    );
    body
}

/// The smallest and largest of some values (None: no value).
type Range = Option<(f64, f64)>;

/// Each checked station's earth-rate and gravity test: measured, expected, the tolerance
/// (k predicted sigmas) and the verdict.
fn check_table(r: &LogReport) -> (String, Range, Range) {
    let k = r.qc_sigmas;
    let mut t = Table::listing(&[
        "stn",
        "MD (m)",
        "earth rate (deg/h)",
        "expected (deg/h)",
        "difference (deg/h)",
        "tolerance &plusmn; (deg/h)",
        "earth rate",
        "|g| (g)",
        "expected (g)",
        "difference (mg)",
        "tolerance &plusmn; (mg)",
        "gravity",
    ]);
    let widen = |r: &mut Range, x: f64| {
        *r = Some(r.map_or((x, x), |(a, b)| (a.min(x), b.max(x))));
    };
    let (mut er_range, mut g_range) = (None, None);
    for s in checks(r) {
        let (Some(er), Some(g)) = (s.earth_rate_rps, s.gravity_mps2) else {
            continue;
        };
        let er_tol = s
            .sigma_earth_rate_rps
            .map(|sg| rps_to_dph(earth_rate_tolerance_rps(k, sg, s.earth_rate_expected_rps)));
        let g_tol = s
            .sigma_gravity_mps2
            .map(|sg| 1e3 * gravity_tolerance_mps2(k, sg, s.gravity_expected_mps2) / STANDARD_GRAVITY_MPS2);
        if let Some(x) = er_tol {
            widen(&mut er_range, x);
        }
        if let Some(x) = g_tol {
            widen(&mut g_range, x);
        }
        let er_ok = !s.qc.contains(&Flag::EarthRate);
        let g_ok = !s.qc.contains(&Flag::Gravity);
        let cells = vec![
            s.station.to_string(),
            format!("{:.2}", s.md_m),
            format!("{:.3}", rps_to_dph(er)),
            format!("{:.3}", rps_to_dph(s.earth_rate_expected_rps)),
            format!("{:+.3}", rps_to_dph(er - s.earth_rate_expected_rps)),
            num(er_tol, 3),
            verdict(er_ok),
            format!("{:.5}", g / STANDARD_GRAVITY_MPS2),
            format!("{:.5}", s.gravity_expected_mps2 / STANDARD_GRAVITY_MPS2),
            format!("{:+.3}", 1e3 * (g - s.gravity_expected_mps2) / STANDARD_GRAVITY_MPS2),
            num(g_tol, 3),
            verdict(g_ok),
        ];
        t.row_marked((!(er_ok && g_ok)).then_some("fail"), cells);
    }
    (t.html(), er_range, g_range)
}

fn qc(r: &LogReport) -> String {
    let q = &r.qc_summary;
    let k = r.qc_sigmas;
    let (table, er_range, g_range) = check_table(r);
    let range = |x: Range, unit: &str| match x {
        Some((a, b)) => format!("{a:.3} to {b:.3} {unit}"),
        None => "&ndash;".into(),
    };
    let failed = if q.failed.is_empty() {
        "none".to_string()
    } else {
        q.failed
            .iter()
            .map(|(k, v)| format!("<code>{}</code>: {v}", esc(k)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let whose = match r.mode {
        Mode::Point => "every station",
        Mode::Continuous => {
            "the run's point stations, compassed on their own (the run integrates the gyro from the start station \
             and has no earth-rate or gravity test of its own; its stations carry the run's flags)"
        }
    };
    let mut body = format!(
        "<p>Tested at {whose}, each against <b>{k} sigma of the error model</b> (the sensor specification propagated \
         through the method, docs/METHOD.md section 6), not a fixed number:</p>\n<ul>\n\
         <li><b>earth rate</b>: |measured horizontal earth rate &minus; Omega cos(latitude)| &le; {k} &sigma;<sub>ER</sub> \
         (&sigma;<sub>ER</sub> floored at 1e-3 of Omega cos(latitude)); tolerances used {};</li>\n\
         <li><b>gravity</b>: | |g| &minus; g<sub>expected</sub> | &le; {k} &sigma;<sub>g</sub> (floored at 1e-6 g); \
         tolerances used {};</li>\n\
         <li><b>repeatability</b>: stations within {:.2} m of depth agree within {} combined sigmas (below);</li>\n\
         <li>the station finder's <code>missing_position</code>, <code>short_position</code>, <code>outliers</code> \
         (more than 1 % of a position's samples left out of its robust mean); <code>unsolved</code>; \
         continuous runs' <code>near_vertical</code>, <code>frame_off_apsidal</code>, <code>depth_reversal</code>, \
         <code>gap</code> (<code>point_station</code> and <code>closure</code> mark rows and are not failures).</li>\n</ul>\n",
        range(er_range, "deg/h"),
        range(g_range, "mg"),
        r.repeat_options.depth_tol_m,
        r.repeat_options.k_sigma,
    );
    body.push_str(&facts(&[
        (
            "Result",
            format!(
                "{} of {} stations pass every check {}",
                q.passed,
                q.stations,
                verdict(q.passed == q.stations)
            ),
        ),
        (
            "Solved",
            format!("{} ({} vertical: heading only)", q.solved, q.vertical),
        ),
        ("Stations failing each check", failed),
        (
            "Largest predicted azimuth sigma",
            format!("{} deg (1 sigma)", num(q.max_sigma_azimuth_deg, 3)),
        ),
    ]));
    let _ = writeln!(body, "<div class=\"scroll\">{table}</div>");
    for s in r.solutions.iter().filter(|s| s.note.is_some()) {
        let _ = writeln!(
            body,
            "<p class=\"note\">station {}: {}</p>",
            s.station,
            esc(s.note.as_deref().unwrap_or(""))
        );
    }
    body
}

fn repeatability(r: &LogReport) -> String {
    let o = &r.repeat_options;
    let mut body = format!(
        "<p>Every two solved stations within {:.2} m of measured depth are repeats of one station and must agree \
         within {} times their combined predicted sigma, sqrt(&sigma;<sub>1</sub><sup>2</sup> + \
         &sigma;<sub>2</sub><sup>2</sup>), in inclination and (where both have one) in azimuth; differences are \
         second minus first. A failed pair marks both stations <code>repeatability</code>.</p>\n",
        o.depth_tol_m, o.k_sigma
    );
    if r.repeats.is_empty() {
        body.push_str("<p>No repeated stations: no two solved stations are that close in depth.</p>\n");
        return body;
    }
    let mut t = Table::listing(&[
        "stations",
        "MD (m)",
        "&Delta; inclination (deg)",
        "tolerance (deg)",
        "&Delta; azimuth (deg)",
        "tolerance (deg)",
        "verdict",
    ]);
    for p in &r.repeats {
        let pass = p.verdict.passed();
        let cells = vec![
            format!("{} / {}", p.station_1, p.station_2),
            format!("{:.2} / {:.2}", p.md_1_m, p.md_2_m),
            format!("{:+.4}", p.d_inclination_deg),
            num(p.inclination_tol_deg, 4),
            num(p.d_azimuth_deg, 3),
            num(p.azimuth_tol_deg, 3),
            verdict(pass),
        ];
        t.row_marked((!pass).then_some("fail"), cells);
    }
    let failed = r.repeats.iter().filter(|p| !p.verdict.passed()).count();
    let _ = write!(body, "<p>{} pairs, {failed} failed.</p>\n{}", r.repeats.len(), t.html());
    body
}

/// One log's part: every item of [`ITEMS`], in order.
fn log_part(n: usize, r: &LogReport, report: &Report) -> Result<String> {
    let mut out = format!(
        "<h2 id=\"log{n}\">Log {n}: {}{}</h2>\n",
        esc(&r.log.path),
        r.metadata
            .get("well")
            .map(|w| format!(" &mdash; well {}", esc(w)))
            .unwrap_or_default()
    );
    for (item, heading) in ITEMS {
        let id = item_id(n, item);
        let body = match item {
            "identification" => identification(r, report),
            "probe" => probe(r),
            "mode" => mode(r),
            "latitude" => latitude(r),
            "depth-reference" => depth_reference(r),
            "running-speed" => running_speed(r),
            "averaging-time" => averaging_time(r),
            "stations" => stations(r),
            "trajectory" => trajectory_listing(r),
            "ellipses" => ellipses(r),
            "qc" => qc(r),
            "repeatability" => repeatability(r),
            _ => {
                let p = match item {
                    "plot-plan" => plots::plan(r)?,
                    "plot-section" => plots::section(r)?,
                    "plot-inclination-azimuth" => plots::inclination_azimuth(r)?,
                    _ => plots::earth_rate(r)?,
                };
                out.push_str(&figure(&id, heading, &p.svg, &p.caption));
                continue;
            }
        };
        out.push_str(&section(&id, heading, &body));
    }
    Ok(out)
}

/// The summary of every log: one row each.
fn summary(report: &Report) -> String {
    let mut t = Table::listing(&[
        "log",
        "well",
        "run",
        "mode",
        "stations",
        "MD at TD (m)",
        "TVD at TD (m)",
        "closure (m)",
        "toward (deg)",
        "QC",
    ]);
    for (i, r) in report.logs.iter().enumerate() {
        let td = r.points.iter().rev().flatten().next();
        let closure = td.map(trajectory::closure);
        let q = &r.qc_summary;
        t.row(vec![
            format!("<a href=\"#log{}\">{}</a>", i + 1, esc(&r.log.path)),
            r.metadata.get("well").map(esc).unwrap_or_else(|| num(None, 0)),
            r.metadata.get("run").map(esc).unwrap_or_else(|| num(None, 0)),
            r.mode.name().into(),
            r.solutions.len().to_string(),
            num(td.map(|p| p.md_m), 2),
            num(td.map(|p| p.tvd_m), 2),
            num(closure.map(|c| c.0), 2),
            num(closure.map(|c| c.1.to_degrees()), 2),
            format!(
                "{} of {} pass {}",
                q.passed,
                q.stations,
                verdict(q.passed == q.stations)
            ),
        ]);
    }
    t.html()
}

fn contents(report: &Report) -> String {
    let mut s = String::from("<nav id=\"contents\">\n");
    for (i, r) in report.logs.iter().enumerate() {
        let n = i + 1;
        let _ = write!(
            s,
            "<h4><a href=\"#log{n}\">Log {n}: {}</a></h4>\n<ul>\n",
            esc(&r.log.path)
        );
        for (item, heading) in ITEMS {
            let _ = writeln!(s, "<li><a href=\"#{}\">{}</a></li>", item_id(n, item), esc(heading));
        }
        s.push_str("</ul>\n");
    }
    s.push_str("</nav>\n");
    s
}

/// The page: title, summary, contents, every log's part.
pub fn page(report: &Report) -> Result<String> {
    let wells: Vec<&str> = report.logs.iter().filter_map(|r| r.metadata.get("well")).collect();
    let title = match wells.first() {
        Some(w) => format!("Gyro survey report: {w}"),
        None => "Gyro survey report".to_string(),
    };
    let mut body = format!(
        "<header>\n<h1>{}</h1>\n<p class=\"sub\">{} log{}; made {} by gyrosurvey {}. Units: metres, degrees, \
         deg/h; sigmas 1 sigma unless stated.</p>\n</header>\n",
        esc(&title),
        report.logs.len(),
        if report.logs.len() == 1 { "" } else { "s" },
        esc(&report.generated_utc),
        env!("CARGO_PKG_VERSION")
    );
    body.push_str(&section("summary", "Summary", &summary(report)));
    body.push_str(&contents(report));
    for (i, r) in report.logs.iter().enumerate() {
        body.push_str(&log_part(i + 1, r, report)?);
    }
    Ok(super::html::page(&title, &body))
}
