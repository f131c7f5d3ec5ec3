//! The plots a tune draws in its folder (PNG and SVG): convergence, the Pareto front of the
//! first two objectives, and the validation's metrics per case, tuned against default.

use std::path::{Path, PathBuf};

use super::outputs::{self, ValidationRow, metric, validation_metrics};
use super::{Evaluation, TuneSpec};
use crate::metrics::Metrics;
use crate::plot::{LinePlot, Series};

/// Draws the plots (PNG and SVG): the best so far against evaluations, the Pareto front of
/// the first two objectives, and the validation's first objective metric, tuned against
/// default. Returns the files written and the warnings for the ones that could not be drawn.
pub fn write_plots(
    spec: &TuneSpec,
    evaluations: &[Evaluation],
    validation: &[ValidationRow],
    dir: &Path,
) -> (Vec<PathBuf>, Vec<String>) {
    let units = Metrics::headers();
    let mut written = Vec::new();
    let mut warnings = Vec::new();
    let mut draw = |stem: &str, f: &dyn Fn(&Path) -> anyhow::Result<()>| {
        for ext in ["png", "svg"] {
            let out = dir.join(format!("{stem}.{ext}"));
            match f(&out) {
                Ok(()) => written.push(out),
                Err(e) => warnings.push(format!("plot {}: {e:#}", out.display())),
            }
        }
    };
    let lines = convergence_lines(spec, evaluations);
    draw("convergence", &|out| {
        LinePlot {
            title: &format!(
                "{}: best feasible so far, relative to the default gains",
                spec.name
            ),
            x_label: "evaluation",
            y_label: "best so far / default [1]",
            log: (false, true),
            series: &lines,
            points: &[],
            failed: &[],
        }
        .write(out)
    });
    if spec.objectives.len() >= 2 {
        let (a, b) = (&spec.objectives[0], &spec.objectives[1]);
        let label = |o: &super::Objective| format!("{} [{}]", o.name(), units.unit_of(&o.metric));
        let (all, front, marks) = pareto_series(evaluations, a, b);
        draw("pareto", &|out| {
            LinePlot {
                title: &format!("{}: {} against {}", spec.name, b.name(), a.name()),
                x_label: &label(a),
                y_label: &label(b),
                log: (true, true),
                series: &[all.clone(), front.clone()],
                points: &marks,
                failed: &[],
            }
            .write(out)
        });
    }
    for m in validation_metrics(spec)
        .iter()
        .filter(|_| !validation.is_empty())
    {
        let (cases, series) = validation_series(validation, m);
        draw(&format!("validation_{m}"), &|out| {
            crate::plot::category_plot(
                out,
                &format!("{}: {m}, default and tuned gains, per case", spec.name),
                &cases,
                &format!("{m} [{}]", units.unit_of(m)),
                &series,
            )
        });
    }
    (written, warnings)
}

/// The feasible candidates and the Pareto front of objectives `a` and `b` (positive points
/// only: log axes), and the marks of the default and the tuned gains.
fn pareto_series(
    evaluations: &[Evaluation],
    a: &super::Objective,
    b: &super::Objective,
) -> (Series, Series, Vec<(String, f64, f64)>) {
    let defaults = evaluations.first();
    let all = Series {
        label: "feasible candidates".into(),
        points: evaluations
            .iter()
            .filter(|e| e.feasible())
            .map(|e| (e.objectives[0], e.objectives[1]))
            .filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite())
            .collect(),
        dots_only: true,
    };
    let mut front: Vec<(f64, f64)> = pareto_front_of_two(evaluations);
    front.retain(|p| p.0 > 0.0 && p.1 > 0.0);
    front.sort_by(|p, q| p.0.total_cmp(&q.0));
    let front = Series {
        label: format!("Pareto front of {} and {}", a.name(), b.name()),
        points: front,
        dots_only: false,
    };
    let mut marks = Vec::new();
    if let Some(d) = defaults {
        marks.push(("default".to_string(), d.objectives[0], d.objectives[1]));
    }
    if let Some(t) = outputs::best(evaluations) {
        marks.push(("tuned".to_string(), t.objectives[0], t.objectives[1]));
    }
    (all, front, marks)
}

/// The best feasible score so far, and each objective's best so far, against evaluations,
/// relative to the defaults (the first evaluation); positive points only (a log axis).
fn convergence_lines(spec: &TuneSpec, evaluations: &[Evaluation]) -> Vec<Series> {
    let defaults = evaluations.first();
    let mut lines = vec![Series {
        label: "weighted score".into(),
        points: Vec::new(),
        dots_only: false,
    }];
    for o in &spec.objectives {
        lines.push(Series {
            label: o.name(),
            points: Vec::new(),
            dots_only: false,
        });
    }
    let mut best = vec![f64::INFINITY; spec.objectives.len() + 1];
    for e in evaluations.iter().filter(|e| e.feasible()) {
        best[0] = best[0].min(e.score);
        for (j, v) in e.objectives.iter().enumerate() {
            best[j + 1] = best[j + 1].min(*v);
        }
        for (j, line) in lines.iter_mut().enumerate() {
            let scale = if j == 0 {
                defaults.map_or(1.0, |d| d.score)
            } else {
                defaults.map_or(1.0, |d| d.objectives[j - 1])
            };
            let v = best[j] / scale;
            if v.is_finite() {
                line.points.push((e.index as f64, v));
            }
        }
    }
    for l in &mut lines {
        l.points.retain(|p| p.1 > 0.0);
    }
    lines.retain(|l| !l.points.is_empty());
    lines
}

/// The validation's metric `m` per case (numbered from 1), default and tuned, and the cases'
/// labels.
fn validation_series(validation: &[ValidationRow], m: &str) -> (Vec<String>, [Series; 2]) {
    let series = |tuned: bool| Series {
        label: if tuned { "tuned" } else { "default" }.into(),
        points: validation
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let s = if tuned { &r.tuned } else { &r.default };
                ((i + 1) as f64, metric(s, m))
            })
            .filter(|p| p.1.is_finite())
            .collect(),
        dots_only: true,
    };
    let cases: Vec<String> = validation
        .iter()
        .enumerate()
        .map(|(i, r)| {
            format!(
                "{} {}{}",
                i + 1,
                r.case,
                if r.held_out { " (held out)" } else { "" }
            )
        })
        .collect();
    (cases, [series(false), series(true)])
}

/// The Pareto front of the first two objectives alone.
fn pareto_front_of_two(evaluations: &[Evaluation]) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = evaluations
        .iter()
        .filter(|e| e.feasible())
        .map(|e| (e.objectives[0], e.objectives[1]))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    pts.iter()
        .filter(|p| {
            !pts.iter()
                .any(|q| q.0 <= p.0 && q.1 <= p.1 && (q.0 < p.0 || q.1 < p.1))
        })
        .copied()
        .collect()
}
