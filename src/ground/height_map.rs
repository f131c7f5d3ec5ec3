//! Reading a height map's samples: a grayscale PNG (8 or 16 bit, decoded by `image`) or a CSV
//! grid of numbers, through [`crate::input`] (a regular file, capped).

use std::path::Path;

/// The largest height-map file read (bytes).
const FILE_LIMIT: u64 = 64 << 20;

/// The most samples a height map may have.
const MOST_SAMPLES: usize = 16 << 20;

/// A height map's samples, row by row (row 0 is the map's +y edge), each in [0, 1] for a PNG
/// (white 1) and as written for a CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightGrid {
    /// Samples per row (≥ 2).
    pub cols: usize,
    /// Rows (≥ 2).
    pub rows: usize,
    /// `rows × cols` samples, row-major.
    pub samples: Vec<f64>,
}

impl HeightGrid {
    /// The sample of row `i`, column `j`.
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.samples[i * self.cols + j]
    }

    /// Reads a PNG (by its extension `.png`) or a CSV file; the error says what is wrong
    /// with it and what was expected.
    pub fn read(path: &Path) -> Result<HeightGrid, String> {
        let bytes = crate::input::read_bytes(path, FILE_LIMIT, "a height map")
            .map_err(|e| e.to_string())?;
        let is_png = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"));
        let grid = if is_png {
            Self::from_png(&bytes)?
        } else {
            Self::from_csv(&bytes)?
        };
        if grid.rows < 2 || grid.cols < 2 {
            return Err(format!(
                "{}: {} × {} samples, expected at least 2 × 2",
                path.display(),
                grid.rows,
                grid.cols
            ));
        }
        Ok(grid)
    }

    fn from_png(bytes: &[u8]) -> Result<HeightGrid, String> {
        let reader =
            image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Png);
        let (width, height) = reader
            .into_dimensions()
            .map_err(|e| format!("not a PNG image: {e}"))?;
        if (width as usize).saturating_mul(height as usize) > MOST_SAMPLES {
            return Err(format!(
                "{width} × {height} pixels, expected at most {MOST_SAMPLES} samples"
            ));
        }
        let image = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
            .map_err(|e| format!("not a PNG image: {e}"))?;
        // Colour images are read by their luma.
        let luma = image.to_luma16();
        Ok(HeightGrid {
            cols: width as usize,
            rows: height as usize,
            samples: luma.pixels().map(|p| p.0[0] as f64 / 65535.0).collect(),
        })
    }

    fn from_csv(bytes: &[u8]) -> Result<HeightGrid, String> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(bytes);
        let mut samples = Vec::new();
        let mut cols = None;
        let mut rows = 0;
        for (i, record) in reader.records().enumerate() {
            let record = record.map_err(|e| format!("row {}: {e}", i + 1))?;
            if cols.is_some_and(|c| c != record.len()) {
                return Err(format!(
                    "row {} has {} numbers, expected {} as row 1",
                    i + 1,
                    record.len(),
                    cols.unwrap_or(0)
                ));
            }
            cols = Some(record.len());
            for (j, field) in record.iter().enumerate() {
                let v: f64 = field
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| {
                        format!(
                            "row {}, column {}: `{}` is not a finite number",
                            i + 1,
                            j + 1,
                            crate::input::shorten(field, 40)
                        )
                    })?;
                samples.push(v);
            }
            rows += 1;
            if samples.len() > MOST_SAMPLES {
                return Err(format!("expected at most {MOST_SAMPLES} samples"));
            }
        }
        Ok(HeightGrid {
            cols: cols.unwrap_or(0),
            rows,
            samples,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_csv_grid_is_read_and_its_faults_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("map.csv");
        std::fs::write(&path, "0, 1, 2\n3, 4, 5\n").unwrap();
        let grid = HeightGrid::read(&path).unwrap();
        assert_eq!((grid.rows, grid.cols, grid.at(1, 2)), (2, 3, 5.0));
        std::fs::write(&path, "0, 1\n3\n").unwrap();
        let e = HeightGrid::read(&path).unwrap_err();
        assert!(e.contains("row 2 has 1 numbers, expected 2"), "{e}");
        std::fs::write(&path, "0, nan\n3, 4\n").unwrap();
        let e = HeightGrid::read(&path).unwrap_err();
        assert!(e.contains("row 1, column 2"), "{e}");
        std::fs::write(dir.path().join("map.png"), "not a png").unwrap();
        let e = HeightGrid::read(&dir.path().join("map.png")).unwrap_err();
        assert!(e.contains("not a PNG"), "{e}");
    }

    #[test]
    fn a_png_is_read_by_its_gray_levels() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("map.png");
        let image = image::GrayImage::from_raw(2, 2, vec![0, 255, 51, 102]).unwrap();
        image.save(&path).unwrap();
        let grid = HeightGrid::read(&path).unwrap();
        assert_eq!((grid.rows, grid.cols), (2, 2));
        assert!((grid.at(0, 1) - 1.0).abs() < 1e-12 && (grid.at(1, 0) - 0.2).abs() < 1e-12);
    }
}
