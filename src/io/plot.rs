//! Plots drawn in pure Rust with the bundled DejaVu Sans (`assets/fonts/DejaVuSans.ttf`,
//! Bitstream Vera / DejaVu licence beside it), so a plot renders the same on a machine
//! without any fonts installed. Every plot is drawn once, as SVG (plotters); a `.png` is that
//! SVG rasterised by resvg with the bundled font alone ([`svg_to_png`]), so the two files
//! carry the same text, kerning and dashes. Drawn in memory and written through
//! [`crate::io::output::AtomicFile`].
//!
//! The conventions every plot shares live here: text sizes in SVG pixels ([`font`], at
//! least [`MIN_TEXT_PX`]), one tick-label rule ([`Ticks`]) and the units spelt out
//! ([`spelt_unit`]: `deg/h`, not `dph`).

use crate::core::allan::noise::{model_dev, Term};
use crate::io::output::AtomicFile;
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;
use std::sync::{Arc, OnceLock};

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file is named neither `*.svg` nor `*.png`.
    #[error("{0}: the plot must be a .svg or .png file")]
    Extension(String),
    /// Nothing the plot could show (`0` says what is missing, with the file when known).
    #[error("{0}")]
    Empty(String),
    /// The drawing backend failed (its message).
    #[error("{0}")]
    Backend(String),
    /// Drawing `path` failed for the reason in `source`.
    #[error("cannot draw {path}")]
    Draw {
        path: String,
        #[source]
        source: Box<Error>,
    },
    /// The drawn file could not be written or renamed into place.
    #[error(transparent)]
    Output(#[from] super::output::Error),
}

/// A plot's result.
pub type Result<T> = std::result::Result<T, Error>;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family name plots use for the bundled font.
pub const FAMILY: &str = "sans-serif";
/// The bundled font's own family name (what the rasteriser's font database answers
/// [`FAMILY`] with).
const FONT_NAME: &str = "DejaVu Sans";

/// The smallest text any plot draws, SVG pixels at the plot's size.
pub const MIN_TEXT_PX: f64 = 11.0;
/// Tick labels, legends and notes.
pub const SMALL_PX: f64 = 12.0;
/// Axis descriptions.
pub const AXIS_PX: f64 = 13.0;
/// A panel's caption.
pub const CAPTION_PX: f64 = 15.0;
/// A plot's title.
pub const TITLE_PX: f64 = 18.0;

/// plotters' SVG backend writes `font-size` as the style's size / 1.24.
const SVG_FONT_SCALE: f64 = 1.24;

/// The bundled font at `px` SVG pixels or a little over (never under [`MIN_TEXT_PX`]), as
/// plotters takes a font: a whole size, since its charts round a style's size down.
pub fn font(px: f64) -> (&'static str, u32) {
    (FAMILY, (px.max(MIN_TEXT_PX) * SVG_FONT_SCALE).ceil() as u32)
}

/// A point of an Allan plot: `(tau_s, dev, confidence bounds)`.
pub type PlotPoint = (f64, f64, Option<(f64, f64)>);

/// One noise term as `allan` reports it, for the plot's slope lines and their labels.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseLine {
    pub term: Term,
    /// The coefficient in the column's unit x s^k (the core's, what [`model_dev`] takes).
    pub value: f64,
    /// The value as `allan` reports it, in `unit`.
    pub reported: f64,
    /// The reported value's unit, spelt ([`spelt_unit`]).
    pub unit: String,
    /// Whether the record resolves the term; else the value is an upper bound, and the
    /// label says so (`B <= ...`).
    pub resolved: bool,
}

/// What an Allan plot shows, in the column's units.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanPlot {
    pub title: String,
    pub y_label: String,
    /// `(tau_s, dev, confidence bounds)`.
    pub points: Vec<PlotPoint>,
    /// The confidence intervals' two-sided level (0.683 for 68.3 %).
    pub confidence: f64,
    /// The fitted noise terms `allan` reports (an unresolved one is absent): each drawn as
    /// its slope line, labelled with its value, and their sum as the fitted model.
    pub noise_lines: Vec<NoiseLine>,
}

/// Refuses a plot file that is neither `.svg` nor `.png` (checked before any work).
pub fn check_extension(path: &Path) -> Result<()> {
    match extension(path).as_deref() {
        Some("svg") | Some("png") => Ok(()),
        _ => Err(Error::Extension(path.display().to_string())),
    }
}

fn extension(path: &Path) -> Option<String> {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase())
}

/// Registers the bundled font under [`FAMILY`] once (plotters lays out text with it; an SVG
/// names the family and the viewer draws it). Every plot of the crate calls this first.
pub(crate) fn register() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font is a compile-time constant that parses; a failure would only drop text.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

// ---------------------------------------------------------------------------------------
// Tick labels and units

/// How many labelled ticks an axis asks plotters for (its `x_labels` / `y_labels`);
/// [`Ticks::linear`] computes the same ticks to choose their decimals.
pub const TICKS: usize = 11;

/// The one tick-label rule of every plot.
///
/// - Linear axes: the fewest decimals that write every tick of the axis exactly (`300`,
///   not `300.0`; `0.25, 0.50, 0.75`), the same for all ticks of the axis; never `-0`.
/// - Logarithmic axes: decades as `10000 ... 10, 1, 0.1 ... 0.0001`, `10^n` beyond; the
///   ticks between decades (d x 10^n) with the decimals they need. Never `1.000e1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ticks {
    Linear { decimals: usize },
    Log,
}

impl Ticks {
    /// The labels of a linear axis over `range`: plotters' own ticks for [`TICKS`] labels.
    pub fn linear(range: &std::ops::Range<f64>) -> Ticks {
        let ticks = RangedCoordf64::from(range.clone()).key_points(TICKS);
        Ticks::Linear {
            decimals: decimals_for(&ticks),
        }
    }

    /// A tick's label.
    pub fn label(&self, v: f64) -> String {
        match *self {
            Ticks::Linear { decimals } => fixed_label(v, decimals),
            Ticks::Log => log_label(v),
        }
    }
}

/// The fewest decimals (at most 9) that write each of `ticks` to within a millionth of the
/// smallest spacing between them.
pub fn decimals_for(ticks: &[f64]) -> usize {
    let step = ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let tol = if step.is_finite() {
        step * 1e-6
    } else {
        ticks.first().map_or(1e-12, |t| (t.abs() * 1e-9).max(1e-12))
    };
    (0..=9usize)
        .find(|&d| {
            let p = 10f64.powi(d as i32);
            ticks.iter().all(|&t| ((t * p).round() / p - t).abs() <= tol)
        })
        .unwrap_or(9)
}

/// `v` with `decimals` decimals, never `-0` (a value that rounds to zero reads `0`).
pub fn fixed_label(v: f64, decimals: usize) -> String {
    let s = format!("{:.*}", decimals, v + 0.0);
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

/// A logarithmic axis's tick (see [`Ticks`]).
pub fn log_label(v: f64) -> String {
    if !(v > 0.0 && v.is_finite()) {
        return fixed_label(v, 0);
    }
    let e = v.log10();
    let n = e.round();
    if (e - n).abs() < 1e-9 {
        let n = n as i32;
        if (-4..=5).contains(&n) {
            fixed_label(10f64.powi(n), n.min(0).unsigned_abs() as usize)
        } else {
            format!("10^{n}")
        }
    } else {
        fixed_label(v, (-e.floor()).max(0.0) as usize)
    }
}

/// `v` to `digits` significant digits in plain decimal notation (no exponent), never `-0`:
/// the values written on a plot beside what they label.
pub fn significant(v: f64, digits: u32) -> String {
    if v == 0.0 || !v.is_finite() {
        return fixed_label(v, 0);
    }
    let magnitude = v.abs().log10().floor() as i32;
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    fixed_label(v, decimals)
}

/// A unit suffix of a column or a key (`dph`, `dprh`, `mps2`, `g_per_rhz`, `m`, ...)
/// spelt for an axis or a label (`deg/h`, `deg/sqrt(h)`, `m/s^2`, `g/sqrt(Hz)`, `m`); a
/// suffix it does not know is kept as it is.
pub fn spelt_unit(suffix: &str) -> String {
    let base = |b: &str| -> String {
        match b {
            "dph" => "deg/h",
            "dprh" => "deg/sqrt(h)",
            "rps" => "rad/s",
            "mps2" => "m/s^2",
            "mps" => "m/s",
            "c" | "degc" => "degC",
            other => other,
        }
        .to_string()
    };
    match suffix {
        "dph_rh" => "deg/h/sqrt(h)".into(),
        "dph_per_h" => "deg/h/h".into(),
        "dph_per_g" => "deg/h/g".into(),
        "g_per_rhz" => "g/sqrt(Hz)".into(),
        _ => match suffix.split_once('_') {
            None => base(suffix),
            Some((b, "s")) => format!("{} s", base(b)),
            Some((b, "rs")) => format!("{} sqrt(s)", base(b)),
            Some((b, "per_rs")) => format!("{}/sqrt(s)", base(b)),
            Some((b, "per_s")) => format!("{}/s", base(b)),
            Some(_) => suffix.to_string(),
        },
    }
}

// ---------------------------------------------------------------------------------------
// Writing: one SVG, rasterised for a PNG

/// A picture drawn on an SVG: [`write_plot`] puts it in an SVG or (rasterised) a PNG.
pub trait Figure {
    /// Draws on `root`, which [`write_plot`] has filled white and presents afterwards.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// A plotters drawing error as an [`Error::Backend`].
pub fn area_error<E: std::error::Error + Send + Sync + 'static>(e: DrawingAreaErrorKind<E>) -> Error {
    Error::Backend(e.to_string())
}

/// `figure` drawn as an SVG document of `size` pixels, with the bundled font's metrics.
pub fn svg_string(size: (u32, u32), figure: &impl Figure) -> Result<String> {
    register();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(area_error)?;
        figure.draw(&root)?;
        root.present().map_err(area_error)?;
    }
    Ok(svg)
}

/// The rasteriser's font database: the bundled DejaVu Sans alone, answering for the generic
/// families (no system font is looked up), built once.
fn font_database() -> Arc<resvg::usvg::fontdb::Database> {
    static DB: OnceLock<Arc<resvg::usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = resvg::usvg::fontdb::Database::new();
        db.load_font_data(FONT.to_vec());
        db.set_sans_serif_family(FONT_NAME);
        db.set_serif_family(FONT_NAME);
        db.set_monospace_family(FONT_NAME);
        Arc::new(db)
    })
    .clone()
}

/// `svg` (a plot's SVG document) rasterised at its own size on white, as PNG bytes: resvg
/// with the bundled font only, so the PNG shows the SVG's text and strokes.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>> {
    let options = resvg::usvg::Options {
        fontdb: font_database(),
        font_family: FONT_NAME.to_string(),
        ..Default::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &options).map_err(|e| Error::Backend(format!("SVG: {e}")))?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| Error::Backend("an empty picture".into()))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(&tree, resvg::tiny_skia::Transform::identity(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| Error::Backend(format!("PNG: {e}")))
}

/// Draws `figure` to `path` (`size` pixels): SVG, or for `.png` that SVG rasterised
/// ([`svg_to_png`]). Drawn in memory and written through [`AtomicFile`]: nothing is left
/// behind on failure.
pub fn write_plot(path: &Path, size: (u32, u32), figure: &impl Figure) -> Result<()> {
    check_extension(path)?;
    let draw_error = |e| Error::Draw {
        path: path.display().to_string(),
        source: Box::new(e),
    };
    let svg = svg_string(size, figure).map_err(draw_error)?;
    let bytes = if extension(path).as_deref() == Some("svg") {
        svg.into_bytes()
    } else {
        svg_to_png(&svg).map_err(draw_error)?
    };
    let mut f = AtomicFile::create(path)?;
    f.write_all(&bytes).map_err(|e| {
        Error::from(super::output::Error::Io {
            what: "cannot write",
            path: path.display().to_string(),
            source: e,
        })
    })?;
    Ok(f.commit()?)
}

/// A legend entry's swatch: a line `width` px long at the entry's anchor.
fn line_swatch(colour: RGBColor, width: u32) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(width))
}

// ---------------------------------------------------------------------------------------
// The Allan plot

/// Draws `plot` to `path` (.svg or .png, 900 x 600).
pub fn plot_allan(path: &Path, plot: &AllanPlot) -> Result<()> {
    write_plot(path, (900, 600), plot)
}

impl Figure for AllanPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        draw_allan(root, self)
    }
}

/// The data's colour, and the slope lines' (one each, in the order of [`Term::ALL`]).
const DATA: RGBColor = RGBColor(0, 70, 160);
const TERM_COLOURS: [RGBColor; 5] = [
    RGBColor(150, 0, 150),
    RGBColor(210, 60, 0),
    RGBColor(0, 130, 60),
    RGBColor(190, 0, 40),
    RGBColor(120, 80, 0),
];

/// A term's letter in IEEE 952 (Q, N, B, K, R).
fn symbol(t: Term) -> &'static str {
    match t {
        Term::Quantization => "Q",
        Term::AngleRandomWalk => "N",
        Term::BiasInstability => "B",
        Term::RateRandomWalk => "K",
        Term::RateRamp => "R",
    }
}

/// Significant digits of the values written on the plot.
const VALUE_DIGITS: u32 = 4;

fn draw_allan<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plot: &AllanPlot) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = area_error::<DB::ErrorType>;
    let pts: Vec<&PlotPoint> = plot
        .points
        .iter()
        .filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.1.is_finite())
        .collect();
    if pts.is_empty() {
        return Err(Error::Empty("nothing to plot: no positive deviation".into()));
    }
    // A lower bound at or under zero cannot be drawn on a log axis: the band and the bar
    // stop at a thousandth of the deviation.
    let low = |p: &PlotPoint| p.2.map(|c| c.0.max(p.1 * 1e-3));
    let lo = pts.iter().map(|p| low(p).unwrap_or(p.1)).fold(f64::INFINITY, f64::min);
    let hi = pts
        .iter()
        .map(|p| p.2.map_or(p.1, |c| c.1.max(p.1)))
        .fold(0.0, f64::max);
    let (t0, t1) = (pts[0].0, pts[pts.len() - 1].0);
    let (x0, x1) = (t0 / 1.5, t1 * 1.5);
    let (y0, y1) = (lo / 2.0, hi * 2.0);
    // The chart above, a strip for the note below.
    let (w, h) = root.dim_in_pixel();
    let (upper, lower) = root.split_vertically(h.saturating_sub(22));
    let mut chart = ChartBuilder::on(&upper)
        .caption(&plot.title, font(TITLE_PX))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_labels(TICKS)
        .y_labels(TICKS)
        .x_desc("tau (s)")
        .y_desc(&plot.y_label)
        .label_style(font(SMALL_PX))
        .axis_desc_style(font(AXIS_PX))
        .x_label_formatter(&|v| log_label(*v))
        .y_label_formatter(&|v| log_label(*v))
        .draw()
        .map_err(err)?;

    // The confidence band: the polygon through the upper bounds and back along the lower;
    // each interval also as an error bar.
    let band: Vec<(f64, f64)> = pts
        .iter()
        .filter_map(|p| p.2.map(|c| (p.0, c.1)))
        .chain(pts.iter().rev().filter_map(|p| low(p).map(|l| (p.0, l))))
        .collect();
    let level = format!("{} % confidence interval", significant(100.0 * plot.confidence, 3));
    let band_colour = DATA.mix(0.15);
    if band.len() >= 3 {
        chart
            .draw_series(std::iter::once(Polygon::new(band, band_colour)))
            .map_err(err)?;
    }
    let bars: Vec<(f64, f64, f64, f64)> = pts.iter().filter_map(|p| Some((p.0, low(p)?, p.1, p.2?.1))).collect();
    if !bars.is_empty() {
        chart
            .draw_series(
                bars.iter()
                    .map(|&(t, l, d, h)| ErrorBar::new_vertical(t, l, d, h, DATA.stroke_width(1), 8)),
            )
            .map_err(err)?
            .label(level)
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Rectangle::new([(0, -6), (20, 6)], band_colour.filled())
                    + PathElement::new(vec![(10, -6), (10, 6)], DATA.stroke_width(1))
                    + PathElement::new(vec![(6, -6), (14, -6)], DATA.stroke_width(1))
                    + PathElement::new(vec![(6, 6), (14, 6)], DATA.stroke_width(1))
            });
    }
    chart
        .draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), DATA.stroke_width(2)))
        .map_err(err)?
        .label("deviation")
        .legend(|(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (20, 0)], DATA.stroke_width(2))
                + Circle::new((10, 0), 3, DATA.filled())
        });
    chart
        .draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 3, DATA.filled())))
        .map_err(err)?;

    // The model and its terms, over the data: the sum thin and solid, each term dashed in
    // its own colour and labelled with its value where its line is in the plot.
    let taus: Vec<f64> = (0..=200).map(|i| x0 * (x1 / x0).powf(f64::from(i) / 200.0)).collect();
    let inside = |p: &(f64, f64)| p.1 >= y0 && p.1 <= y1;
    let terms: Vec<(Term, f64)> = plot.noise_lines.iter().map(|l| (l.term, l.value)).collect();
    if !terms.is_empty() {
        let sum: Vec<(f64, f64)> = taus.iter().map(|&t| (t, model_dev(&terms, t))).filter(inside).collect();
        chart
            .draw_series(LineSeries::new(sum, BLACK.stroke_width(1)))
            .map_err(err)?
            .label("fitted model (sum of the terms)")
            .legend(line_swatch(BLACK, 1));
    }
    let mut tags = Vec::new();
    for line in &plot.noise_lines {
        let c = TERM_COLOURS[Term::ALL.iter().position(|t| *t == line.term).unwrap_or(0)];
        let pts: Vec<(f64, f64)> = taus
            .iter()
            .map(|&t| (t, model_dev(&[(line.term, line.value)], t)))
            .filter(inside)
            .collect();
        let text = format!(
            "{} {} {} {}{}",
            symbol(line.term),
            if line.resolved { "=" } else { "<=" },
            significant(line.reported, VALUE_DIGITS),
            line.unit,
            if line.resolved { "" } else { " (upper bound)" }
        );
        chart
            .draw_series(DashedLineSeries::new(pts.clone(), 8, 5, c.stroke_width(2)))
            .map_err(err)?
            .label(format!("{}: {text}", line.term.name()))
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (6, 0)], c.stroke_width(2))
                    + PathElement::new(vec![(9, 0), (15, 0)], c.stroke_width(2))
                    + PathElement::new(vec![(18, 0), (20, 0)], c.stroke_width(2))
            });
        if let Some(at) = tag_point(line.term, &pts) {
            tags.push((at, symbol(line.term), c, line.term.power() > 0));
        }
    }
    // Each line's letter beside it, where the line is in the plot.
    for ((t, d), sym, c, rising) in tags {
        let (px, py) = chart.backend_coord(&(t, d));
        let style = TextStyle::from(font(AXIS_PX)).color(&c);
        // Above a falling or flat line, below and right of a rising one (the data is above it).
        let at = if rising { (px + 8, py) } else { (px + 4, py - 18) };
        upper.draw(&Text::new(sym.to_string(), at, style)).map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(font(SMALL_PX))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    if !plot.noise_lines.is_empty() {
        let note = format!(
            "IEEE 952 terms fitted to the overlapping Allan deviation, values to {VALUE_DIGITS} significant digits (allan --format json: full precision)"
        );
        let style = TextStyle::from(font(SMALL_PX)).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Right,
            plotters::style::text_anchor::VPos::Center,
        ));
        lower.draw(&Text::new(note, (w as i32 - 15, 10), style)).map_err(err)?;
    }
    Ok(())
}

/// Where a term's letter goes on its visible line `pts`: a falling line (Q, N) near its
/// left end, the flat one (B) near its right end, a rising one (K, R) near its right end.
fn tag_point(term: Term, pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    if pts.is_empty() {
        return None;
    }
    let k = match term.power() {
        p if p < 0 => pts.len() / 8,
        0 => pts.len() - 1 - pts.len() / 8,
        _ => pts.len() - 1 - pts.len() / 5,
    };
    pts.get(k).copied()
}

// ---------------------------------------------------------------------------------------
// Linear charts: the trajectory's panels, the budget's and the comparison's

/// A chart of two linear axes.
pub type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The margin around a linear chart, and its label areas (x below, y left), px.
const MARGIN_PX: u32 = 15;
const X_LABEL_PX: u32 = 45;
const Y_LABEL_PX: u32 = 80;

/// A chart on `area` over `axes` (x, y), in the plots' style (a caption, when there is
/// one, is the area's own: [`DrawingArea::titled`]).
fn chart_on<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    axes: (std::ops::Range<f64>, std::ops::Range<f64>),
) -> Result<Chart2d<'a, DB>>
where
    DB::ErrorType: 'static,
{
    ChartBuilder::on(area)
        .margin(MARGIN_PX)
        .x_label_area_size(X_LABEL_PX)
        .y_label_area_size(Y_LABEL_PX)
        .build_cartesian_2d(axes.0, axes.1)
        .map_err(area_error)
}

/// The plotting area [`chart_on`] leaves inside an area of `dim` pixels.
fn plotting_px(dim: (u32, u32)) -> (f64, f64) {
    (
        f64::from(dim.0.saturating_sub(2 * MARGIN_PX + Y_LABEL_PX).max(1)),
        f64::from(dim.1.saturating_sub(2 * MARGIN_PX + X_LABEL_PX).max(1)),
    )
}

/// The grid, the axes' descriptions `x` and `y` and their tick labels ([`Ticks::linear`]);
/// `flip_y`: the chart's y is a depth drawn negated (-TVD), labelled as the depth.
pub fn linear_mesh<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    x: &str,
    y: &str,
    flip_y: bool,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    linear_mesh_sized(chart, (x, y), flip_y, (SMALL_PX, AXIS_PX))
}

/// [`linear_mesh`] with its tick labels and axis descriptions at `(tick_px, axis_px)` SVG
/// pixels (the survey report draws larger text, for print).
pub fn linear_mesh_sized<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    (x, y): (&str, &str),
    flip_y: bool,
    (tick_px, axis_px): (f64, f64),
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let xt = Ticks::linear(&chart.x_range());
    let yt = Ticks::linear(&chart.y_range());
    let sign = if flip_y { -1.0 } else { 1.0 };
    let x_label = move |v: &f64| xt.label(*v);
    let y_label = move |v: &f64| yt.label(sign * *v);
    chart
        .configure_mesh()
        .x_labels(TICKS)
        .y_labels(TICKS)
        .x_desc(x)
        .y_desc(y)
        .label_style(font(tick_px))
        .axis_desc_style(font(axis_px))
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .draw()
}

/// The legend of a chart's labelled series at `position`.
pub fn linear_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart2d<'a, DB>,
    position: SeriesLabelPosition,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font(font(SMALL_PX))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
}

/// A horizontal error ellipse and the TVD sigma at a station.
///
/// # Units
/// Lengths in the plot's unit; `azimuth_major_rad` clockwise from north, radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotEllipse {
    pub semi_major: f64,
    pub semi_minor: f64,
    pub azimuth_major_rad: f64,
    pub sigma_tvd: f64,
}

/// One station of a trajectory plot, in the plot's length unit (TVD positive down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotStation {
    pub md: f64,
    pub north: f64,
    pub east: f64,
    pub tvd: f64,
    pub vsec: f64,
    pub ellipse: Option<PlotEllipse>,
}

/// What `trajectory --plot` draws: the plan view (north against east) and the vertical
/// section (TVD against the section), side by side, each at one scale on both axes.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryPlot {
    /// The well's name (else the stations file as the user named it).
    pub title: String,
    /// The line under the title (the file, the method, the north reference).
    pub subtitle: String,
    /// The length unit's symbol (`m`, `ft`) for the axis labels.
    pub unit: String,
    /// The north the north/east offsets refer to: `true` or `grid` (the north arrow's label).
    pub north: String,
    /// # Units
    /// Degrees clockwise from north.
    pub vs_azimuth_deg: f64,
    /// Whether `stations[0]` is the tie-in point (`--tie-in`), labelled as such.
    pub tie_in: bool,
    pub stations: Vec<PlotStation>,
}

/// Draws `plot` to `path` (.svg or .png, 1400 x 720).
pub fn plot_trajectory(path: &Path, plot: &TrajectoryPlot) -> Result<()> {
    if plot.stations.is_empty() {
        return Err(Error::Empty(format!(
            "{}: nothing to plot: no stations",
            path.display()
        )));
    }
    write_plot(path, (1400, 720), plot)
}

/// The most ellipses (and TVD bars) one plot draws (evenly spread, the last station's
/// always among them): more would hide the path.
const MAX_ELLIPSES: usize = 40;

/// The least distance between two MD labels, px.
const LABEL_SPACING_PX: f64 = 40.0;

/// `lo..hi` of `values` (finite ones), widened to at least `span` around its middle and
/// padded by 5 %.
fn range_with_span(values: impl Iterator<Item = f64>, span: f64) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (0.0, 0.0) };
    let mid = 0.5 * (lo + hi);
    let half = 0.5 * (hi - lo).max(span).max(1e-9) * 1.05;
    (mid - half)..(mid + half)
}

/// The span of `values` (finite ones).
fn span(values: impl Iterator<Item = f64>) -> f64 {
    let r = range_with_span(values, 0.0);
    (r.end - r.start) / 1.05
}

/// `x` and `y` widened about their middles so that one unit is as many pixels across as
/// up on a plotting area of `px` (width, height): an equal-scale chart.
pub fn equal_scale(
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    px: (f64, f64),
) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let per_px = ((x.end - x.start) / px.0).max((y.end - y.start) / px.1);
    let about = |r: &std::ops::Range<f64>, n: f64| {
        let mid = 0.5 * (r.start + r.end);
        (mid - 0.5 * per_px * n)..(mid + 0.5 * per_px * n)
    };
    (about(&x, px.0), about(&y, px.1))
}

/// The round factor (1, 2, 5, 10, 20, ...) that draws an error of `largest` at about 4 % of
/// a plot `side` long; 1 where it is that large already.
fn magnification(largest: f64, side: f64) -> f64 {
    round_factor(0.04 * side / largest)
}

/// The largest of 1, 2, 5 x 10^n not above `x` (1 for `x <= 1` or not finite): the round
/// exaggeration every plot states ("drawn x5").
pub fn round_factor(x: f64) -> f64 {
    if !x.is_finite() || x <= 1.0 {
        return 1.0;
    }
    let decade = 10f64.powf(x.log10().floor());
    let step = [5.0, 2.0, 1.0].into_iter().find(|m| m * decade <= x).unwrap_or(1.0);
    step * decade
}

/// The outline of an ellipse centred at `(east, north)`, axes times `factor`, as
/// `(east, north)` points.
fn ellipse_outline(east: f64, north: f64, e: &PlotEllipse, factor: f64) -> Vec<(f64, f64)> {
    let (sa, ca) = e.azimuth_major_rad.sin_cos();
    // Major axis along (east, north) = (sin A, cos A); minor axis at right angles.
    (0..=48)
        .map(|k| {
            let t = std::f64::consts::TAU * f64::from(k) / 48.0;
            let (a, b) = (factor * e.semi_major * t.cos(), factor * e.semi_minor * t.sin());
            (east + a * sa + b * ca, north + a * ca - b * sa)
        })
        .collect()
}

/// The stations to label, from their pixel positions `px`: the first, then each one at
/// least `spacing` px from the last labelled, and the last (TD) always, the labels too
/// close before it given up for it (never the first).
pub fn labelled(px: &[(i32, i32)], spacing: f64) -> Vec<usize> {
    let far = |a: (i32, i32), b: (i32, i32)| f64::from(a.0 - b.0).hypot(f64::from(a.1 - b.1)) >= spacing;
    let Some(last) = px.len().checked_sub(1) else {
        return Vec::new();
    };
    let mut keep = vec![0];
    for (i, &p) in px.iter().enumerate().skip(1) {
        if far(p, px[keep[keep.len() - 1]]) {
            keep.push(i);
        }
    }
    if keep[keep.len() - 1] != last {
        while keep.len() > 1 && !far(px[keep[keep.len() - 1]], px[last]) {
            keep.pop();
        }
        keep.push(last);
    }
    keep
}

/// The stations that carry an ellipse, at most [`MAX_ELLIPSES`] evenly spread with the
/// last among them.
fn with_ellipses(st: &[PlotStation]) -> Vec<&PlotStation> {
    let all: Vec<&PlotStation> = st.iter().filter(|s| s.ellipse.is_some()).collect();
    let every = all.len().div_ceil(MAX_ELLIPSES).max(1);
    let last = all.len().saturating_sub(1);
    all.iter()
        .enumerate()
        .filter(|(i, _)| (last - i) % every == 0)
        .map(|(_, s)| *s)
        .collect()
}

/// The colour of the labelled stations' dots and of their labels.
const LABEL_COLOUR: RGBColor = RGBColor(40, 40, 40);

/// Labels `text[k]` beside pixel `px[k]` of a path, on the side of the path's normal
/// that points right (left-anchored) or, where that is straight up or down, below;
/// `clear_px(k)` more pixels away where something is drawn around the station (its ellipse).
fn draw_labels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    px: &[(i32, i32)],
    which: &[usize],
    text: &dyn Fn(usize) -> String,
    clear_px: &dyn Fn(usize) -> f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let colour = LABEL_COLOUR;
    for &k in which {
        let (a, b) = (px[k.saturating_sub(1)], px[(k + 1).min(px.len() - 1)]);
        let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
        let len = dx.hypot(dy);
        // The normal to the path on screen, turned to the right; a point with no
        // direction (a vertical hole in plan) is labelled to its right.
        let (mut nx, mut ny) = if len > 0.0 { (-dy / len, dx / len) } else { (1.0, 0.0) };
        if nx < 0.0 || (nx == 0.0 && ny < 0.0) {
            (nx, ny) = (-nx, -ny);
        }
        let off = 9.0 + clear_px(k);
        let at = (px[k].0 + (off * nx).round() as i32, px[k].1 + (off * ny).round() as i32);
        let h = if nx > 0.3 { HPos::Left } else { HPos::Center };
        let v = if nx > 0.3 { VPos::Center } else { VPos::Top };
        let style = TextStyle::from(font(SMALL_PX)).color(&colour).pos(Pos::new(h, v));
        area.draw(&Text::new(text(k), at, style)).map_err(area_error)?;
    }
    Ok(())
}

/// The north arrow in the top right corner of `area` (a chart's plotting area), labelled
/// `N (true)` or `N (grid)`.
fn north_arrow<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, north: &str) -> Result<()>
where
    DB::ErrorType: 'static,
{
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (w, _) = area.dim_in_pixel();
    let x = w as i32 - 45;
    let (top, bottom) = (30, 80);
    area.draw(&Rectangle::new(
        [(x - 38, 6), (x + 38, bottom + 8)],
        WHITE.mix(0.9).filled(),
    ))
    .map_err(area_error)?;
    area.draw(&Rectangle::new(
        [(x - 38, 6), (x + 38, bottom + 8)],
        BLACK.stroke_width(1),
    ))
    .map_err(area_error)?;
    area.draw(&PathElement::new(
        vec![(x, bottom), (x, top + 4)],
        BLACK.stroke_width(2),
    ))
    .map_err(area_error)?;
    area.draw(&Polygon::new(
        vec![(x, top), (x - 7, top + 14), (x + 7, top + 14)],
        BLACK.filled(),
    ))
    .map_err(area_error)?;
    let style = TextStyle::from(font(AXIS_PX)).pos(Pos::new(HPos::Center, VPos::Top));
    area.draw(&Text::new(format!("N ({north})"), (x, 10), style))
        .map_err(area_error)
}

/// A small hollow circle for the stations the legend names (first, TD).
fn ring<C: Color>(at: (f64, f64), r: i32, colour: &C) -> Circle<(f64, f64), i32> {
    Circle::new(at, r, colour.stroke_width(2))
}

impl Figure for TrajectoryPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, font(TITLE_PX)).map_err(area_error)?;
        let root = root.titled(&self.subtitle, font(SMALL_PX)).map_err(area_error)?;
        let panels = root.split_evenly((1, 2));
        let u = &self.unit;
        let st = &self.stations;
        let path_colour = RGBColor(0, 90, 180);
        let ellipse_colour = RGBColor(200, 30, 30);
        let md_decimals = decimals_for(&st.iter().map(|s| s.md).collect::<Vec<_>>()).min(2);
        let md_text = |k: usize| {
            let md = fixed_label(st[k].md, md_decimals);
            if k == 0 && self.tie_in {
                format!("tie-in {md}")
            } else {
                md
            }
        };

        // Plan view: east across, north up, one scale. Ellipses too small to see beside the
        // path are drawn magnified by a round factor, which the legend states.
        let path_side = span(st.iter().map(|s| s.east)).max(span(st.iter().map(|s| s.north)));
        let largest = st
            .iter()
            .filter_map(|s| s.ellipse.map(|e| e.semi_major))
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max);
        let factor = magnification(largest, path_side);
        let reach = |s: &PlotStation| s.ellipse.map_or(0.0, |e| factor * e.semi_major);
        let east = st.iter().flat_map(|s| [s.east - reach(s), s.east + reach(s)]);
        let north = st.iter().flat_map(|s| [s.north - reach(s), s.north + reach(s)]);
        // At least 10 units across, so a vertical hole's plan is a point in a square.
        let side = span(east.clone()).max(span(north.clone())).max(10.0);
        let times = if factor > 1.0 {
            format!(", drawn x{factor}")
        } else {
            String::new()
        };
        let area = panels[0]
            .titled("plan view (equal scale)", font(CAPTION_PX))
            .map_err(area_error)?;
        let axes = equal_scale(
            range_with_span(east, side),
            range_with_span(north, side),
            plotting_px(area.dim_in_pixel()),
        );
        let mut plan = chart_on(&area, axes)?;
        linear_mesh(&mut plan, &format!("east ({u})"), &format!("north ({u})"), false).map_err(area_error)?;
        plan.draw_series(LineSeries::new(
            st.iter().map(|s| (s.east, s.north)),
            path_colour.stroke_width(2),
        ))
        .map_err(area_error)?
        .label("well path")
        .legend(line_swatch(path_colour, 2));
        // The labelled stations' dots over the path, under the ellipses.
        let px: Vec<(i32, i32)> = st.iter().map(|s| plan.backend_coord(&(s.east, s.north))).collect();
        let plan_labels = labelled(&px, LABEL_SPACING_PX);
        plan.draw_series(
            plan_labels
                .iter()
                .map(|&k| Circle::new((st[k].east, st[k].north), 2, LABEL_COLOUR.filled())),
        )
        .map_err(area_error)?
        .label(format!("station, labelled with its MD ({u})"))
        .legend(move |(x, y)| Circle::new((x + 10, y), 2, LABEL_COLOUR.filled()));
        // The ends as rings under the ellipses, which are drawn over them.
        let first = st[0];
        let first_label = if self.tie_in { "tie-in point" } else { "first station" };
        let green = RGBColor(0, 150, 0);
        plan.draw_series(std::iter::once(ring((first.east, first.north), 6, &green)))
            .map_err(area_error)?
            .label(first_label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, green.stroke_width(2)));
        let td = st[st.len() - 1];
        plan.draw_series(std::iter::once(ring((td.east, td.north), 8, &BLACK)))
            .map_err(area_error)?
            .label("TD (last station)")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(2)));
        let shown = with_ellipses(st);
        if !shown.is_empty() {
            let outlines = shown
                .iter()
                .filter_map(|s| s.ellipse.map(|e| ellipse_outline(s.east, s.north, &e, factor)))
                .map(|pts| PathElement::new(pts, ellipse_colour.stroke_width(2)));
            plan.draw_series(outlines)
                .map_err(area_error)?
                .label(format!("error ellipse (1 sigma{times})"))
                .legend(move |(x, y)| {
                    let outline = (0..=24).map(|k| {
                        let t = std::f64::consts::TAU * f64::from(k) / 24.0;
                        (
                            x + 10 + (10.0 * t.cos()).round() as i32,
                            y + (5.0 * t.sin()).round() as i32,
                        )
                    });
                    PathElement::new(outline.collect::<Vec<_>>(), ellipse_colour.stroke_width(2))
                });
        }
        let plan_area = plan.plotting_area().strip_coord_spec();
        let (x0, y0) = {
            let (xr, yr) = plan.plotting_area().get_pixel_range();
            (xr.start, yr.start)
        };
        let local: Vec<(i32, i32)> = px.iter().map(|p| (p.0 - x0, p.1 - y0)).collect();
        let (xr, _) = plan.plotting_area().get_pixel_range();
        let px_per_unit = f64::from(xr.end - xr.start) / (plan.x_range().end - plan.x_range().start);
        let ellipse_px = |k: usize| {
            let drawn = st[k].ellipse.is_some() && shown.iter().any(|s| std::ptr::eq(*s, &st[k]));
            if drawn {
                reach(&st[k]) * px_per_unit
            } else {
                0.0
            }
        };
        draw_labels(&plan_area, &local, &plan_labels, &md_text, &ellipse_px)?;
        north_arrow(&plan_area, &self.north)?;
        linear_legend(&mut plan, SeriesLabelPosition::UpperLeft).map_err(area_error)?;

        // Vertical section: the section across, TVD down (drawn as -TVD, labelled as TVD),
        // one scale on both axes.
        // Its TVD bars magnified by their own round factor (the section is usually the
        // longer picture), which its legend states.
        let section_side = span(st.iter().map(|s| s.vsec)).max(span(st.iter().map(|s| s.tvd)));
        let largest_tvd = st
            .iter()
            .filter_map(|s| s.ellipse.map(|e| e.sigma_tvd))
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max);
        let factor = magnification(largest_tvd, section_side);
        let times = if factor > 1.0 {
            format!(", drawn x{factor}")
        } else {
            String::new()
        };
        let sigma_tvd = |s: &PlotStation| s.ellipse.map_or(0.0, |e| factor * e.sigma_tvd);
        let vs = st.iter().map(|s| s.vsec);
        let depth = st.iter().flat_map(|s| [-s.tvd - sigma_tvd(s), -s.tvd + sigma_tvd(s)]);
        let side = span(vs.clone()).max(span(depth.clone())).max(10.0);
        let area = panels[1]
            .titled("vertical section (equal scale)", font(CAPTION_PX))
            .map_err(area_error)?;
        let axes = equal_scale(
            range_with_span(vs, side),
            range_with_span(depth, side),
            plotting_px(area.dim_in_pixel()),
        );
        let mut section = chart_on(&area, axes)?;
        let x = format!("vertical section on {:.1} deg ({u})", self.vs_azimuth_deg);
        linear_mesh(&mut section, &x, &format!("TVD ({u})"), true).map_err(area_error)?;
        section
            .draw_series(LineSeries::new(
                st.iter().map(|s| (s.vsec, -s.tvd)),
                path_colour.stroke_width(2),
            ))
            .map_err(area_error)?;
        let px: Vec<(i32, i32)> = st.iter().map(|s| section.backend_coord(&(s.vsec, -s.tvd))).collect();
        let section_labels = labelled(&px, LABEL_SPACING_PX);
        section
            .draw_series(
                section_labels
                    .iter()
                    .map(|&k| Circle::new((st[k].vsec, -st[k].tvd), 2, LABEL_COLOUR.filled())),
            )
            .map_err(area_error)?;
        if !shown.is_empty() {
            let bars = shown.iter().map(|s| {
                let d = sigma_tvd(s);
                ErrorBar::new_vertical(
                    s.vsec,
                    -s.tvd - d,
                    -s.tvd,
                    -s.tvd + d,
                    ellipse_colour.stroke_width(2),
                    6,
                )
            });
            section
                .draw_series(bars)
                .map_err(area_error)?
                .label(format!("TVD +/- 1 sigma{times}"))
                .legend(move |(x, y)| {
                    EmptyElement::at((x + 10, y))
                        + PathElement::new(vec![(0, -6), (0, 6)], ellipse_colour.stroke_width(2))
                        + PathElement::new(vec![(-5, -6), (5, -6)], ellipse_colour.stroke_width(2))
                        + PathElement::new(vec![(-5, 6), (5, 6)], ellipse_colour.stroke_width(2))
                });
            linear_legend(&mut section, SeriesLabelPosition::UpperRight).map_err(area_error)?;
        }
        let (x0, y0) = {
            let (xr, yr) = section.plotting_area().get_pixel_range();
            (xr.start, yr.start)
        };
        let local: Vec<(i32, i32)> = px.iter().map(|p| (p.0 - x0, p.1 - y0)).collect();
        let section_area = section.plotting_area().strip_coord_spec();
        draw_labels(&section_area, &local, &section_labels, &md_text, &|_| 3.0)?;
        Ok(())
    }
}

/// Curves against measured depth (`budget --plot`): one panel, depth across.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthPlot {
    pub title: String,
    /// The line under the title (the well, the latitude), when there is one.
    pub subtitle: Option<String>,
    pub depth_label: String,
    pub y_label: String,
    /// `(name, [(md, value)])`; points that are not finite are left out.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
}

/// Draws `plot` to `path` (.svg or .png, 1000 x 600).
pub fn plot_against_depth(path: &Path, plot: &DepthPlot) -> Result<()> {
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    if plot.series.iter().all(|(_, pts)| !pts.iter().any(|p| finite(&p))) {
        return Err(Error::Empty(format!(
            "{}: nothing to plot: no finite value",
            path.display()
        )));
    }
    write_plot(path, (1000, 600), plot)
}

impl Figure for DepthPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let pts = || {
            self.series
                .iter()
                .flat_map(|(_, p)| p.iter())
                .filter(|p| p.0.is_finite() && p.1.is_finite())
        };
        let depth = range_with_span(pts().map(|p| p.0), 1.0);
        let top = pts().map(|p| p.1).fold(0.0, f64::max).max(1e-9) * 1.1;
        let bottom = pts().map(|p| p.1).fold(0.0, f64::min) * 1.1;
        let mut area = root.titled(&self.title, font(TITLE_PX)).map_err(area_error)?;
        if let Some(sub) = &self.subtitle {
            area = area.titled(sub, font(SMALL_PX)).map_err(area_error)?;
        }
        let mut chart = chart_on(&area, (depth, bottom..top))?;
        linear_mesh(&mut chart, &self.depth_label, &self.y_label, false).map_err(area_error)?;
        let colours = [RGBColor(0, 90, 180), RED, BLACK, MAGENTA, GREEN, CYAN];
        for (k, (name, points)) in self.series.iter().enumerate() {
            let c = colours[k % colours.len()];
            // A gap (a value that is not finite) breaks the line.
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for p in points {
                match (p.0.is_finite() && p.1.is_finite(), runs.last_mut()) {
                    (true, Some(run)) => run.push(*p),
                    (false, Some(run)) if !run.is_empty() => runs.push(Vec::new()),
                    _ => {}
                }
            }
            let mut labelled = false;
            for run in runs.into_iter().filter(|r| !r.is_empty()) {
                let dots = run.iter().map(|p| Circle::new(*p, 2, c.filled())).collect::<Vec<_>>();
                let line = chart
                    .draw_series(LineSeries::new(run, c.stroke_width(2)))
                    .map_err(area_error)?;
                if !labelled {
                    line.label(name.as_str()).legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (20, 0)], c.stroke_width(2))
                            + Circle::new((10, 0), 2, c.filled())
                    });
                    labelled = true;
                }
                chart.draw_series(dots).map_err(area_error)?;
            }
        }
        linear_legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(area_error)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_factors() {
        assert_eq!(round_factor(0.3), 1.0);
        assert_eq!(round_factor(1.7), 1.0);
        assert_eq!(round_factor(3.9), 2.0);
        assert_eq!(round_factor(7.0), 5.0);
        assert_eq!(round_factor(19.0), 10.0);
        assert_eq!(round_factor(260.0), 200.0);
    }
}
