//! Reading an experiment file (`scenes/sweeps/NAME.toml`) into an [`ExperimentSpec`]: the
//! file as written, deserialized through [`crate::load::Document`], then each part checked by
//! itself (the scenes, each varied key's values, the zipped groups, the plots, the name); an
//! error names the file, the line, the key and what was expected.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::spec::{Axis, ExperimentSpec, NAME_LIMIT, PlotRequest, Variation, check_plots};
use super::variation::range;
use crate::load::{Document, FileError, leaves, set_overrides};
use crate::param::ParamError;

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

/// `[table]`: the metrics of `table.md`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TableRequest {
    columns: Vec<String>,
}

/// A varied key's `{ from, to, step }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RangeSpec {
    from: f64,
    to: f64,
    step: f64,
}

impl ExperimentSpec {
    /// Reads an experiment file; errors name the file, the line, the key and what was
    /// expected.
    pub fn load(path: &Path) -> Result<Self, FileError> {
        let doc = Document::read(path, "experiment file")?;
        let file: ExperimentFile = doc.deserialize()?;
        if file.scenes.is_empty() {
            return Err(doc.error("scenes", "expected at least one scene file"));
        }
        let scenes = file.scenes.iter().map(|s| doc.dir().join(s)).collect();
        let variations = variations_of(&file.vary).map_err(|e| doc.param_error(e))?;
        let axes = axes_of(variations, &file.zip).map_err(|e| doc.param_error(e))?;
        // The sweep's folder is `<out>/<name>.sweep`, each plot `<file>.png` in it: names
        // that would leave the folder (`..`, `/`), hide (a leading `.`) or be empty are refused.
        let name = doc.name_or_stem(file.name, NAME_LIMIT)?;
        check_plots(&file.plot).map_err(|e| doc.param_error(e))?;
        Ok(ExperimentSpec {
            name: Some(name),
            scenes,
            overrides: set_overrides(&file.set),
            axes,
            plots: file.plot,
            table: file.table.map(|t| t.columns).unwrap_or_default(),
        })
    }
}

/// The varied keys of `[vary]`, in file order, each with its values; keys of the file.
fn variations_of(vary: &toml::Table) -> Result<Vec<Variation>, ParamError> {
    let is_leaf = |v: &toml::Value| match v {
        toml::Value::Table(t) => t.contains_key("from"),
        _ => true,
    };
    leaves(vary, &is_leaf)
        .into_iter()
        .map(|(key, value)| {
            let values =
                values_of(&value).map_err(|m| ParamError::new(format!("vary.{key}"), m))?;
            Ok(Variation { key, values })
        })
        .collect()
}

/// A varied key's values: a list of values, or a range `{ from, to, step }`.
fn values_of(value: &toml::Value) -> Result<Vec<String>, String> {
    match value {
        toml::Value::Array(a) if !a.is_empty() => Ok(a.iter().map(|v| v.to_string()).collect()),
        toml::Value::Table(t) => {
            let RangeSpec { from, to, step } =
                t.clone().try_into().map_err(|e: toml::de::Error| {
                    format!("{}; expected {{ from, to, step }}", e.message())
                })?;
            range(from, to, step)
                .map_err(|p| format!("{p} (from = {from}, to = {to}, step = {step})"))
        }
        other => Err(format!(
            "is {other}, expected a list of values or {{ from, to, step }}"
        )),
    }
}

/// The grid's axes: each varied key its own, except zipped keys, which become one axis (their
/// values taken together) at the place of the first. Keys of the file (`zip[0]`).
fn axes_of(variations: Vec<Variation>, zip: &[Vec<String>]) -> Result<Vec<Axis>, ParamError> {
    let mut zipped_into: Vec<Option<usize>> = vec![None; variations.len()];
    for (g, group) in zip.iter().enumerate() {
        for m in
            zip_members(&variations, group).map_err(|m| ParamError::new(format!("zip[{g}]"), m))?
        {
            if zipped_into[m].is_some() {
                return Err(ParamError::new(
                    format!("zip[{g}]"),
                    format!("`{}` is zipped twice", variations[m].key),
                ));
            }
            zipped_into[m] = Some(g);
        }
    }
    let mut axes: Vec<Axis> = Vec::new();
    let mut placed_groups = vec![None; zip.len()];
    for (v, zipped) in variations.into_iter().zip(zipped_into) {
        match zipped.map(|g| (g, placed_groups[g])) {
            None => axes.push(v.into()),
            Some((g, None)) => {
                placed_groups[g] = Some(axes.len());
                axes.push(v.into());
            }
            Some((_, Some(a))) => {
                let axis: &mut Axis = &mut axes[a];
                axis.keys.push(v.key);
                for (point, value) in axis.points.iter_mut().zip(v.values) {
                    point.push(value);
                }
            }
        }
    }
    Ok(axes)
}

/// The places among `variations` of a zipped group's keys: two or more keys of `[vary]`, with
/// as many values each.
fn zip_members(variations: &[Variation], group: &[String]) -> Result<Vec<usize>, String> {
    if group.len() < 2 {
        return Err("expected two or more varied keys".into());
    }
    let members: Vec<usize> = group
        .iter()
        .map(|k| {
            variations
                .iter()
                .position(|v| &v.key == k)
                .ok_or_else(|| format!("`{k}` is not a key of [vary]"))
        })
        .collect::<Result<_, _>>()?;
    let n = variations[members[0]].values.len();
    if let Some(&m) = members.iter().find(|&&m| variations[m].values.len() != n) {
        return Err(format!(
            "`{}` has {} values and `{}` {}: zipped keys need as many values",
            variations[members[0]].key,
            n,
            variations[m].key,
            variations[m].values.len()
        ));
    }
    Ok(members)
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

    #[test]
    fn a_bad_value_names_the_file_its_line_and_its_key() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("e.toml");
        for (text, line, key, message) in [
            (
                "scenes = [\"a.toml\"]\n\n[vary]\nground.mu = 0.5\n",
                4,
                "vary.ground.mu",
                "is 0.5, expected a list",
            ),
            (
                "scenes = [\"a.toml\"]\n[vary]\nlimiter.mode = [\"off\"]\nground.mu = { from = 0.1, to = 0.3, step = \"x\" }\n",
                4,
                "vary.ground.mu",
                "invalid type: string \"x\", expected f64",
            ),
            (
                "scenes = [\"a.toml\"]\n[[plot]]\nx = \"a\"\ny = 3\n",
                4,
                "plot[0].y",
                "invalid type: integer `3`, expected a string",
            ),
            (
                "scenes = [\"a.toml\"]\n[table]\ncolumns = \"rmse\"\n",
                3,
                "table.columns",
                "invalid type: string \"rmse\", expected a sequence",
            ),
        ] {
            std::fs::write(&file, text).unwrap();
            let e = ExperimentSpec::load(&file).unwrap_err();
            assert_eq!(e.file, file);
            assert_eq!(e.key.as_deref(), Some(key), "{e}");
            assert_eq!(e.line, Some(line), "{e}");
            assert!(e.message.contains(message), "{e}");
            assert!(
                e.to_string()
                    .contains(&format!("e.toml: line {line}: {key}: ")),
                "{e}"
            );
        }
    }
}
