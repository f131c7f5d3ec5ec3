//! Per-wheel pairs in the JSON outputs, labelled: `{"right": …, "left": …}` (as
//! `#[serde(with = "per_wheel")]` on a `[T; 2]` field in `[right, left]` order). Read back from
//! that form or from the unlabelled `[right, left]` arrays that earlier summaries hold, so that
//! a sweep resumes over them. A wheel left out is refused where a figure must have both
//! (`[f64; 2]`), and reads as none where it may be absent (`[Option<f64>; 2]`, an onset).

use serde::ser::SerializeStruct;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Writes `[right, left]` as `{"right": right, "left": left}`.
pub fn serialize<S: Serializer, T: Serialize>(pair: &[T; 2], s: S) -> Result<S::Ok, S::Error> {
    let mut wheels = s.serialize_struct("PerWheel", 2)?;
    wheels.serialize_field("right", &pair[0])?;
    wheels.serialize_field("left", &pair[1])?;
    wheels.end()
}

/// Either form a summary has held.
#[derive(Deserialize)]
#[serde(untagged)]
enum EitherForm<T> {
    Labelled { right: T, left: T },
    Array([T; 2]),
}

/// Reads `{"right": …, "left": …}`, or an earlier summary's `[right, left]`.
pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<[T; 2], D::Error> {
    Ok(match EitherForm::deserialize(d)? {
        EitherForm::Labelled { right, left } => [right, left],
        EitherForm::Array(pair) => pair,
    })
}

#[cfg(test)]
mod tests {
    #[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
    struct Pair {
        #[serde(with = "super")]
        onset: [Option<f64>; 2],
    }

    #[test]
    fn pairs_are_labelled_and_old_arrays_still_read() {
        let pair = Pair {
            onset: [Some(1.5), None],
        };
        let text = serde_json::to_string(&pair).expect("serializes");
        assert_eq!(text, r#"{"onset":{"right":1.5,"left":null}}"#);
        assert_eq!(serde_json::from_str::<Pair>(&text).expect("reads"), pair);
        let old: Pair = serde_json::from_str(r#"{"onset":[1.5,null]}"#).expect("reads");
        assert_eq!(old, pair);
        // A figure of one wheel only is not a pair.
        #[derive(serde::Deserialize, Debug)]
        struct Figures {
            #[serde(with = "super")]
            #[allow(dead_code)]
            slip_time: [f64; 2],
        }
        assert!(serde_json::from_str::<Figures>(r#"{"slip_time":{"right":1.5}}"#).is_err());
        assert!(serde_json::from_str::<Figures>(r#"{"slip_time":[1.5]}"#).is_err());
    }
}
