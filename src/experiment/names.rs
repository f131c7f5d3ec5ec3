//! The names of a sweep's runs: the base scene's name and each varied value, made
//! file-name safe without two runs ever getting one name.

use std::collections::HashMap;

use super::SweepRun;
use super::fingerprint::short_hash;

/// Refuses two runs whose names are one file name (also on a file system that ignores
/// case), and a run named `table`: one would overwrite the other's files.
pub(super) fn check_distinct_names(runs: &[SweepRun]) -> anyhow::Result<()> {
    let mut seen: HashMap<String, usize> = HashMap::new();
    for (i, run) in runs.iter().enumerate() {
        // `table.csv` is the sweep's table.
        if run.scene.name.eq_ignore_ascii_case("table") {
            anyhow::bail!(
                "a run named `{}` would write over the sweep's table.csv: expected another scene name",
                run.scene.name
            );
        }
        if let Some(&j) = seen.get(&run.scene.name.to_lowercase()) {
            let values = |r: &SweepRun| {
                r.assignments
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            anyhow::bail!(
                "the runs {} and {} would both write `{}.*`: expected varied values that stay distinct as file names",
                values(&runs[j]),
                values(run),
                run.scene.name
            );
        }
        seen.insert(run.scene.name.to_lowercase(), i);
    }
    Ok(())
}

/// A TOML string value without its quotes (`"paper"` → `paper`), for names and tables.
pub(super) fn unquoted(v: &str) -> &str {
    v.strip_prefix('"')
        .and_then(|v| v.strip_suffix('"'))
        .unwrap_or(v)
}

/// A varied value as part of a run's name: as written if it is short and file-name safe;
/// else its safe characters (others become `_`, at most 24) and a short hash of the value, so
/// that two values never give one name (`../a/b` and `../a_b` differ).
pub(super) fn name_part(value: &str) -> String {
    let shown = unquoted(value);
    let safe = file_safe(shown);
    if safe == shown && safe.len() <= 40 {
        safe
    } else {
        let head: String = safe.chars().take(24).collect();
        format!("{head}~{}", short_hash(shown, 8))
    }
}

fn file_safe(v: &str) -> String {
    v.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect()
}
