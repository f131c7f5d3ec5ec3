//! The two optimizers, from their crates, driven over the [`Evaluator`]: NSGA-II (`moors`) on
//! the objectives with the constraint violation, and CMA-ES (`cmaes`) on the weighted score.
//! Both search the unit box of the parameters' positions (linear or logarithmic between their
//! bounds), so gains of different sizes are searched alike.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use ndarray::{Array1, Array2};

use super::{Evaluator, Method, Tune};

/// What an optimizer is told of a candidate that could not be scored (the tune was
/// interrupted) or whose figure is not finite: far worse than any real one.
const UNSCORED: f64 = 1e30;

/// Runs the spec's optimizer to its budget; `Ok(false)` if interrupted.
pub fn run(tune: &Tune, ev: &Evaluator) -> anyhow::Result<bool> {
    match tune.spec.optimizer.method {
        Method::Nsga2 => nsga2(tune, ev),
        Method::Cmaes => cmaes(tune, ev),
    }
}

fn finite_or_unscored(v: f64) -> f64 {
    if v.is_finite() { v } else { UNSCORED }
}

/// NSGA-II's constraint: the candidate's violation (≤ 0 feasible), and the unit box.
struct Violation<'a, 'b>(&'a Evaluator<'b>);

impl moors::ConstraintsFn for Violation<'_, '_> {
    type Dim = ndarray::Ix1;

    fn call(&self, genes: &Array2<f64>) -> Array1<f64> {
        genes
            .rows()
            .into_iter()
            .map(|row| {
                let values = self.0.values_at(&row.to_vec());
                self.0.evaluate(&values).map_or(UNSCORED, |e| e.violation)
            })
            .collect()
    }

    fn lower_bound(&self) -> Option<f64> {
        Some(0.0)
    }

    fn upper_bound(&self) -> Option<f64> {
        Some(1.0)
    }
}

/// NSGA-II with `population` parents and as many offspring per generation, for as many
/// generations as the budget allows.
fn nsga2(tune: &Tune, ev: &Evaluator) -> anyhow::Result<bool> {
    let o = &tune.spec.optimizer;
    let population = tune.spec.population();
    // The defaults are evaluation 0.
    let budget = o.evaluations - 1;
    let generations = budget.saturating_sub(population) / population;
    let objectives = tune.spec.objectives.len();
    let generation = AtomicUsize::new(1);
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let fitness = |genes: &Array2<f64>| -> Array2<f64> {
        let rows: Vec<Vec<f64>> = genes
            .rows()
            .into_iter()
            .map(|r| ev.values_at(&r.to_vec()))
            .collect();
        let evaluations = ev.evaluate_all(&rows);
        if evaluations.iter().all(Option::is_some) {
            let g = generation.fetch_add(1, Ordering::Relaxed);
            if let Err(e) = ev.commit(&rows, g) {
                failure.lock().unwrap().get_or_insert(e);
            }
        }
        let mut out = Array2::zeros((rows.len(), objectives));
        for (i, e) in evaluations.iter().enumerate() {
            for j in 0..objectives {
                out[[i, j]] = e
                    .as_ref()
                    .map_or(UNSCORED, |e| finite_or_unscored(e.objectives[j]));
            }
        }
        out
    };
    let mut algorithm = moors::Nsga2Builder::default()
        .sampler(moors::RandomSamplingFloat::new(0.0, 1.0))
        .crossover(moors::SimulatedBinaryCrossover::new(15.0))
        .mutation(moors::GaussianMutation::new(0.5, 0.1))
        .duplicates_cleaner(moors::CloseDuplicatesCleaner::new(1e-9))
        .fitness_fn(fitness)
        .constraints_fn(Violation(ev))
        .num_vars(ev.dimensions())
        .population_size(population)
        .num_offsprings(population)
        .num_iterations(generations)
        .mutation_rate(0.2)
        .crossover_rate(0.9)
        .keep_infeasible(true)
        .verbose(false)
        .seed(o.seed)
        .build()
        .map_err(|e| anyhow::anyhow!("cannot set up NSGA-II: {e}"))?;
    let result = algorithm.run();
    if let Some(e) = failure.lock().unwrap().take() {
        return Err(e);
    }
    if ev.interrupted() {
        return Ok(false);
    }
    result.map_err(|e| anyhow::anyhow!("NSGA-II: {e}"))?;
    Ok(true)
}

/// `x` folded into [0, 1] (a triangle wave): CMA-ES searches all of ℝⁿ, and a reflection at
/// the bounds keeps its steps continuous where clamping would flatten the landscape.
fn reflect(x: f64) -> f64 {
    let t = x.rem_euclid(2.0);
    if t <= 1.0 { t } else { 2.0 - t }
}

/// CMA-ES from the defaults, with a step of `sigma` of the box, until the budget or its own
/// stopping criteria.
fn cmaes(tune: &Tune, ev: &Evaluator) -> anyhow::Result<bool> {
    let o = &tune.spec.optimizer;
    let budget = o.evaluations - 1;
    let mean: Vec<f64> = tune
        .spec
        .parameters
        .iter()
        .zip(&tune.defaults)
        .map(|(p, d)| p.position_of(*d))
        .collect();
    let pending: Mutex<Vec<Vec<f64>>> = Mutex::new(Vec::new());
    let objective = |x: &cmaes::DVector<f64>| -> f64 {
        let u: Vec<f64> = x.iter().map(|&x| reflect(x)).collect();
        let values = ev.values_at(&u);
        match ev.evaluate(&values) {
            // CMA-ES only ranks the values: every feasible score is squashed into (0, 1), so
            // that any infeasible candidate ranks below it, the nearer feasible the better.
            Some(e) => {
                pending.lock().unwrap().push(values);
                if e.feasible() && e.score.is_finite() {
                    e.score.atan() / std::f64::consts::PI + 0.5
                } else {
                    1.0 + e.violation.min(1e12)
                }
            }
            None => UNSCORED,
        }
    };
    // Whole generations within the budget, so that none is cut short (a candidate run and
    // not logged would be run again by every resume).
    let population = tune.spec.population();
    let generations = budget / population;
    let mut cma = cmaes::CMAESOptions::new(mean, o.sigma)
        .seed(o.seed)
        .population_size(population)
        .max_generations(generations)
        .build(objective)
        .map_err(|e| anyhow::anyhow!("cannot set up CMA-ES: {e:?}"))?;
    let mut generation = 1;
    loop {
        let end = cma.next_parallel();
        if ev.interrupted() {
            return Ok(false);
        }
        // The generation's candidates in an order that does not depend on the threads.
        let mut batch = std::mem::take(&mut *pending.lock().unwrap());
        batch.sort_by(|a, b| {
            a.iter()
                .map(|v| v.to_bits())
                .cmp(b.iter().map(|v| v.to_bits()))
        });
        ev.commit(&batch, generation)?;
        generation += 1;
        if end.is_some() || generation > generations {
            return Ok(true);
        }
    }
}
