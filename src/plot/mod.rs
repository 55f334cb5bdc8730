//! Plots as PNG images, for the workbench's maps, the tuner's convergence and the report:
//! plotters drawing into an RGB buffer with an embedded font (egui's Ubuntu Light, so no
//! system font or FreeType is needed), encoded by the `image` crate.
//!
//! This module owns the font, the buffer ([`Canvas`]), the colour map, the tick labels and the
//! heat map of a metric over two parameters, and the trade-off of two metrics against one on
//! two axes; [`chart`] is the one line chart every other plot is (the report's, a metric
//! against one parameter, the tuner's convergence).

pub mod chart;

use plotters::chart::DualCoordChartContext;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// The font family every chart names.
pub const FONT: &str = "sans-serif";

/// Why a plot could not be made.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the plot: {0}")]
pub struct PlotError(pub String);

fn err(e: impl std::fmt::Display) -> PlotError {
    PlotError(e.to_string())
}

/// Registers the embedded font once per process (plotters keeps fonts in a global map).
fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // the bytes are egui's own default font: valid by construction
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Bold,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// An RGB picture being drawn.
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    rgb: Vec<u8>,
}

impl Canvas {
    pub fn new(width: u32, height: u32) -> Self {
        register_font();
        Canvas {
            width,
            height,
            rgb: vec![255; (width * height * 3) as usize],
        }
    }

    /// Draws on the canvas with plotters; the area starts white.
    pub fn draw(
        &mut self,
        f: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), PlotError>,
    ) -> Result<(), PlotError> {
        let root = BitMapBackend::with_buffer(&mut self.rgb, (self.width, self.height))
            .into_drawing_area();
        f(&root)?;
        root.present().map_err(err)
    }

    /// The picture as PNG bytes.
    pub fn png(&self) -> Result<Vec<u8>, PlotError> {
        let mut out = Vec::new();
        image::ImageEncoder::write_image(
            image::codecs::png::PngEncoder::new(&mut out),
            &self.rgb,
            self.width,
            self.height,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(err)?;
        Ok(out)
    }

    /// The picture's pixels, RGB, row by row.
    pub fn rgb(&self) -> &[u8] {
        &self.rgb
    }
}

/// The colour of `v` on the viridis scale from `lo` (dark blue) to `hi` (yellow).
pub fn colour(v: f64, lo: f64, hi: f64) -> RGBColor {
    let h = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
    ViridisRGB::get_color(h.clamp(0.0, 1.0))
}

/// Whether values from `lo` to `hi` are coloured in log scale: when they are positive and
/// span more than a factor of 30, where a linear scale would show one colour and an outlier.
fn log_colours(lo: f64, hi: f64) -> bool {
    lo > 0.0 && hi / lo > LOG_SPAN
}

/// The span of positive values (hi / lo) beyond which a scale turns logarithmic.
pub const LOG_SPAN: f64 = 30.0;

/// A tick label: up to 3 significant digits, no trailing zeros, scientific beyond 1e5 or
/// below 1e-3.
pub fn tick(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let digits = if a >= 100.0 {
        0
    } else if a >= 10.0 {
        1
    } else if a >= 1.0 {
        2
    } else {
        3
    };
    let t = format!("{v:.digits$}");
    let t = if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    };
    if t == "-0" {
        "0".into()
    } else {
        t
    }
}

/// A tick label on a log axis: only at 1, 2 and 5 times a power of ten (plotters puts one at
/// every integer multiple, which crowd).
fn log_tick(v: f64) -> String {
    let m = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0].iter().any(|k| (m - k).abs() < 1e-6) {
        tick(v)
    } else {
        String::new()
    }
}

/// An axis: its label (with the unit) and whether it is logarithmic.
#[derive(Debug, Clone)]
pub struct Axis {
    pub label: String,
    pub log: bool,
}

/// One cell of a heat map: its centre, its value (None: no value, e.g. a fall).
#[derive(Debug, Clone, Copy)]
pub struct Cell {
    pub x: f64,
    pub y: f64,
    pub value: Option<f64>,
    /// Marked with a cross (the robot fell in this run).
    pub marked: bool,
}

/// Cell edges around sorted distinct centres: midpoints between neighbours (geometric ones
/// on a log axis), the ends mirrored.
fn edges(centres: &[f64], log: bool) -> Vec<f64> {
    type Map = fn(f64) -> f64;
    let (to, from): (Map, Map) = if log {
        (f64::ln, f64::exp)
    } else {
        (|v| v, |v| v)
    };
    let c: Vec<f64> = centres.iter().map(|&v| to(v)).collect();
    if c.len() == 1 {
        let half = if c[0] == 0.0 { 0.5 } else { c[0].abs() * 0.1 };
        return vec![from(c[0] - half), from(c[0] + half)];
    }
    let mut e = vec![c[0] - 0.5 * (c[1] - c[0])];
    e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(c[c.len() - 1] + 0.5 * (c[c.len() - 1] - c[c.len() - 2]));
    e.into_iter().map(from).collect()
}

fn distinct_sorted(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = v.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// A heat map of a metric over a grid of two parameters, with a colour bar; marked cells get
/// a cross (falls), cells with no value are grey.
pub fn heat_map(
    title: &str,
    x: &Axis,
    y: &Axis,
    metric_label: &str,
    cells: &[Cell],
    marker: Option<(f64, f64, &str)>,
    size: (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    let grid = HeatGrid::of(cells, x, y)?;
    let mut canvas = Canvas::new(size.0, size.1);
    canvas.draw(|root| {
        root.fill(&WHITE).map_err(err)?;
        let (main, bar) = root.split_horizontally(size.0.saturating_sub(130));
        let (xe, ye) = (&grid.x_edges, &grid.y_edges);
        let xr = xe[0]..xe[xe.len() - 1];
        let yr = ye[0]..ye[ye.len() - 1];
        let mut builder = ChartBuilder::on(&main);
        builder
            .caption(title, (FONT, 20))
            .margin(12)
            .x_label_area_size(46)
            .y_label_area_size(70);
        let b = &mut builder;
        match (x.log, y.log) {
            (false, false) => {
                let mut c = b.build_cartesian_2d(xr, yr).map_err(err)?;
                grid.draw(&mut c, x, y, marker)?
            }
            (true, false) => {
                let mut c = b.build_cartesian_2d(xr.log_scale(), yr).map_err(err)?;
                grid.draw(&mut c, x, y, marker)?
            }
            (false, true) => {
                let mut c = b.build_cartesian_2d(xr, yr.log_scale()).map_err(err)?;
                grid.draw(&mut c, x, y, marker)?
            }
            (true, true) => {
                let mut c = b
                    .build_cartesian_2d(xr.log_scale(), yr.log_scale())
                    .map_err(err)?;
                grid.draw(&mut c, x, y, marker)?
            }
        }
        colour_bar(&bar, metric_label, grid.lo, grid.hi, grid.log_colours)
    })?;
    canvas.png()
}

/// A heat map's cells placed on their grid and coloured.
struct HeatGrid<'c> {
    cells: &'c [Cell],
    xs: Vec<f64>,
    ys: Vec<f64>,
    x_edges: Vec<f64>,
    y_edges: Vec<f64>,
    /// The values' extent ((0, 1) with none) and whether they are coloured in log scale.
    lo: f64,
    hi: f64,
    log_colours: bool,
}

impl<'c> HeatGrid<'c> {
    fn of(cells: &'c [Cell], x: &Axis, y: &Axis) -> Result<Self, PlotError> {
        let xs = distinct_sorted(cells.iter().map(|c| c.x));
        let ys = distinct_sorted(cells.iter().map(|c| c.y));
        if xs.is_empty() || ys.is_empty() {
            return Err(PlotError("no cells to draw".into()));
        }
        let values: Vec<f64> = cells.iter().filter_map(|c| c.value).collect();
        let (lo, hi) = if values.is_empty() {
            (0.0, 1.0)
        } else {
            (
                values.iter().copied().fold(f64::INFINITY, f64::min),
                values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        };
        Ok(HeatGrid {
            cells,
            x_edges: edges(&xs, x.log),
            y_edges: edges(&ys, y.log),
            xs,
            ys,
            lo,
            hi,
            log_colours: log_colours(lo, hi),
        })
    }

    fn fill_of(&self, v: f64) -> RGBColor {
        if self.log_colours {
            colour(v.ln(), self.lo.ln(), self.hi.ln())
        } else {
            colour(v, self.lo, self.hi)
        }
    }

    /// The axes, the cells (grey without a value, crossed when marked) and the marker.
    fn draw<'a, 'b: 'a, X: chart::Coord, Y: chart::Coord>(
        &self,
        chart: &mut chart::Ctx<'a, 'b, X, Y>,
        x: &Axis,
        y: &Axis,
        marker: Option<(f64, f64, &str)>,
    ) -> Result<(), PlotError> {
        let fx = |v: &f64| if x.log { log_tick(*v) } else { tick(*v) };
        let fy = |v: &f64| if y.log { log_tick(*v) } else { tick(*v) };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x.label.as_str())
            .y_desc(y.label.as_str())
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        let index = |v: f64, centres: &[f64]| centres.iter().position(|&c| c == v).unwrap_or(0);
        let (xe, ye) = (&self.x_edges, &self.y_edges);
        let mut rects = Vec::new();
        let mut crosses = Vec::new();
        for c in self.cells {
            let (i, j) = (index(c.x, &self.xs), index(c.y, &self.ys));
            let fill = c.value.map_or(RGBColor(190, 190, 190), |v| self.fill_of(v));
            let (x0, y0, x1, y1) = (xe[i], ye[j], xe[i + 1], ye[j + 1]);
            rects.push(Rectangle::new([(x0, y0), (x1, y1)], fill.filled()));
            if c.marked {
                crosses.push(PathElement::new(vec![(x0, y0), (x1, y1)], BLACK));
                crosses.push(PathElement::new(vec![(x0, y1), (x1, y0)], BLACK));
            }
        }
        chart.draw_series(rects).map_err(err)?;
        chart.draw_series(crosses).map_err(err)?;
        if let Some((mx, my, label)) = marker {
            let white = WHITE.stroke_width(2);
            chart
                .draw_series([Circle::new((mx, my), 7, white)])
                .map_err(err)?;
            chart
                .draw_series([Text::new(
                    label.to_string(),
                    (mx, my),
                    (FONT, 15).into_font().color(&WHITE).pos(
                        plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Left,
                            plotters::style::text_anchor::VPos::Bottom,
                        ),
                    ),
                )])
                .map_err(err)?;
        }
        Ok(())
    }
}

/// A vertical colour bar from `lo` to `hi` with its label, in log scale when `log`.
fn colour_bar(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    label: &str,
    lo: f64,
    hi: f64,
    log: bool,
) -> Result<(), PlotError> {
    let hi = if hi > lo { hi } else { lo + 1.0 };
    let mut chart = ChartBuilder::on(area);
    chart
        .margin_top(44)
        .margin_bottom(58)
        .margin_right(8)
        .y_label_area_size(70);
    let n = 100;
    macro_rules! body {
        ($chart:expr, $at:expr, $fmt:expr) => {{
            let mut chart = $chart.map_err(err)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .disable_x_axis()
                .y_desc(label)
                .y_label_formatter(&$fmt)
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .draw()
                .map_err(err)?;
            chart
                .draw_series((0..n).map(|k| {
                    let (a, b) = ($at(k as f64 / n as f64), $at((k + 1) as f64 / n as f64));
                    let c = ViridisRGB::get_color((k as f64 + 0.5) / n as f64);
                    Rectangle::new([(0.0, a), (1.0, b)], c.filled())
                }))
                .map_err(err)?;
        }};
    }
    if log {
        let at = |u: f64| (lo.ln() + u * (hi.ln() - lo.ln())).exp();
        body!(
            chart.build_cartesian_2d(0.0..1.0, (lo..hi).log_scale()),
            at,
            |v: &f64| log_tick(*v)
        );
    } else {
        let at = |u: f64| lo + u * (hi - lo);
        body!(chart.build_cartesian_2d(0.0..1.0, lo..hi), at, |v: &f64| {
            tick(*v)
        });
    }
    Ok(())
}

/// A run's point on a line plot: the parameter's value, the metric's (None: no value, e.g. a
/// fall) and whether the robot fell.
pub type Point = (f64, Option<f64>, bool);

/// The points sorted by their parameter's value.
fn sorted(points: &[Point]) -> Vec<Point> {
    let mut v = points.to_vec();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// The x axis's extent over `xs`, widened around a single value.
fn x_extent(xs: impl Iterator<Item = f64>) -> (f64, f64) {
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if x1 > x0 {
        (x0, x1)
    } else {
        (x0 * 0.9 - 0.5, x1 * 1.1 + 0.5)
    }
}

/// The extent of the points' values: (0, 1) with none, widened around a single value.
fn value_extent(points: &[Point]) -> (f64, f64) {
    let v: Vec<f64> = points.iter().filter_map(|p| p.1).collect();
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if v.is_empty() {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5 * lo.abs().max(1e-9), hi + 0.5 * hi.abs().max(1e-9))
    }
}

/// An extent with 5 % of it added at each end.
fn padded((lo, hi): (f64, f64)) -> (f64, f64) {
    (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
}

/// A metric against one parameter: a line through the runs, falls as red crosses.
pub fn line(
    title: &str,
    x: &Axis,
    metric_label: &str,
    points: &[Point],
    size: (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    use chart::{Chart, ChartAxis, ChartStyle, Mark, Series, Ticks};
    let pts = sorted(points);
    // padded when the values differ (one value, or none, is already widened)
    let values = || pts.iter().filter_map(|p| p.1);
    let differ = values().any(|v| Some(v) != values().next());
    let (lo, hi) = if differ {
        padded(value_extent(&pts))
    } else {
        value_extent(&pts)
    };
    let line: Vec<(f64, f64)> = pts.iter().filter_map(|p| p.1.map(|v| (p.0, v))).collect();
    let fell = pts
        .iter()
        .filter(|p| p.2)
        .map(|p| (p.0, p.1.unwrap_or(lo)))
        .collect();
    let series = |mark, colour, points| Series {
        label: String::new(),
        colour,
        mark,
        points,
    };
    Chart {
        title: title.into(),
        size,
        style: ChartStyle::WORKBENCH,
        x: ChartAxis {
            label: x.label.clone(),
            range: x_extent(pts.iter().map(|p| p.0)),
            log: x.log,
            ticks: Ticks::Short,
        },
        y: ChartAxis {
            label: metric_label.into(),
            range: (lo, hi),
            log: false,
            ticks: Ticks::Short,
        },
        verticals: vec![],
        series: vec![
            series(Mark::Line(2), BLUE, line.clone()),
            series(Mark::Dots(3), BLUE, line),
            series(Mark::Crosses(6, 2), RED, fell),
        ],
        legend: None,
    }
    .png()
}

/// Two metrics against one parameter, on a left and a right axis (a trade-off: what one
/// gains as the other is lost), with a legend. The right axis is logarithmic when its values
/// are positive and span more than a factor of 10; the left metric's falls are red crosses on
/// its axis.
pub fn two_lines(
    title: &str,
    x: &Axis,
    left: (&str, &[Point]),
    right: (&str, &[Point]),
    size: (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    let (a, b) = (sorted(left.1), sorted(right.1));
    let (x0, x1) = x_extent(a.iter().chain(&b).map(|p| p.0));
    let (la, ha) = padded(value_extent(&a));
    let (lb, hb) = value_extent(&b);
    // a lower threshold than the colour bar's: a trade-off's tail is what the plot is for
    let right_log = lb > 0.0 && hb / lb > 10.0;
    let (lb, hb) = if right_log {
        (lb / 1.15, hb * 1.15)
    } else {
        padded((lb, hb))
    };
    let line_of = |p: &[Point]| -> Vec<(f64, f64)> {
        p.iter().filter_map(|p| p.1.map(|v| (p.0, v))).collect()
    };
    let t = TradeOff {
        x,
        left: (left.0, line_of(&a)),
        right: (right.0, line_of(&b)),
        right_log,
        fell: a.iter().filter(|p| p.2).map(|p| p.0).collect(),
        left_floor: la,
    };
    let mut canvas = Canvas::new(size.0, size.1);
    canvas.draw(|root| {
        root.fill(&WHITE).map_err(err)?;
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(title, (FONT, 20))
            .margin(12)
            .x_label_area_size(46)
            .y_label_area_size(80)
            .right_y_label_area_size(80);
        let b = &mut builder;
        let (xr, yl, yr) = (x0..x1, la..ha, lb..hb);
        match (x.log, right_log) {
            (true, true) => t.draw(
                &mut b
                    .build_cartesian_2d(xr.clone().log_scale(), yl)
                    .map_err(err)?
                    .set_secondary_coord(xr.log_scale(), yr.log_scale()),
            ),
            (true, false) => t.draw(
                &mut b
                    .build_cartesian_2d(xr.clone().log_scale(), yl)
                    .map_err(err)?
                    .set_secondary_coord(xr.log_scale(), yr),
            ),
            (false, true) => t.draw(
                &mut b
                    .build_cartesian_2d(xr.clone(), yl)
                    .map_err(err)?
                    .set_secondary_coord(xr, yr.log_scale()),
            ),
            (false, false) => t.draw(
                &mut b
                    .build_cartesian_2d(xr.clone(), yl)
                    .map_err(err)?
                    .set_secondary_coord(xr, yr),
            ),
        }
    })?;
    canvas.png()
}

/// What [`two_lines`] draws: the left metric's line, the right one's, the falls.
struct TradeOff<'a> {
    x: &'a Axis,
    left: (&'a str, Vec<(f64, f64)>),
    right: (&'a str, Vec<(f64, f64)>),
    right_log: bool,
    /// The parameter's values of the runs that fell, crossed at `left_floor`.
    fell: Vec<f64>,
    left_floor: f64,
}

impl TradeOff<'_> {
    fn draw<'a, 'b: 'a, X: chart::Coord, X2: chart::Coord, Y2: chart::Coord>(
        &self,
        chart: &mut DualCoordChartContext<
            'a,
            BitMapBackend<'b>,
            Cartesian2d<X, RangedCoordf64>,
            Cartesian2d<X2, Y2>,
        >,
    ) -> Result<(), PlotError> {
        let x = self.x;
        let fx = |v: &f64| if x.log { log_tick(*v) } else { tick(*v) };
        let right_log = self.right_log;
        let fy2 = |v: &f64| if right_log { log_tick(*v) } else { tick(*v) };
        chart
            .configure_mesh()
            .x_desc(x.label.as_str())
            .y_desc(self.left.0)
            .x_label_formatter(&fx)
            .y_label_formatter(&|v: &f64| tick(*v))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        chart
            .configure_secondary_axes()
            .y_desc(self.right.0)
            .y_label_formatter(&fy2)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(err)?;
        let (line_a, line_b) = (&self.left.1, &self.right.1);
        let colour_b = RGBColor(200, 60, 30);
        chart
            .draw_series(LineSeries::new(line_a.clone(), BLUE.stroke_width(2)))
            .map_err(err)?
            .label(format!("{} (left)", self.left.0))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        chart
            .draw_series(line_a.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))
            .map_err(err)?;
        chart
            .draw_secondary_series(LineSeries::new(line_b.clone(), colour_b.stroke_width(2)))
            .map_err(err)?
            .label(format!("{} (right)", self.right.0))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour_b.stroke_width(2))
            });
        chart
            .draw_secondary_series(
                line_b
                    .iter()
                    .map(|&p| TriangleMarker::new(p, 4, colour_b.filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(
                self.fell
                    .iter()
                    .map(|&x| Cross::new((x, self.left_floor), 6, RED.stroke_width(2))),
            )
            .map_err(err)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperMiddle)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(300000.0), "3.0e5");
        assert_eq!(tick(12.0), "12");
        assert_eq!(tick(0.125), "0.125");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(log_tick(70.0), "");
        assert_eq!(log_tick(50.0), "50");
    }

    #[test]
    fn cell_edges_are_midpoints_and_geometric_on_a_log_axis() {
        assert_eq!(edges(&[1.0, 2.0, 4.0], false), vec![0.5, 1.5, 3.0, 5.0]);
        let e = edges(&[1.0, 4.0], true);
        assert!((e[1] - 2.0).abs() < 1e-12 && (e[0] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_heat_map_draws_its_colours_and_marks() {
        let cells: Vec<Cell> = (0..4)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| Cell {
                x: 1.0 + i as f64,
                y: 10.0 * (1 + j) as f64,
                value: if (i, j) == (3, 2) {
                    None
                } else {
                    Some((i + j) as f64)
                },
                marked: (i, j) == (3, 2),
            })
            .collect();
        let axis = |l: &str, log| Axis {
            label: l.into(),
            log,
        };
        let png = heat_map(
            "t",
            &axis("x (1/s)", false),
            &axis("y (m/s^2)", true),
            "v",
            &cells,
            Some((2.0, 20.0, "here")),
            (500, 400),
        )
        .unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (500, 400));
        // the lowest value's dark blue and the highest's yellow are both somewhere
        let has = |c: RGBColor| img.pixels().any(|p| p.0 == [c.0, c.1, c.2]);
        assert!(has(colour(0.0, 0.0, 4.0)) && has(colour(4.0, 0.0, 4.0)));
        assert!(
            has(RGBColor(190, 190, 190)),
            "the cell with no value is grey"
        );
    }
}
