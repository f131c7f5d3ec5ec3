//! What a sweep runs, written down: base scenes, fixed overrides, the varied keys (axes), and
//! the plots and table it writes. From the command line (`--vary`) or an experiment file
//! (`scenes/sweeps/NAME.toml`).

use std::path::{Path, PathBuf};

use serde::Deserialize;

pub use super::variation::{Variation, VariationError};
use crate::input::check_file_name;
use crate::param::ParamError;
use crate::plot::PlotSpec;

/// One axis of the grid: a key, or several keys zipped (their values taken together).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The dotted scene keys.
    pub keys: Vec<String>,
    /// Each point of the axis: one value per key.
    pub points: Vec<Vec<String>>,
}

impl From<Variation> for Axis {
    fn from(v: Variation) -> Self {
        Axis {
            keys: vec![v.key],
            points: v.values.into_iter().map(|x| vec![x]).collect(),
        }
    }
}

/// A plot a sweep draws from its table (PNG and SVG).
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlotRequest {
    /// File name without extension; absent: `Y_vs_X`.
    #[serde(default)]
    pub file: Option<String>,
    /// Column on the x axis: a varied key or a metric.
    pub x: String,
    /// Column on the y axis.
    pub y: String,
    /// Column whose values make one line each.
    #[serde(default)]
    pub series: Option<String>,
    /// Logarithmic x axis.
    #[serde(default)]
    pub log_x: bool,
    /// Logarithmic y axis.
    #[serde(default)]
    pub log_y: bool,
    /// Plot |y|.
    #[serde(default)]
    pub abs_y: bool,
    /// Title; absent: "y against x".
    #[serde(default)]
    pub title: Option<String>,
    /// Only the runs with these values, e.g. `only = { scene = "tight_turn" }`.
    #[serde(default)]
    pub only: std::collections::BTreeMap<String, toml::Value>,
}

impl PlotRequest {
    /// The file name, without extension.
    pub fn file_stem(&self) -> String {
        self.file.clone().unwrap_or_else(|| {
            format!("{}_vs_{}", self.y, self.x)
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '_' {
                        c
                    } else {
                        '_'
                    }
                })
                .collect()
        })
    }

    /// As the plot module takes it.
    pub fn spec(&self) -> PlotSpec {
        PlotSpec {
            x: self.x.clone(),
            y: self.y.clone(),
            series: self.series.clone(),
            log_x: self.log_x,
            log_y: self.log_y,
            abs_y: self.abs_y,
            title: self.title.clone().unwrap_or_default(),
            points: Vec::new(),
            // As the table writes them: strings without their quotes.
            only: self
                .only
                .iter()
                .map(|(k, v)| {
                    let text = match v {
                        toml::Value::String(s) => s.clone(),
                        v => v.to_string(),
                    };
                    (k.clone(), text)
                })
                .collect(),
        }
    }
}

/// What a sweep runs and writes.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentSpec {
    /// The sweep's name (its folder is `<out>/<name>.sweep`); absent: the first scene's.
    pub name: Option<String>,
    /// The base scenes; more than one makes the scene an axis of its own.
    pub scenes: Vec<PathBuf>,
    /// Overrides of every run (`key=value`, as for `--set`).
    pub overrides: Vec<String>,
    /// The grid's axes, in order.
    pub axes: Vec<Axis>,
    /// Plots drawn from the table.
    pub plots: Vec<PlotRequest>,
    /// Metrics of the markdown table `table.md` (none: no markdown table).
    pub table: Vec<String>,
}

impl ExperimentSpec {
    /// The quick form: one scene, `--set` overrides, `--vary` variations.
    pub fn quick(scene: &Path, overrides: &[String], variations: Vec<Variation>) -> Self {
        ExperimentSpec {
            name: None,
            scenes: vec![scene.to_path_buf()],
            overrides: overrides.to_vec(),
            axes: variations.into_iter().map(Axis::from).collect(),
            plots: Vec::new(),
            table: Vec::new(),
        }
    }

    /// Whether the TOML file at `path` is an experiment file (it has `scenes` or `vary`) rather
    /// than a scene.
    pub fn is_experiment_file(path: &Path) -> bool {
        crate::input::read_document(path)
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .is_some_and(|t| t.contains_key("scenes") || t.contains_key("vary"))
    }
}

/// Longest sweep or plot name (the sweep's folder adds `.sweep`).
pub(super) const NAME_LIMIT: usize = 200;

/// Checks that every plot's file name stays in the sweep's folder and that no two plots
/// write the same file: the key at fault (`plot[1].file`) and the problem.
pub(crate) fn check_plots(plots: &[PlotRequest]) -> Result<(), ParamError> {
    for (i, p) in plots.iter().enumerate() {
        let key = if p.file.is_some() {
            format!("plot[{i}].file")
        } else {
            format!("plot[{i}]")
        };
        let stem = p.file_stem();
        check_file_name(&stem, NAME_LIMIT).map_err(|m| {
            let m = if p.file.is_some() {
                m
            } else {
                format!("its file name from x and y {m}; give a file")
            };
            ParamError::new(&key, m)
        })?;
        if let Some(j) = plots[..i].iter().position(|q| q.file_stem() == stem) {
            return Err(ParamError::new(
                key,
                format!("writes {stem}.png and .svg, as plot[{j}] does: expected distinct files"),
            ));
        }
    }
    Ok(())
}
