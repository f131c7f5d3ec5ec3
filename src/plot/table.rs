//! Plots of a CSV table: its columns found by name, its rows turned into lines.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;

use super::range::plottable;
use super::{LinePlot, PlotFormat, PlotSpec, Series};
use crate::input::{TABLE_LIMIT, read_bytes, shorten};

/// A column asked for that the table does not have: bad input, not a failure to plot.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct NoColumn(String);

/// The index of column `name` in `header`: an exact match, or the header's name before its
/// ` [unit]`.
fn column(header: &csv::StringRecord, name: &str, file: &Path) -> anyhow::Result<usize> {
    crate::input::column_index(header, name).ok_or_else(|| {
        NoColumn(format!(
            "{}: no column `{}`; columns: {}",
            file.display(),
            shorten(name, 80),
            shorten(&header.iter().collect::<Vec<_>>().join(", "), 600)
        ))
        .into()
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
        "angle_deg" | "uphill_heading_deg" | "grade_deg" | "heading_deg" => "°",
        "radius" | "half_size" => "m",
        "rate" => "Hz",
        "gravity" => "m/s²",
        _ => return None,
    })
}

/// Reads `table` and plots `spec` to `out`, a file of an output folder (a sweep's plots):
/// written atomically, replacing whatever is under that name (see [`crate::output`]).
pub fn plot_table(table: &Path, spec: &PlotSpec, out: &Path) -> anyhow::Result<()> {
    let format = PlotFormat::of(out)?;
    crate::output::write_atomically(out, render_table(table, spec, out, format)?)?;
    Ok(())
}

/// Reads `table` and plots `spec` to `out`, a file the user named (`twmr plot --out`): a bad
/// extension or a path that cannot take an output is refused before the table is read, and
/// the plot is written by [`crate::output::write_output_file`] (through a link, into a device).
pub fn plot_table_to_output_file(table: &Path, spec: &PlotSpec, out: &Path) -> anyhow::Result<()> {
    let format = PlotFormat::of(out)?;
    crate::output::output_target(out)?;
    crate::output::write_output_file(out, render_table(table, spec, out, format)?)?;
    Ok(())
}

/// The plot of `spec` from `table` (a regular file of at most [`TABLE_LIMIT`] bytes), as the
/// bytes of `format`; `out` names the plot in errors.
fn render_table(
    table: &Path,
    spec: &PlotSpec,
    out: &Path,
    format: PlotFormat,
) -> anyhow::Result<Vec<u8>> {
    let bytes = read_bytes(table, TABLE_LIMIT, "a table")?;
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let header = reader
        .headers()
        .with_context(|| format!("{}: header", table.display()))?
        .clone();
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
    let status = header.iter().position(|h| h == "status");
    let mut lines: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    let mut failed = Vec::new();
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
        // Missing, non-finite and out-of-range figures (a failed run's, a zero on a log axis)
        // are left out of the plot, as an empty cell is.
        if !(plottable(x, spec.log_x) && plottable(y, spec.log_y)) {
            continue;
        }
        // A run that diverged or tipped over is drawn apart, not as a point of its line.
        if status
            .and_then(|i| record.get(i))
            .is_some_and(|s| !s.is_empty() && s != "completed")
        {
            failed.push((x, y));
            continue;
        }
        let label = si
            .and_then(|i| record.get(i))
            .map(|v| {
                format!(
                    "{} = {}",
                    header.get(si.unwrap_or(0)).unwrap_or(""),
                    shorten(v, 80)
                )
            })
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
    LinePlot {
        title: &title,
        x_label: &header_of(&header, xi),
        y_label: &y_label,
        log: (spec.log_x, spec.log_y),
        series: &series,
        points: &spec.points,
        failed: &failed,
    }
    .render(out, format)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn svg_of(rows: &str) -> String {
        let dir = tempfile::tempdir().expect("temp dir");
        let table = dir.path().join("table.csv");
        std::fs::write(
            &table,
            format!("ground.mu,rmse_position [m],status\n{rows}"),
        )
        .expect("write");
        let spec = PlotSpec {
            x: "ground.mu".into(),
            y: "rmse_position".into(),
            series: None,
            log_x: false,
            log_y: false,
            abs_y: false,
            title: String::new(),
            points: Vec::new(),
            only: Vec::new(),
        };
        let out = dir.path().join("plot.svg");
        String::from_utf8(render_table(&table, &spec, &out, PlotFormat::Svg).expect("renders"))
            .expect("utf-8")
    }

    #[test]
    fn runs_that_did_not_complete_are_drawn_apart() {
        let completed = svg_of("0.1,0.5,completed\n0.2,0.4,completed\n0.3,0.3,completed\n");
        assert!(!completed.contains("did not complete"));
        let one_diverged = svg_of("0.1,0.5,completed\n0.2,40.0,diverged\n0.3,0.3,completed\n");
        assert!(one_diverged.contains("did not complete (diverged, tipped over, …)"));
        // The line joins the completed runs only: its path has two points, not three.
        let polyline = |svg: &str| {
            svg.lines()
                .filter(|l| l.contains("<polyline"))
                .map(|l| l.matches(',').count())
                .max()
                .unwrap_or(0)
        };
        assert_eq!(polyline(&completed), 3);
        assert_eq!(polyline(&one_diverged), 2);
    }
}
