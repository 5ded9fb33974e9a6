//! The report's plots, drawn as SVG text (plotters) for the page to carry inline: plan view
//! with error ellipses, vertical section, inclination and azimuth against depth, and the
//! gyro's earth-rate check against depth. Text uses the font family that
//! [`crate::io::plot`] registers (plotters lays labels out with the bundled DejaVu Sans; the
//! browser draws the family it names).
//!
//! Each function returns the `<svg>` element (without the `xmlns` attribute, which inline
//! SVG in HTML does not need, so that the page holds no URL at all) and a caption that says
//! what is drawn, at which scale and confidence.

use super::{checks, LogReport};
use super::{Error, Result};
use crate::core::budget::ipm::{confidence_scale_2d, Ellipse};
use crate::core::compass::earth_rate_tolerance_rps;
use crate::core::qc::Flag;
use crate::io::plot::{equal_scale, labelled, linear_mesh_sized, register, round_factor, FAMILY};
use crate::units::rps_to_dph;
use maud::{html, Markup, Render};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::f64::consts::TAU;

/// One plot: the SVG element and its caption.
pub struct Plot {
    pub svg: Svg,
    pub caption: Markup,
}

/// An `<svg>` element as plotters' SVG writer made it, which escapes every text and
/// attribute value it writes: the one piece of the page that maud does not escape, and
/// only [`svg`] makes one.
pub struct Svg(String);

impl Render for Svg {
    fn render_to(&self, buffer: &mut String) {
        buffer.push_str(&self.0);
    }
}

/// The probability content of the drawn ellipses.
pub const ELLIPSE_CONFIDENCE: f64 = 0.95;

/// The plan view's plotting area: its width, and the range of its height, px.
const PLAN_WIDTH_PX: f64 = 625.0;
const PLAN_MIN_PX: f64 = 320.0;
const PLAN_MAX_PX: f64 = 800.0;

const PATH: RGBColor = RGBColor(0, 84, 166);
const ELLIPSE: RGBColor = RGBColor(230, 120, 0);
const FAIL: RGBColor = RGBColor(200, 0, 0);
const BAND: RGBColor = RGBColor(60, 160, 60);

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
type DrawResult = std::result::Result<(), DrawingAreaErrorKind<std::io::Error>>;

/// Draws with `draw` on a white `size` canvas and returns the inline `<svg>` element,
/// labelled `label` for assistive technology.
fn svg(size: (u32, u32), label: &str, draw: impl FnOnce(&Area) -> DrawResult) -> Result<Svg> {
    register();
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| Error::Draw(e.to_string()))?;
        draw(&root).map_err(|e| Error::Draw(format!("cannot draw {label}: {e}")))?;
        root.present().map_err(|e| Error::Draw(e.to_string()))?;
    }
    // maud escapes the label as text, quotes included, so it is safe inside the attribute.
    let attrs = format!(
        "class=\"plot\" role=\"img\" aria-label=\"{}\"",
        html! { (label) }.into_string()
    );
    let text = text.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1);
    Ok(Svg(text.replacen("<svg ", &format!("<svg {attrs} "), 1)))
}

/// Text sizes as plotters takes them: its SVG writes `font-size` = size / 1.24, so 19 gives
/// 15.3 px of the drawing. The plots are drawn at most 900 px wide and printed 680 px wide
/// (180 mm: A4 or Letter less their margins), where that text is 11.6 px.
const LABEL_PX: u32 = 19;
const TITLE_PX: u32 = 20;
/// The same sizes as SVG pixels, as [`crate::io::plot::font`] takes them.
const TEXT_PX: f64 = LABEL_PX as f64 / 1.24;
const AXIS_TEXT_PX: f64 = TITLE_PX as f64 / 1.24;

/// The margin around a chart and the room for its axes' labels, px.
const MARGIN_PX: u32 = 15;
const X_LABELS_PX: u32 = 55;
const Y_LABELS_PX: u32 = 90;

/// A chart on `area` over `x` and `y`, with the room for the axes' labels.
fn chart<'a, 'b>(
    area: &'a Area<'b>,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
) -> std::result::Result<Chart<'a, 'b>, DrawingAreaErrorKind<std::io::Error>> {
    ChartBuilder::on(area)
        .margin(MARGIN_PX)
        .x_label_area_size(X_LABELS_PX)
        .y_label_area_size(Y_LABELS_PX)
        .build_cartesian_2d(x, y)
}

/// A chart's mesh with axis titles.
fn mesh(chart: &mut Chart, x: &str, y: &str) -> DrawResult {
    depth_mesh(chart, x, y, false)
}

/// The same; `flip_y`: the chart's y is a depth drawn negated (-TVD), labelled as the
/// depth. Tick labels by the plots' one rule ([`crate::io::plot::Ticks`]: `300`, not
/// `300.0`; never `-0`), text at the report's sizes.
fn depth_mesh(chart: &mut Chart, x: &str, y: &str, flip_y: bool) -> DrawResult {
    linear_mesh_sized(chart, (x, y), flip_y, (TEXT_PX, AXIS_TEXT_PX))
}

fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, pos: SeriesLabelPosition) -> DrawResult {
    chart
        .configure_series_labels()
        .position(pos)
        .label_font((FAMILY, LABEL_PX))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
}

/// A message in the middle of an empty canvas (a plot with nothing to show is still a plot:
/// the page's structure does not depend on the data).
fn message(area: &Area, text: &str) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    let style = TextStyle::from((FAMILY, TITLE_PX + 2).into_font()).pos(plotters::style::text_anchor::Pos::new(
        plotters::style::text_anchor::HPos::Center,
        plotters::style::text_anchor::VPos::Center,
    ));
    area.draw(&Text::new(text.to_string(), (w as i32 / 2, h as i32 / 2), style))
}

/// The plot of a survey without a solved station.
fn unsolved(size: (u32, u32), label: &str) -> Result<Plot> {
    Ok(Plot {
        svg: svg(size, label, |a| message(a, "no solved station: nothing to plot"))?,
        caption: html! { "No station was solved." },
    })
}

/// `lo..hi` padded by `pad` of its span (at least `min_span` wide).
fn padded(lo: f64, hi: f64, pad: f64, min_span: f64) -> std::ops::Range<f64> {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let mid = 0.5 * (lo + hi);
    let half = (0.5 * (hi - lo) * (1.0 + 2.0 * pad)).max(0.5 * min_span);
    (mid - half)..(mid + half)
}

fn min_max(xs: impl Iterator<Item = f64>) -> (f64, f64) {
    xs.filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)))
}

/// The outline of `e` around `(east, north)`, axes times `k`, as (east, north) points.
///
/// # Units
/// Metres; the major axis at `e.azimuth_major_rad` clockwise from north.
fn ellipse_outline(east: f64, north: f64, e: &Ellipse, k: f64) -> Vec<(f64, f64)> {
    let (sa, ca) = e.azimuth_major_rad.sin_cos();
    // Unit vectors (east, north) of the major axis and of the minor one (90 deg clockwise).
    let (u, v) = ((sa, ca), (ca, -sa));
    (0..=72)
        .map(|i| {
            let t = TAU * f64::from(i) / 72.0;
            let (a, b) = (k * e.semi_major_m * t.cos(), k * e.semi_minor_m * t.sin());
            (east + a * u.0 + b * v.0, north + a * u.1 + b * v.1)
        })
        .collect()
}

/// The trajectory's start: the tie-in point or the origin, as (north, east, tvd, vsec),
/// north and east in the report's north.
fn start(r: &LogReport) -> (f64, f64, f64, f64) {
    match &r.tie_in {
        Some(t) => {
            let (s, c) = r.vs_azimuth_rad.sin_cos();
            let (n, e) = r.north_east(t.north_m, t.east_m);
            (n, e, t.tvd_m, t.north_m * c + t.east_m * s)
        }
        None => (0.0, 0.0, 0.0, 0.0),
    }
}

/// Equal scales on a plotting area `width_px` wide: its height follows the spans' ratio
/// within [`PLAN_MIN_PX`, `PLAN_MAX_PX`], and the shorter span grows to fill it. Returns
/// the two ranges and the height, px.
fn equal_scales(
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    width_px: f64,
) -> (std::ops::Range<f64>, std::ops::Range<f64>, f64) {
    let (x_span, y_span) = ((x1 - x0) * 1.08, (y1 - y0) * 1.08);
    let height_px = (width_px * y_span / x_span.max(1e-9))
        .clamp(PLAN_MIN_PX, PLAN_MAX_PX)
        .round();
    // At least 1 m across, so a vertical hole's plan is a point in a square.
    let about = |lo: f64, hi: f64, span: f64| {
        let mid = 0.5 * (lo + hi);
        (mid - 0.5 * span)..(mid + 0.5 * span)
    };
    let (xr, yr) = equal_scale(
        about(x0, x1, x_span.max(1.0)),
        about(y0, y1, y_span),
        (width_px, height_px),
    );
    (xr, yr, height_px)
}

/// The least distance between two MD labels of the plan view, px (a label is about 40 px
/// wide at the report's text size).
const MD_LABEL_SPACING_PX: f64 = 60.0;

/// The room right of a plan view's chart for its north arrow, px.
const NORTH_ARROW_PX: u32 = 90;

/// A north arrow right of a plan view's chart (outside it, so it hides no data), naming
/// the north.
fn north_arrow(root: &Area, size: (u32, u32), north: &str) -> DrawResult {
    let x = size.0 as i32 - NORTH_ARROW_PX as i32 / 2;
    let y = MARGIN_PX as i32 + 12;
    root.draw(&PathElement::new(vec![(x, y + 44), (x, y + 4)], BLACK.stroke_width(2)))?;
    root.draw(&Polygon::new(
        vec![(x, y), (x - 7, y + 14), (x + 7, y + 14)],
        BLACK.filled(),
    ))?;
    let centred = |px: u32| {
        TextStyle::from((FAMILY, px).into_font()).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ))
    };
    root.draw(&Text::new("N".to_string(), (x, y + 48), centred(TITLE_PX)))?;
    root.draw(&Text::new(north.to_string(), (x, y + 68), centred(LABEL_PX)))
}

/// Plan view: north against east at one scale on both axes, in the report's north, the
/// stations, and each station's horizontal error ellipse at [`ELLIPSE_CONFIDENCE`],
/// exaggerated by a round factor (stated) so that the ellipse at TD is visible beside the
/// well's extent; stations labelled by MD; a north arrow.
pub fn plan(r: &LogReport) -> Result<Plot> {
    let label = "Plan view: north against east with error ellipses";
    let gamma = r.north.reference.offset_rad();
    let pts: Vec<(f64, f64)> = r
        .points
        .iter()
        .flatten()
        .map(|p| {
            let (n, e) = r.north_east(p.north_m, p.east_m);
            (e, n)
        })
        .collect();
    let mds: Vec<f64> = r.points.iter().flatten().map(|p| p.md_m).collect();
    let (n0, e0, _, _) = start(r);
    let scale = confidence_scale_2d(ELLIPSE_CONFIDENCE).unwrap_or(1.0);
    let ellipses: Vec<(f64, f64, Ellipse)> = r
        .points
        .iter()
        .zip(r.covariances())
        .filter_map(|(p, c)| {
            let (n, e) = r.north_east(p.as_ref()?.north_m, p.as_ref()?.east_m);
            let mut el = c.as_ref()?.ellipse(scale);
            el.azimuth_major_rad -= gamma;
            Some((e, n, el))
        })
        .collect();
    if pts.is_empty() {
        return unsolved((720, 500), label);
    }
    let (xe0, xe1) = min_max(pts.iter().map(|p| p.0).chain([e0]));
    let (yn0, yn1) = min_max(pts.iter().map(|p| p.1).chain([n0]));
    let extent = (xe1 - xe0).max(yn1 - yn0).max(1.0);
    let td = ellipses.last().map_or(0.0, |e| e.2.semi_major_m);
    let k = if td > 0.0 {
        round_factor(0.04 * extent / td)
    } else {
        1.0
    };
    let reach = ellipses.iter().map(|e| k * e.2.semi_major_m).fold(0.0, f64::max);
    let (xr, yr, height_px) = equal_scales((xe0 - reach, xe1 + reach), (yn0 - reach, yn1 + reach), PLAN_WIDTH_PX);
    let size = (
        PLAN_WIDTH_PX as u32 + 2 * MARGIN_PX + Y_LABELS_PX + NORTH_ARROW_PX,
        height_px as u32 + 2 * MARGIN_PX + X_LABELS_PX,
    );
    let north = format!("{} north", r.north.reference.name());
    let svg = svg(size, label, |root| {
        let (plot_area, _) = root.split_horizontally(size.0 - NORTH_ARROW_PX);
        let mut chart = chart(&plot_area, xr, yr)?;
        mesh(&mut chart, "east (m)", "north (m)")?;
        chart
            .draw_series(LineSeries::new(
                std::iter::once((e0, n0)).chain(pts.iter().copied()),
                PATH.stroke_width(2),
            ))?
            .label("well path")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], PATH.stroke_width(2)));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 2, PATH.filled())))?;
        chart.draw_series(std::iter::once(Circle::new((e0, n0), 5, BLACK.stroke_width(2))))?;
        if let Some(&last) = pts.last() {
            chart
                .draw_series(std::iter::once(Circle::new(last, 4, FAIL.filled())))?
                .label("TD")
                .legend(|(x, y)| Circle::new((x + 10, y), 4, FAIL.filled()));
        }
        // The ellipses above the path and the TD marker, so that neither hides them.
        for (i, (e, n, el)) in ellipses.iter().enumerate() {
            let outline = ellipse_outline(*e, *n, el, k);
            let s = chart.draw_series(std::iter::once(Polygon::new(outline.clone(), ELLIPSE.mix(0.25))))?;
            if i == 0 {
                s.label(format!("{:.0} % ellipse x{k}", 100.0 * ELLIPSE_CONFIDENCE))
                    .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], ELLIPSE.mix(0.4).filled()));
            }
            chart.draw_series(std::iter::once(PathElement::new(outline, ELLIPSE.stroke_width(1))))?;
        }
        // Stations labelled by MD, at least MD_LABEL_SPACING_PX apart (the first and TD
        // always), right of and below their dots.
        let px: Vec<(i32, i32)> = pts.iter().map(|&p| chart.backend_coord(&p)).collect();
        let style = TextStyle::from((FAMILY, LABEL_PX).into_font()).color(&BLACK);
        for k in labelled(&px, MD_LABEL_SPACING_PX) {
            let text = format!("{:.0}", mds[k]);
            root.draw(&Text::new(text, (px[k].0 + 6, px[k].1 + 4), style.clone()))?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        north_arrow(root, size, &north)
    })?;
    let start_name = if r.tie_in.is_some() {
        "tie-in point"
    } else {
        "origin (MD 0)"
    };
    let caption = match ellipses.last() {
        Some((_, _, e)) => html! {
            "Equal scales on both axes, " (r.north.describe()) "; the open circle is the " (start_name)
            ". Horizontal error ellipses at " (format!("{:.0}", 100.0 * ELLIPSE_CONFIDENCE)) " % confidence ("
            (format!("{scale:.3}")) " sigma) from " (r.model_name()) ", " b { "drawn " (k) " times their size" }
            "; at TD the semi-axes are " (format!("{:.2}", e.semi_major_m)) " m and " (format!("{:.2}", e.semi_minor_m))
            " m, the major axis at " (format!("{:.1}", crate::units::wrap_360(e.azimuth_major_rad.to_degrees()) % 180.0))
            " deg."
        },
        None => html! {
            "Equal scales on both axes, " (r.north.describe()) ". No error ellipses: the error model is not \
             available (see the error-ellipse section)."
        },
    };
    Ok(Plot { svg, caption })
}

/// Vertical section: TVD (down) against the section's departure along `vs_azimuth`, at
/// one scale on both axes (a 35 deg hole looks 35 deg).
pub fn section(r: &LogReport) -> Result<Plot> {
    let label = "Vertical section: TVD against vertical section";
    let pts: Vec<(f64, f64)> = r.points.iter().flatten().map(|p| (p.vsec_m, -p.tvd_m)).collect();
    let (_, _, tvd0, vs0) = start(r);
    const WIDTH_PX: f64 = 560.0;
    if pts.is_empty() {
        return unsolved((900, 560), label);
    }
    let (x0, x1) = min_max(pts.iter().map(|p| p.0).chain([vs0]));
    let (y0, y1) = min_max(pts.iter().map(|p| p.1).chain([-tvd0]));
    let (xr, yr, height_px) = equal_scales((x0, x1), (y0, y1), WIDTH_PX);
    let size = (
        WIDTH_PX as u32 + 2 * MARGIN_PX + Y_LABELS_PX,
        height_px as u32 + 2 * MARGIN_PX + X_LABELS_PX,
    );
    let svg = svg(size, label, |root| {
        let mut chart = chart(root, xr, yr)?;
        // TVD grows downwards: the axis holds -TVD and its labels show TVD.
        depth_mesh(&mut chart, "vertical section (m)", "TVD (m)", true)?;
        chart.draw_series(LineSeries::new(
            std::iter::once((vs0, -tvd0)).chain(pts.iter().copied()),
            PATH.stroke_width(2),
        ))?;
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 2, PATH.filled())))?;
        if let Some(&last) = pts.last() {
            chart.draw_series(std::iter::once(Circle::new(last, 5, FAIL.filled())))?;
        }
        Ok(())
    })?;
    Ok(Plot {
        svg,
        caption: html! {
            "Vertical section along azimuth " (format!("{:.2}", r.azimuth_deg(r.vs_azimuth_rad))) " deg ("
            (r.north.reference.name()) " north) against TVD, " b { "equal scales on both axes" } "; TD in red."
        },
    })
}

/// Inclination and azimuth against measured depth, one panel each; stations that fail a
/// QC check in red. Azimuths are unwrapped (no jump at north); vertical stations have none.
pub fn inclination_azimuth(r: &LogReport) -> Result<Plot> {
    let label = "Inclination and azimuth against measured depth";
    let size = (900, 700);
    let fails = |i: usize| {
        r.solutions
            .get(i)
            .is_some_and(|s| super::failed_checks(s).next().is_some())
    };
    let inc: Vec<(f64, f64, bool)> = r
        .solutions
        .iter()
        .enumerate()
        .filter_map(|(i, s)| Some((s.md_m, s.inclination_rad?.to_degrees(), fails(i))))
        .collect();
    let mut azi: Vec<(f64, f64, bool)> = Vec::new();
    for (i, s) in r.solutions.iter().enumerate() {
        if let Some(a) = s.azimuth_rad {
            let mut d = r.azimuth_deg(a);
            if let Some(&(_, prev, _)) = azi.last() {
                d += 360.0 * ((prev - d) / 360.0).round();
            }
            azi.push((s.md_m, d, fails(i)));
        }
    }
    if inc.is_empty() {
        return unsolved(size, label);
    }
    let (m0, m1) = min_max(inc.iter().map(|p| p.0));
    let depth = padded(m0, m1, 0.02, 10.0);
    let svg = svg(size, label, |root| {
        let panels = root.split_evenly((2, 1));
        let panel = |area: &Area, data: &[(f64, f64, bool)], y: &str, min_span: f64| -> DrawResult {
            if data.is_empty() {
                return message(area, "no azimuth: every station is vertical");
            }
            let (v0, v1) = min_max(data.iter().map(|p| p.1));
            let mut chart = chart(area, depth.clone(), padded(v0, v1, 0.08, min_span))?;
            mesh(&mut chart, "measured depth (m)", y)?;
            chart.draw_series(LineSeries::new(data.iter().map(|p| (p.0, p.1)), PATH.stroke_width(2)))?;
            chart.draw_series(
                data.iter()
                    .map(|p| Circle::new((p.0, p.1), 3, if p.2 { FAIL.filled() } else { PATH.filled() })),
            )?;
            Ok(())
        };
        panel(&panels[0], &inc, "inclination (deg)", 0.5)?;
        panel(&panels[1], &azi, "azimuth (deg)", 2.0)
    })?;
    Ok(Plot {
        svg,
        caption: html! {
            "Inclination (top) and azimuth (bottom, " (r.north.describe()) ") of every solved station against \
             measured depth; a station that fails a QC check is drawn red. Azimuths are unwrapped across north."
        },
    })
}

/// The gyro's earth-rate check against depth: each station's measured horizontal earth
/// rate against `Omega cos(phi)`, inside its tolerance band (`k` predicted sigmas of the
/// error model, per station); failures in red.
pub fn earth_rate(r: &LogReport) -> Result<Plot> {
    let label = "Gyro earth-rate check against measured depth";
    let size = (900, 480);
    let k = r.qc_sigmas;
    // (md, measured, expected, tolerance, passed), deg/h.
    let rows: Vec<(f64, f64, f64, f64, bool)> = checks(r)
        .iter()
        .filter_map(|s| {
            let er = rps_to_dph(s.earth_rate_rps?);
            let exp = rps_to_dph(s.earth_rate_expected_rps);
            let tol = rps_to_dph(earth_rate_tolerance_rps(
                k,
                s.sigma_earth_rate_rps?,
                s.earth_rate_expected_rps,
            ));
            Some((s.md_m, er, exp, tol, !s.qc.contains(&Flag::EarthRate)))
        })
        .collect();
    let what = match r.mode {
        super::Mode::Point => "every point station",
        super::Mode::Continuous => {
            "the run's point stations (the run itself integrates the gyro and has no such check)"
        }
    };
    if rows.is_empty() {
        let svg = svg(size, label, |a| message(a, "no station with an earth-rate check"))?;
        return Ok(Plot {
            svg,
            caption: html! { "No earth-rate check: no solved point station (" (what) ")." },
        });
    }
    let (m0, m1) = min_max(rows.iter().map(|p| p.0));
    let (v0, v1) = min_max(rows.iter().flat_map(|p| [p.1, p.2 - p.3, p.2 + p.3]));
    // Headroom above the band for the legend.
    let top = v1 + 0.45 * (v1 - v0).max(0.1);
    let (xr, yr) = (padded(m0, m1, 0.03, 20.0), padded(v0, top, 0.05, 0.1));
    let expected = rows[0].2;
    let svg = svg(size, label, |root| {
        let mut chart = chart(root, xr.clone(), yr)?;
        mesh(&mut chart, "measured depth (m)", "horizontal earth rate (deg/h)")?;
        if rows.len() > 1 {
            let band: Vec<(f64, f64)> = rows
                .iter()
                .map(|p| (p.0, p.2 + p.3))
                .chain(rows.iter().rev().map(|p| (p.0, p.2 - p.3)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(band, BAND.mix(0.18))))?
                .label(format!("tolerance: {k} sigma"))
                .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], BAND.mix(0.3).filled()));
        }
        chart.draw_series(
            rows.iter()
                .map(|p| PathElement::new(vec![(p.0, p.2 - p.3), (p.0, p.2 + p.3)], BAND.stroke_width(2))),
        )?;
        chart
            .draw_series(LineSeries::new(
                [(xr.start, expected), (xr.end, expected)],
                BLACK.stroke_width(1),
            ))?
            .label(format!("Omega cos(latitude) = {expected:.3} deg/h"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        chart
            .draw_series(
                rows.iter()
                    .map(|p| Circle::new((p.0, p.1), 4, if p.4 { PATH.filled() } else { FAIL.filled() })),
            )?
            .label("measured")
            .legend(|(x, y)| Circle::new((x + 10, y), 4, PATH.filled()));
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    })?;
    let failed = rows.iter().filter(|p| !p.4).count();
    Ok(Plot {
        svg,
        caption: html! {
            "The horizontal earth rate each station measured (wx1, wx2 with the bias and drift removed) against \
             Omega cos(latitude), " (what) "; the band is " (k) " predicted sigmas of the error model at each \
             station (green bars). " (failed) " of " (rows.len()) " outside, drawn red."
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipse_outline_has_its_axes() {
        // Major axis 3 m toward 30 deg, minor 1 m.
        let e = Ellipse {
            semi_major_m: 3.0,
            semi_minor_m: 1.0,
            azimuth_major_rad: 30f64.to_radians(),
        };
        let pts = ellipse_outline(10.0, 20.0, &e, 2.0);
        let r: Vec<f64> = pts.iter().map(|p| (p.0 - 10.0).hypot(p.1 - 20.0)).collect();
        let (lo, hi) = min_max(r.iter().copied());
        assert!((hi - 6.0).abs() < 1e-9 && (lo - 2.0).abs() < 0.01, "{lo} {hi}");
        // The first point is the end of the major axis: 30 deg clockwise from north.
        let (de, dn) = (pts[0].0 - 10.0, pts[0].1 - 20.0);
        assert!((de.atan2(dn).to_degrees() - 30.0).abs() < 1e-9);
    }
}
