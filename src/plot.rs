//! Plots of result tables (a sweep's or a benchmark's CSV): one metric against another, one
//! line per value of a third column, written as SVG or PNG (plotters; the PNG's text in the
//! DejaVu Sans font compiled in, so no system fonts or libraries are needed).

use std::path::Path;

use anyhow::Context;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;

mod layout;
mod range;
mod table;

pub use categories::category_plot;
pub use range::{LARGEST, LARGEST_ON_LOG, SMALLEST_ON_LOG, log_ticks, tick_label};
pub use table::{NoColumn, plot_table, plot_table_to_output_file};

use range::{axis_range, bounds, plottable, why_not_plottable};

/// The image format of a plot file, from its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotFormat {
    /// `.svg`, or no extension (`/dev/stdout`).
    Svg,
    /// `.png`.
    Png,
}

impl PlotFormat {
    /// The format of `out`: `.svg` (or none) or `.png`, in any case; another extension is
    /// refused rather than given SVG bytes under a misleading name.
    pub fn of(out: &Path) -> anyhow::Result<PlotFormat> {
        match out
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
        {
            None => Ok(PlotFormat::Svg),
            Some(e) if e == "svg" => Ok(PlotFormat::Svg),
            Some(e) if e == "png" => Ok(PlotFormat::Png),
            Some(e) => anyhow::bail!(
                "{}: cannot write a plot as .{}, expected a file ending in .svg or .png",
                out.display(),
                crate::input::shorten(&e, 20)
            ),
        }
    }
}

/// What to plot from a table.
#[derive(Debug, Clone)]
pub struct PlotSpec {
    /// Column on the x axis (its name, with or without the ` [unit]` of the header).
    pub x: String,
    /// Column on the y axis.
    pub y: String,
    /// Column whose values make one line each; none: one line.
    pub series: Option<String>,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Plot |y|.
    pub abs_y: bool,
    /// Title; empty: "y against x".
    pub title: String,
    /// Extra labelled points (label, x, y), e.g. other engines' figures.
    pub points: Vec<(String, f64, f64)>,
    /// Only the rows whose column (first) has this value (second).
    pub only: Vec<(String, String)>,
}

/// One line of a plot.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Its points, in order of x.
    pub points: Vec<(f64, f64)>,
    /// Draw the points only, not the line through them (a scatter).
    pub dots_only: bool,
}

/// Draws a plot with `draw(root, scale)` and returns its bytes in `format`: SVG of `size`,
/// or a PNG of twice that size with text and lines scaled by 2, so that it is sharp at README
/// width; `out` names it in errors. (A macro: the drawing is generic over the backend.)
macro_rules! render_plot {
    ($out:expr, $format:expr, $size:expr, |$root:ident, $scale:ident| $draw:expr) => {{
        let out: &Path = $out;
        let (w, h): (u32, u32) = $size;
        // Text is measured with the font for SVG too.
        register_font();
        let bytes = if $format == PlotFormat::Png {
            let (w, h) = (2 * w, 2 * h);
            let mut pixels = vec![0u8; (w * h * 3) as usize];
            {
                let $root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
                let $scale = 2.0;
                $draw?;
            }
            encode_png(out, w, h, pixels)?
        } else {
            let mut svg = String::new();
            {
                let $root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
                let $scale = 1.0;
                $draw?;
            }
            svg.into_bytes()
        };
        anyhow::Ok(bytes)
    }};
}

// After `render_plot!`, which it uses.
mod categories;

/// RGB `pixels` of a `w` × `h` image as PNG bytes.
fn encode_png(out: &Path, w: u32, h: u32, pixels: Vec<u8>) -> anyhow::Result<Vec<u8>> {
    let image = image::RgbImage::from_raw(w, h, pixels).context("plot buffer size")?;
    let mut encoded = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut encoded, image::ImageFormat::Png)
        .with_context(|| format!("cannot encode {}", out.display()))?;
    Ok(encoded.into_inner())
}

/// The font of every plot's text, registered once for the PNG backend.
fn register_font() {
    static REGISTERED: std::sync::Once = std::sync::Once::new();
    REGISTERED.call_once(|| {
        let font: &'static [u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
        // The bytes are a valid TrueType font, compiled in.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, font);
    });
}

/// A plot of lines and labelled points: `series` (one line each, with markers, or dots only)
/// and `points` (a black triangle and its label each), on linear or logarithmic axes.
#[derive(Debug, Clone, Copy)]
pub struct LinePlot<'a> {
    /// The caption.
    pub title: &'a str,
    /// The x axis' description.
    pub x_label: &'a str,
    /// The y axis' description.
    pub y_label: &'a str,
    /// Logarithmic (x, y) axes.
    pub log: (bool, bool),
    /// The lines.
    pub series: &'a [Series],
    /// Labelled points (label, x, y), e.g. other engines' figures.
    pub points: &'a [(String, f64, f64)],
    /// Runs that did not complete (diverged, tipped over), drawn apart as crosses: their
    /// figures are not those of the law's tracking.
    pub failed: &'a [(f64, f64)],
}

impl LinePlot<'_> {
    /// Writes the plot to `out`, a file of an output folder, atomically: SVG, or PNG if `out`
    /// ends in `.png` (see [`PlotFormat::of`]). Series points that cannot be drawn
    /// (non-finite, beyond ±[`LARGEST`], not positive on a logarithmic axis) are left out;
    /// such a labelled point is an error naming it.
    pub fn write(&self, out: &Path) -> anyhow::Result<()> {
        let bytes = self.render(out, PlotFormat::of(out)?)?;
        crate::output::write_atomically(out, bytes)?;
        Ok(())
    }

    /// The bytes of the plot in `format`; `out` names it in errors.
    fn render(&self, out: &Path, format: PlotFormat) -> anyhow::Result<Vec<u8>> {
        let log = self.log;
        for (label, x, y) in self.points {
            for (axis, v, on_log) in [("x", *x, log.0), ("y", *y, log.1)] {
                if let Some(why) = why_not_plottable(v, on_log) {
                    anyhow::bail!(
                        "{}: point `{}`: {axis}: {why}",
                        out.display(),
                        crate::input::shorten(label, 80)
                    );
                }
            }
        }
        let series: Vec<Series> = (self.series.iter())
            .map(|s| Series {
                points: (s.points.iter().copied())
                    .filter(|p| plottable(p.0, log.0) && plottable(p.1, log.1))
                    .collect(),
                ..s.clone()
            })
            .collect();
        let failed: Vec<(f64, f64)> = (self.failed.iter().copied())
            .filter(|p| plottable(p.0, log.0) && plottable(p.1, log.1))
            .collect();
        let points = layout::merge_coinciding(self.points);
        let plot = LinePlot {
            series: &series,
            failed: &failed,
            points: &points,
            ..*self
        };
        render_plot!(out, format, (800, 500), |root, scale| plot
            .draw(root, &Pen { scale, out }))
    }

    /// Draws the plot on `root`: the axes' ranges and scales, then [`LinePlot::draw_on`].
    /// Every point is plottable (checked by [`LinePlot::render`]).
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
        pen: &Pen,
    ) -> anyhow::Result<()> {
        let all: Vec<(f64, f64)> = (self.series.iter())
            .flat_map(|s| s.points.iter().copied())
            .chain(self.points.iter().map(|p| (p.1, p.2)))
            .chain(self.failed.iter().copied())
            .collect();
        anyhow::ensure!(!all.is_empty(), "nothing to plot for {}", pen.out.display());
        let (log_x, log_y) = self.log;
        // The ranges are finite and not empty: every point is plottable.
        let x = axis_range(
            bounds(all.iter().map(|p| p.0)),
            log_x,
            1.3,
            0.05,
            0.0,
            false,
        );
        let y = axis_range(
            bounds(all.iter().map(|p| p.1)),
            log_y,
            1.5,
            0.08,
            0.05,
            true,
        );
        let error = pen.error::<DB>();
        root.fill(&WHITE).map_err(&error)?;
        let mut builder = ChartBuilder::on(&root);
        // Room on the left for the widest tick label and the axis title beside it, on the
        // right for the last x label's half.
        builder
            .caption(self.title, pen.font(17.0))
            .margin(pen.px(15.0))
            .margin_right(pen.px(30.0))
            .x_label_area_size(pen.px(50.0))
            .y_label_area_size(pen.px(layout::label_area(&y, log_y)));
        let corner = layout::legend_corner(self, &x, &y);
        // One arm per pair of axis scales: the chart's coordinate type differs in each. Log
        // axes take their ticks from `log_ticks`.
        let log_scale =
            |r: &std::ops::Range<f64>| r.clone().log_scale().with_key_points(log_ticks(r));
        match (log_x, log_y) {
            (true, true) => self.draw_on(
                builder
                    .build_cartesian_2d(log_scale(&x), log_scale(&y))
                    .map_err(&error)?,
                pen,
                corner,
            ),
            (true, false) => self.draw_on(
                builder
                    .build_cartesian_2d(log_scale(&x), y)
                    .map_err(&error)?,
                pen,
                corner,
            ),
            (false, true) => self.draw_on(
                builder
                    .build_cartesian_2d(x, log_scale(&y))
                    .map_err(&error)?,
                pen,
                corner,
            ),
            (false, false) => self.draw_on(
                builder.build_cartesian_2d(x, y).map_err(&error)?,
                pen,
                corner,
            ),
        }?;
        root.present().map_err(&error)?;
        Ok(())
    }

    /// Draws the grid, the lines, the labelled points and the legend on `chart`.
    fn draw_on<'a, DB, X, Y>(
        &self,
        mut chart: ChartContext<'a, DB, Cartesian2d<X, Y>>,
        pen: &Pen,
        corner: SeriesLabelPosition,
    ) -> anyhow::Result<()>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let error = pen.error::<DB>();
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .axis_desc_style(pen.font(15.0))
            .label_style(pen.font(12.0))
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .bold_line_style(BLACK.mix(0.15))
            .light_line_style(BLACK.mix(0.04))
            .draw()
            .map_err(&error)?;
        let (dot, dash) = (pen.px(4.0), pen.px(20.0));
        let legend_x = pen.px(10.0) as i32;
        // Series that share points would hide one another: each earlier one is drawn wider,
        // so that it shows as a band around the later ones where they coincide.
        let overlapping = layout::overlapping(self.series);
        let n = self.series.len();
        for (k, s) in self.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let wider = if overlapping {
                (n - 1 - k).min(4) as f64
            } else {
                0.0
            };
            let (marker, width) = (pen.px(3.0 + 0.8 * wider), pen.px(2.0 + 1.2 * wider));
            let dots = chart
                .draw_series((s.points.iter()).map(|p| Circle::new(*p, marker, color.filled())))
                .map_err(&error)?;
            if s.dots_only {
                dots.label(s.label.clone())
                    .legend(move |(x, y)| Circle::new((x + legend_x, y), dot, color.filled()));
                continue;
            }
            chart
                .draw_series(LineSeries::new(s.points.clone(), color.stroke_width(width)))
                .map_err(&error)?
                .label(s.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(
                        vec![(x, y), (x + dash as i32, y)],
                        color.stroke_width(width),
                    )
                });
        }
        for (label, x, y) in self.points {
            let at = (*x, *y);
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    at,
                    pen.px(6.0),
                    BLACK.filled(),
                )))
                .map_err(&error)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    label.clone(),
                    at,
                    pen.font(14.0),
                )))
                .map_err(&error)?;
        }
        if !self.failed.is_empty() {
            let (cross, stroke) = (pen.px(6.0), pen.px(2.0));
            chart
                .draw_series(
                    (self.failed.iter()).map(|p| Cross::new(*p, cross, BLACK.stroke_width(stroke))),
                )
                .map_err(&error)?
                .label("did not complete (diverged, tipped over, …)")
                .legend(move |(x, y)| {
                    Cross::new((x + legend_x, y), cross, BLACK.stroke_width(stroke))
                });
        }
        if self.series.iter().any(|s| !s.label.is_empty()) || !self.failed.is_empty() {
            pen.legend(&mut chart.configure_series_labels())
                .position(corner)
                .draw()
                .map_err(&error)?;
        }
        Ok(())
    }
}

/// The colours of a plot's series, in order.
const PALETTE: [&RGBColor; 6] = [&BLUE, &RED, &GREEN, &MAGENTA, &CYAN, &BLACK];

/// Sizes and fonts scaled for the backend (×2 for PNG), and the plot's name for errors.
struct Pen<'a> {
    scale: f64,
    out: &'a Path,
}

impl Pen<'_> {
    /// Every plot's legend style: a white box with a black border, its labels at 13 pt.
    fn legend<'b, 'c, DB: DrawingBackend + 'b, CT: plotters::coord::CoordTranslate>(
        &self,
        labels: &'c mut plotters::chart::SeriesLabelStyle<'b, 'c, DB, CT>,
    ) -> &'c mut plotters::chart::SeriesLabelStyle<'b, 'c, DB, CT> {
        labels
            .background_style(WHITE.mix(0.8))
            .label_font(self.font(13.0))
            .legend_area_size(self.px(30.0))
            .border_style(BLACK)
    }

    /// `v` pixels at the plot's scale.
    fn px(&self, v: f64) -> u32 {
        (v * self.scale).round() as u32
    }

    /// The plot font at `size` points, scaled.
    fn font(&self, size: f64) -> (&'static str, f64) {
        ("sans-serif", size * self.scale)
    }

    /// A drawing error of backend `DB` as an error naming the plot.
    fn error<DB: DrawingBackend>(
        &self,
    ) -> impl Fn(DrawingAreaErrorKind<DB::ErrorType>) -> anyhow::Error + '_ {
        |e| anyhow::anyhow!("cannot draw {}: {e:?}", self.out.display())
    }
}
