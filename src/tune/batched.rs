//! A tune's generations in batched worlds ([`crate::batch`]): every (candidate, case) run of
//! a generation, `batch` runs to a world, the worlds in parallel.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::Tune;
use super::evaluation::Evaluated;
use crate::runner::{batches, score_batch};
use crate::scene::Scene;
use crate::summary::Summary;

impl Tune {
    /// The same tune with each generation's runs stepped `batch` to a world (1: each run
    /// alone). A batched run depends on its batch, so the batch size is part of the tune's
    /// setup: a tune resumed with another is refused (`--force` starts it again).
    pub fn with_batch(mut self, batch: usize) -> Self {
        if batch > 1
            && let Some(setup) = self.setup.as_object_mut()
        {
            setup.insert("batch".into(), batch.into());
        }
        self.batch = batch.max(1);
        self
    }

    /// Scores each of `candidates` on every case, the runs batched; `None` for a candidate
    /// whose runs were interrupted.
    pub(super) fn evaluate_many(
        &self,
        candidates: &[Vec<f64>],
        interrupt: &AtomicBool,
    ) -> Vec<Option<Evaluated>> {
        if interrupt.load(Ordering::Relaxed) {
            return candidates.iter().map(|_| None).collect();
        }
        let cases = self.cases.len();
        // Run r is candidate r / cases on case r % cases.
        let scenes: Vec<anyhow::Result<Scene>> = (0..candidates.len() * cases)
            .map(|r| self.scene_of(&self.cases[r % cases], &candidates[r / cases]))
            .collect();
        let runnable: Vec<usize> = (0..scenes.len()).filter(|r| scenes[*r].is_ok()).collect();
        let refs: Vec<&Scene> = (runnable.iter())
            .filter_map(|r| scenes[*r].as_ref().ok())
            .collect();
        let chunks = batches(&refs, self.batch);
        let ran: Vec<Vec<(usize, anyhow::Result<Summary>)>> = chunks
            .par_iter()
            .map(|chunk| {
                let runs: Vec<_> = (chunk.iter())
                    .map(|j| (refs[*j], &self.cases[runnable[*j] % cases].model))
                    .collect();
                let summaries = score_batch(&runs, self.law.as_ref(), interrupt);
                match summaries {
                    Ok(s) => (chunk
                        .iter()
                        .map(|j| runnable[*j])
                        .zip(s.into_iter().map(Ok)))
                    .collect(),
                    Err(e) => (chunk.iter())
                        .map(|j| (runnable[*j], Err(anyhow::anyhow!("{e:#}"))))
                        .collect(),
                }
            })
            .collect();
        let mut results: Vec<Option<anyhow::Result<Summary>>> =
            scenes.into_iter().map(|s| s.err().map(Err)).collect();
        for (r, summary) in ran.into_iter().flatten() {
            results[r] = Some(summary);
        }
        let mut results = results.into_iter();
        (0..candidates.len())
            .map(|_| {
                let runs: Vec<anyhow::Result<Summary>> = (results.by_ref().take(cases))
                    .map(|r| r.unwrap_or_else(|| Err(anyhow::anyhow!("not run"))))
                    .collect();
                self.combine_runs(runs)
            })
            .collect()
    }
}
