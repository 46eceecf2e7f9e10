//! Line plots ([`Figure`]) and colour maps of scattered points ([`MapFigure`]) as PNG and
//! SVG, with a font bundled in the repository (DejaVu Sans, see
//! `assets/DejaVuSans-LICENSE.txt`), so no system font library is needed.

use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ColorType, ImageEncoder};
use plotters::coord::Shift;
use plotters::coord::combinators::{LogCoord, WithKeyPoints};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use sph_core::io::{OutputError, write_atomically};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The bundled font, registered with plotters as "sans-serif".
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FONT_FAMILY: &str = "sans-serif";

/// One curve: a label and its points (non-finite points are left out of the drawing, and a
/// curve with any non-finite point, a singular one, does not set the automatic y range).
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (x, y) points in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Index into the palette, so that one quantity keeps its colour across panels.
    pub colour: usize,
}

/// One chart of a figure.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Caption above the chart.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// y range to show; curves beyond it are clipped (default: the data's range).
    pub y_range: Option<Range<f64>>,
    /// A horizontal reference line (e.g. the ideal value 1) and its label.
    pub reference: Option<(f64, String)>,
    /// Mark every point with a dot (for sparse data, where single points must show).
    pub markers: bool,
}

/// Charts on a grid of `columns` columns under a title: a [`Figure`] of line panels, a
/// [`MapFigure`] of colour maps, a [`BarFigure`] or a [`MeasuredFigure`].
#[derive(Debug, Clone, PartialEq)]
pub struct PanelGrid<C> {
    /// Title over all panels.
    pub title: String,
    /// The charts, filled row by row.
    pub panels: Vec<C>,
    /// Number of panel columns.
    pub columns: usize,
}

/// One chart of a [`PanelGrid`], drawn into its own area.
pub trait Chart {
    /// Whether the chart is also written as SVG: yes for lines, bars and markers; not for a
    /// colour map of thousands of dots, whose SVG (a megabyte or more) shows nothing its PNG
    /// does not.
    const VECTOR: bool = true;

    /// Draws the chart into `area`.
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

impl<C: Chart> Drawing for PanelGrid<C> {
    fn title(&self) -> &str {
        &self.title
    }

    fn has_vector(&self) -> bool {
        C::VECTOR
    }

    fn grid(&self) -> (usize, usize) {
        (self.panels.len(), self.columns)
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        index: usize,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        self.panels[index].draw(area)
    }
}

/// A figure: line panels on a grid under a title.
pub type Figure = PanelGrid<Panel>;

impl Chart for Panel {
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw_panel(area, self)
    }
}

/// A plot that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing failed (a plotting backend error).
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// The file being drawn.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
    /// Writing the file failed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Points beyond which a series is drawn one pixel wide (about a panel's width in pixels:
/// denser, neighbouring points share a pixel column).
const DENSE_POINTS: usize = 500;

/// Size in pixels of one panel.
const PANEL_SIZE: (u32, u32) = (560, 400);
const TITLE_HEIGHT: u32 = 44;

/// Something drawn as a grid of panels under a title: a [`PanelGrid`] of charts, or one
/// animation frame ([`PointFrame`]).
pub trait Drawing {
    /// The title over all panels.
    fn title(&self) -> &str;
    /// The number of panels and of panel columns.
    fn grid(&self) -> (usize, usize);
    /// Draws panel `index` into `area`.
    fn draw_panel<DB: DrawingBackend>(
        &self,
        index: usize,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;

    /// Whether an SVG adds to the PNG (not for thousands of dots: see [`Chart::VECTOR`]).
    fn has_vector(&self) -> bool {
        true
    }

    /// Writes `stem.png` and, if it [`has_vector`](Drawing::has_vector), `stem.svg`,
    /// atomically, and returns their paths.
    fn save(&self, stem: &Path) -> Result<Vec<PathBuf>, PlotError>
    where
        Self: Sized,
    {
        register_bundled_font();
        let png = stem.with_extension("png");
        save_png(self, &png)?;
        let mut files = vec![png];
        if self.has_vector() {
            let svg = stem.with_extension("svg");
            save_svg(self, &svg)?;
            files.push(svg);
        }
        Ok(files)
    }
}

impl<C: Chart> PanelGrid<C> {
    /// Writes `stem.png` (and `stem.svg` for a chart drawn as lines) atomically and returns
    /// their paths.
    pub fn save(&self, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
        Drawing::save(self, stem)
    }
}

/// The size in pixels of a drawing.
fn size(drawing: &impl Drawing) -> (u32, u32) {
    let (panels, columns) = drawing.grid();
    let columns = columns.max(1);
    let rows = panels.div_ceil(columns).max(1);
    (
        PANEL_SIZE.0 * columns as u32,
        PANEL_SIZE.1 * rows as u32 + TITLE_HEIGHT,
    )
}

/// Draws into an RGB buffer in memory and encodes it as PNG through
/// [`write_atomically`], so that the temporary is named like every other (`NAME.png.tmp`):
/// plotters' own file target picks the encoder from the extension and so needs a
/// temporary that ends in `.png`, which readers would take for a plot. The encoder is the
/// one plotters uses (`image`'s), at zlib's default level with adaptive row filters rather
/// than its fast default: a quarter of the size on these plots (flat colours, sharp edges),
/// within 5 % of zlib's best level at half its time.
fn save_png(drawing: &impl Drawing, path: &Path) -> Result<(), PlotError> {
    let (width, height) = size(drawing);
    let mut pixels = vec![0; 3 * width as usize * height as usize];
    draw(
        BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area(),
        drawing,
    )
    .map_err(|message| PlotError::Draw {
        path: path.to_owned(),
        message,
    })?;
    Ok(write_atomically(path, |w| {
        PngEncoder::new_with_quality(w, CompressionType::Default, FilterType::Adaptive)
            .write_image(&pixels, width, height, ColorType::Rgb8)
            .map_err(std::io::Error::other)
    })?)
}

fn save_svg(drawing: &impl Drawing, path: &Path) -> Result<(), PlotError> {
    let mut svg = String::new();
    draw(
        SVGBackend::with_string(&mut svg, size(drawing)).into_drawing_area(),
        drawing,
    )
    .map_err(|message| PlotError::Draw {
        path: path.to_owned(),
        message,
    })?;
    Ok(write_atomically(path, |w| w.write_all(svg.as_bytes()))?)
}

fn register_bundled_font() {
    static REGISTERED: OnceLock<()> = OnceLock::new();
    REGISTERED.get_or_init(|| {
        register_font(FONT_FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the bundled font is a valid TrueType file"));
    });
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    drawing: &impl Drawing,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (title, body) = root.split_vertically(TITLE_HEIGHT);
    title
        .titled(drawing.title(), (FONT_FAMILY, 24))
        .map_err(|e| e.to_string())?;
    let (panels, columns) = drawing.grid();
    let columns = columns.max(1);
    let rows = panels.div_ceil(columns).max(1);
    for (index, area) in body
        .split_evenly((rows, columns))
        .iter()
        .take(panels)
        .enumerate()
    {
        drawing.draw_panel(index, area).map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (x_range, y_range) = ranges(panel);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT_FAMILY, 17))
        .margin(12)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(x_range.clone(), y_range.clone())?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .label_style((FONT_FAMILY, 13))
        .draw()?;
    draw_curves(&mut chart, panel, (&x_range, &y_range), Axis::Linear)
}

/// How an axis maps values to distances, so that a curve is cut where it is straight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Linear, on both axes.
    Linear,
    /// Base-10 logarithmic, on both axes.
    Log,
}

impl Axis {
    fn drawn(self, (x, y): (f64, f64)) -> (f64, f64) {
        match self {
            Axis::Linear => (x, y),
            Axis::Log => (x.log10(), y.log10()),
        }
    }

    fn undrawn(self, (x, y): (f64, f64)) -> (f64, f64) {
        match self {
            Axis::Linear => (x, y),
            Axis::Log => (10_f64.powf(x), 10_f64.powf(y)),
        }
    }
}

/// The parts of the polyline `points` inside the rectangle `x` × `y`, each segment cut where
/// it crosses the rectangle's edge (Liang & Barsky 1984), in the coordinates `axis` draws
/// straight. Plotters draws a coordinate beyond the axes as it is, over the captions and the
/// neighbouring panels, so a curve with a spike beyond a panel's fixed range must be cut.
pub fn clipped(
    points: &[(f64, f64)],
    (x, y): (&Range<f64>, &Range<f64>),
    axis: Axis,
) -> Vec<Vec<(f64, f64)>> {
    let corner = |p| axis.drawn(p);
    let (low, high) = (corner((x.start, y.start)), corner((x.end, y.end)));
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    for pair in points.windows(2) {
        let (a, b) = (axis.drawn(pair[0]), axis.drawn(pair[1]));
        let Some((t0, t1)) = segment_inside(a, b, low, high) else {
            open = false;
            continue;
        };
        let at = |t: f64| axis.undrawn((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
        let end = if t1 == 1.0 { pair[1] } else { at(t1) };
        match runs.last_mut() {
            Some(run) if open && t0 == 0.0 => run.push(end),
            _ => {
                let start = if t0 == 0.0 { pair[0] } else { at(t0) };
                runs.push(vec![start, end]);
            }
        }
        open = t1 == 1.0;
    }
    runs
}

/// The parameter interval `[t0, t1]` of the segment `a + t (b - a)`, `t` in `[0, 1]`, that
/// lies in the rectangle from `low` to `high` (Liang-Barsky), if any.
fn segment_inside(
    a: (f64, f64),
    b: (f64, f64),
    low: (f64, f64),
    high: (f64, f64),
) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - low.0),
        (dx, high.0 - a.0),
        (-dy, a.1 - low.1),
        (dy, high.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// The reference line, the curves (and their markers) and the legend of `panel` on a chart
/// whose axes are drawn over `ranges` (x, y): the curves cut at the panel's edges
/// ([`clipped`]), the markers outside them left out.
fn draw_curves<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    panel: &Panel,
    ranges: (&Range<f64>, &Range<f64>),
    axis: Axis,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let (x_range, y_range) = ranges;
    if let Some((value, label)) = &panel.reference {
        let line = [(x_range.start, *value), (x_range.end, *value)];
        let line = clipped(&line, ranges, axis).concat();
        chart
            .draw_series(LineSeries::new(line, BLACK.stroke_width(1)))?
            .label(label)
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK.stroke_width(1)));
    }
    let within = |v: f64, range: &Range<f64>| range.start <= v && v <= range.end;
    let inside = |&(x, y): &(f64, f64)| within(x, x_range) && within(y, y_range);
    for series in &panel.series {
        let points: Vec<(f64, f64)> = series
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        // A dense series is drawn one pixel wide: the bitmap backend mitres a wider line's
        // joins without a limit, and at the sharp turns of a noisy signal the miters run far
        // out of the panel.
        let width = if points.len() > DENSE_POINTS { 1 } else { 2 };
        let style = Palette99::pick(series.colour).stroke_width(width);
        if panel.markers {
            let dots = points.iter().filter(|p| inside(p));
            chart.draw_series(dots.map(|&p| Circle::new(p, 3, style.filled())))?;
        }
        let mut runs = clipped(&points, ranges, axis).into_iter();
        // The first run carries the legend entry (an empty one if nothing is in range).
        chart
            .draw_series(LineSeries::new(runs.next().unwrap_or_default(), style))?
            .label(&series.label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], style));
        for run in runs {
            chart.draw_series(LineSeries::new(run, style))?;
        }
    }
    chart
        .configure_series_labels()
        .label_font((FONT_FAMILY, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
}

/// A [`Panel`] on logarithmic x and y axes (base 10), for quantities that span decades, such
/// as a cost against a particle count. Points with a coordinate that is not a positive
/// finite number are left out of the drawing and of the axis ranges; `y_range`, if set,
/// must be positive. The axes are labelled with the values themselves (`1e4`, `2e4`, ...),
/// so the axis labels need not say "log".
#[derive(Debug, Clone, Default)]
pub struct LogLogPanel {
    /// The curves, labels, reference line and markers, as on a linear panel.
    pub panel: Panel,
}

/// Log-log panels on a grid under a title.
pub type LogLogFigure = PanelGrid<LogLogPanel>;

impl Chart for LogLogPanel {
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let panel = Panel {
            series: self.panel.series.iter().map(positive_points).collect(),
            ..self.panel.clone()
        };
        let (x_range, y_range) = log_ranges(&panel);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (FONT_FAMILY, 17))
            .margin(12)
            .x_label_area_size(38)
            .y_label_area_size(62)
            .build_cartesian_2d(log_axis(&x_range), log_axis(&y_range))?;
        chart
            .configure_mesh()
            .x_desc(&panel.x_label)
            .y_desc(&panel.y_label)
            .x_label_formatter(&|x| log_axis_label(*x))
            .y_label_formatter(&|y| log_axis_label(*y))
            .label_style((FONT_FAMILY, 13))
            .draw()?;
        draw_curves(&mut chart, &panel, (&x_range, &y_range), Axis::Log)
    }
}

/// The series without its points that cannot be drawn on log axes.
fn positive_points(series: &Series) -> Series {
    let positive = |v: f64| v > 0.0 && v.is_finite();
    Series {
        points: series
            .points
            .iter()
            .copied()
            .filter(|&(x, y)| positive(x) && positive(y))
            .collect(),
        ..series.clone()
    }
}

/// The data's x and y ranges (y: the panel's range if set), widened by a factor 1.1 each
/// way so that the end points do not sit on the frame; the points must be positive.
fn log_ranges(panel: &Panel) -> (Range<f64>, Range<f64>) {
    let points = || panel.series.iter().flat_map(|s| s.points.iter().copied());
    let x = widened(points().map(|(x, _)| x));
    let y = panel.y_range.clone().unwrap_or_else(|| {
        let reference = panel.reference.iter().map(|r| r.0).filter(|&v| v > 0.0);
        widened(points().map(|(_, y)| y).chain(reference))
    });
    (x, y)
}

/// The range of positive `values` widened by a factor 1.1 each way (1..10 for none).
fn widened(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo.is_finite() {
        (lo / 1.1)..(hi * 1.1)
    } else {
        1.0..10.0
    }
}

/// A log axis over `range` labelled at 1, 2 and 5 times the powers of ten inside it (at every
/// integer multiple if that gives less than three labels), with light grid lines at every
/// integer multiple (plotters' own log ticks leave the part below
/// the first power of ten unlabelled and crowd the labels above it).
pub fn log_axis(range: &Range<f64>) -> WithKeyPoints<LogCoord<f64>> {
    let multiples = |factors: &[f64]| -> Vec<f64> {
        let (first, last) = (range.start.log10().floor(), range.end.log10().ceil());
        let decades = (first as i32)..=(last as i32);
        decades
            .flat_map(|k| factors.iter().map(move |f| f * 10_f64.powi(k)))
            .filter(|v| range.contains(v))
            .collect()
    };
    let every: Vec<f64> = (1..10).map(f64::from).collect();
    let mut labelled = multiples(&[1.0, 2.0, 5.0]);
    if labelled.len() < 3 {
        // Less than a decade: label every integer multiple.
        labelled = multiples(&every);
    }
    range
        .clone()
        .log_scale()
        .with_key_points(labelled)
        .with_light_points(multiples(&every))
}

/// An axis label of a log axis: `1e4` for a power of ten, else the value with up to three
/// significant digits in the same notation (`2e4`, `2.5e4`), plain below 1000 (`200`, `0.5`).
pub fn log_axis_label(value: f64) -> String {
    if value.abs() < 1e3 && value.abs() >= 1e-2 {
        format!("{}", (value * 1e3).round() / 1e3)
    } else {
        let text = format!("{value:.2e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        format!("{mantissa}e{exponent}")
    }
}

/// The data's x range and the panel's y range (or the data's, padded by 5 %).
fn ranges(panel: &Panel) -> (Range<f64>, Range<f64>) {
    let is_finite = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite();
    let finite = || {
        panel
            .series
            .iter()
            .filter(|s| s.points.iter().all(is_finite))
            .flat_map(|s| s.points.iter().copied())
    };
    let x = padded(finite().map(|(x, _)| x), 0.0);
    let y = panel.y_range.clone().unwrap_or_else(|| {
        padded(
            finite()
                .map(|(_, y)| y)
                .chain(panel.reference.iter().map(|r| r.0)),
            0.05,
        )
    });
    (x, y)
}

fn padded(values: impl Iterator<Item = f64>, fraction: f64) -> Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * fraction).max(1e-12 * hi.abs().max(1.0));
    (lo - pad)..(hi + pad)
}

/// One colour map: scattered points coloured by a value on a fixed scale.
#[derive(Debug, Clone, Default)]
pub struct ColourMap {
    /// Caption above the map.
    pub title: String,
    /// (x, y, value) per point; a non-finite value is drawn grey.
    pub points: Vec<(f64, f64, f64)>,
    /// The value range of the colour scale, blue (start) to red (end); values beyond it
    /// take the end colours.
    pub range: Range<f64>,
    /// What the value is, shown under the map with the scale's ends.
    pub value_label: String,
}

/// Colour maps on a grid under a title.
pub type MapFigure = PanelGrid<ColourMap>;

impl Chart for ColourMap {
    const VECTOR: bool = false;

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw_map(area, self)
    }
}

fn draw_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: &ColourMap,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let finite = |f: fn(&(f64, f64, f64)) -> f64| padded(map.points.iter().map(f), 0.02);
    let (x_range, y_range) = (finite(|p| p.0), finite(|p| p.1));
    let x_label = format!(
        "{}: blue {:.2} .. red {:.2}",
        map.value_label, map.range.start, map.range.end
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&map.title, (FONT_FAMILY, 17))
        .margin(12)
        .x_label_area_size(38)
        .y_label_area_size(40)
        .build_cartesian_2d(x_range, y_range)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .label_style((FONT_FAMILY, 13))
        .draw()?;
    let span = map.range.end - map.range.start;
    let colour = |v: f64| -> RGBColor {
        if !v.is_finite() {
            return RGBColor(160, 160, 160);
        }
        let t = ((v - map.range.start) / span).clamp(0.0, 1.0);
        let (r, g, b) = HSLColor(0.66 * (1.0 - t), 0.9, 0.5).rgb();
        RGBColor(r, g, b)
    };
    chart.draw_series(
        map.points
            .iter()
            .map(|&(x, y, v)| Circle::new((x, y), 2, colour(v).filled())),
    )?;
    Ok(())
}

// Bar charts.

use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One bar of a [`BarGroup`]: its height, or `None` for no value (drawn as a cross at zero),
/// and its palette colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bar {
    /// The height; `None` (or a non-finite height) is drawn as a cross on the axis.
    pub value: Option<f64>,
    /// Index into the palette.
    pub colour: usize,
}

/// Bars side by side under one label.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    /// The label, written over the group.
    pub label: String,
    /// The bars, left to right; an empty slot (a gap) is `None`.
    pub bars: Vec<Option<Bar>>,
}

/// One bar chart: groups of bars along x, a legend of colours, an optional reference line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BarPanel {
    /// Caption above the chart.
    pub title: String,
    /// What the bars are, under the chart.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The groups, left to right.
    pub groups: Vec<BarGroup>,
    /// The legend: a label per palette colour used.
    pub legend: Vec<(String, usize)>,
    /// The legend's entry for the crosses of bars without a value.
    pub missing_label: String,
    /// A horizontal reference line and its label.
    pub reference: Option<(f64, String)>,
}

/// Bar charts on a grid under a title.
pub type BarFigure = PanelGrid<BarPanel>;

impl Chart for BarPanel {
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw_bars(area, self)
    }
}

/// The width of a bar in slots (a slot is one bar's place).
const BAR_WIDTH: f64 = 0.8;

/// Where each group starts along x (in slots; one empty slot between groups), and the end.
fn group_starts(groups: &[BarGroup]) -> (Vec<f64>, f64) {
    let mut starts = Vec::with_capacity(groups.len());
    let mut x = 0.0;
    for group in groups {
        starts.push(x);
        x += group.bars.len() as f64 + 1.0;
    }
    (starts, (x - 1.0).max(1.0))
}

fn draw_bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &BarPanel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (starts, end) = group_starts(&panel.groups);
    let heights = panel
        .groups
        .iter()
        .flat_map(|g| g.bars.iter().flatten().filter_map(|b| b.value))
        .filter(|v| v.is_finite());
    let top = heights
        .chain(panel.reference.iter().map(|r| r.0))
        .fold(0.0_f64, f64::max);
    // Room above the bars for the legend.
    let y_max = if top > 0.0 { 1.45 * top } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT_FAMILY, 17))
        .margin(12)
        .x_label_area_size(52)
        .y_label_area_size(62)
        .build_cartesian_2d(-0.5..end - 0.5, 0.0..y_max)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .label_style((FONT_FAMILY, 13))
        .draw()?;
    let missing = RGBColor(90, 90, 90);
    for (group, &start) in panel.groups.iter().zip(&starts) {
        for (slot, bar) in group.bars.iter().enumerate() {
            let Some(bar) = bar else { continue };
            let x = start + slot as f64;
            match bar.value.filter(|v| v.is_finite()) {
                Some(value) => {
                    let corners = [(x - BAR_WIDTH / 2.0, 0.0), (x + BAR_WIDTH / 2.0, value)];
                    let fill = Palette99::pick(bar.colour).filled();
                    chart.draw_series(std::iter::once(Rectangle::new(corners, fill)))?;
                }
                None => {
                    let cross = Cross::new((x, 0.02 * y_max), 4, missing.stroke_width(2));
                    chart.draw_series(std::iter::once(cross))?;
                }
            }
        }
        // The group's label under the axis, where the x tick labels would be.
        let centre = start + (group.bars.len() as f64 - 1.0) / 2.0;
        let (x, y) = chart.backend_coord(&(centre, 0.0));
        let style =
            TextStyle::from((FONT_FAMILY, 13).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
        area.draw(&Text::new(
            group.label.clone(),
            (x - area.get_base_pixel().0, y - area.get_base_pixel().1 + 6),
            style,
        ))?;
    }
    if let Some((value, label)) = &panel.reference {
        let line = [(-0.5, *value), (end - 0.5, *value)];
        chart
            .draw_series(LineSeries::new(line, BLACK.stroke_width(1)))?
            .label(label)
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLACK.stroke_width(1)));
    }
    for (label, colour) in &panel.legend {
        let fill = Palette99::pick(*colour).filled();
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], fill));
    }
    if !panel.missing_label.is_empty() {
        chart
            .draw_series(std::iter::empty::<Cross<(f64, f64), i32>>())?
            .label(&panel.missing_label)
            .legend(move |(x, y)| Cross::new((x + 6, y), 4, missing.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .label_font((FONT_FAMILY, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
}

// ---------------------------------------------------------------------------------------
// Animations: scattered points on fixed axes, coloured by a value, as the frames of an
// animated GIF (the `gif` encoder of the `image` crate: pure Rust, no system library).
// ---------------------------------------------------------------------------------------

/// One frame of an animation: points coloured by a value, on axes that stay the same from
/// frame to frame (so that the picture does not jump).
#[derive(Debug, Clone, Default)]
pub struct PointFrame {
    /// Caption over the frame (e.g. the time).
    pub title: String,
    /// (x, y, value) per point; a non-finite value is drawn grey.
    pub points: Vec<(f64, f64, f64)>,
    /// The x range shown.
    pub x_range: Range<f64>,
    /// The y range shown.
    pub y_range: Range<f64>,
    /// The value range of the colour scale, blue (start) to red (end).
    pub range: Range<f64>,
    /// What the value is, shown under the frame with the scale's ends.
    pub value_label: String,
    /// Radius of a point in pixels.
    pub radius: u32,
}

impl Drawing for PointFrame {
    fn title(&self) -> &str {
        &self.title
    }

    fn grid(&self) -> (usize, usize) {
        (1, 1)
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        _index: usize,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let x_label = format!(
            "x (m); {}: blue {:.1} .. red {:.1}",
            self.value_label, self.range.start, self.range.end
        );
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(40)
            .build_cartesian_2d(self.x_range.clone(), self.y_range.clone())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x_label)
            .y_desc("y (m)")
            .label_style((FONT_FAMILY, 12))
            .draw()?;
        let span = self.range.end - self.range.start;
        let colour = |v: f64| -> RGBColor {
            if !v.is_finite() {
                return RGBColor(160, 160, 160);
            }
            let t = ((v - self.range.start) / span).clamp(0.0, 1.0);
            let (r, g, b) = HSLColor(0.66 * (1.0 - t), 0.9, 0.5).rgb();
            RGBColor(r, g, b)
        };
        let radius = self.radius;
        chart.draw_series(
            self.points
                .iter()
                .map(|&(x, y, v)| Circle::new((x, y), radius, colour(v).filled())),
        )?;
        Ok(())
    }
}

/// Writes `frames` as an animated GIF of `size` pixels (width, height, title included) to
/// `path` atomically, each frame shown for `frame_ms` milliseconds, looping. Colours are
/// quantised per frame by the encoder (NeuQuant, deterministic).
pub fn save_gif(
    frames: &[impl Drawing],
    size: (u32, u32),
    frame_ms: u32,
    path: &Path,
) -> Result<PathBuf, PlotError> {
    use image::codecs::gif::{GifEncoder, Repeat};
    use image::{Delay, Frame, RgbaImage};
    register_bundled_font();
    let (width, height) = size;
    let mut images = Vec::with_capacity(frames.len());
    for drawing in frames {
        let mut rgb = vec![0; 3 * width as usize * height as usize];
        draw(
            BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
            drawing,
        )
        .map_err(|message| PlotError::Draw {
            path: path.to_owned(),
            message,
        })?;
        let rgba: Vec<u8> = rgb
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect();
        let image = RgbaImage::from_raw(width, height, rgba).expect("the buffer fits the size");
        images.push(Frame::from_parts(
            image,
            0,
            0,
            Delay::from_numer_denom_ms(frame_ms, 1),
        ));
    }
    write_atomically(path, |w| {
        let mut encoder = GifEncoder::new_with_speed(w, 10);
        encoder
            .set_repeat(Repeat::Infinite)
            .map_err(std::io::Error::other)?;
        encoder.encode_frames(images).map_err(std::io::Error::other)
    })?;
    Ok(path.to_owned())
}

// ---------------------------------------------------------------------------------------
// Curves against measurements: a line panel with measured points drawn as black dots.
// ---------------------------------------------------------------------------------------

/// A [`Panel`] of curves with measured points (an experiment's table) drawn over them as
/// black dots; the points set the x range too.
#[derive(Debug, Clone, Default)]
pub struct MeasuredPanel {
    /// The curves, their axes and range.
    pub panel: Panel,
    /// The measured (x, y) points.
    pub measured: Vec<(f64, f64)>,
    /// Their legend label.
    pub measured_label: String,
    /// The legend in the upper left corner (for rising curves) instead of the upper right.
    pub legend_left: bool,
}

/// Measured panels on a grid under a title.
pub type MeasuredFigure = PanelGrid<MeasuredPanel>;

impl Chart for MeasuredPanel {
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        draw_measured_panel(area, self)
    }
}

fn draw_measured_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    measured: &MeasuredPanel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let panel = &measured.panel;
    let (curves_x, y_range) = ranges(panel);
    let x_range = padded(
        measured
            .measured
            .iter()
            .map(|p| p.0)
            .chain([curves_x.start, curves_x.end]),
        0.0,
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT_FAMILY, 17))
        .margin(12)
        .x_label_area_size(38)
        .y_label_area_size(62)
        .build_cartesian_2d(x_range, y_range)?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .label_style((FONT_FAMILY, 13))
        .draw()?;
    for series in &panel.series {
        let style = Palette99::pick(series.colour).stroke_width(2);
        let points = series
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        chart
            .draw_series(LineSeries::new(points, style))?
            .label(&series.label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], style));
    }
    chart
        .draw_series(
            measured
                .measured
                .iter()
                .map(|&p| Circle::new(p, 4, BLACK.filled())),
        )?
        .label(&measured.measured_label)
        .legend(|(x, y)| Circle::new((x + 9, y), 4, BLACK.filled()));
    chart
        .configure_series_labels()
        .label_font((FONT_FAMILY, 12))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(if measured.legend_left {
            SeriesLabelPosition::UpperLeft
        } else {
            SeriesLabelPosition::UpperRight
        })
        .draw()
}
