//! What a sweep runs, written down: base scenes, fixed overrides, the varied keys (axes), and
//! the plots and table it writes. From the command line (`--vary`) or an experiment file
//! (`scenes/sweeps/NAME.toml`).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::variation::range;
pub use super::variation::{Variation, VariationError};
use crate::input::check_file_name;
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

    /// Reads an experiment file; errors name the file, the key and what was expected.
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = crate::input::read_document(path)?;
        let fail =
            |key: &str, problem: String| anyhow::anyhow!("{}: {key}: {problem}", path.display());
        let file: ExperimentFile = toml::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.message()))?;
        if file.scenes.is_empty() {
            return Err(fail("scenes", "expected at least one scene file".into()));
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let scenes = file.scenes.iter().map(|s| dir.join(s)).collect();
        let mut overrides = Vec::new();
        let mut set = Vec::new();
        flatten("", &toml::Value::Table(file.set), &mut set, &|v| {
            !v.is_table()
        });
        for (key, value) in set {
            overrides.push(format!("{key}={value}"));
        }
        let mut varied = Vec::new();
        let is_leaf = |v: &toml::Value| match v {
            toml::Value::Table(t) => t.contains_key("from"),
            _ => true,
        };
        flatten("", &toml::Value::Table(file.vary), &mut varied, &is_leaf);
        let mut variations = Vec::new();
        for (key, value) in varied {
            let what = format!("vary.{key}");
            let values = match &value {
                toml::Value::Array(a) if !a.is_empty() => a.iter().map(|v| v.to_string()).collect(),
                toml::Value::Table(t) => {
                    let range_spec: RangeSpec =
                        t.clone().try_into().map_err(|e: toml::de::Error| {
                            fail(
                                &what,
                                format!("{}; expected {{ from, to, step }}", e.message()),
                            )
                        })?;
                    let RangeSpec { from, to, step } = range_spec;
                    range(from, to, step).map_err(|p| {
                        fail(
                            &what,
                            format!("{p} (from = {from}, to = {to}, step = {step})"),
                        )
                    })?
                }
                other => {
                    return Err(fail(
                        &what,
                        format!("is {other}, expected a list of values or {{ from, to, step }}"),
                    ));
                }
            };
            variations.push(Variation { key, values });
        }
        // Zipped keys become one axis, at the place of the first.
        let mut axes: Vec<Axis> = Vec::new();
        let mut zipped_into: Vec<Option<usize>> = vec![None; variations.len()];
        for (g, group) in file.zip.iter().enumerate() {
            let what = format!("zip[{g}]");
            if group.len() < 2 {
                return Err(fail(&what, "expected two or more varied keys".into()));
            }
            let members: Vec<usize> = group
                .iter()
                .map(|k| {
                    variations
                        .iter()
                        .position(|v| &v.key == k)
                        .ok_or_else(|| fail(&what, format!("`{k}` is not a key of [vary]")))
                })
                .collect::<anyhow::Result<_>>()?;
            let n = variations[members[0]].values.len();
            if let Some(&m) = members.iter().find(|&&m| variations[m].values.len() != n) {
                return Err(fail(
                    &what,
                    format!(
                        "`{}` has {} values and `{}` {}: zipped keys need as many values",
                        variations[members[0]].key,
                        n,
                        variations[m].key,
                        variations[m].values.len()
                    ),
                ));
            }
            for &m in &members {
                if zipped_into[m].is_some() {
                    return Err(fail(
                        &what,
                        format!("`{}` is zipped twice", variations[m].key),
                    ));
                }
                zipped_into[m] = Some(g);
            }
        }
        let mut placed_groups = vec![None; file.zip.len()];
        for (i, v) in variations.iter().enumerate() {
            match zipped_into[i] {
                None => axes.push(v.clone().into()),
                Some(g) => match placed_groups[g] {
                    None => {
                        placed_groups[g] = Some(axes.len());
                        axes.push(v.clone().into());
                    }
                    Some(a) => {
                        let axis: &mut Axis = &mut axes[a];
                        axis.keys.push(v.key.clone());
                        for (point, value) in axis.points.iter_mut().zip(&v.values) {
                            point.push(value.clone());
                        }
                    }
                },
            }
        }
        // The sweep's folder is `<out>/<name>.sweep`, each plot `<file>.png` in it: names
        // that would leave the folder (`..`, `/`), hide (a leading `.`) or be empty are refused.
        let name = match file.name {
            Some(name) => {
                check_file_name(&name, NAME_LIMIT).map_err(|m| fail("name", m))?;
                name
            }
            None => {
                let stem = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                check_file_name(&stem, NAME_LIMIT).map_err(|m| {
                    fail(
                        "name",
                        format!("absent, and the file's stem {m}; give a name"),
                    )
                })?;
                stem
            }
        };
        check_plots(&file.plot).map_err(|(key, m)| fail(&key, m))?;
        Ok(ExperimentSpec {
            name: Some(name),
            scenes,
            overrides,
            axes,
            plots: file.plot,
            table: file.table.map(|t| t.columns).unwrap_or_default(),
        })
    }
}

/// Longest sweep or plot name (the sweep's folder adds `.sweep`).
const NAME_LIMIT: usize = 200;

/// Checks that every plot's file name stays in the sweep's folder and that no two plots
/// write the same file: the key at fault (`plot[1].file`) and the problem.
pub(crate) fn check_plots(plots: &[PlotRequest]) -> Result<(), (String, String)> {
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
            (key.clone(), m)
        })?;
        if let Some(j) = plots[..i].iter().position(|q| q.file_stem() == stem) {
            return Err((
                key,
                format!("writes {stem}.png and .svg, as plot[{j}] does: expected distinct files"),
            ));
        }
    }
    Ok(())
}

/// An experiment file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExperimentFile {
    #[serde(default)]
    name: Option<String>,
    /// Scene files, relative to the experiment file.
    #[serde(default)]
    scenes: Vec<PathBuf>,
    /// Fixed overrides (dotted keys or nested tables).
    #[serde(default)]
    set: toml::Table,
    /// Varied keys: a list of values or `{ from, to, step }`.
    #[serde(default)]
    vary: toml::Table,
    /// Groups of varied keys taken together.
    #[serde(default)]
    zip: Vec<Vec<String>>,
    #[serde(default)]
    plot: Vec<PlotRequest>,
    #[serde(default)]
    table: Option<TableRequest>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TableRequest {
    columns: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RangeSpec {
    from: f64,
    to: f64,
    step: f64,
}

/// The leaves of a TOML tree as dotted keys, in file order.
pub(crate) fn flatten(
    prefix: &str,
    value: &toml::Value,
    out: &mut Vec<(String, toml::Value)>,
    is_leaf: &dyn Fn(&toml::Value) -> bool,
) {
    match value {
        toml::Value::Table(t) if prefix.is_empty() || !is_leaf(value) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out, is_leaf);
            }
        }
        v => out.push((prefix.to_string(), v.clone())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn experiment_files_give_axes_in_file_order_with_zips_and_named_errors() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("e.toml");
        std::fs::write(
            &file,
            r#"
scenes = ["a.toml"]
zip = [["limiter.mu", "ground.mu"]]
[set]
duration = 5.0
controller.k_a = 2.0
[vary]
ground.mu = { from = 0.1, to = 0.3, step = 0.1 }
limiter.mode = ["off", "traction"]
limiter.mu = [0.1, 0.2, 0.3]
[[plot]]
x = "ground.mu"
y = "rmse_position"
series = "limiter.mode"
only = { "limiter.mode" = "off", "ground.mu" = 0.1 }
"#,
        )
        .unwrap();
        let spec = ExperimentSpec::load(&file).unwrap();
        assert_eq!(spec.name.as_deref(), Some("e"));
        assert_eq!(spec.scenes, [dir.path().join("a.toml")]);
        assert_eq!(spec.overrides, ["duration=5.0", "controller.k_a=2.0"]);
        assert_eq!(spec.axes.len(), 2);
        assert_eq!(spec.axes[0].keys, ["ground.mu", "limiter.mu"]);
        assert_eq!(spec.axes[0].points[2], ["0.3", "0.3"]);
        assert_eq!(spec.axes[1].keys, ["limiter.mode"]);
        assert_eq!(spec.axes[1].points, [["\"off\""], ["\"traction\""]]);
        assert_eq!(spec.plots[0].file_stem(), "rmse_position_vs_ground_mu");
        assert_eq!(
            spec.plots[0].spec().only,
            [
                ("ground.mu".to_string(), "0.1".to_string()),
                ("limiter.mode".to_string(), "off".to_string())
            ]
        );
        assert!(ExperimentSpec::is_experiment_file(&file));

        for (text, must) in [
            ("scenes = []", "scenes: expected at least one"),
            (
                "scenes = [\"a.toml\"]\n[vary]\nground.mu = 0.5",
                "vary.ground.mu: is 0.5, expected a list",
            ),
            (
                "scenes = [\"a.toml\"]\n[vary]\nground.mu = { from = 1, to = 0, step = 0.1 }",
                "vary.ground.mu: expected START ≤ STOP",
            ),
            (
                "scenes = [\"a.toml\"]\nzip = [[\"a\", \"b\"]]\n[vary]\na = [1]\nb = [1, 2]",
                "zip[0]: `a` has 1 values and `b` 2",
            ),
            ("scenes = [\"a.toml\"]\nplots = 1", "unknown field `plots`"),
            (
                "name = \"../out\"\nscenes = [\"a.toml\"]",
                "name: got \"../out\"",
            ),
            (
                "name = \"/abs\"\nscenes = [\"a.toml\"]",
                "name: got \"/abs\"",
            ),
            ("name = \"\"\nscenes = [\"a.toml\"]", "name: got \"\""),
            (
                "scenes = [\"a.toml\"]\n[[plot]]\nx = \"a\"\ny = \"b\"\nfile = \"../p\"",
                "plot[0].file: got \"../p\"",
            ),
            (
                "scenes = [\"a.toml\"]\n[[plot]]\nx = \"a\"\ny = \"b\"\n[[plot]]\nx = \"a\"\ny = \"b\"",
                "plot[1]: writes b_vs_a.png and .svg, as plot[0] does",
            ),
        ] {
            std::fs::write(&file, text).unwrap();
            let error = ExperimentSpec::load(&file).unwrap_err().to_string();
            assert!(error.contains("e.toml") && error.contains(must), "{error}");
        }
    }
}
