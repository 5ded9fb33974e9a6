//! Plots drawn in pure Rust (plotters) with the bundled DejaVu Sans
//! (`assets/fonts/DejaVuSans.ttf`, Bitstream Vera / DejaVu licence beside it), so a plot
//! renders the same on a machine without any fonts installed. SVG or PNG by the file's
//! extension; drawn in memory and written through [`crate::io::output::AtomicFile`].

use crate::core::allan::noise::{model_dev, Term};
use crate::io::output::AtomicFile;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::io::Write;
use std::path::Path;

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

/// A plotted point: `(tau_s, dev, confidence bounds)`.
pub type PlotPoint = (f64, f64, Option<(f64, f64)>);

/// What an Allan plot shows, in the column's units.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanPlot {
    pub title: String,
    pub y_label: String,
    /// `(tau_s, dev, confidence bounds)`.
    pub points: Vec<PlotPoint>,
    /// Fitted noise terms to draw as lines (each alone, and their sum).
    pub noise_lines: Vec<(Term, f64)>,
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

/// Draws `plot` to `path` (.svg or .png, 900 x 600).
pub fn plot_allan(path: &Path, plot: &AllanPlot) -> Result<()> {
    write_plot(path, (900, 600), plot)
}

impl Figure for AllanPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        draw(root, self)
    }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plot: &AllanPlot) -> Result<()>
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
    let lo = pts
        .iter()
        .map(|p| p.2.map_or(p.1, |c| c.0.max(p.1 * 1e-3)))
        .fold(f64::INFINITY, f64::min);
    let hi = pts.iter().map(|p| p.2.map_or(p.1, |c| c.1)).fold(0.0, f64::max);
    let (t0, t1) = (pts[0].0, pts[pts.len() - 1].0);
    let (x0, x1) = (t0 / 1.5, t1 * 1.5);
    let (y0, y1) = (lo / 2.0, hi * 2.0);
    let mut chart = ChartBuilder::on(root)
        .caption(&plot.title, (FAMILY, 24))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("tau (s)")
        .y_desc(&plot.y_label)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .x_label_formatter(&|v| format!("{v:.3e}"))
        .y_label_formatter(&|v| format!("{v:.3e}"))
        .draw()
        .map_err(err)?;
    // The confidence band: the polygon through the upper bounds and back along the lower.
    let band: Vec<(f64, f64)> = pts
        .iter()
        .filter_map(|p| p.2.map(|c| (p.0, c.1)))
        .chain(pts.iter().rev().filter_map(|p| p.2.map(|c| (p.0, c.0.max(y0)))))
        .collect();
    if band.len() >= 3 {
        chart
            .draw_series(std::iter::once(Polygon::new(band, BLUE.mix(0.15))))
            .map_err(err)?
            .label("confidence band");
    }
    chart
        .draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), BLUE.stroke_width(2)))
        .map_err(err)?
        .label("deviation")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    chart
        .draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 3, BLUE.filled())))
        .map_err(err)?;
    let taus: Vec<f64> = (0..=100).map(|i| x0 * (x1 / x0).powf(f64::from(i) / 100.0)).collect();
    let colours = [RED, GREEN, MAGENTA, CYAN, BLACK];
    for (k, &(term, v)) in plot.noise_lines.iter().enumerate() {
        let c = colours[k % colours.len()];
        let line = taus
            .iter()
            .map(|&t| (t, model_dev(&[(term, v)], t)))
            .filter(|p| p.1 >= y0 && p.1 <= y1);
        chart
            .draw_series(LineSeries::new(line, c.stroke_width(1)))
            .map_err(err)?
            .label(term.name())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
    }
    if !plot.noise_lines.is_empty() {
        let sum = taus
            .iter()
            .map(|&t| (t, model_dev(&plot.noise_lines, t)))
            .filter(|p| p.1 >= y0 && p.1 <= y1);
        chart
            .draw_series(LineSeries::new(sum, BLACK.stroke_width(1)))
            .map_err(err)?
            .label("fitted model")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    }
    chart
        .configure_series_labels()
        .label_font((FAMILY, 13))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// A picture that any plotters backend can draw: [`write_plot`] puts it in an SVG or a PNG.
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

/// Draws `figure` to `path` (`size` pixels): SVG or PNG by the extension, with the bundled
/// font. The picture is drawn in memory (an SVG string, an RGB buffer encoded as PNG) and
/// written through [`AtomicFile`]: nothing is left behind on failure.
pub fn write_plot(path: &Path, size: (u32, u32), figure: &impl Figure) -> Result<()> {
    check_extension(path)?;
    register();
    fn on<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, figure: &impl Figure) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(area_error)?;
        figure.draw(&root)?;
        root.present().map_err(area_error)
    }
    let draw_error = |e| Error::Draw {
        path: path.display().to_string(),
        source: Box::new(e),
    };
    let bytes = if extension(path).as_deref() == Some("svg") {
        let mut svg = String::new();
        on(SVGBackend::with_string(&mut svg, size).into_drawing_area(), figure).map_err(draw_error)?;
        svg.into_bytes()
    } else {
        let (w, h) = size;
        let mut rgb = vec![0u8; 3 * w as usize * h as usize];
        on(BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(), figure).map_err(draw_error)?;
        let mut png = Vec::new();
        image::ImageEncoder::write_image(
            image::codecs::png::PngEncoder::new(&mut png),
            &rgb,
            w,
            h,
            image::ColorType::Rgb8,
        )
        .map_err(|e| draw_error(Error::Backend(e.to_string())))?;
        png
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

/// A chart of two linear axes.
type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart on `area` with `caption` (text, size) over `axes` (x, y), in the plots' style.
fn chart_on<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: (&str, u32),
    axes: (std::ops::Range<f64>, std::ops::Range<f64>),
) -> Result<Chart2d<'a, DB>>
where
    DB::ErrorType: 'static,
{
    ChartBuilder::on(area)
        .caption(caption.0, (FAMILY, caption.1))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(axes.0, axes.1)
        .map_err(area_error)
}

/// The grid and the axes' labels `x` and `y`; `y_format` writes the y tick labels.
fn mesh<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    x: &str,
    y: &str,
    y_format: Option<&dyn Fn(&f64) -> String>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mut m = chart.configure_mesh();
    m.x_desc(x)
        .y_desc(y)
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 15));
    if let Some(f) = y_format {
        m.y_label_formatter(f);
    }
    m.draw().map_err(area_error)
}

/// The legend of a chart's labelled series at `position`.
fn legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart2d<'a, DB>, position: SeriesLabelPosition) -> Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FAMILY, 13))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(area_error)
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
    pub title: String,
    /// The length unit's symbol (`m`, `ft`) for the axis labels.
    pub unit: String,
    /// # Units
    /// Degrees clockwise from north.
    pub vs_azimuth_deg: f64,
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

/// The most ellipses one plan view draws (evenly spread, the last station's always among
/// them): more would hide the path.
const MAX_ELLIPSES: usize = 40;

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

/// The round factor (1, 2, 5, 10, 20, ...) that draws an error of `largest` at about 4 % of
/// a plot `side` long; 1 where it is that large already.
fn magnification(largest: f64, side: f64) -> f64 {
    let raw = 0.04 * side / largest;
    if !raw.is_finite() || raw <= 1.0 {
        return 1.0;
    }
    let decade = 10f64.powf(raw.log10().floor());
    let step = [5.0, 2.0, 1.0].into_iter().find(|m| m * decade <= raw).unwrap_or(1.0);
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

impl Figure for TrajectoryPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, (FAMILY, 22)).map_err(area_error)?;
        let panels = root.split_evenly((1, 2));
        let u = &self.unit;
        let st = &self.stations;
        let path_colour = RGBColor(0, 90, 180);
        let ellipse_colour = RGBColor(200, 30, 30);

        // Plan view: east across, north up, one scale. Ellipses too small to see beside the
        // path are drawn magnified by a round factor, which the legend states.
        let path_side = span(st.iter().map(|s| s.east)).max(span(st.iter().map(|s| s.north)));
        let largest = st
            .iter()
            .filter_map(|s| s.ellipse.map(|e| e.semi_major.max(e.sigma_tvd)))
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max);
        let factor = magnification(largest, path_side);
        let reach = |s: &PlotStation| s.ellipse.map_or(0.0, |e| factor * e.semi_major);
        let east = st.iter().flat_map(|s| [s.east - reach(s), s.east + reach(s)]);
        let north = st.iter().flat_map(|s| [s.north - reach(s), s.north + reach(s)]);
        let side = span(east.clone()).max(span(north.clone()));
        let times = if factor > 1.0 {
            format!(", drawn x{factor}")
        } else {
            String::new()
        };
        let axes = (range_with_span(east, side), range_with_span(north, side));
        let mut plan = chart_on(&panels[0], ("plan view", 18), axes)?;
        mesh(&mut plan, &format!("east ({u})"), &format!("north ({u})"), None)?;
        plan.draw_series(LineSeries::new(
            st.iter().map(|s| (s.east, s.north)),
            path_colour.stroke_width(2),
        ))
        .map_err(area_error)?
        .label("well path")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], path_colour.stroke_width(2)));
        let with_ellipse: Vec<&PlotStation> = st.iter().filter(|s| s.ellipse.is_some()).collect();
        if !with_ellipse.is_empty() {
            let every = with_ellipse.len().div_ceil(MAX_ELLIPSES).max(1);
            let last = with_ellipse.len() - 1;
            let outlines = with_ellipse
                .iter()
                .enumerate()
                .filter(|(i, _)| (last - i) % every == 0)
                .filter_map(|(_, s)| s.ellipse.map(|e| ellipse_outline(s.east, s.north, &e, factor)))
                .map(|pts| PathElement::new(pts, ellipse_colour.stroke_width(1)));
            plan.draw_series(outlines)
                .map_err(area_error)?
                .label(format!("error ellipse (1 sigma{times})"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], ellipse_colour));
        }
        let ends = [(st.first(), GREEN, "first station"), (st.last(), BLACK, "last station")];
        for (s, colour, label) in ends {
            if let Some(s) = s {
                plan.draw_series(std::iter::once(Circle::new((s.east, s.north), 4, colour.filled())))
                    .map_err(area_error)?
                    .label(label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
            }
        }
        legend(&mut plan, SeriesLabelPosition::UpperLeft)?;

        // Vertical section: the section across, TVD down (drawn as -TVD, labelled as TVD).
        let sigma_tvd = |s: &PlotStation| s.ellipse.map_or(0.0, |e| factor * e.sigma_tvd);
        let vs = st.iter().map(|s| s.vsec);
        let depth = st.iter().flat_map(|s| [-s.tvd - sigma_tvd(s), -s.tvd + sigma_tvd(s)]);
        let side = span(vs.clone()).max(span(depth.clone()));
        let axes = (range_with_span(vs, side), range_with_span(depth, side));
        let mut section = chart_on(&panels[1], ("vertical section", 18), axes)?;
        // + 0.0: the top label reads 0, not -0.
        let tvd_label = |v: &f64| format!("{:.0}", -v + 0.0);
        let x = format!("vertical section on {:.1} deg ({u})", self.vs_azimuth_deg);
        mesh(&mut section, &x, &format!("TVD ({u})"), Some(&tvd_label))?;
        section
            .draw_series(LineSeries::new(
                st.iter().map(|s| (s.vsec, -s.tvd)),
                path_colour.stroke_width(2),
            ))
            .map_err(area_error)?;
        if !with_ellipse.is_empty() {
            let bars = st.iter().filter(|s| s.ellipse.is_some()).map(|s| {
                let d = sigma_tvd(s);
                PathElement::new(vec![(s.vsec, -s.tvd - d), (s.vsec, -s.tvd + d)], ellipse_colour)
            });
            section
                .draw_series(bars)
                .map_err(area_error)?
                .label(format!("TVD +/- 1 sigma{times}"))
                .legend(move |(x, y)| PathElement::new(vec![(x + 10, y - 6), (x + 10, y + 6)], ellipse_colour));
            legend(&mut section, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    }
}

/// Curves against measured depth (`budget --plot`): one panel, depth across.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthPlot {
    pub title: String,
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
        let mut chart = chart_on(root, (&self.title, 20), (depth, bottom..top))?;
        mesh(&mut chart, &self.depth_label, &self.y_label, None)?;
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
                    line.label(name.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
                    labelled = true;
                }
                chart.draw_series(dots).map_err(area_error)?;
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)
    }
}
