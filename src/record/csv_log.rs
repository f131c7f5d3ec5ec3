//! The per-sample table: one row per recorded sample, one column per quantity of
//! [`super::columns`], headed `name [unit]`.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use anyhow::Context;

use super::columns::{Column, columns};
use crate::sim::Sample;

/// Writes samples to a CSV file.
pub struct CsvRecorder {
    writer: csv::Writer<BufWriter<File>>,
    columns: Vec<Column>,
    row: Vec<String>,
}

impl CsvRecorder {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut writer = csv::Writer::from_writer(BufWriter::new(file));
        let columns = columns();
        writer.write_record(columns.iter().map(Column::header))?;
        Ok(CsvRecorder {
            writer,
            row: Vec::with_capacity(columns.len()),
            columns,
        })
    }

    /// Appends one row. Numbers are written in Rust's shortest round-trip form, so a row
    /// read back gives the very same f64.
    pub fn push(&mut self, sample: &Sample) -> anyhow::Result<()> {
        self.row.clear();
        for c in &self.columns {
            self.row.push(c.value(sample).to_string());
        }
        self.writer.write_record(&self.row)?;
        Ok(())
    }

    /// Flushes the file.
    pub fn finish(mut self) -> anyhow::Result<()> {
        self.writer.flush()?;
        Ok(())
    }
}
