//! The one line chart: every PNG plot that is not a heat map (the report's time series, the
//! sweep's metric against one parameter, the tuner's convergence) is a [`Chart`], described
//! by its axes, its series, vertical event lines and a legend, and drawn by [`Chart::png`].
//! Its look comes from a [`ChartStyle`]: the report's or the workbench's.

use super::{err, log_tick, tick, Canvas, PlotError, FONT};
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;

/// How a series is drawn, and its sample in the legend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mark {
    /// A solid line of this width (px).
    Line(u32),
    /// A dashed line (7 px on, 5 off) of this width.
    Dashed(u32),
    /// A cross of this size and line width at each point.
    Crosses(i32, u32),
    /// A filled dot of this radius at each point.
    Dots(u32),
}

/// A line or markers of a chart; an empty label keeps it out of the legend.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub colour: RGBColor,
    pub mark: Mark,
    pub points: Vec<(f64, f64)>,
}

/// A vertical line across the chart (an event's time), 1 px; its label goes into the legend
/// once, however many lines carry it.
#[derive(Debug, Clone)]
pub struct Vertical {
    pub x: f64,
    pub label: String,
    pub colour: RGBColor,
    pub dashed: bool,
}

/// An axis's tick labels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ticks {
    /// plotters' own labels.
    Default,
    /// [`tick`] (or, on a log axis, 1, 2 and 5 times a power of ten only).
    Short,
    /// The decimals a twentieth of the axis's span needs, and no "-0" (the report's).
    Span,
    /// Whole numbers (a count).
    Whole,
    /// The number as Rust prints it.
    Plain,
}

/// One axis: its label, extent and scale.
#[derive(Debug, Clone)]
pub struct ChartAxis {
    pub label: String,
    pub range: (f64, f64),
    pub log: bool,
    pub ticks: Ticks,
}

impl ChartAxis {
    fn label_of(&self, v: f64) -> String {
        match self.ticks {
            Ticks::Default => format!("{v}"), // not used: plotters labels these itself
            Ticks::Short if self.log => log_tick(v),
            Ticks::Short => tick(v),
            Ticks::Span => span_tick(v, self.range.1 - self.range.0),
            Ticks::Whole => format!("{v:.0}"),
            Ticks::Plain => format!("{v}"),
        }
    }
}

/// The chart's look: fonts, margins, the grid, the legend's box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartStyle {
    pub caption_px: u32,
    pub margin_px: u32,
    pub x_label_area_px: u32,
    pub y_label_area_px: u32,
    pub tick_px: u32,
    pub axis_label_px: u32,
    /// The grid's fine and bold lines; `None`: plotters' own.
    pub grid: Option<(RGBColor, RGBColor)>,
    /// The legend's background (white at this opacity), border and font size.
    pub legend_opacity: f64,
    pub legend_border: RGBColor,
    pub legend_px: u32,
}

impl ChartStyle {
    /// The report's plots: small, two side by side, a light grid.
    pub const REPORT: ChartStyle = ChartStyle {
        caption_px: 19,
        margin_px: 10,
        x_label_area_px: 40,
        y_label_area_px: 64,
        tick_px: 13,
        axis_label_px: 15,
        grid: Some((RGBColor(238, 238, 238), RGBColor(215, 215, 215))),
        legend_opacity: 0.9,
        legend_border: RGBColor(200, 200, 200),
        legend_px: 13,
    };
    /// The workbench's plots (the sweep's, the tuner's): 900 x 600.
    pub const WORKBENCH: ChartStyle = ChartStyle {
        caption_px: 20,
        margin_px: 12,
        x_label_area_px: 46,
        y_label_area_px: 80,
        tick_px: 14,
        axis_label_px: 16,
        grid: None,
        legend_opacity: 0.8,
        legend_border: BLACK,
        legend_px: 14,
    };
}

/// A line chart.
#[derive(Debug, Clone)]
pub struct Chart {
    pub title: String,
    pub size: (u32, u32),
    pub style: ChartStyle,
    pub x: ChartAxis,
    pub y: ChartAxis,
    /// Drawn first, under the series.
    pub verticals: Vec<Vertical>,
    pub series: Vec<Series>,
    /// Where the legend goes; `None`: no legend.
    pub legend: Option<SeriesLabelPosition>,
}

/// A chart's drawing context on any of the four scales (linear or log on each axis).
pub type Ctx<'a, 'b, X, Y> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>;

/// One axis's coordinate, linear or logarithmic: plotters' types differ, the code does not.
pub trait Coord: Ranged<ValueType = f64> + ValueFormatter<f64> {}
impl<T: Ranged<ValueType = f64> + ValueFormatter<f64>> Coord for T {}

impl Chart {
    /// The chart as PNG bytes.
    pub fn png(&self) -> Result<Vec<u8>, PlotError> {
        let (x0, x1) = self.x.range;
        let (y0, y1) = self.y.range;
        let st = &self.style;
        let mut canvas = Canvas::new(self.size.0, self.size.1);
        canvas.draw(|root| {
            root.fill(&WHITE).map_err(err)?;
            let mut builder = ChartBuilder::on(root);
            builder
                .caption(&self.title, (FONT, st.caption_px))
                .margin(st.margin_px)
                .x_label_area_size(st.x_label_area_px)
                .y_label_area_size(st.y_label_area_px);
            let b = &mut builder;
            match (self.x.log, self.y.log) {
                (false, false) => {
                    self.body(&mut b.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?)
                }
                (true, false) => self.body(
                    &mut b
                        .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                        .map_err(err)?,
                ),
                (false, true) => self.body(
                    &mut b
                        .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                        .map_err(err)?,
                ),
                (true, true) => self.body(
                    &mut b
                        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                        .map_err(err)?,
                ),
            }
        })?;
        canvas.png()
    }

    /// The grid, the verticals, the series and the legend on a built chart.
    fn body<'a, 'b: 'a, X: Coord, Y: Coord>(
        &self,
        chart: &mut Ctx<'a, 'b, X, Y>,
    ) -> Result<(), PlotError> {
        self.mesh(chart)?;
        self.draw_verticals(chart)?;
        self.draw_series(chart)?;
        if let Some(position) = &self.legend {
            let st = &self.style;
            chart
                .configure_series_labels()
                .position(position.clone())
                .background_style(WHITE.mix(st.legend_opacity))
                .border_style(st.legend_border)
                .label_font((FONT, st.legend_px))
                .draw()
                .map_err(err)?;
        }
        Ok(())
    }

    /// The axes, their labels and the grid.
    fn mesh<'a, 'b: 'a, X: Coord, Y: Coord>(
        &self,
        chart: &mut Ctx<'a, 'b, X, Y>,
    ) -> Result<(), PlotError> {
        let st = &self.style;
        let (fx, fy) = (|v: &f64| self.x.label_of(*v), |v: &f64| self.y.label_of(*v));
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(self.x.label.as_str())
            .y_desc(self.y.label.as_str())
            .label_style((FONT, st.tick_px))
            .axis_desc_style((FONT, st.axis_label_px));
        if self.x.ticks != Ticks::Default {
            mesh.x_label_formatter(&fx);
        }
        if self.y.ticks != Ticks::Default {
            mesh.y_label_formatter(&fy);
        }
        if let Some((light, bold)) = st.grid {
            mesh.light_line_style(light).bold_line_style(bold);
        }
        mesh.draw().map_err(err)
    }

    /// The vertical lines, each label into the legend once.
    fn draw_verticals<'a, 'b: 'a, X: Coord, Y: Coord>(
        &self,
        chart: &mut Ctx<'a, 'b, X, Y>,
    ) -> Result<(), PlotError> {
        let (y0, y1) = self.y.range;
        let mut labelled = std::collections::BTreeSet::new();
        for v in &self.verticals {
            let style = v.colour.stroke_width(1);
            let pts = vec![(v.x, y0), (v.x, y1)];
            let drawn = if v.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 5, 4, style))
            } else {
                chart.draw_series(LineSeries::new(pts, style))
            }
            .map_err(err)?;
            if labelled.insert(v.label.clone()) {
                let (c, dashed) = (v.colour, v.dashed);
                drawn
                    .label(v.label.as_str())
                    .legend(move |(x, y)| legend_line(x, y, c, dashed, 1));
            }
        }
        Ok(())
    }

    /// The series, each with its sample in the legend unless its label is empty.
    fn draw_series<'a, 'b: 'a, X: Coord, Y: Coord>(
        &self,
        chart: &mut Ctx<'a, 'b, X, Y>,
    ) -> Result<(), PlotError> {
        for s in &self.series {
            let c = s.colour;
            let pts = s.points.iter().copied();
            let drawn = match s.mark {
                Mark::Line(w) => chart.draw_series(LineSeries::new(pts, c.stroke_width(w))),
                Mark::Dashed(w) => {
                    chart.draw_series(DashedLineSeries::new(pts, 7, 5, c.stroke_width(w)))
                }
                Mark::Crosses(size, w) => chart
                    .draw_series(pts.map(|p| Cross::new(p, size, c.stroke_width(w)).into_dyn())),
                Mark::Dots(r) => {
                    chart.draw_series(pts.map(|p| Circle::new(p, r, c.filled()).into_dyn()))
                }
            }
            .map_err(err)?;
            if s.label.is_empty() {
                continue;
            }
            let mark = s.mark;
            drawn
                .label(s.label.as_str())
                .legend(move |(x, y)| match mark {
                    Mark::Line(w) => legend_line(x, y, c, false, w),
                    Mark::Dashed(w) => legend_line(x, y, c, true, w),
                    Mark::Crosses(size, w) => {
                        Cross::new((x + 10, y), size - 1, c.stroke_width(w)).into_dyn()
                    }
                    Mark::Dots(r) => Circle::new((x + 10, y), r, c.filled()).into_dyn(),
                });
        }
        Ok(())
    }
}

/// A tick's label with the decimals a twentieth of `span` needs, and no "-0".
pub fn span_tick(v: f64, span: f64) -> String {
    let decimals = (-(span / 20.0).log10()).ceil().clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// A legend's sample line, 20 pixels long.
fn legend_line<DB: DrawingBackend>(
    x: i32,
    y: i32,
    c: RGBColor,
    dashed: bool,
    width: u32,
) -> DynElement<'static, DB, (i32, i32)> {
    let pts = vec![(x, y), (x + 20, y)];
    if dashed {
        plotters::element::DashedPathElement::new(pts, 4, 3, c.stroke_width(width)).into_dyn()
    } else {
        PathElement::new(pts, c.stroke_width(width)).into_dyn()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn span_ticks_have_the_decimals_of_the_range() {
        assert_eq!(span_tick(-0.00001, 0.4), "0.00");
        assert_eq!(span_tick(0.05, 0.4), "0.05");
        assert_eq!(span_tick(0.5, 4.0), "0.5");
        assert_eq!(span_tick(6.0, 12.0), "6.0");
        assert_eq!(span_tick(20.0, 40.0), "20");
    }

    /// Every mark and a vertical on every scale draws, and the picture is the chart's size.
    #[test]
    fn every_mark_draws_on_every_scale() {
        for (xlog, ylog) in [(false, false), (true, false), (false, true), (true, true)] {
            let axis = |log| ChartAxis {
                label: "a".into(),
                range: (1.0, 10.0),
                log,
                ticks: Ticks::Short,
            };
            let pts = vec![(1.0, 2.0), (5.0, 3.0), (9.0, 8.0)];
            let series = [
                Mark::Line(2),
                Mark::Dashed(2),
                Mark::Crosses(6, 3),
                Mark::Dots(3),
            ]
            .into_iter()
            .map(|mark| Series {
                label: format!("{mark:?}"),
                colour: BLUE,
                mark,
                points: pts.clone(),
            })
            .collect();
            let chart = Chart {
                title: "t".into(),
                size: (300, 200),
                style: ChartStyle::REPORT,
                x: axis(xlog),
                y: axis(ylog),
                verticals: vec![Vertical {
                    x: 4.0,
                    label: "event".into(),
                    colour: RED,
                    dashed: true,
                }],
                series,
                legend: Some(SeriesLabelPosition::UpperLeft),
            };
            let png = chart.png().unwrap();
            let img = image::load_from_memory(&png).unwrap();
            assert_eq!((img.width(), img.height()), (300, 200));
        }
    }
}
