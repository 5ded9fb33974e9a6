//! One function per item of the report ([`super::ITEMS`]), and the page that puts them in
//! order: a one-page summary (the wells, their TD positions and ellipses, the QC verdicts,
//! the references and the sign-off block), a table of contents, then each log's part.
//! Every item is a maud template: text goes in escaped.

use super::html::{facts, figure, num, section, Table, DASH};
use super::plots::{self, ELLIPSE_CONFIDENCE};
use super::Result;
use super::{checks, failed_checks, item_id, Ellipses, LogReport, Mode, Report, Signature, ITEMS};
use crate::core::budget::ipm::{confidence_scale_2d, sigma_of_variance, StationCovariance};
use crate::core::compass::{earth_rate_tolerance_rps, gravity_tolerance_mps2, StationSolution};
use crate::core::qc::flag::{join as join_flags, Flag};
use crate::core::trajectory::{self, TrajectoryPoint};
use crate::units::{rps_to_dph, wrap_360, STANDARD_GRAVITY_MPS2};
use maud::{html, Markup, Render};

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
const PROBE_KEYS: [(&str, &str); 5] = [
    ("probe", "Probe"),
    ("probe_serial", "Probe serial number"),
    ("serial", "Serial number"),
    ("firmware", "Firmware"),
    ("calibration_id", "Calibration id the probe reports"),
];

/// Metadata keys that describe the depth reference beyond its name and elevation.
const DEPTH_KEYS: [(&str, &str); 4] = [
    ("datum", "Datum"),
    ("elevation_m", "Elevation of the depth reference above the datum (m)"),
    ("ground_elevation_m", "Ground elevation (m)"),
    ("water_depth_m", "Water depth (m)"),
];

/// A number the tests (and other programs) can find: `<span data-key="KEY">x</span>`.
fn value(key: &str, x: f64, digits: usize) -> Markup {
    html! { span data-key=(key) { (fixed_or_undefined(x, digits)) } }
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

fn note(text: &str) -> Markup {
    html! { span.note { (text) } }
}

fn not_stated() -> Markup {
    note("not stated in the log's metadata")
}

/// A cell of plain text.
fn t(text: impl AsRef<str>) -> Markup {
    html! { (text.as_ref()) }
}

/// `(label, value)` of the metadata keys present; every key of `always` is shown, as
/// "not stated" when absent.
fn meta_facts(r: &LogReport, keys: &[(&str, &'static str)], always: &[&str]) -> Vec<(&'static str, Markup)> {
    keys.iter()
        .filter_map(|&(k, label)| match r.metadata.get(k) {
            Some(v) => Some((label, t(v))),
            None if always.contains(&k) => Some((label, not_stated())),
            None => None,
        })
        .collect()
}

/// A file by the name it was given, its size, CRC-32 and modification time.
fn file_id(f: &super::FileId) -> Markup {
    html! {
        code { (f.path) } " (" (f.bytes) " bytes, CRC-32 " code { (f.crc32) }
        @if let Some(m) = &f.modified_utc { ", modified " (m) }
        ")"
    }
}

/// Keys and values as written in a file, two pairs a row.
fn kv_table(values: &[(String, String)]) -> Markup {
    let mut table = Table::new(&["key", "value", "key", "value"]);
    for pair in values.chunks(2) {
        let mut cells = Vec::new();
        for (k, v) in pair {
            cells.push(html! { code { (k) } });
            cells.push(t(v));
        }
        cells.resize(4, html! {});
        table.row(cells);
    }
    table.render()
}

fn deg(x: Option<f64>, digits: usize) -> Markup {
    t(num(x.map(f64::to_degrees), digits))
}

fn fixed(x: f64, digits: usize) -> Markup {
    t(format!("{x:.digits$}"))
}

fn azimuth_cell(r: &LogReport, s: &StationSolution) -> Markup {
    match (s.azimuth_rad, s.heading_rad) {
        (Some(a), _) => fixed(r.azimuth_deg(a), 2),
        (None, Some(h)) => t(format!("H{:.2}", r.azimuth_deg(h))),
        _ => t(DASH),
    }
}

fn qc_cell(s: &StationSolution) -> Markup {
    if s.qc.is_empty() {
        t("ok")
    } else {
        t(join_flags(&s.qc, ", "))
    }
}

fn is_failed(s: &StationSolution) -> bool {
    failed_checks(s).next().is_some()
}

fn verdict(pass: bool) -> Markup {
    if pass {
        html! { span.pass { "pass" } }
    } else {
        html! { span.failed { "FAIL" } }
    }
}

/// The program that made the report and how it was run: the name and version, and the
/// arguments as typed (no path of the machine's binary).
fn made_by(report: &Report) -> Markup {
    html! { "gyrosurvey " (env!("CARGO_PKG_VERSION")) ": " code { (report.command_line) } }
}

fn identification(r: &LogReport, report: &Report) -> Markup {
    let mut f = meta_facts(r, &IDENTITY_KEYS, &["well", "run"]);
    f.push(("Log file", file_id(&r.log)));
    if let Some(n) = r.records {
        f.push((
            "Records",
            t(format!("{n} samples read, {} rows rejected (skipped)", r.rejected_rows)),
        ));
    }
    if let Some((t0, t1)) = r.time_span_s {
        f.push((
            "Time span of the log",
            t(format!("{t0:.2} s to {t1:.2} s ({:.1} min)", (t1 - t0) / 60.0)),
        ));
    }
    if let Some(hz) = r.sample_rate_hz {
        f.push(("Sample rate (from the time stamps)", t(format!("{hz:.3} Hz"))));
    }
    f.push(("Report made", t(&report.generated_utc)));
    f.push(("Made by", made_by(report)));
    html! {
        (facts(&f))
        p { "The log's metadata as written" @if let Some(k) = &r.metadata.kind { " (" code { (k) } ")" } ":" }
        (kv_table(&r.metadata.entries))
    }
}

/// The calibration's own identity: the `id` and `date` the file states, and the CRC-32 of
/// its bytes (which identifies it whether or not it states them).
fn calibration_identity(c: &super::SettingsFile) -> Markup {
    let get = |k: &str| {
        c.values
            .iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.trim_matches('"').to_string())
    };
    html! {
        @match get("id") { Some(id) => { code { (id) } }, None => { (note("no id stated in the file")) } }
        "; calibrated "
        @match get("date") { Some(d) => { (d) }, None => { (note("no date stated in the file")) } }
        "; CRC-32 " code { (c.file.crc32) } " of the file's bytes"
    }
}

fn probe(r: &LogReport) -> Markup {
    let mut f = meta_facts(r, &PROBE_KEYS, &["probe"]);
    f.push((
        "Sensor specification",
        match &r.sensor.file {
            Some(id) => html! { (file_id(id)) " (" code { "--sensor" } ")" },
            None => html! {
                "the built-in default specification (a realistic MEMS probe; no " code { "--sensor" } " given)"
            },
        },
    ));
    f.push((
        "Calibration",
        match &r.calibration {
            Some(c) => html! { (file_id(&c.file)) ", from " (c.source) },
            None => t(&r.calibration_note),
        },
    ));
    if let Some(c) = &r.calibration {
        f.push(("Calibration id and date", calibration_identity(c)));
    }
    f.push((
        "Pre- and post-job calibration checks",
        note("none given: no check run accompanies this survey, so the calibration is not verified against the job"),
    ));
    html! {
        (facts(&f))
        p { "Sensor specification used for the predicted sigmas, the QC tolerances and the error model \
             (data-sheet units, 1 sigma):" }
        (kv_table(&r.sensor.values))
        @if let Some(c) = &r.calibration {
            p { "Calibration constants applied to every sample before processing, as written in " code { (c.file.path) } ":" }
            (kv_table(&c.values))
        }
    }
}

fn mode(r: &LogReport) -> Markup {
    let what = match r.mode {
        Mode::Point => html! {
            b { "point" } ": the probe at rest at each station, the frame turned through 0, 90, 180, 270 and back \
            to 0 deg; each station compassed from its five positions (docs/METHOD.md sections 3-4)"
        },
        Mode::Continuous => html! {
            b { "continuous" } ": a five-position start station, then the probe running with the gyro held in \
            the apsidal plane and the azimuth rate integrated (docs/METHOD.md section 5)"
        },
    };
    let mut f = vec![("Survey mode", what)];
    for (k, v) in &r.settings {
        f.push((k.as_str(), t(v)));
    }
    facts(&f)
}

fn latitude(r: &LogReport) -> Markup {
    let lat = r.site.latitude_rad.to_degrees();
    facts(&[
        (
            "Latitude",
            t(format!(
                "{:.4} deg {} ({})",
                lat.abs(),
                if lat < 0.0 { "S" } else { "N" },
                r.latitude_source
            )),
        ),
        (
            "Horizontal earth rate expected, Omega cos(latitude)",
            t(format!("{:.4} deg/h", rps_to_dph(r.site.horizontal_earth_rate_rps()))),
        ),
        (
            "Gravity expected",
            html! {
                (format!("{:.6}", r.site.gravity_mps2)) " m/s" sup { "2" } " = "
                (format!("{:.6}", r.site.gravity_mps2 / STANDARD_GRAVITY_MPS2)) " g (" (r.gravity_source) ")"
            },
        ),
    ])
}

fn north_reference(r: &LogReport) -> Markup {
    let n = &r.north;
    let mut f = vec![(
        "Azimuths and north/east offsets in this report",
        html! { b { (n.describe()) } },
    )];
    f.push((
        "What the gyro measures",
        t(
            "true (geographic) north: the earth's rotation axis; the compassing is done in true north and a grid \
           azimuth is the true one less the grid convergence",
        ),
    ));
    match (n.convergence_rad, &n.source) {
        (Some(c), Some(src)) => f.push((
            "Grid convergence",
            t(format!(
                "{:.4} deg (grid north lies {} of true north), from {src}",
                c.to_degrees(),
                if c >= 0.0 { "east" } else { "west" }
            )),
        )),
        _ => f.push(("Grid convergence", note("not known (none given, no site longitude)"))),
    }
    f.push((
        "Magnetic declination",
        t("not applicable: a gyro survey has no magnetic reference"),
    ));
    facts(&f)
}

/// The tie-on's six numbers (MD, inclination, azimuth, TVD, N, E) in the report's north,
/// and where each came from.
struct TieOn {
    md_m: f64,
    inclination_deg: Option<f64>,
    azimuth_deg: Option<f64>,
    tvd_m: f64,
    north_m: f64,
    east_m: f64,
    how: &'static str,
}

fn tie_on(r: &LogReport) -> TieOn {
    let first = r.points.iter().flatten().next();
    let along_first = (
        first.map(|p| p.inclination_rad.to_degrees()),
        first.map(|p| r.azimuth_deg(p.azimuth_rad)),
    );
    match &r.tie_in {
        Some(ti) => {
            let (n, e) = r.north_east(ti.north_m, ti.east_m);
            let ((inc, azi), how) = match ti.direction_rad {
                Some((i, a)) => (
                    (Some(i.to_degrees()), Some(r.azimuth_deg(a))),
                    "--tie-in, a full tie-on: the first course runs from its direction by minimum curvature",
                ),
                None => (
                    along_first,
                    "--tie-in, a known point: joined to the first station along that station's direction \
                     (the inclination and azimuth shown are the first station's)",
                ),
            };
            TieOn {
                md_m: ti.md_m,
                inclination_deg: inc,
                azimuth_deg: azi,
                tvd_m: ti.tvd_m,
                north_m: n,
                east_m: e,
                how,
            }
        }
        None => TieOn {
            md_m: 0.0,
            inclination_deg: Some(0.0),
            azimuth_deg: None,
            tvd_m: 0.0,
            north_m: 0.0,
            east_m: 0.0,
            how: "none given: the hole is taken as vertical from MD 0 at the origin down to the first station \
                  (a vertical hole has no azimuth)",
        },
    }
}

fn tie_on_table(r: &LogReport) -> Markup {
    let ti = tie_on(r);
    let mut table = Table::listing(&[
        "MD (m)",
        "inclination (deg)",
        "azimuth (deg)",
        "TVD (m)",
        "N (m)",
        "E (m)",
    ]);
    table.row(vec![
        fixed(ti.md_m, 2),
        t(num(ti.inclination_deg, 2)),
        t(num(ti.azimuth_deg, 2)),
        fixed(ti.tvd_m, 2),
        fixed(ti.north_m, 2),
        fixed(ti.east_m, 2),
    ]);
    html! { (table) p.note { "Tie-on: " (ti.how) "." } }
}

fn depth_reference(r: &LogReport) -> Markup {
    let mut f = vec![(
        "Depth reference (zero of MD and TVD)",
        match &r.depth_reference {
            Some(d) => t(d),
            None => not_stated(),
        },
    )];
    f.push((
        "Elevation of the depth reference above mean sea level",
        match &r.datum {
            Some(d) => html! { (value("datum-elevation-m", d.elevation_m, 2)) " m: TVDSS = TVD \u{2212} " (format!("{:.2}", d.elevation_m)) " m" },
            None => note("not known (no --datum-elevation-m, no datum_elevation_m metadata): no TVDSS"),
        },
    ));
    f.extend(meta_facts(r, &DEPTH_KEYS, &[]));
    f.push((
        "Measured depth",
        html! {
            "the log's cable depth (" code { "depth_m" } ", or " code { "md_ft" } " converted), as recorded; \
             the same zero as the depth reference"
        },
    ));
    f.push((
        "Vertical section azimuth",
        t(format!(
            "{:.2} deg ({})",
            r.azimuth_deg(r.vs_azimuth_rad),
            r.north.reference.name()
        )),
    ));
    html! { (facts(&f)) h4 { "Tie-on" } (tie_on_table(r)) }
}

fn running_speed(r: &LogReport) -> Markup {
    match (&r.mode, &r.running) {
        (Mode::Point, _) => html! { p { "Not applicable: in point mode the probe is at rest at every station." } },
        (Mode::Continuous, None) => {
            html! { p { "The log shows no run: the depth never changed faster than 2 cm/s." } }
        }
        (Mode::Continuous, Some(v)) => facts(&[
            (
                "Mean running speed",
                html! { (value("mean-speed-mps", v.mean_mps, 3)) " m/s (" (format!("{:.0}", v.mean_mps * 3600.0)) " m/h)" },
            ),
            ("Fastest 2-s window", t(format!("{:.3} m/s", v.max_mps))),
            (
                "Time moving",
                t(format!("{:.1} s ({:.1} min)", v.moving_s, v.moving_s / 60.0)),
            ),
            ("Depth travelled", t(format!("{:.1} m", v.distance_m))),
            ("Run began", t(format!("at t = {:.1} s of the log", v.start_t_s))),
            (
                "Measured",
                t("from the log's depth against time over 2-s windows, counting the windows faster than 2 cm/s"),
            ),
        ]),
    }
}

fn averaging_time(r: &LogReport) -> Markup {
    let a = &r.averaging;
    let whose = match r.mode {
        Mode::Point => "each frame position of every station",
        Mode::Continuous => "each frame position of the run's point stations (the start station and any others)",
    };
    let mut f = vec![(
        "Averaging time required",
        t(format!("{:.1} s per position ({})", a.nominal_tau_s, a.source)),
    )];
    if a.windows_s.is_empty() {
        f.push(("Measured", note("the input gives no window lengths")));
    } else {
        let mut w = a.windows_s.clone();
        w.sort_by(f64::total_cmp);
        let median = w[w.len() / 2];
        f.push((
            "Measured windows",
            t(format!(
                "{} positions: shortest {:.1} s, median {median:.1} s, longest {:.1} s ({whose}; samples while the \
                 frame turns and 0.5 s after each stop are not averaged)",
                w.len(),
                w[0],
                w[w.len() - 1]
            )),
        ));
    }
    let short = checks(r).iter().filter(|s| s.qc.contains(&Flag::ShortPosition)).count();
    f.push((
        "Stations with a position shorter than required",
        html! { (short) " (flagged " code { "short_position" } ")" },
    ));
    facts(&f)
}

fn stations(r: &LogReport) -> Markup {
    let mut table = Table::listing(&[
        "stn",
        "MD (m)",
        "inclination (deg)",
        "azimuth (deg)",
        "toolface (deg)",
        "\u{3c3} inc (deg)",
        "\u{3c3} azi (deg)",
        "QC",
    ]);
    for s in &r.solutions {
        let cells = vec![
            t(s.station.to_string()),
            fixed(s.md_m, 2),
            deg(s.inclination_rad, 3),
            azimuth_cell(r, s),
            t(num(s.toolface_rad.map(|x| wrap_360(x.to_degrees())), 1)),
            deg(s.sigma_inclination_rad, 4),
            deg(s.sigma_azimuth_rad.or(s.sigma_heading_rad), 3),
            qc_cell(s),
        ];
        table.row_marked(is_failed(s).then_some("fail"), cells);
    }
    html! {
        p {
            (r.solutions.len()) " stations. Azimuth of the down-hole direction clockwise from " (r.north.describe())
            " in [0, 360); " code { "H" } " marks a vertical station (inclination below the vertical threshold), \
            which has no azimuth and shows the frame heading of docs/METHOD.md eq. 13 instead. Toolface: the \
            frame's angle, 0 = +y on the high side. Sigmas are 1-sigma predictions from the sensor specification. \
            QC lists the failed checks by name (see the QC summary)."
        }
        div.scroll { (table) }
    }
}

/// The TD point: the deepest point on the path.
fn td_point(r: &LogReport) -> Option<&TrajectoryPoint> {
    r.points.iter().rev().flatten().next()
}

/// The closure at TD in the report's north: distance (m) and direction (deg).
fn closure(r: &LogReport, p: &TrajectoryPoint) -> (f64, f64) {
    let (d, a) = trajectory::closure(p);
    (d, r.azimuth_deg(a))
}

fn trajectory_listing(r: &LogReport) -> Markup {
    let tvdss = r.datum.as_ref();
    let mut head = vec![
        "stn",
        "MD (m)",
        "inclination (deg)",
        "azimuth (deg)",
        "N (m)",
        "E (m)",
        "TVD (m)",
    ];
    if tvdss.is_some() {
        head.push("TVDSS (m)");
    }
    head.extend(["DLS (deg/30 m)", "VS (m)"]);
    let mut table = Table::listing(&head);
    let with_tvdss = |mut cells: Vec<Markup>, tvd_m: f64, rest: Vec<Markup>| {
        if let Some(d) = tvdss {
            cells.push(fixed(tvd_m - d.elevation_m, 2));
        }
        cells.extend(rest);
        cells
    };
    if r.tie_in.is_some() {
        let ti = tie_on(r);
        table.row(with_tvdss(
            vec![
                t("tie-in"),
                fixed(ti.md_m, 2),
                t(num(ti.inclination_deg, 2)),
                t(num(ti.azimuth_deg, 2)),
                fixed(ti.north_m, 2),
                fixed(ti.east_m, 2),
                fixed(ti.tvd_m, 2),
            ],
            ti.tvd_m,
            vec![t(DASH), t(DASH)],
        ));
    }
    let last = r.points.iter().rposition(Option::is_some);
    for (i, (s, p)) in r.solutions.iter().zip(&r.points).enumerate() {
        let Some(p) = p else { continue };
        let (n, e) = r.north_east(p.north_m, p.east_m);
        let cells = with_tvdss(
            vec![
                t(s.station.to_string()),
                fixed(p.md_m, 2),
                fixed(p.inclination_rad.to_degrees(), 3),
                fixed(r.azimuth_deg(p.azimuth_rad), 2),
                fixed(n, 2),
                fixed(e, 2),
                fixed(p.tvd_m, 2),
            ],
            p.tvd_m,
            vec![fixed(p.dls_rad_per_m.to_degrees() * 30.0, 2), fixed(p.vsec_m, 2)],
        );
        table.row_marked((Some(i) == last).then_some("td"), cells);
    }
    let at_td = match td_point(r) {
        Some(p) => {
            let (d, a) = closure(r, p);
            let (n, e) = r.north_east(p.north_m, p.east_m);
            html! {
                p {
                    b { "At TD" } ", MD " (value("td-md-m", p.md_m, 2)) " m: TVD " (value("td-tvd-m", p.tvd_m, 2)) " m"
                    @if let Some(dt) = tvdss { " (TVDSS " (value("td-tvdss-m", p.tvd_m - dt.elevation_m, 2)) " m)" }
                    ", N " (value("td-north-m", n, 2)) " m, E " (value("td-east-m", e, 2)) " m; closure "
                    (format!("{d:.2}")) " m toward " (format!("{a:.2}")) " deg; vertical section "
                    (format!("{:.2}", p.vsec_m)) " m."
                }
            }
        }
        None => html! { p { "No station was solved: there is no trajectory." } },
    };
    html! {
        p {
            "Minimum curvature through the solved stations (unsolved ones are left out). A vertical station takes \
             the nearest solved azimuth above it (the first one, above that). Azimuths and N, E in "
            (r.north.describe()) "; DLS in deg per 30 m; VS along " (format!("{:.2}", r.azimuth_deg(r.vs_azimuth_rad)))
            " deg."
            @if let Some(d) = tvdss { " TVDSS = TVD \u{2212} " (format!("{:.2}", d.elevation_m)) " m (the depth reference's elevation)." }
        }
        (at_td)
        div.scroll { (table) }
    }
}

/// The TD ellipse's numbers as the summary and the ellipse section state them.
fn td_ellipse(r: &LogReport) -> Option<(f64, &StationCovariance)> {
    let covs = r.covariances();
    let last = covs.iter().rposition(Option::is_some)?;
    Some((r.solutions.get(last).map_or(f64::NAN, |s| s.md_m), covs[last].as_ref()?))
}

fn ellipses(r: &LogReport) -> Markup {
    let (model, acq, covs) = match &r.ellipses {
        Ellipses::Computed {
            model,
            acquisition,
            covariances,
        } => (model, acquisition, covariances),
        Ellipses::Unavailable(why) => return html! { p { "No error ellipses: " (why) "." } },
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
    let mut table = Table::listing(&[
        "stn",
        "MD (m)",
        "\u{3c3} N (m)",
        "\u{3c3} E (m)",
        "\u{3c3} TVD (m)",
        "\u{3c3} lateral (m)",
        "\u{3c3} high side (m)",
        "semi-major 1\u{3c3} (m)",
        "semi-minor 1\u{3c3} (m)",
        "major axis (deg)",
        "semi-major 95 % (m)",
        "semi-minor 95 % (m)",
    ]);
    let last = covs.iter().rposition(Option::is_some);
    for (i, (s, c)) in r.solutions.iter().zip(covs).enumerate() {
        let Some(c) = c else { continue };
        let e = c.ellipse(1.0);
        let m = &c.cov_nev_m2;
        // The north and east sigmas in the report's north: the covariance turned with it.
        let (sn, se) = if c.is_defined() {
            let gamma = r.north.reference.offset_rad();
            let (sg, cg) = gamma.sin_cos();
            let (nn, ee, ne) = (m[(0, 0)], m[(1, 1)], m[(0, 1)]);
            (
                sigma_of_variance(cg * cg * nn + 2.0 * sg * cg * ne + sg * sg * ee),
                sigma_of_variance(sg * sg * nn - 2.0 * sg * cg * ne + cg * cg * ee),
            )
        } else {
            (f64::NAN, f64::NAN)
        };
        let f3 = |x: f64| t(fixed_or_undefined(x, 3));
        let major = if e.azimuth_major_rad.is_finite() {
            // An axis, not a direction: in [0, 180).
            fixed(r.azimuth_deg(e.azimuth_major_rad) % 180.0, 1)
        } else {
            t("undefined")
        };
        let cells = vec![
            t(s.station.to_string()),
            fixed(c.md_m, 2),
            f3(sn),
            f3(se),
            f3(c.sigma_tvd_m()),
            f3(c.sigma_lateral_m()),
            f3(c.sigma_highside_m()),
            f3(e.semi_major_m),
            f3(e.semi_minor_m),
            major,
            f3(k95 * e.semi_major_m),
            f3(k95 * e.semi_minor_m),
        ];
        table.row_marked((Some(i) == last).then_some("td"), cells);
    }
    let mut terms = Table::new(&["term", "value", "units", "propagation"]);
    for term in &model.terms {
        terms.row(vec![
            html! { code { (term.name) } },
            t(format!("{:.6e}", term.value)),
            t(unit_text(&term.units)),
            t(format!("{:?}", term.propagation_mode)),
        ]);
    }
    html! {
        p {
            "The position covariance of every station by the ISCWSA method (SPE 67616; the gyro terms of SPE \
             90408) under " b { (meta("long_name")) } " (" code { (meta("short_name")) } "; " (meta("source"))
            "), with magnitudes derived from the sensor specification above at an averaging time of "
            (value("model-tau-s", acq.tau_s, 3)) " s per position (" (tau_what) ") and "
            (format!("{:.1}", acq.turn_time_s)) " s per frame turn" (run) "; " (model.terms.len())
            " terms, the SPE 90408 wireline depth terms (DRE, DSR, DSC, DST) included. The covariance starts at \
             the " (if r.tie_in.is_some() { "tie-in point" } else { "origin (MD 0)" })
            " with no error. Semi-axes at 1 sigma and at " (format!("{:.0}", 100.0 * ELLIPSE_CONFIDENCE))
            " % confidence (" (format!("{k95:.4}")) " sigma, 2-D normal); azimuth of the major axis clockwise from "
            (r.north.describe()) "."
        }
        @if let Some((_, c)) = td_ellipse(r) {
            @let e = c.ellipse(1.0);
            p {
                b { "At TD" } " (MD " (format!("{:.2}", c.md_m)) " m): semi-major "
                (value("td-semi-major-m", e.semi_major_m, 3)) " m, semi-minor "
                (value("td-semi-minor-m", e.semi_minor_m, 3)) " m at 1 sigma ("
                (fixed_or_undefined(k95 * e.semi_major_m, 3)) " m and " (fixed_or_undefined(k95 * e.semi_minor_m, 3))
                " m at " (format!("{:.0}", 100.0 * ELLIPSE_CONFIDENCE)) " %), major axis toward "
                (if e.azimuth_major_rad.is_finite() { format!("{:.1}", r.azimuth_deg(e.azimuth_major_rad) % 180.0) } else { "undefined".into() })
                " deg; sigma TVD " (value("td-sigma-tvd-m", c.sigma_tvd_m(), 3)) " m."
            }
        }
        div.scroll { (table) }
        details { summary { "The model's " (model.terms.len()) " terms" } (terms) }
    }
}

/// A model term's unit as the report spells units everywhere (`deg/h`, not the error-model
/// files' `deg/hr`).
fn unit_text(unit: &str) -> &str {
    match unit {
        "deg/hr" => "deg/h",
        "deg/rt-hr" | "deg/sqrt(hr)" => "deg/sqrt(h)",
        "deg/hr/g" => "deg/h/g",
        other => other,
    }
}

/// The smallest and largest of some values (None: no value).
type Range = Option<(f64, f64)>;

/// Each checked station's earth-rate and gravity test: measured, expected, the tolerance
/// (k predicted sigmas) and the verdict.
fn check_table(r: &LogReport) -> (Markup, Range, Range) {
    let k = r.qc_sigmas;
    let mut table = Table::listing(&[
        "stn",
        "MD (m)",
        "earth rate (deg/h)",
        "expected (deg/h)",
        "difference (deg/h)",
        "tolerance \u{b1} (deg/h)",
        "earth rate",
        "|g| (g)",
        "expected (g)",
        "difference (mg)",
        "tolerance \u{b1} (mg)",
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
            t(s.station.to_string()),
            fixed(s.md_m, 2),
            fixed(rps_to_dph(er), 3),
            fixed(rps_to_dph(s.earth_rate_expected_rps), 3),
            t(format!("{:+.3}", rps_to_dph(er - s.earth_rate_expected_rps))),
            t(num(er_tol, 3)),
            verdict(er_ok),
            fixed(g / STANDARD_GRAVITY_MPS2, 5),
            fixed(s.gravity_expected_mps2 / STANDARD_GRAVITY_MPS2, 5),
            t(format!(
                "{:+.3}",
                1e3 * (g - s.gravity_expected_mps2) / STANDARD_GRAVITY_MPS2
            )),
            t(num(g_tol, 3)),
            verdict(g_ok),
        ];
        table.row_marked((!(er_ok && g_ok)).then_some("fail"), cells);
    }
    (table.render(), er_range, g_range)
}

fn qc(r: &LogReport) -> Markup {
    let q = &r.qc_summary;
    let k = r.qc_sigmas;
    let (table, er_range, g_range) = check_table(r);
    let range = |x: Range, unit: &str| match x {
        Some((a, b)) => format!("{a:.3} to {b:.3} {unit}"),
        None => DASH.into(),
    };
    let whose = match r.mode {
        Mode::Point => "every station",
        Mode::Continuous => {
            "the run's point stations, compassed on their own (the run integrates the gyro from the start station \
             and has no earth-rate or gravity test of its own; its stations carry the run's flags)"
        }
    };
    let failed = if q.failed.is_empty() {
        t("none")
    } else {
        html! {
            @for (i, (name, count)) in q.failed.iter().enumerate() {
                @if i > 0 { ", " }
                code { (name) } ": " (count)
            }
        }
    };
    html! {
        p {
            "Tested at " (whose) ", each against " b { (k) " sigma of the error model" }
            " (the sensor specification propagated through the method, docs/METHOD.md section 6), not a fixed number:"
        }
        ul {
            li {
                b { "earth rate" } ": |measured horizontal earth rate \u{2212} Omega cos(latitude)| \u{2264} " (k)
                " \u{3c3}" sub { "ER" } " (\u{3c3}" sub { "ER" } " floored at 1e-3 of Omega cos(latitude)); \
                tolerances used " (range(er_range, "deg/h")) ";"
            }
            li {
                b { "gravity" } ": | |g| \u{2212} g" sub { "expected" } " | \u{2264} " (k) " \u{3c3}" sub { "g" }
                " (floored at 1e-6 g); tolerances used " (range(g_range, "mg")) ";"
            }
            li {
                b { "repeatability" } ": stations within " (format!("{:.2}", r.repeat_options.depth_tol_m))
                " m of depth agree within " (r.repeat_options.k_sigma) " combined sigmas (below);"
            }
            li {
                "the station finder's " code { "missing_position" } ", " code { "short_position" } ", "
                code { "outliers" } " (more than 1 % of a position's samples left out of its robust mean); "
                code { "unsolved" } "; continuous runs' " code { "near_vertical" } ", " code { "frame_off_apsidal" }
                ", " code { "depth_reversal" } ", " code { "gap" } " (" code { "point_station" } " and "
                code { "closure" } " mark rows and are not failures)."
            }
        }
        (facts(&[
            (
                "Result",
                html! {
                    (q.passed) " of " (q.stations) " stations pass every check " (verdict(q.passed == q.stations))
                },
            ),
            ("Solved", t(format!("{} ({} vertical: heading only)", q.solved, q.vertical))),
            ("Stations failing each check", failed),
            (
                "Largest predicted azimuth sigma",
                t(format!("{} deg (1 sigma)", num(q.max_sigma_azimuth_deg, 3))),
            ),
        ]))
        div.scroll { (table) }
        @for s in r.solutions.iter().filter(|s| s.note.is_some()) {
            p.note { "station " (s.station) ": " (s.note.as_deref().unwrap_or("")) }
        }
    }
}

fn repeatability(r: &LogReport) -> Markup {
    let o = &r.repeat_options;
    let intro = html! {
        p {
            "Every two solved stations within " (format!("{:.2}", o.depth_tol_m)) " m of measured depth are repeats \
             of one station and must agree within " (o.k_sigma) " times their combined predicted sigma, sqrt(\u{3c3}"
            sub { "1" } sup { "2" } " + \u{3c3}" sub { "2" } sup { "2" } "), in inclination and (where both have \
             one) in azimuth; differences are second minus first. A failed pair marks both stations "
            code { "repeatability" } "."
        }
    };
    if r.repeats.is_empty() {
        return html! { (intro) p { "No repeated stations: no two solved stations are that close in depth." } };
    }
    let mut table = Table::listing(&[
        "stations",
        "MD (m)",
        "\u{394} inclination (deg)",
        "tolerance (deg)",
        "\u{394} azimuth (deg)",
        "tolerance (deg)",
        "verdict",
    ]);
    for p in &r.repeats {
        let pass = p.verdict.passed();
        let cells = vec![
            t(format!("{} / {}", p.station_1, p.station_2)),
            t(format!("{:.2} / {:.2}", p.md_1_m, p.md_2_m)),
            t(format!("{:+.4}", p.d_inclination_deg)),
            t(num(p.inclination_tol_deg, 4)),
            t(num(p.d_azimuth_deg, 3)),
            t(num(p.azimuth_tol_deg, 3)),
            verdict(pass),
        ];
        table.row_marked((!pass).then_some("fail"), cells);
    }
    let failed = r.repeats.iter().filter(|p| !p.verdict.passed()).count();
    html! { (intro) p { (r.repeats.len()) " pairs, " (failed) " failed." } (table) }
}

/// One log's part: every item of [`ITEMS`], in order.
fn log_part(n: usize, r: &LogReport, report: &Report) -> Result<Markup> {
    let mut items = Vec::new();
    for (item, heading) in ITEMS {
        let id = item_id(n, item);
        let body = match item {
            "identification" => identification(r, report),
            "probe" => probe(r),
            "mode" => mode(r),
            "latitude" => latitude(r),
            "north-reference" => north_reference(r),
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
                items.push(figure(&id, heading, &p.svg, &p.caption));
                continue;
            }
        };
        items.push(section(&id, heading, body));
    }
    Ok(html! {
        h2 id={ "log" (n) } {
            "Log " (n) ": " (r.log.path)
            @if let Some(w) = r.metadata.get("well") { " \u{2014} well " (w) }
        }
        @for i in &items { (i) }
    })
}

/// The summary of every log: one row each, the TD position and its ellipse, the verdict.
fn summary_table(report: &Report) -> Markup {
    let mut table = Table::listing(&[
        "log",
        "well",
        "run",
        "mode",
        "stations",
        "MD at TD (m)",
        "TVD at TD (m)",
        "N at TD (m)",
        "E at TD (m)",
        "closure (m)",
        "toward (deg)",
        "TD ellipse 95 % (m)",
        "QC",
    ]);
    let k95 = confidence_scale_2d(ELLIPSE_CONFIDENCE).unwrap_or(1.0);
    for (i, r) in report.logs.iter().enumerate() {
        let td = td_point(r);
        let ne = td.map(|p| r.north_east(p.north_m, p.east_m));
        let cl = td.map(|p| closure(r, p));
        let q = &r.qc_summary;
        let ellipse = match td_ellipse(r) {
            Some((_, c)) => {
                let e = c.ellipse(k95);
                t(format!(
                    "{} \u{d7} {}",
                    fixed_or_undefined(e.semi_major_m, 2),
                    fixed_or_undefined(e.semi_minor_m, 2)
                ))
            }
            None => t(DASH),
        };
        table.row(vec![
            html! { a href={ "#log" (i + 1) } { (r.log.path) } },
            t(r.metadata.get("well").unwrap_or(DASH)),
            t(r.metadata.get("run").unwrap_or(DASH)),
            t(r.mode.name()),
            t(r.solutions.len().to_string()),
            t(num(td.map(|p| p.md_m), 2)),
            t(num(td.map(|p| p.tvd_m), 2)),
            t(num(ne.map(|x| x.0), 2)),
            t(num(ne.map(|x| x.1), 2)),
            t(num(cl.map(|c| c.0), 2)),
            t(num(cl.map(|c| c.1), 2)),
            ellipse,
            html! { (q.passed) " of " (q.stations) " pass " (verdict(q.passed == q.stations)) },
        ]);
    }
    table.render()
}

/// Each log's references on the summary page: north, depth reference and datum, tie-on.
fn references_table(report: &Report) -> Markup {
    let mut table = Table::new(&[
        "log",
        "north reference",
        "depth reference",
        "datum elevation (m)",
        "tie-on",
    ]);
    for (i, r) in report.logs.iter().enumerate() {
        let ti = tie_on(r);
        table.row(vec![
            t(format!("{}", i + 1)),
            t(r.north.describe()),
            t(r.depth_reference.as_deref().unwrap_or("not stated")),
            t(r.datum
                .as_ref()
                .map_or_else(|| "not known".into(), |d| format!("{:.2}", d.elevation_m))),
            t(format!(
                "MD {:.2} m, inc {} deg, azi {} deg, TVD {:.2} m, N {:.2} m, E {:.2} m{}",
                ti.md_m,
                num(ti.inclination_deg, 2),
                num(ti.azimuth_deg, 2),
                ti.tvd_m,
                ti.north_m,
                ti.east_m,
                if r.tie_in.is_none() { " (none given)" } else { "" }
            )),
        ]);
    }
    table.render()
}

/// The approval block: a row per role, the name and date where given, lines to sign on.
fn sign_off(report: &Report) -> Markup {
    let s = &report.sign_off;
    let row = |role: &str, who: &Signature| {
        html! {
            tr {
                th { (role) }
                td.name { @if let Some(n) = &who.name { (n) } }
                td.signature {}
                td.date { @if let Some(d) = &who.date { (d) } }
            }
        }
    };
    html! {
        section.signoff id="sign-off" {
            h3 { "Approval" }
            table.signoff {
                thead { tr { th { "role" } th { "name" } th { "signature" } th { "date" } } }
                tbody {
                    (row("Prepared by", &s.prepared))
                    (row("Checked by", &s.checked))
                    (row("Approved by", &s.approved))
                }
            }
            p.note {
                "Names and dates from " code { "--prepared-by" } ", " code { "--checked-by" } ", "
                code { "--approved-by" } " and their " code { "--*-date" } " options, or the log's "
                code { "prepared_by" } ", " code { "checked_by" } ", " code { "approved_by" } " metadata; \
                blank where not given, to be filled in by hand."
            }
        }
    }
}

/// The first page: what the survey found and who signs it.
fn summary_page(report: &Report, title: &str) -> Markup {
    let first = report.logs.first();
    let ids: Vec<(&str, String)> = first
        .map(|r| {
            IDENTITY_KEYS
                .iter()
                .filter(|(k, _)| ["well", "field", "company", "client", "rig", "job", "date"].contains(k))
                .filter_map(|&(k, label)| Some((label, r.metadata.get(k)?.to_string())))
                .collect()
        })
        .unwrap_or_default();
    let all_pass = report.logs.iter().all(|r| r.qc_summary.passed == r.qc_summary.stations);
    html! {
        section.summary-page id="summary" {
            header {
                h1 { (title) }
                p.sub {
                    (report.logs.len()) " log" (if report.logs.len() == 1 { "" } else { "s" }) "; made "
                    (report.generated_utc) " by gyrosurvey " (env!("CARGO_PKG_VERSION"))
                    ". Units: metres, degrees, deg/h; sigmas 1 sigma unless stated; azimuths in each log's north \
                     reference (below)."
                }
            }
            @if !ids.is_empty() {
                (facts(&ids.iter().map(|(k, v)| (*k, t(v))).collect::<Vec<_>>()))
            }
            h3 { "Summary" }
            (summary_table(report))
            p {
                "QC verdict: " (verdict(all_pass))
                @if all_pass { " (every station of every log passes every check)" }
                @else { " (see each log's QC summary)" }
                ". TD ellipse: the horizontal semi-axes at " (format!("{:.0}", 100.0 * ELLIPSE_CONFIDENCE))
                " % confidence under each log's error model."
            }
            h3 { "References" }
            (references_table(report))
            (sign_off(report))
        }
    }
}

fn contents(report: &Report) -> Markup {
    html! {
        nav id="contents" {
            @for (i, r) in report.logs.iter().enumerate() {
                @let n = i + 1;
                h4 { a href={ "#log" (n) } { "Log " (n) ": " (r.log.path) } }
                ul { @for (item, heading) in ITEMS { li { a href={ "#" (item_id(n, item)) } { (heading) } } } }
            }
        }
    }
}

/// The page: the summary page, contents, every log's part.
pub fn page(report: &Report) -> Result<String> {
    let wells: Vec<&str> = report.logs.iter().filter_map(|r| r.metadata.get("well")).collect();
    let title = match wells.first() {
        Some(w) => format!("Gyro survey report: {w}"),
        None => "Gyro survey report".to_string(),
    };
    let mut parts = Vec::new();
    for (i, r) in report.logs.iter().enumerate() {
        parts.push(log_part(i + 1, r, report)?);
    }
    let body = html! {
        (summary_page(report, &title))
        (contents(report))
        @for p in &parts { (p) }
    };
    Ok(super::html::page(&title, body))
}
