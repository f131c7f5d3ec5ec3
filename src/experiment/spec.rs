//! What a sweep runs, written down: base scenes, fixed overrides, the varied keys (axes), and
//! the plots and table it writes. From the command line (`--vary`) or an experiment file
//! (`scenes/sweeps/NAME.toml`).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::plot::PlotSpec;

/// A `--vary` that cannot be parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--vary {spec}: {problem}")]
pub struct VariationError {
    /// The `--vary` argument as given.
    pub spec: String,
    /// What is wrong, and what was expected.
    pub problem: String,
}

/// Most values one range may give.
const MAX_VALUES: usize = 10_000;

/// One varied key and its values (each a TOML value, as for `--set`).
#[derive(Debug, Clone, PartialEq)]
pub struct Variation {
    /// Dotted scene key, e.g. `ground.mu`.
    pub key: String,
    /// The values, as written.
    pub values: Vec<String>,
}

impl Variation {
    /// Parses `KEY=V1,V2,...` or `KEY=START:STOP:STEP` (inclusive of STOP within half a step).
    /// Commas inside brackets, braces or quotes do not split.
    pub fn parse(spec: &str) -> Result<Variation, VariationError> {
        let error = |problem: String| VariationError {
            spec: spec.to_string(),
            problem,
        };
        let (key, rest) = spec
            .split_once('=')
            .ok_or_else(|| error("expected KEY=V1,V2,... or KEY=START:STOP:STEP".into()))?;
        let key = key.trim().to_string();
        if key.is_empty() {
            return Err(error("empty key".into()));
        }
        let rest = rest.trim();
        let parts: Vec<&str> = rest.split(':').collect();
        let values = if parts.len() == 3 && !rest.contains([',', '[', '{', '"']) {
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .map_err(|_| error(format!("`{s}` is not a number")))
            };
            range(num(parts[0])?, num(parts[1])?, num(parts[2])?).map_err(error)?
        } else {
            split_top_level(rest)
        };
        if values.iter().any(|v| v.is_empty()) {
            return Err(error("empty value".into()));
        }
        Ok(Variation { key, values })
    }
}

/// `start, start + step, ...` up to `stop` (within half a step), each rounded to 12
/// significant digits so that 0.1 + 0.2 prints as 0.3.
fn range(start: f64, stop: f64, step: f64) -> Result<Vec<String>, String> {
    if !(step > 0.0 && step.is_finite() && start.is_finite() && stop >= start) {
        return Err("expected START ≤ STOP and STEP > 0".into());
    }
    let n = ((stop - start) / step + 0.5).floor() as usize + 1;
    if n > MAX_VALUES {
        return Err(format!("{n} values, expected at most {MAX_VALUES}"));
    }
    Ok((0..n)
        .map(|i| format!("{}", round12(start + step * i as f64)))
        .collect())
}

fn round12(v: f64) -> f64 {
    if v == 0.0 {
        return 0.0;
    }
    let digits = 12 - v.abs().log10().ceil() as i32;
    let scale = 10f64.powi(digits);
    (v * scale).round() / scale
}

fn split_top_level(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut quoted = false;
    let mut current = String::new();
    for c in s.chars() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                out.push(current.trim().to_string());
                current.clear();
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    out.push(current.trim().to_string());
    out
}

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
        std::fs::read_to_string(path)
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .is_some_and(|t| t.contains_key("scenes") || t.contains_key("vary"))
    }

    /// Reads an experiment file; errors name the file, the key and what was expected.
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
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
                    range(range_spec.from, range_spec.to, range_spec.step)
                        .map_err(|p| fail(&what, p))?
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
        Ok(ExperimentSpec {
            name: Some(file.name.unwrap_or_else(|| {
                path.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "sweep".into())
            })),
            scenes,
            overrides,
            axes,
            plots: file.plot,
            table: file.table.map(|t| t.columns).unwrap_or_default(),
        })
    }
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
    fn variations_parse_lists_and_ranges() {
        let v = Variation::parse("ground.mu=0.1:0.7:0.2").unwrap();
        assert_eq!(v.values, ["0.1", "0.3", "0.5", "0.7"]);
        let v = Variation::parse("limiter.mode=off,\"paper\",traction").unwrap();
        assert_eq!(v.values, ["off", "\"paper\"", "traction"]);
        let v = Variation::parse("ground.patches=[{min=[1,2],max=[3,4],mu=0.1}],[]").unwrap();
        assert_eq!(v.values.len(), 2);
        assert!(Variation::parse("ground.mu").is_err());
        assert!(Variation::parse("ground.mu=0.7:0.1:0.1").is_err());
    }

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
        ] {
            std::fs::write(&file, text).unwrap();
            let error = ExperimentSpec::load(&file).unwrap_err().to_string();
            assert!(error.contains("e.toml") && error.contains(must), "{error}");
        }
    }
}
