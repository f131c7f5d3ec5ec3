//! The per-sample table: one row per recorded sample, one column per quantity of
//! [`super::columns`], headed `name [unit]`.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use anyhow::Context;

use super::columns::{Column, columns_with};
use crate::sample::Sample;

/// Writes samples to a CSV file.
pub struct CsvRecorder {
    writer: csv::Writer<BufWriter<File>>,
    /// The file the table is for, named in errors.
    name: std::path::PathBuf,
    columns: Vec<Column>,
    number: ryu::Buffer,
}

impl CsvRecorder {
    /// Creates the file at `path` and writes the header; errors name `name`, the file the table
    /// is for (`path` may be its temporary file).
    pub fn create(path: &Path, name: &Path, analytic: bool, sensors: bool) -> anyhow::Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", name.display()))?;
        let mut writer = csv::Writer::from_writer(BufWriter::new(file));
        let columns = columns_with(analytic, sensors);
        writer
            .write_record(columns.iter().map(Column::header))
            .with_context(|| format!("cannot write {}", name.display()))?;
        Ok(CsvRecorder {
            name: name.to_path_buf(),
            writer,
            columns,
            number: ryu::Buffer::new(),
        })
    }

    /// Appends one row. Numbers are written in their shortest round-trip form (ryu), so a row
    /// read back gives the very same f64; ±∞ as `inf`/`-inf`, NaN as `NaN`.
    pub fn push(&mut self, sample: &Sample) -> anyhow::Result<()> {
        self.write_row(sample)
            .with_context(|| format!("cannot write {}", self.name.display()))
    }

    fn write_row(&mut self, sample: &Sample) -> anyhow::Result<()> {
        for c in &self.columns {
            let v = c.value(sample);
            if v.is_finite() {
                self.writer.write_field(self.number.format_finite(v))?;
            } else if v.is_nan() {
                self.writer.write_field("NaN")?;
            } else if v > 0.0 {
                self.writer.write_field("inf")?;
            } else {
                self.writer.write_field("-inf")?;
            }
        }
        self.writer.write_record(None::<&[u8]>)?;
        Ok(())
    }

    /// Flushes the file.
    pub fn finish(mut self) -> anyhow::Result<()> {
        self.writer
            .flush()
            .with_context(|| format!("cannot write {}", self.name.display()))?;
        Ok(())
    }
}
