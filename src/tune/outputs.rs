//! What a tune writes in its folder: the log of every evaluation (`evaluations.csv`, read
//! back to resume), the result as a scene snippet (`best.toml`), the Pareto front
//! (`pareto.csv`), the validation against the defaults (`validation.csv`, `validation.md`) and
//! the plots (PNG and SVG).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;

use super::{Evaluation, Feasibility, TuneSpec};
use crate::metrics::Metrics;
use crate::output::write_atomically;
use crate::summary::Summary;

/// The header of `evaluations.csv`.
pub(super) fn header(spec: &TuneSpec) -> Vec<String> {
    let units = Metrics::headers();
    let mut h = vec!["evaluation".to_string(), "generation".to_string()];
    h.extend(spec.parameters.iter().map(|p| p.key.clone()));
    for o in &spec.objectives {
        let unit = units.unit_of(&o.metric);
        h.push(format!("{} [{unit}]", o.name()));
    }
    h.extend(["score", "violation", "feasible", "status"].map(String::from));
    h
}

/// A number as the log writes it: the shortest decimal that reads back as the same f64.
fn number(v: f64) -> String {
    format!("{v:?}")
}

/// The evaluation log, appended a generation at a time.
pub struct Log {
    writer: csv::Writer<std::fs::File>,
    next: usize,
    path: PathBuf,
}

impl Log {
    /// Starts `path` afresh with the `kept` evaluations of an earlier run.
    pub fn create(spec: &TuneSpec, path: &Path, kept: &[Evaluation]) -> anyhow::Result<Log> {
        // The kept rows are written to a new file that replaces the old one whole, so a kill
        // now cannot lose the evaluations already logged.
        let mut start = csv::Writer::from_writer(Vec::new());
        start.write_record(header(spec))?;
        for e in kept {
            start.write_record(row(e))?;
        }
        write_atomically(path, start.into_inner().context("evaluation log")?)?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        Ok(Log {
            writer: csv::Writer::from_writer(file),
            next: kept.len(),
            path: path.to_path_buf(),
        })
    }

    /// The index the next new evaluation gets.
    pub fn next_index(&mut self) -> usize {
        let i = self.next;
        self.next += 1;
        i
    }

    /// Adds a row.
    pub fn append(&mut self, e: &Evaluation) -> anyhow::Result<()> {
        self.writer
            .write_record(row(e))
            .with_context(|| format!("cannot write {}", self.path.display()))
    }

    /// Writes what was appended through to the file.
    pub fn flush(&mut self) -> anyhow::Result<()> {
        self.writer
            .flush()
            .with_context(|| format!("cannot write {}", self.path.display()))?;
        Ok(())
    }

    /// Flushes and closes.
    pub fn finish(mut self) -> anyhow::Result<()> {
        self.flush()
    }
}

/// An evaluation as a row of the log.
fn row(e: &Evaluation) -> Vec<String> {
    let mut row = vec![e.index.to_string(), e.generation.to_string()];
    row.extend(e.values.iter().map(|v| number(*v)));
    row.extend(e.objectives.iter().map(|v| number(*v)));
    row.push(number(e.score));
    row.push(number(e.violation));
    row.push(e.feasible().to_string());
    row.push(e.feasibility.to_string());
    row
}

/// The evaluations of a log written by `spec`'s tune, in order (a last row cut short by a
/// kill, which has no line end, is dropped).
pub fn read_log(spec: &TuneSpec, path: &Path) -> anyhow::Result<Vec<Evaluation>> {
    let text =
        crate::input::read_bytes(path, crate::input::TABLE_LIMIT, "a tune's evaluation log")?;
    let whole_lines = text
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(&text[..0], |end| &text[..=end]);
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(whole_lines);
    let expected = header(spec);
    let found: Vec<String> = reader.headers()?.iter().map(String::from).collect();
    anyhow::ensure!(
        found == expected,
        "{}: its columns are not this tune's (expected {})",
        path.display(),
        expected.join(",")
    );
    let (n, k) = (spec.parameters.len(), spec.objectives.len());
    let mut out = Vec::new();
    for record in reader.records() {
        let Ok(record) = record else { break };
        if record.len() != expected.len() {
            break;
        }
        let f = |i: usize| record.get(i).and_then(|v| v.parse::<f64>().ok());
        let parsed = (|| {
            Some(Evaluation {
                index: record.get(0)?.parse().ok()?,
                generation: record.get(1)?.parse().ok()?,
                values: (0..n).map(|i| f(2 + i)).collect::<Option<_>>()?,
                objectives: (0..k).map(|i| f(2 + n + i)).collect::<Option<_>>()?,
                score: f(2 + n + k)?,
                violation: f(3 + n + k)?,
                feasibility: Feasibility::parse(record.get(5 + n + k)?),
            })
        })();
        match parsed {
            Some(e) if e.index == out.len() => out.push(e),
            _ => break,
        }
    }
    Ok(out)
}

/// The feasible evaluations that no other feasible one dominates (no worse in every
/// objective and better in one), in log order.
pub fn pareto_front(evaluations: &[Evaluation]) -> Vec<&Evaluation> {
    let feasible: Vec<&Evaluation> = evaluations
        .iter()
        .filter(|e| e.feasible() && e.objectives.iter().all(|v| v.is_finite()))
        .collect();
    let dominates = |a: &Evaluation, b: &Evaluation| {
        a.objectives.iter().zip(&b.objectives).all(|(x, y)| x <= y)
            && a.objectives.iter().zip(&b.objectives).any(|(x, y)| x < y)
    };
    feasible
        .iter()
        .filter(|e| !feasible.iter().any(|o| dominates(o, e)))
        .copied()
        .collect()
}

/// The result: the feasible evaluation of lowest score (the first of equals); on a Pareto
/// front it is the member the weights prefer.
pub fn best(evaluations: &[Evaluation]) -> Option<&Evaluation> {
    evaluations
        .iter()
        .filter(|e| e.feasible() && e.score.is_finite())
        .min_by(|a, b| a.score.total_cmp(&b.score).then(a.index.cmp(&b.index)))
}

/// `values` as a scene snippet: the dotted keys grouped into their tables.
pub fn scene_snippet(spec: &TuneSpec, values: &[f64], comment: &str) -> String {
    let mut out = String::new();
    for line in comment.lines() {
        out.push_str(&format!("# {line}\n"));
    }
    let mut tables: Vec<(String, Vec<(String, String)>)> = Vec::new();
    for (p, v) in spec.parameters.iter().zip(values) {
        let (table, key) = p.key.rsplit_once('.').unwrap_or(("", &p.key));
        let entry = (key.to_string(), p.format(*v));
        match tables.iter_mut().find(|(t, _)| t == table) {
            Some((_, keys)) => keys.push(entry),
            None => tables.push((table.to_string(), vec![entry])),
        }
    }
    // Keys of no table first: after a [table] header they would belong to it.
    tables.sort_by_key(|(t, _)| !t.is_empty());
    for (table, keys) in tables {
        if !table.is_empty() {
            out.push_str(&format!("\n[{table}]\n"));
        }
        for (k, v) in keys {
            out.push_str(&format!("{k} = {v}\n"));
        }
    }
    out
}

/// One row of the validation: a case with the defaults and with the tuned parameters.
#[derive(Debug, Clone)]
pub struct ValidationRow {
    /// The case's label.
    pub case: String,
    /// Not one the tune scored.
    pub held_out: bool,
    /// With the defaults.
    pub default: Summary,
    /// With the tuned parameters.
    pub tuned: Summary,
}

/// The metrics the validation shows: the objectives', then tracking after the transient, torque
/// variation and slip time.
pub(super) fn validation_metrics(spec: &TuneSpec) -> Vec<String> {
    let mut m: Vec<String> = Vec::new();
    for name in spec.objectives.iter().map(|o| o.metric.as_str()).chain([
        "rmse_after_transient",
        "torque_variation",
        "slip_time",
    ]) {
        if !m.iter().any(|x| x == name) {
            m.push(name.to_string());
        }
    }
    m
}

/// The value of metric `name` (a column, or a pair's sum) in a summary; NaN if none.
pub(super) fn metric(summary: &Summary, name: &str) -> f64 {
    summary.metrics.columns().value_of(name).unwrap_or(f64::NAN)
}

/// Writes `validation.csv` and `validation.md`.
pub fn write_validation(
    spec: &TuneSpec,
    rows: &[ValidationRow],
    dir: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let units = Metrics::headers();
    let metrics = validation_metrics(spec);
    let mut csv_text = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["case".to_string(), "held_out".into(), "gains".into()];
    header.push("status".into());
    for m in &metrics {
        header.push(format!("{m} [{}]", units.unit_of(m)));
    }
    csv_text.write_record(&header)?;
    let mut md = String::new();
    md.push_str("| case | gains | status |");
    for m in &metrics {
        md.push_str(&format!(" {m} [{}] |", units.unit_of(m)));
    }
    md.push_str("\n|---|---|---|");
    md.push_str(&"---:|".repeat(metrics.len()));
    md.push('\n');
    for r in rows {
        for (gains, s) in [("default", &r.default), ("tuned", &r.tuned)] {
            let mut row = vec![
                r.case.clone(),
                r.held_out.to_string(),
                gains.to_string(),
                s.status.name().to_string(),
            ];
            row.extend(metrics.iter().map(|m| number(metric(s, m))));
            csv_text.write_record(&row)?;
            let label = if r.held_out {
                format!("{} (held out)", r.case)
            } else {
                r.case.clone()
            };
            md.push_str(&format!("| {label} | {gains} | {} |", s.status.name()));
            for m in &metrics {
                md.push_str(&format!(
                    " {} |",
                    crate::experiment::significant(metric(s, m), 4)
                ));
            }
            md.push('\n');
        }
    }
    let csv_bytes = csv_text.into_inner().context("validation table")?;
    Ok(vec![
        write_atomically(&dir.join("validation.csv"), csv_bytes)?,
        write_atomically(&dir.join("validation.md"), md)?,
    ])
}

/// Writes `pareto.csv`: the front's rows of the log.
pub fn write_front(
    spec: &TuneSpec,
    evaluations: &[Evaluation],
    dir: &Path,
) -> anyhow::Result<PathBuf> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header(spec))?;
    for e in pareto_front(evaluations) {
        w.write_record(row(e))?;
    }
    write_atomically(
        &dir.join("pareto.csv"),
        w.into_inner().context("pareto table")?,
    )
}

/// Writes `best.toml`.
pub fn write_best(
    spec: &TuneSpec,
    best: &Evaluation,
    defaults: &Evaluation,
    dir: &Path,
) -> anyhow::Result<PathBuf> {
    let mut comment = format!(
        "twmr tune {}: evaluation {} of {}, score {:.4} (the defaults: {:.4})",
        spec.name, best.index, spec.optimizer.evaluations, best.score, defaults.score
    );
    for (i, o) in spec.objectives.iter().enumerate() {
        comment.push_str(&format!(
            "\n{} = {:.6} (defaults {:.6})",
            o.name(),
            best.objectives[i],
            defaults.objectives[i]
        ));
    }
    comment.push_str("\npaste into a scene, or give each line as --set KEY=VALUE");
    let snippet = scene_snippet(spec, &best.values, &comment);
    let mut file = Vec::new();
    file.write_all(snippet.as_bytes())?;
    write_atomically(&dir.join("best.toml"), file)
}
