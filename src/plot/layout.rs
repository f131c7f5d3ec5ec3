//! Where a plot's parts go: room for the tick labels, the legend's corner, and whether
//! series overlap (and are drawn as bands).

use std::ops::Range;

use plotters::coord::ranged1d::Ranged;
use plotters::prelude::SeriesLabelPosition;

use super::range::{log_ticks, tick_label};
use super::{LinePlot, Series};

/// Whether two series share a point (to 1e-9 of the larger coordinate).
pub(super) fn overlapping(series: &[Series]) -> bool {
    let same = |a: &(f64, f64), b: &(f64, f64)| {
        let close = |u: f64, v: f64| (u - v).abs() <= 1e-9 * u.abs().max(v.abs()).max(1e-300);
        close(a.0, b.0) && close(a.1, b.1)
    };
    series.iter().enumerate().any(|(k, s)| {
        series[k + 1..]
            .iter()
            .any(|t| s.points.iter().any(|p| t.points.iter().any(|q| same(p, q))))
    })
}

/// The corner of the plot where the legend covers the fewest points: of the four boxes
/// a legend of this many entries takes (in the axes' own scales), the emptiest; the upper
/// right on a tie.
pub(super) fn legend_corner(
    plot: &LinePlot,
    x: &Range<f64>,
    y: &Range<f64>,
) -> SeriesLabelPosition {
    let unit = |v: f64, r: &Range<f64>, log: bool| {
        if log {
            (v.ln() - r.start.ln()) / (r.end.ln() - r.start.ln())
        } else {
            (v - r.start) / (r.end - r.start)
        }
    };
    let entries = plot.series.len() + usize::from(!plot.failed.is_empty());
    let (width, height) = (0.45, (0.07 * entries as f64 + 0.05).min(0.9));
    let points: Vec<(f64, f64)> = (plot.series.iter())
        .flat_map(|s| s.points.iter().copied())
        .chain(plot.failed.iter().copied())
        .map(|p| (unit(p.0, x, plot.log.0), unit(p.1, y, plot.log.1)))
        .collect();
    let covered = |right: bool, upper: bool| {
        points
            .iter()
            .filter(|(u, v)| {
                (if right {
                    *u >= 1.0 - width
                } else {
                    *u <= width
                }) && (if upper {
                    *v >= 1.0 - height
                } else {
                    *v <= height
                })
            })
            .count()
    };
    [
        (SeriesLabelPosition::UpperRight, covered(true, true)),
        (SeriesLabelPosition::UpperLeft, covered(false, true)),
        (SeriesLabelPosition::LowerRight, covered(true, false)),
        (SeriesLabelPosition::LowerLeft, covered(false, false)),
    ]
    .into_iter()
    .min_by_key(|(_, n)| *n)
    .map_or(SeriesLabelPosition::UpperRight, |(p, _)| p)
}

/// Width of the y label area (px at scale 1): the widest tick label of `range` and the axis
/// title beside it.
pub(super) fn label_area(range: &Range<f64>, log: bool) -> f64 {
    use plotters::coord::types::RangedCoordf64;
    let ticks: Vec<f64> = if log {
        log_ticks(range)
    } else {
        RangedCoordf64::from(range.clone()).key_points(10usize)
    };
    let widest = ticks
        .iter()
        .map(|v| tick_label(*v).chars().count())
        .max()
        .unwrap_or(4);
    (7.5 * widest as f64 + 45.0).clamp(70.0, 220.0)
}

/// Labelled points with one label per place: points at the same place share it
/// (`default, tuned`), instead of two labels written over each other.
pub(super) fn merge_coinciding(points: &[(String, f64, f64)]) -> Vec<(String, f64, f64)> {
    let mut merged: Vec<(String, f64, f64)> = Vec::with_capacity(points.len());
    for (label, x, y) in points {
        match merged.iter_mut().find(|(_, mx, my)| mx == x && my == y) {
            Some((shared, _, _)) => {
                shared.push_str(", ");
                shared.push_str(label);
            }
            None => merged.push((label.clone(), *x, *y)),
        }
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(points: &[(f64, f64)]) -> Series {
        Series {
            label: "s".into(),
            points: points.to_vec(),
            dots_only: false,
        }
    }

    fn plot<'a>(series: &'a [Series], failed: &'a [(f64, f64)]) -> LinePlot<'a> {
        LinePlot {
            title: "",
            x_label: "",
            y_label: "",
            log: (false, false),
            series,
            points: &[],
            failed,
        }
    }

    #[test]
    fn the_legend_goes_where_the_data_is_not() {
        let (x, y) = (0.0..1.0, 0.0..1.0);
        // A line rising to the upper right: the legend leaves that corner.
        let rising = [series(&[(0.0, 0.0), (0.5, 0.5), (0.9, 0.95), (0.95, 0.9)])];
        let corner = legend_corner(&plot(&rising, &[]), &x, &y);
        assert!(
            !matches!(corner, SeriesLabelPosition::UpperRight),
            "{corner:?}"
        );
        // Data only low on the right: upper right is free.
        let low = [series(&[(0.6, 0.05), (0.9, 0.1)])];
        let corner = legend_corner(&plot(&low, &[]), &x, &y);
        assert!(
            matches!(corner, SeriesLabelPosition::UpperRight),
            "{corner:?}"
        );
        // Failed runs count as data too.
        let corner = legend_corner(&plot(&low, &[(0.95, 0.95), (0.9, 0.98)]), &x, &y);
        assert!(
            !matches!(corner, SeriesLabelPosition::UpperRight),
            "{corner:?}"
        );
    }

    #[test]
    fn labelled_points_at_one_place_share_a_label() {
        let points = [
            ("default".to_string(), 0.006, 36.0),
            ("tuned".to_string(), 0.006, 36.0),
            ("mujoco".to_string(), 0.01, 40.0),
        ];
        let merged = merge_coinciding(&points);
        assert_eq!(merged.len(), 2);
        assert_eq!(merged[0].0, "default, tuned");
    }

    #[test]
    fn series_that_share_a_point_overlap() {
        let a = series(&[(0.1, 2.0), (0.2, 3.0)]);
        let b = series(&[(0.1, 2.5), (0.2, 3.0)]);
        let c = series(&[(0.1, 2.5), (0.2, 3.5)]);
        assert!(overlapping(&[a.clone(), b.clone()]));
        assert!(!overlapping(&[a, c]));
        assert!(!overlapping(&[b]));
    }

    #[test]
    fn the_label_area_fits_the_widest_tick_label() {
        assert!(label_area(&(0.0..1.0), false) < label_area(&(0.0..0.000_3), false));
        assert!(label_area(&(1e-6..1e-3), true) >= 70.0);
    }
}
