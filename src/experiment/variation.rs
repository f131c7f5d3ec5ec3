//! `--vary` and `{ from, to, step }`: a varied key's values, from a list or a range. Range
//! arithmetic never gives NaN or an infinity: a range too large, or of a step too small for
//! its values to be told apart, is refused.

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
/// significant digits so that 0.1 + 0.2 prints as 0.3. Refused: a range of more than
/// [`MAX_VALUES`] values (or of a count that is not finite), and a step too small to tell two
/// values apart in 12 digits. Never gives NaN or an infinity.
pub(super) fn range(start: f64, stop: f64, step: f64) -> Result<Vec<String>, String> {
    if !(step > 0.0 && step.is_finite() && start.is_finite() && stop.is_finite() && stop >= start) {
        return Err("expected START ≤ STOP and STEP > 0, all finite".into());
    }
    // stop − start overflows for ranges spanning more than f64::MAX; the quotients do not.
    let span = stop - start;
    let steps = if span.is_finite() {
        span / step
    } else {
        stop / step - start / step
    };
    if !(steps.is_finite() && steps + 1.0 <= MAX_VALUES as f64) {
        return Err(format!(
            "the range gives {} values, expected at most {MAX_VALUES}",
            if steps.is_finite() {
                format!("{:.0}", (steps + 0.5).floor() + 1.0)
            } else {
                "more than 10^308".to_string()
            }
        ));
    }
    let n = (steps + 0.5).floor() as usize + 1;
    let mut values: Vec<f64> = Vec::with_capacity(n);
    for i in 0..n {
        let k = i as f64;
        let mut v = start + step * k;
        if !v.is_finite() {
            // step · i overflows on the way to a value that does not.
            v = (start / 2.0 + step / 2.0 * k) * 2.0;
        }
        // 0.1 · 2 − 0.2 is 2.8e-17, not 0: a value within a billionth of a step of zero is
        // zero.
        let v = if v.abs() < step * 1e-9 {
            0.0
        } else {
            round12(v)
        };
        if !v.is_finite() {
            return Err(format!("value {i} of the range is not a finite number"));
        }
        if values.last() == Some(&v) {
            return Err(format!(
                "STEP is too small to tell values apart near {} (values are written with 12 significant digits)",
                number(v)
            ));
        }
        values.push(v);
    }
    Ok(values.into_iter().map(number).collect())
}

/// `v` rounded to 12 significant digits (through its decimal form, so that no scale factor
/// can overflow).
fn round12(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// `v` as a TOML number: plain for ordinary magnitudes, with an exponent for tiny and huge
/// ones (a plain 1e20 would be an integer too large for TOML; a plain 1e-300 would be 300
/// zeros in a run name).
fn number(v: f64) -> String {
    if v == 0.0 || (1e-5..1e15).contains(&v.abs()) {
        format!("{}", v + 0.0)
    } else {
        format!("{v:e}")
    }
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
    fn tiny_and_huge_ranges_give_finite_distinct_values_and_overflowing_ones_are_refused() {
        let values = |spec: &str| Variation::parse(spec).map(|v| v.values);
        assert_eq!(
            values("x=1e-300:3e-300:1e-300").unwrap(),
            ["1e-300", "2e-300", "3e-300"]
        );
        assert_eq!(
            values("x=-1e308:1e308:1e308").unwrap(),
            ["-1e308", "0", "1e308"]
        );
        assert_eq!(
            values("x=1e15:3e15:1e15").unwrap(),
            ["1e15", "2e15", "3e15"]
        );
        assert_eq!(
            values("x=-0.2:0.2:0.1").unwrap(),
            ["-0.2", "-0.1", "0", "0.1", "0.2"]
        );
        for spec in [
            "x=1e-300:1e-299:1e-301",
            "x=-1e308:1e308:1e307",
            "x=0:1e-20:1e-22",
        ] {
            let v = values(spec).unwrap();
            assert!(
                v.iter().all(|x| x.parse::<f64>().is_ok_and(f64::is_finite)),
                "{spec}: {v:?}"
            );
        }
        for (spec, must) in [
            ("x=-1e308:1e308:1", "more than 10^308 values"),
            ("x=0:1:1e-320", "values, expected at most 10000"),
            ("x=0:20000:1", "20001 values, expected at most 10000"),
            (
                "x=1:1.000000000001:1e-14",
                "STEP is too small to tell values apart near 1",
            ),
            ("x=0:inf:1", "all finite"),
            ("x=0:1:NaN", "all finite"),
        ] {
            let e = Variation::parse(spec).unwrap_err().to_string();
            assert!(e.contains(spec) && e.contains(must), "{spec}: {e}");
            assert!(!e.contains("NaN is"), "{e}");
        }
    }
}
