//! Scoring candidates: each case's run as the objectives see it, a candidate's objectives,
//! violation and [`Feasibility`], and the [`Evaluator`] the optimizers call, which scores
//! each candidate once and logs them a generation at a time.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use super::{Aggregate, Tune, outputs};
use crate::sample::Status;
use crate::summary::Summary;

/// How a case's run went: it ran to a [`Status`], or its scene could not be made.
#[derive(Debug, Clone, PartialEq)]
pub enum CaseRun {
    /// It ran and ended so.
    Ran(Status),
    /// It could not run (the candidate's scene is not valid): the error, on one line
    /// without commas (it goes into the log's status column).
    Failed(String),
}

impl std::fmt::Display for CaseRun {
    /// As the log's status column writes it: the status's name, or `error: …`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CaseRun::Ran(status) => f.write_str(status.name()),
            CaseRun::Failed(error) => write!(f, "error: {error}"),
        }
    }
}

/// How a case's run came out, in the units the objectives need.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResult {
    /// How it went.
    pub run: CaseRun,
    /// Each objective's metric in this case.
    pub metrics: Vec<f64>,
    /// The longer of the two wheels' slip times (s).
    pub slip_time: f64,
}

impl CaseResult {
    /// Whether the run went to its end: only then are its figures comparable.
    pub fn completed(&self) -> bool {
        self.run == CaseRun::Ran(Status::Completed)
    }
}

/// Whether a candidate is feasible, and if not, why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Feasibility {
    /// Every case completed within the constraints, with every objective defined.
    Feasible,
    /// Why not, one reason per case and constraint (`tipped_over in circle`, `slips 0.80 s >
    /// 0.5 s in circle`).
    Infeasible(Vec<String>),
}

impl Feasibility {
    /// From the reasons found: feasible if there are none.
    pub fn of(reasons: Vec<String>) -> Self {
        if reasons.is_empty() {
            Feasibility::Feasible
        } else {
            Feasibility::Infeasible(reasons)
        }
    }

    /// As the log's status column reads: `ok`, or the reasons joined by `; `.
    pub fn parse(text: &str) -> Self {
        if text == "ok" {
            Feasibility::Feasible
        } else {
            Feasibility::Infeasible(text.split("; ").map(String::from).collect())
        }
    }
}

impl std::fmt::Display for Feasibility {
    /// As the log's status column writes it: `ok`, or the reasons joined by `; `.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Feasibility::Feasible => f.write_str("ok"),
            Feasibility::Infeasible(reasons) => f.write_str(&reasons.join("; ")),
        }
    }
}

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Its place in the log (0: the default parameters).
    pub index: usize,
    /// The optimizer's generation (0: the defaults; 1: the first population).
    pub generation: usize,
    /// The parameters' values, in the spec's order.
    pub values: Vec<f64>,
    /// Each objective over the cases (NaN if a run did not complete).
    pub objectives: Vec<f64>,
    /// Σ weight · objective / scale (the file's, or the objective with the defaults): what
    /// CMA-ES minimises and what picks the result from a Pareto front.
    pub score: f64,
    /// How far from feasible: 1 per case that did not complete, plus the seconds of slip
    /// beyond the limit; 0 means feasible.
    pub violation: f64,
    /// Feasible, or why not (the log's `status` column).
    pub feasibility: Feasibility,
}

impl Evaluation {
    /// No run failed and no constraint is broken.
    pub fn feasible(&self) -> bool {
        self.feasibility == Feasibility::Feasible
    }

    pub(super) fn evaluated(&self) -> Evaluated {
        Evaluated {
            objectives: self.objectives.clone(),
            violation: self.violation,
            feasibility: self.feasibility.clone(),
        }
    }
}

impl Tune {
    /// What the objectives need of a case's summary.
    pub(super) fn case_result(&self, summary: &Summary) -> CaseResult {
        let columns = summary.metrics.columns();
        CaseResult {
            run: CaseRun::Ran(summary.status.clone()),
            metrics: self
                .spec
                .objectives
                .iter()
                .map(|o| columns.value_of(&o.metric).unwrap_or(f64::NAN))
                .collect(),
            slip_time: summary.metrics.slip_time[0].max(summary.metrics.slip_time[1]),
        }
    }

    /// Scores `values` on every case (in parallel); `None` if interrupted.
    pub(super) fn evaluate_values(
        &self,
        values: &[f64],
        interrupt: &AtomicBool,
    ) -> Option<Evaluated> {
        if interrupt.load(Ordering::Relaxed) {
            return None;
        }
        let results: Vec<anyhow::Result<Summary>> = self
            .cases
            .par_iter()
            .map(|c| self.run_case(c, values, interrupt))
            .collect();
        self.combine_runs(results)
    }

    /// A candidate's evaluation from its cases' runs; `None` if one was interrupted.
    pub(super) fn combine_runs(
        &self,
        runs: impl IntoIterator<Item = anyhow::Result<Summary>>,
    ) -> Option<Evaluated> {
        let mut cases = Vec::new();
        for r in runs {
            match r {
                Ok(summary) if summary.status == Status::Interrupted => return None,
                Ok(summary) => cases.push(self.case_result(&summary)),
                Err(e) => cases.push(CaseResult {
                    run: CaseRun::Failed(format!("{e:#}").replace(['\n', ','], " ")),
                    metrics: vec![f64::NAN; self.spec.objectives.len()],
                    slip_time: f64::NAN,
                }),
            }
        }
        Some(self.combine(&cases))
    }

    /// The objectives, violation and feasibility of a candidate from its cases.
    pub(super) fn combine(&self, cases: &[CaseResult]) -> Evaluated {
        // A run that ended early has figures of a shorter run (less slip, less torque
        // variation): not comparable, so its objectives are not defined.
        let comparable = |c: &CaseResult, i: usize| {
            if c.completed() {
                c.metrics[i]
            } else {
                f64::NAN
            }
        };
        let objectives: Vec<f64> = self
            .spec
            .objectives
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let values = cases.iter().map(|c| comparable(c, i));
                match o.over {
                    Aggregate::Max => values.fold(f64::NEG_INFINITY, |a, v| {
                        if v.is_nan() || a.is_nan() {
                            f64::NAN
                        } else {
                            a.max(v)
                        }
                    }),
                    Aggregate::Mean => values.sum::<f64>() / cases.len() as f64,
                }
            })
            .collect();
        let mut violation = 0.0;
        let mut reasons = Vec::new();
        for (c, prepared) in cases.iter().zip(&self.cases) {
            if !c.completed() {
                violation += 1.0;
                reasons.push(format!("{} in {}", c.run, prepared.case.label));
            } else if let Some(limit) = self.spec.constraints.max_slip_time
                && c.slip_time > limit
            {
                violation += c.slip_time - limit;
                reasons.push(format!(
                    "slips {:.2} s > {limit} s in {}",
                    c.slip_time, prepared.case.label
                ));
            }
            for (o, v) in self.spec.objectives.iter().zip(&c.metrics) {
                if c.completed() && !v.is_finite() {
                    violation += 1.0;
                    reasons.push(format!(
                        "{} is not defined in {} (is the run long enough?)",
                        o.metric, prepared.case.label
                    ));
                }
            }
        }
        Evaluated {
            objectives,
            violation,
            feasibility: Feasibility::of(reasons),
        }
    }

    /// Each objective's scale in the score: the file's, or its value with the default
    /// parameters (1 if that is 0 or not finite).
    pub(super) fn scales(&self, defaults: &Evaluated) -> Vec<f64> {
        defaults
            .objectives
            .iter()
            .zip(&self.spec.objectives)
            .map(|(v, o)| {
                if let Some(s) = o.scale {
                    s
                } else if v.is_finite() && v.abs() > 1e-9 {
                    v.abs()
                } else {
                    1.0
                }
            })
            .collect()
    }
}

/// A candidate's figures before it has a place in the log.
#[derive(Debug, Clone)]
pub(super) struct Evaluated {
    objectives: Vec<f64>,
    violation: f64,
    feasibility: Feasibility,
}

/// The f64 bits of parameter values: the key of the evaluations known.
pub(super) fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// What the optimizers call: scores candidates, once each, and logs them a generation at a
/// time in the order the optimizer gives.
pub struct Evaluator<'a> {
    pub(super) tune: &'a Tune,
    pub(super) interrupt: &'a AtomicBool,
    /// Every evaluation known (logged, or of the generation in progress), by its values.
    pub(super) known: Mutex<HashMap<Vec<u64>, Evaluation>>,
    pub(super) committed: Mutex<Committed>,
    pub(super) done: AtomicUsize,
    /// Set when the log could not be written.
    pub(super) failed: AtomicBool,
    pub(super) scales: Mutex<Option<Vec<f64>>>,
    pub(super) on_evaluated: &'a (dyn Fn(usize, f64) + Sync),
}

pub(super) struct Committed {
    pub(super) log: outputs::Log,
    pub(super) evaluations: Vec<Evaluation>,
    /// The indices in `evaluations`.
    pub(super) indices: std::collections::HashSet<usize>,
    pub(super) best: f64,
}

impl Evaluator<'_> {
    /// The evaluation of `values` (from the log, or run now); `None` once interrupted.
    pub fn evaluate(&self, values: &[f64]) -> Option<Evaluation> {
        // Once stopped, nothing more is scored, not even from the log: an optimizer that
        // goes on after an interruption (moors does) must not commit anything.
        if self.stopped() {
            return None;
        }
        let key = bits(values);
        if let Some(e) = self.known.lock().unwrap().get(&key) {
            return Some(e.clone());
        }
        let evaluated = self.tune.evaluate_values(values, self.interrupt)?;
        let score = self.score(&evaluated.objectives);
        let e = Evaluation {
            index: usize::MAX,
            generation: 0,
            values: values.to_vec(),
            objectives: evaluated.objectives,
            score,
            violation: evaluated.violation,
            feasibility: evaluated.feasibility,
        };
        self.known.lock().unwrap().insert(key, e.clone());
        Some(e)
    }

    /// The evaluations of `rows` (a generation): those not known yet run together, a batch of
    /// runs per world when the tune is batched ([`Tune::with_batch`]), else each alone in
    /// parallel. `None` for each once interrupted.
    pub fn evaluate_all(&self, rows: &[Vec<f64>]) -> Vec<Option<Evaluation>> {
        if self.tune.batch > 1 && !self.stopped() {
            let mut todo: Vec<Vec<f64>> = Vec::new();
            {
                let known = self.known.lock().unwrap();
                for v in rows {
                    if !known.contains_key(&bits(v)) && !todo.iter().any(|t| bits(t) == bits(v)) {
                        todo.push(v.clone());
                    }
                }
            }
            let evaluated = self.tune.evaluate_many(&todo, self.interrupt);
            let mut known = self.known.lock().unwrap();
            for (values, evaluated) in todo.iter().zip(evaluated) {
                let Some(evaluated) = evaluated else { continue };
                let score = self.score(&evaluated.objectives);
                known.insert(
                    bits(values),
                    Evaluation {
                        index: usize::MAX,
                        generation: 0,
                        values: values.clone(),
                        objectives: evaluated.objectives,
                        score,
                        violation: evaluated.violation,
                        feasibility: evaluated.feasibility,
                    },
                );
            }
        }
        rows.par_iter().map(|v| self.evaluate(v)).collect()
    }

    /// Scores `values` again (the defaults, once the scales are known).
    pub(super) fn rescore(&self, values: &[f64]) {
        let mut known = self.known.lock().unwrap();
        if let Some(e) = known.get_mut(&bits(values))
            && e.index == usize::MAX
        {
            e.score = self.score(&e.objectives);
        }
    }

    /// Σ weight · objective / scale (infinite while a run failed).
    fn score(&self, objectives: &[f64]) -> f64 {
        let scales = self.scales.lock().unwrap();
        let Some(scales) = scales.as_ref() else {
            return 1.0;
        };
        let s: f64 = self
            .tune
            .spec
            .objectives
            .iter()
            .zip(objectives)
            .zip(scales)
            .map(|((o, v), s)| o.weight * v / s)
            .sum();
        if s.is_finite() { s } else { f64::INFINITY }
    }

    /// Whether the tune was interrupted.
    pub fn interrupted(&self) -> bool {
        self.interrupt.load(Ordering::Relaxed)
    }

    /// Interrupted, or the log could not be written: no more evaluations or commits.
    pub fn stopped(&self) -> bool {
        self.interrupted() || self.failed.load(Ordering::Relaxed)
    }

    /// The parameters' count.
    pub fn dimensions(&self) -> usize {
        self.tune.spec.parameters.len()
    }

    /// The values at positions `u` of the search box.
    pub fn values_at(&self, u: &[f64]) -> Vec<f64> {
        self.tune
            .spec
            .parameters
            .iter()
            .zip(u)
            .map(|(p, u)| p.value_at(*u))
            .collect()
    }

    /// Logs the evaluations of `batch` not logged yet, in its order, as of `generation`;
    /// then each is counted as done.
    pub fn commit(&self, batch: &[Vec<f64>], generation: usize) -> anyhow::Result<()> {
        if self.stopped() {
            return Ok(());
        }
        let result = self.commit_unstopped(batch, generation);
        if result.is_err() {
            self.failed.store(true, Ordering::Relaxed);
        }
        result
    }

    fn commit_unstopped(&self, batch: &[Vec<f64>], generation: usize) -> anyhow::Result<()> {
        let mut committed = self.committed.lock().unwrap();
        let mut known = self.known.lock().unwrap();
        for values in batch {
            // The budget is a hard limit: CMA-ES's last generation may go past it.
            if committed.evaluations.len() >= self.tune.spec.optimizer.evaluations {
                break;
            }
            let Some(e) = known.get_mut(&bits(values)) else {
                continue;
            };
            if e.index == usize::MAX {
                e.index = committed.log.next_index();
                e.generation = generation;
                committed.log.append(e)?;
            } else if committed.indices.contains(&e.index) {
                continue;
            }
            committed.indices.insert(e.index);
            if e.feasible() {
                committed.best = committed.best.min(e.score);
            }
            committed.evaluations.push(e.clone());
            let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
            (self.on_evaluated)(n, committed.best);
        }
        committed.evaluations.sort_by_key(|e| e.index);
        committed.log.flush()?;
        Ok(())
    }

    /// Evaluations logged so far.
    pub fn count(&self) -> usize {
        self.committed.lock().unwrap().evaluations.len()
    }
}
