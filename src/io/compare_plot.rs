//! `compare --plot`: the differences of a comparison against measured depth, three panels
//! (inclination, azimuth, position), each difference inside its tolerance band; stations
//! that fail are drawn red. SVG or PNG by the extension, the bundled font as in
//! [`crate::io::plot`], written by [`crate::io::plot::write_plot`].

use crate::core::qc::{Comparison, StationDiff};
use crate::io::plot::{area_error, font, linear_legend, linear_mesh, write_plot, Chart2d, Error, Figure, TITLE_PX};

type Result<T, E = Error> = std::result::Result<T, E>;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const SIZE: (u32, u32) = (1000, 1100);
const PASS: RGBColor = RGBColor(0, 110, 200);
const FAIL: RGBColor = RED;

/// Draws `c` to `path` (.svg or .png).
pub fn plot_comparison(path: &Path, a: &str, b: &str, c: &Comparison) -> Result<()> {
    crate::io::plot::check_extension(path)?;
    if c.stations.is_empty() {
        return Err(Error::Empty(format!(
            "{}: nothing to plot: no common depths",
            path.display()
        )));
    }
    let title = format!("B - A: {b} against {a} ({})", c.verdict.name());
    write_plot(path, SIZE, &ComparisonFigure { title, c })
}

/// The three panels under one title, for [`write_plot`].
struct ComparisonFigure<'a> {
    title: String,
    c: &'a Comparison,
}

impl Figure for ComparisonFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        draw(root, &self.title, self.c)
    }
}

/// A panel's axes: measured depth across, `-top..top` of `label` up.
fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    depth: std::ops::Range<f64>,
    top: f64,
    label: &str,
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(depth, -top..top)?;
    linear_mesh(&mut chart, "measured depth (m)", label, false)?;
    Ok(chart)
}

type Chart<'a, DB> = Chart2d<'a, DB>;

/// The legend of a panel's labelled series, top left.
fn legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    linear_legend(chart, SeriesLabelPosition::UpperLeft)
}

/// One panel's difference of a station (deg), its tolerance (None: no band there) and
/// whether it passed; None where the station has no such difference.
type Pick = fn(&StationDiff) -> Option<(f64, Option<f64>, bool)>;

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, c: &Comparison) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = area_error::<DB::ErrorType>;
    let root = root.titled(title, font(TITLE_PX)).map_err(err)?;
    let panels = root.split_evenly((3, 1));
    let first = c.stations.first().map_or(0.0, |s| s.md_m);
    let last = c.stations.last().map_or(1.0, |s| s.md_m);
    let pad = ((last - first) * 0.02).max(1.0);
    let depth = (first - pad)..(last + pad);
    let inclination: Pick = |s| {
        let tol = s.inclination_tol_rad.to_degrees();
        Some((s.d_inclination_rad.to_degrees(), Some(tol), s.inclination_ok()))
    };
    let azimuth: Pick = |s| {
        let tol = s.azimuth_tol_rad.map(f64::to_degrees);
        Some((s.d_azimuth_rad?.to_degrees(), tol, s.azimuth_ok()?))
    };
    angle_panel(
        &panels[0],
        c,
        depth.clone(),
        "inclination difference (deg)",
        inclination,
    )
    .map_err(err)?;
    angle_panel(&panels[1], c, depth.clone(), "azimuth difference (deg)", azimuth).map_err(err)?;
    position_panel(&panels[2], c, depth).map_err(err)?;
    Ok(())
}

/// An angle difference against depth: the tolerance band (a step at each station, halfway
/// to its neighbours) and the stations, red where they fail.
fn angle_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &Comparison,
    depth: std::ops::Range<f64>,
    label: &str,
    pick: Pick,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let pts: Vec<(f64, f64, Option<f64>, bool)> = c
        .stations
        .iter()
        .filter_map(|s| pick(s).map(|(d, t, ok)| (s.md_m, d, t, ok)))
        .collect();
    let banded: Vec<(f64, f64)> = pts.iter().filter_map(|p| p.2.map(|t| (p.0, t))).collect();
    let top = pts
        .iter()
        .map(|p| p.1.abs())
        .chain(banded.iter().map(|b| b.1))
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.25;
    let mut chart = chart(area, depth.clone(), top, label)?;
    // The band: up the stations' upper tolerances, back along the lower ones.
    let mid = |k: usize, side: isize| -> f64 {
        let here = banded[k].0;
        let other = k
            .checked_add_signed(side)
            .and_then(|j| banded.get(j))
            .map_or(here, |b| b.0);
        0.5 * (here + other)
    };
    let upper = (0..banded.len()).flat_map(|k| [(mid(k, -1), banded[k].1), (mid(k, 1), banded[k].1)]);
    let lower = (0..banded.len())
        .rev()
        .flat_map(|k| [(mid(k, 1), -banded[k].1), (mid(k, -1), -banded[k].1)]);
    let band: Vec<(f64, f64)> = upper.chain(lower).collect();
    if band.len() >= 3 {
        chart
            .draw_series(std::iter::once(Polygon::new(band, GREEN.mix(0.18))))?
            .label("tolerance")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], GREEN.mix(0.3).filled()));
    }
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(depth.start, 0.0), (depth.end, 0.0)],
        BLACK.mix(0.4),
    )))?;
    chart
        .draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), PASS.stroke_width(1)))?
        .label("B - A")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], PASS));
    chart.draw_series(
        pts.iter()
            .map(|p| Circle::new((p.0, p.1), 3, if p.3 { PASS.filled() } else { FAIL.filled() })),
    )?;
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label("fails")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, FAIL.filled()));
    legend(&mut chart)
}

/// A position difference to draw: its name, colour and value, m.
type Series = (&'static str, RGBColor, fn(&StationDiff) -> f64);

/// The position differences (north, east, TVD) against depth.
fn position_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &Comparison,
    depth: std::ops::Range<f64>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let series: [Series; 3] = [
        ("north", BLUE, |s| s.d_north_m),
        ("east", MAGENTA, |s| s.d_east_m),
        ("TVD", BLACK, |s| s.d_tvd_m),
    ];
    let top = c
        .stations
        .iter()
        .flat_map(|s| series.iter().map(move |(_, _, f)| f(s).abs()))
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.15;
    let mut chart = chart(area, depth, top, "position difference (m)")?;
    for (name, colour, f) in series {
        chart
            .draw_series(LineSeries::new(
                c.stations.iter().map(|s| (s.md_m, f(s))),
                colour.stroke_width(2),
            ))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    legend(&mut chart)
}
