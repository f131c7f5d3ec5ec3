//! Plots of result tables (a sweep's or a benchmark's CSV): one metric against another, one
//! line per value of a third column, written as SVG or PNG (plotters; the PNG's text in the
//! DejaVu Sans font compiled in, so no system fonts or libraries are needed).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;
use plotters::prelude::*;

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

/// The index of column `name` in `header`: an exact match, or the header's name before its
/// ` [unit]`.
fn column(header: &csv::StringRecord, name: &str, file: &Path) -> anyhow::Result<usize> {
    header
        .iter()
        .position(|h| h == name || h.split(" [").next() == Some(name))
        .with_context(|| {
            format!(
                "{}: no column `{name}`; columns: {}",
                file.display(),
                header.iter().collect::<Vec<_>>().join(", ")
            )
        })
}

/// The header of column `index` (with its unit), for an axis label: a metric's header carries
/// its unit; a varied scene key gets the unit of that key.
fn header_of(header: &csv::StringRecord, index: usize) -> String {
    let h = header.get(index).unwrap_or("");
    match scene_key_unit(h) {
        Some(unit) if !h.contains(" [") => format!("{h} [{unit}]"),
        _ => h.to_string(),
    }
}

/// The unit of a dotted scene key, for the keys one sweeps over.
fn scene_key_unit(key: &str) -> Option<&'static str> {
    let last = key.rsplit('.').next().unwrap_or(key);
    Some(match last {
        "dt" | "duration" | "step_time" | "fopid_memory" => "s",
        "mu" | "mu_kinetic" | "mu_static" | "mu_from" | "mu_to" | "substeps" | "margin" => "1",
        "v_max" | "speed" | "speed_after" | "v" => "m/s",
        "a_max" => "m/s²",
        "omega_max" | "omega" => "rad/s",
        "alpha_max" => "rad/s²",
        "angle_deg" | "uphill_heading_deg" => "°",
        "radius" | "half_size" => "m",
        "rate" => "Hz",
        "gravity" => "m/s²",
        _ => return None,
    })
}

/// Draws a plot with `draw(root, scale)` and writes it to `out`: SVG of `size`, or, if `out`
/// ends in `.png`, a PNG of twice that size with text and lines scaled by 2, so that it is
/// sharp at README width. (A macro: the drawing is generic over the backend.)
macro_rules! write_plot {
    ($out:expr, $size:expr, |$root:ident, $scale:ident| $draw:expr) => {{
        let out: &Path = $out;
        let (w, h): (u32, u32) = $size;
        // Text is measured with the font for SVG too.
        register_font();
        let bytes = if out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        {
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
        crate::output::write_atomically(out, bytes)?;
        Ok(())
    }};
}

/// RGB `pixels` of a `w` × `h` image as PNG bytes.
fn encode_png(out: &Path, w: u32, h: u32, pixels: Vec<u8>) -> anyhow::Result<Vec<u8>> {
    let image = image::RgbImage::from_raw(w, h, pixels).context("plot buffer size")?;
    let mut encoded = std::io::Cursor::new(Vec::new());
    image
        .write_to(&mut encoded, image::ImageOutputFormat::Png)
        .with_context(|| format!("cannot encode {}", out.display()))?;
    Ok(encoded.into_inner())
}

/// Reads `table` and plots `spec` to `out` (SVG, or PNG if `out` ends in `.png`).
pub fn plot_table(table: &Path, spec: &PlotSpec, out: &Path) -> anyhow::Result<()> {
    let mut reader = csv::Reader::from_path(table)
        .with_context(|| format!("cannot read {}", table.display()))?;
    let header = reader.headers()?.clone();
    let (xi, yi) = (
        column(&header, &spec.x, table)?,
        column(&header, &spec.y, table)?,
    );
    let si = spec
        .series
        .as_ref()
        .map(|s| column(&header, s, table))
        .transpose()?;
    let only = spec
        .only
        .iter()
        .map(|(c, v)| Ok((column(&header, c, table)?, v.as_str())))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut lines: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for (row, record) in reader.records().enumerate() {
        let record = record.with_context(|| format!("{}: row {}", table.display(), row + 2))?;
        if only.iter().any(|(i, v)| record.get(*i) != Some(*v)) {
            continue;
        }
        let value = |i: usize| record.get(i).and_then(|v| v.parse::<f64>().ok());
        let (Some(x), Some(y)) = (value(xi), value(yi)) else {
            continue;
        };
        let y = if spec.abs_y { y.abs() } else { y };
        if !(x.is_finite() && y.is_finite()) || (spec.log_x && x <= 0.0) || (spec.log_y && y <= 0.0)
        {
            continue;
        }
        let label = si
            .and_then(|i| record.get(i))
            .map(|v| format!("{} = {v}", header.get(si.unwrap_or(0)).unwrap_or("")))
            .unwrap_or_default();
        lines.entry(label).or_default().push((x, y));
    }
    let series: Vec<Series> = lines
        .into_iter()
        .map(|(label, mut points)| {
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            Series {
                label,
                points,
                dots_only: false,
            }
        })
        .collect();
    let y_label = if spec.abs_y {
        format!("|{}|", header_of(&header, yi))
    } else {
        header_of(&header, yi)
    };
    let title = if spec.title.is_empty() {
        format!("{y_label} against {}", header_of(&header, xi))
    } else {
        spec.title.clone()
    };
    line_plot(
        out,
        &title,
        &header_of(&header, xi),
        &y_label,
        (spec.log_x, spec.log_y),
        &series,
        &spec.points,
    )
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

/// Draws `series` (one line each, with markers) and labelled `points` to `out`: SVG, or PNG if
/// `out` ends in `.png` (written atomically either way).
pub fn line_plot(
    out: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    log: (bool, bool),
    series: &[Series],
    points: &[(String, f64, f64)],
) -> anyhow::Result<()> {
    write_plot!(out, (800, 500), |root, scale| draw_plot(
        root, scale, out, title, x_label, y_label, log, series, points
    ))
}

/// Draws the plot on `root`, its text and lines scaled by `scale`.
#[allow(clippy::too_many_arguments)]
fn draw_plot<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    scale: f64,
    out: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    (log_x, log_y): (bool, bool),
    series: &[Series],
    points: &[(String, f64, f64)],
) -> anyhow::Result<()> {
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(points.iter().map(|p| (p.1, p.2)))
        .collect();
    anyhow::ensure!(!all.is_empty(), "nothing to plot for {}", out.display());
    let (mut x0, mut x1) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (mut y0, mut y1) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    if log_x {
        anyhow::ensure!(x0 > 0.0, "a logarithmic x axis needs x > 0 (got {x0})");
        (x0, x1) = (x0 / 1.3, x1 * 1.3);
    } else {
        let pad = ((x1 - x0) * 0.05).max(1e-12);
        (x0, x1) = (x0 - pad, x1 + pad);
    }
    if log_y {
        anyhow::ensure!(y0 > 0.0, "a logarithmic y axis needs y > 0 (got {y0})");
        (y0, y1) = (y0 / 1.5, y1 * 1.5);
    } else {
        let pad = ((y1 - y0) * 0.08).max(y1.abs() * 0.05).max(1e-12);
        (y0, y1) = (if y0 >= 0.0 { 0.0 } else { y0 - pad }, y1 + pad);
    }

    let px = |v: f64| (v * scale).round() as u32;
    let font = |size: f64| ("sans-serif", size * scale);
    let draw = |e: DrawingAreaErrorKind<DB::ErrorType>| {
        anyhow::anyhow!("cannot draw {}: {e:?}", out.display())
    };
    root.fill(&WHITE).map_err(draw)?;
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(title, font(17.0))
        .margin(px(15.0))
        .x_label_area_size(px(50.0))
        .y_label_area_size(px(85.0));
    let palette = [&BLUE, &RED, &GREEN, &MAGENTA, &CYAN, &BLACK];
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .axis_desc_style(font(15.0))
                .label_style(font(12.0))
                .bold_line_style(BLACK.mix(0.15))
                .light_line_style(BLACK.mix(0.04))
                .draw()
                .map_err(draw)?;
            for (k, s) in series.iter().enumerate() {
                let color = palette[k % palette.len()];
                let dots = chart
                    .draw_series(
                        s.points
                            .iter()
                            .map(|p| Circle::new(*p, px(3.0), color.filled())),
                    )
                    .map_err(draw)?;
                if s.dots_only {
                    dots.label(s.label.clone()).legend(move |(x, y)| {
                        Circle::new((x + px(10.0) as i32, y), px(4.0), color.filled())
                    });
                    continue;
                }
                chart
                    .draw_series(LineSeries::new(
                        s.points.clone(),
                        color.stroke_width(px(2.0)),
                    ))
                    .map_err(draw)?
                    .label(s.label.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(
                            vec![(x, y), (x + px(20.0) as i32, y)],
                            color.stroke_width(px(2.0)),
                        )
                    });
            }
            for (label, x, y) in points {
                chart
                    .draw_series(std::iter::once(TriangleMarker::new(
                        (*x, *y),
                        px(6.0),
                        BLACK.filled(),
                    )))
                    .map_err(draw)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        label.clone(),
                        (*x, *y),
                        font(14.0),
                    )))
                    .map_err(draw)?;
            }
            if series.iter().any(|s| !s.label.is_empty()) {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .label_font(font(13.0))
                    .legend_area_size(px(30.0))
                    .border_style(BLACK)
                    .draw()
                    .map_err(draw)?;
            }
        }};
    }
    match (log_x, log_y) {
        (true, true) => finish!(
            builder
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(draw)?
        ),
        (true, false) => finish!(
            builder
                .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(draw)?
        ),
        (false, true) => finish!(
            builder
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(draw)?
        ),
        (false, false) => finish!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(draw)?),
    }
    root.present().map_err(draw)?;
    Ok(())
}

/// A dot plot of one figure per category (the categories down the left, the figure along the
/// bottom), one colour per series; each series' `points` are (category number from 1, value).
/// SVG, or PNG if `out` ends in `.png`.
pub fn category_plot(
    out: &Path,
    title: &str,
    categories: &[String],
    value_label: &str,
    series: &[Series],
) -> anyhow::Result<()> {
    let height = 140 + 40 * categories.len() as u32;
    write_plot!(out, (800, height), |root, scale| draw_categories(
        root,
        scale,
        out,
        title,
        categories,
        value_label,
        series
    ))
}

fn draw_categories<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    scale: f64,
    out: &Path,
    title: &str,
    categories: &[String],
    value_label: &str,
    series: &[Series],
) -> anyhow::Result<()> {
    let values: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .collect();
    anyhow::ensure!(!values.is_empty(), "nothing to plot for {}", out.display());
    let top = values.iter().fold(f64::NEG_INFINITY, |a, v| a.max(*v));
    let low = values.iter().fold(f64::INFINITY, |a, v| a.min(*v)).min(0.0);
    let x1 = top + (top - low).max(1e-12) * 0.08;
    let n = categories.len();
    let px = |v: f64| (v * scale).round() as u32;
    let font = |size: f64| ("sans-serif", size * scale);
    let draw = |e: DrawingAreaErrorKind<DB::ErrorType>| {
        anyhow::anyhow!("cannot draw {}: {e:?}", out.display())
    };
    root.fill(&WHITE).map_err(draw)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, font(17.0))
        .margin(px(15.0))
        .x_label_area_size(px(50.0))
        .y_label_area_size(px(300.0))
        .build_cartesian_2d(low..x1, 0.5..(n as f64 + 0.5))
        .map_err(draw)?;
    // Category k (from 1) is drawn at height n + 1 − k, so the first is on top.
    let name = |y: &f64| {
        let k = n as f64 + 1.0 - y;
        if (k - k.round()).abs() < 1e-6 && k >= 1.0 && k <= n as f64 {
            categories[k.round() as usize - 1].clone()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .x_desc(value_label)
        .axis_desc_style(font(15.0))
        .label_style(font(12.0))
        .y_labels(n + 1)
        .y_label_formatter(&name)
        .bold_line_style(BLACK.mix(0.15))
        .light_line_style(BLACK.mix(0.04))
        .draw()
        .map_err(draw)?;
    let palette = [&BLUE, &RED, &GREEN, &MAGENTA, &CYAN, &BLACK];
    for (k, s) in series.iter().enumerate() {
        let color = palette[k % palette.len()];
        let offset = (k as f64 - (series.len() as f64 - 1.0) / 2.0) * 0.15;
        chart
            .draw_series(s.points.iter().map(|&(c, v)| {
                Circle::new((v, n as f64 + 1.0 - c + offset), px(5.0), color.filled())
            }))
            .map_err(draw)?
            .label(s.label.clone())
            .legend(move |(x, y)| Circle::new((x + px(10.0) as i32, y), px(5.0), color.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .label_font(font(13.0))
        .border_style(BLACK)
        .draw()
        .map_err(draw)?;
    root.present().map_err(draw)?;
    Ok(())
}
