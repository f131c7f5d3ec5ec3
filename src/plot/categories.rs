//! A dot plot of one figure per category: a tune's cases down the left, default and tuned
//! gains along the bottom.

use std::path::Path;

use plotters::prelude::*;

use super::range::{axis_range, bounds, plottable};
use super::{PALETTE, Pen, PlotFormat, Series, encode_png, register_font, tick_label};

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
    let format = PlotFormat::of(out)?;
    let bytes = render_plot!(out, format, (800, height), |root, scale| draw_categories(
        root,
        &Pen { scale, out },
        title,
        categories,
        value_label,
        series
    ))?;
    crate::output::write_atomically(out, bytes)?;
    Ok(())
}

fn draw_categories<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    pen: &Pen,
    title: &str,
    categories: &[String],
    value_label: &str,
    series: &[Series],
) -> anyhow::Result<()> {
    let values: Vec<f64> = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| plottable(*v, false))
        .collect();
    anyhow::ensure!(
        !values.is_empty(),
        "nothing to plot for {}",
        pen.out.display()
    );
    let (low, top) = bounds(values.iter().copied());
    let low = low.min(0.0);
    let x1 = axis_range((low, top), false, 1.0, 0.08, 0.0, true).end;
    let n = categories.len();
    let error = pen.error::<DB>();
    root.fill(&WHITE).map_err(&error)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, pen.font(17.0))
        .margin(pen.px(15.0))
        .x_label_area_size(pen.px(50.0))
        .y_label_area_size(pen.px(300.0))
        .build_cartesian_2d(low..x1, 0.5..(n as f64 + 0.5))
        .map_err(&error)?;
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
        .axis_desc_style(pen.font(15.0))
        .label_style(pen.font(12.0))
        .y_labels(n + 1)
        .y_label_formatter(&name)
        .x_label_formatter(&|v| tick_label(*v))
        .bold_line_style(BLACK.mix(0.15))
        .light_line_style(BLACK.mix(0.04))
        .draw()
        .map_err(&error)?;
    let (dot, legend_x) = (pen.px(5.0), pen.px(10.0) as i32);
    for (k, s) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let offset = (k as f64 - (series.len() as f64 - 1.0) / 2.0) * 0.15;
        chart
            .draw_series(
                s.points
                    .iter()
                    .filter(|p| plottable(p.1, false))
                    .map(|&(c, v)| {
                        Circle::new((v, n as f64 + 1.0 - c + offset), dot, color.filled())
                    }),
            )
            .map_err(&error)?
            .label(s.label.clone())
            .legend(move |(x, y)| Circle::new((x + legend_x, y), dot, color.filled()));
    }
    pen.legend(&mut chart.configure_series_labels())
        .draw()
        .map_err(&error)?;
    root.present().map_err(&error)?;
    Ok(())
}
