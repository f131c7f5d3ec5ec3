//! The axis ranges of a plot: always finite, never empty, never so wide or so narrow that the
//! tick computation of plotters loses its way.
//!
//! NOTE: plotters 0.3.7 finds a linear axis's ticks by dividing the range's decade
//! (`10^floor(log10(span))`) by 10 until enough ticks fit, and a logarithmic axis's by
//! multiplying from the first decade up to the end. An infinite span makes the decade
//! infinite, a span near the denormals makes it zero, and either makes the first loop spin for
//! ever (NaN tick counts never exceed the limit); a logarithmic range from 0 or to infinity
//! makes the second spin (0 × 10 = 0, ∞ ≤ ∞), and so does one whose end over start overflows
//! (its count of decades becomes `usize::MAX`, counted down one by one). Values are therefore
//! kept within ±1e300 on a linear axis and within 1e±150 on a logarithmic one, and ranges
//! padded relative to their magnitude, leaving orders of magnitude before overflow or
//! underflow.

use std::ops::Range;

/// The largest magnitude drawn on a linear axis.
pub const LARGEST: f64 = 1e300;
/// The smallest value drawn on a logarithmic axis.
pub const SMALLEST_ON_LOG: f64 = 1e-150;
/// The largest value drawn on a logarithmic axis (its ratio to [`SMALLEST_ON_LOG`], padded,
/// stays finite).
pub const LARGEST_ON_LOG: f64 = 1e150;

/// Whether `v` can be drawn on an axis, logarithmic if `log`.
pub fn plottable(v: f64, log: bool) -> bool {
    if log {
        (SMALLEST_ON_LOG..=LARGEST_ON_LOG).contains(&v)
    } else {
        v.is_finite() && v.abs() <= LARGEST
    }
}

/// Why a value cannot be drawn, for an error naming it (`None` if it can).
pub fn why_not_plottable(v: f64, log: bool) -> Option<String> {
    if plottable(v, log) {
        None
    } else if log {
        Some(format!(
            "got {v:e}, expected a number from {SMALLEST_ON_LOG:e} to {LARGEST_ON_LOG:e} on a logarithmic axis"
        ))
    } else {
        Some(format!(
            "got {v:e}, expected a finite number from -{LARGEST:e} to {LARGEST:e}"
        ))
    }
}

/// The smallest and largest of `values` (which must be plottable and not empty).
pub fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    })
}

/// The range of an axis whose values span `lo..=hi` (plottable): on a logarithmic axis, `lo`
/// divided and `hi` multiplied by `log_factor`; on a linear one, padded by `fraction` of the
/// span on each side, at least by `floor_of_hi` × |hi| above (0: none), and from 0 if
/// `from_zero` and every value is ≥ 0. Never empty, always finite.
pub fn axis_range(
    (lo, hi): (f64, f64),
    log: bool,
    log_factor: f64,
    fraction: f64,
    floor_of_hi: f64,
    from_zero: bool,
) -> Range<f64> {
    if log {
        return lo / log_factor..hi * log_factor;
    }
    let magnitude = lo.abs().max(hi.abs());
    // The span is at most 2e300: no overflow. A relative floor keeps an axis of equal large
    // values from being narrower than the resolution of its numbers.
    let pad = ((hi - lo) * fraction)
        .max(hi.abs() * floor_of_hi)
        .max(magnitude * 1e-9)
        .max(1e-12);
    let start = if from_zero && lo >= 0.0 {
        0.0
    } else {
        lo - pad
    };
    start..hi + pad
}

/// The ticks of a logarithmic axis over `range`: its powers of ten; where they are fewer than
/// four, their 2× and 5× too; where those are fewer than three, every multiple 1–9 of a power of ten in the
/// range (plotters' own give none on an axis within a decade, 2..8 or 0.012..0.09).
pub fn log_ticks(range: &Range<f64>) -> Vec<f64> {
    let (lo, hi) = (range.start, range.end);
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let first = lo.log10().floor() as i32;
    let last = hi.log10().ceil() as i32;
    let within = |multiples: &[f64]| -> Vec<f64> {
        (first..=last)
            .flat_map(|e| multiples.iter().map(move |m| m * 10f64.powi(e)))
            // Printed as the powers of ten they stand for (1e-5, not 1.0000000000000001e-5).
            .map(tick_value)
            .filter(|v| *v >= lo * (1.0 - 1e-12) && *v <= hi * (1.0 + 1e-12))
            .collect()
    };
    // Long axes: every power of ten would crowd the axis; keep at most about ten of them.
    if last - first > 12 {
        let every = ((last - first) / 10).max(1);
        return (first..=last)
            .filter(|e| e % every == 0)
            .map(|e| tick_value(10f64.powi(e)))
            .filter(|v| *v >= lo && *v <= hi)
            .collect();
    }
    for (multiples, enough) in [
        (&[1.0][..], 4),
        (&[1.0, 2.0, 5.0], 3),
        (&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0], 3),
    ] {
        let ticks = within(multiples);
        if ticks.len() >= enough {
            return ticks;
        }
    }
    within(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
}

/// `v` rounded to 12 significant digits: what a tick stands for, without the float noise of
/// the arithmetic that made it (0.1 + 0.2 is 0.30000000000000004).
fn tick_value(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// A tick's label: its value to 12 significant digits, trailing zeros dropped; in scientific
/// notation below 1e-4 and from 1e6 in magnitude (`2.5e-5`, `1e6`).
pub fn tick_label(v: f64) -> String {
    let v = tick_value(v);
    if v == 0.0 {
        return "0".into();
    }
    let magnitude = v.abs();
    if !(1e-4..1e6).contains(&magnitude) {
        let text = format!("{v:e}");
        return text;
    }
    let decimals = (11 - magnitude.log10().floor() as i32).clamp(0, 15) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::coord::combinators::{IntoLogRange, LogCoord};
    use plotters::coord::ranged1d::Ranged;
    use plotters::coord::types::RangedCoordf64;

    /// How many key points plotters computes for `range`, linear or logarithmic.
    fn ticks(range: Range<f64>, log: bool) -> usize {
        if log {
            let coord: LogCoord<f64> = range.log_scale().into();
            coord.key_points(20usize).len()
        } else {
            let coord: RangedCoordf64 = range.into();
            coord.key_points(20usize).len()
        }
    }

    #[test]
    fn log_axes_within_a_decade_get_ticks_and_labels_carry_no_float_noise() {
        for range in [
            2.0..8.0,
            0.012..0.09,
            0.1..1.0,
            0.3..5.0,
            1e-6..1e-3,
            0.7..70.0,
        ] {
            let ticks = log_ticks(&range);
            assert!(ticks.len() >= 3, "{range:?}: {ticks:?}");
            assert!(ticks.iter().all(|t| range.contains(t) || *t == range.end));
        }
        assert_eq!(log_ticks(&(2.0..8.0)), [2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        assert_eq!(log_ticks(&(1e-6..1e-3)), [1e-6, 1e-5, 1e-4, 1e-3]);
        assert_eq!(
            log_ticks(&(0.09..11.0)),
            [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0]
        );
        assert!(log_ticks(&(1e-150..1e150)).len() <= 12);
        assert_eq!(tick_label(0.1 + 0.2), "0.3");
        assert_eq!(tick_label(3.0 * 0.1), "0.3");
        assert_eq!(tick_label(1.0), "1");
        assert_eq!(tick_label(-2.5), "-2.5");
        assert_eq!(tick_label(0.00015), "0.00015");
        assert_eq!(tick_label(2.5e-5), "2.5e-5");
        assert_eq!(tick_label(1e-5 * 3.0), "3e-5");
        assert_eq!(tick_label(1.0e6), "1e6");
        assert_eq!(tick_label(123456.0), "123456");
        assert_eq!(tick_label(0.0), "0");
    }

    #[test]
    fn extreme_values_give_finite_ranges_whose_ticks_plotters_can_count() {
        let extremes = [
            -LARGEST,
            LARGEST,
            1e-300,
            SMALLEST_ON_LOG,
            LARGEST_ON_LOG,
            5e-324,
            0.0,
            -0.0,
            1.0,
            1e20,
            -7.5,
            f64::MAX,
            f64::NAN,
            f64::INFINITY,
        ];
        assert!(!plottable(f64::MAX, false) && !plottable(0.0, true));
        assert!(why_not_plottable(f64::INFINITY, false).is_some());
        // plotters spins for ever on a bad range: bound the check instead of hanging the suite.
        let (done, checked) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for &a in &extremes {
                for &b in &extremes {
                    for log in [false, true] {
                        if !(plottable(a, log) && plottable(b, log)) {
                            continue;
                        }
                        let range =
                            axis_range(bounds([a, b].into_iter()), log, 1.5, 0.08, 0.05, true);
                        assert!(
                            range.start.is_finite()
                                && range.end.is_finite()
                                && range.start < range.end,
                            "{a} {b} log {log}: {range:?}"
                        );
                        let n = ticks(range.clone(), log);
                        assert!(n <= 5000, "{a} {b} log {log}: {range:?} gave {n} ticks");
                    }
                }
            }
            let _ = done.send(());
        });
        checked
            .recv_timeout(std::time::Duration::from_secs(60))
            .expect("the ticks of every range are counted (a panic is shown above; no answer is a spin)");
    }
}
