//! Your own path: waypoints, inline or from a CSV file, timed or untimed, smoothed so that the
//! references the controller needs exist.
//!
//! The points become a path in time, p̂(t): timed points are joined by straight segments at
//! their own times; untimed points are timed along their polyline by a speed profile (the
//! cruise `speed`, and ramps from and to rest at `accel` where one is given). p̂ is sampled
//! every `smoothing` seconds into the control points c_m of a uniform quintic B-spline,
//!
//!   p(t) = Σ_m c_m N⁵(u − m),   u = (t − τ₀)/h + 3,
//!
//! whose control point c_m sits at its basis function's centre (the Greville abscissa), so
//! that a straight run at constant speed is reproduced exactly and a corner is rounded over
//! about 3h. p is C⁴: v, θ, ω, v̇ and ω̇ (which takes p⃛) are continuous. Its derivatives are
//! B-splines of the differenced control points: d/du Σ c_m N^k(u − m) = Σ (c_m − c_{m−1})
//! N^{k−1}(u − m), and d/dt = (1/h) d/du.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::param::{self, ParamError};

/// `[trajectory] type = "waypoints"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsSpec {
    /// The points: `[x, y]` (m), timed by `speed`, or `[t, x, y]` (s, m) at their own times
    /// (counted from the first point's). Read from `file` when the scene loads.
    #[serde(default)]
    pub points: Vec<Vec<f64>>,
    /// A CSV file of the points, relative to the scene file: a header naming columns `x` and
    /// `y`, and `t` for timed points (units in brackets are ignored: a twmr run's own CSV is
    /// a recorded path).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// Cruise speed along untimed points (m/s); given, it times the points along their path
    /// (times in the points are then ignored).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Acceleration of the ramps from rest at the start and to rest at the end of untimed
    /// points (m/s²); absent: the path starts at `speed` and stops over the smoothing span.
    /// The smoothed reference starts nearly at rest: at t = 0 its speed is (7/24)·accel·h
    /// (the spline averages the ramp over its knots), 0 at the end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel: Option<f64>,
    /// Knot interval h of the smoothing spline (s): corners are rounded over about 3h.
    #[serde(default = "default_smoothing")]
    pub smoothing: f64,
}

fn default_smoothing() -> f64 {
    0.5
}

/// Most control points of a waypoints spline (the path's duration over `smoothing`): four
/// vectors of them take 64 MB at the cap.
pub const MAX_CONTROL_POINTS: f64 = 1e6;

impl WaypointsSpec {
    /// Whether the points carry their times.
    fn timed(&self) -> bool {
        self.speed.is_none()
    }

    /// Checks the values; keys relative to `[trajectory]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        param::positive("smoothing", self.smoothing, "(s)")?;
        if let Some(v) = self.speed {
            param::positive("speed", v, "(m/s)")?;
        }
        if let Some(a) = self.accel {
            param::positive("accel", a, "(m/s²)")?;
            if self.timed() {
                return Err(ParamError::new(
                    "accel",
                    "is for untimed points, expected a `speed` beside it",
                ));
            }
        }
        let n = self.points.len();
        if n < 2 {
            return Err(ParamError::new(
                "points",
                format!("got {n} point(s), expected at least 2"),
            ));
        }
        let width = self.points[0].len();
        let expected = if self.timed() {
            "[t, x, y] (s, m); untimed [x, y] points need a `speed` (m/s)"
        } else {
            "[x, y] or [t, x, y]"
        };
        for (i, p) in self.points.iter().enumerate() {
            let fits = if self.timed() {
                p.len() == 3
            } else {
                p.len() == 2 || p.len() == 3
            };
            if !fits || p.len() != width {
                return Err(ParamError::new(
                    format!("points.{i}"),
                    format!(
                        "got {} numbers, expected {expected}, as every point",
                        p.len()
                    ),
                ));
            }
            if let Some(v) = p.iter().find(|v| !v.is_finite()) {
                return Err(ParamError::new(
                    format!("points.{i}"),
                    format!("got {v}, expected finite numbers"),
                ));
            }
            if self.timed() && i > 0 && p[0] <= self.points[i - 1][0] {
                return Err(ParamError::new(
                    format!("points.{i}"),
                    format!(
                        "got t = {} after t = {}, expected strictly increasing times",
                        param::shown(p[0]),
                        param::shown(self.points[i - 1][0])
                    ),
                ));
            }
        }
        let path = TimedPath::of(self);
        if path.end <= 0.0 {
            return Err(ParamError::new(
                "points",
                "got points that all coincide, expected a path of some length",
            ));
        }
        if path.end / self.smoothing > MAX_CONTROL_POINTS {
            return Err(ParamError::new(
                "smoothing",
                format!(
                    "got {} s over a path of {} s, expected at most {MAX_CONTROL_POINTS} knots",
                    param::shown(self.smoothing),
                    param::shown(path.end)
                ),
            ));
        }
        Ok(())
    }

    /// Reads the points of `file` unless they are given; `base`: the folder a relative path
    /// as written is resolved against (`None`: resolved already).
    pub fn read_file(&mut self, base: Option<&Path>) -> Result<(), String> {
        let Some(file) = self.file.as_mut() else {
            return Ok(());
        };
        if let Some(base) = base.filter(|_| file.is_relative()) {
            *file = base.join(&*file);
        }
        if self.points.is_empty() {
            self.points = read_points(file)?;
        }
        Ok(())
    }
}

/// The points of a CSV file with a header naming `x`, `y` and, optionally, `t` (`x [m]` reads
/// as `x`): `[t, x, y]` rows where there is a `t` column, else `[x, y]`.
fn read_points(path: &Path) -> Result<Vec<Vec<f64>>, String> {
    let text = crate::input::read_text(path, crate::input::TABLE_LIMIT, "a CSV table")
        .map_err(|e| e.to_string())?;
    let shown = path.display();
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| format!("{shown}: cannot read its header: {e}"))?
        .clone();
    let column = |name: &str| crate::input::column_index(&header, name);
    let (Some(x), Some(y)) = (column("x"), column("y")) else {
        return Err(format!(
            "{shown}: got columns {}, expected a header with `x` and `y` (and `t` for timed points)",
            crate::input::shorten(&header.iter().collect::<Vec<_>>().join(", "), 120)
        ));
    };
    let t = column("t");
    let mut points = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let line = i + 2;
        let record = record.map_err(|e| format!("{shown}: line {line}: {e}"))?;
        let number = |c: usize, name: &str| -> Result<f64, String> {
            let field = record.get(c).unwrap_or("");
            field.parse::<f64>().map_err(|_| {
                format!(
                    "{shown}: line {line}: column `{name}`: got {:?}, expected a number",
                    crate::input::shorten(field, 40)
                )
            })
        };
        let mut row = Vec::with_capacity(3);
        if let Some(t) = t {
            row.push(number(t, "t")?);
        }
        row.push(number(x, "x")?);
        row.push(number(y, "y")?);
        points.push(row);
    }
    Ok(points)
}

/// The points as a path in time: timed points joined by straight segments at their own
/// times, or untimed points travelled along their polyline by a speed profile.
struct TimedPath {
    positions: Vec<[f64; 2]>,
    /// The vertices' times (timed) or distances along the polyline (untimed).
    stations: Vec<f64>,
    /// The speed profile of untimed points.
    profile: Option<SpeedProfile>,
    /// When the path reaches its last point (s).
    end: f64,
}

impl TimedPath {
    fn of(spec: &WaypointsSpec) -> Self {
        let xy = |p: &Vec<f64>| [p[p.len() - 2], p[p.len() - 1]];
        let positions: Vec<[f64; 2]> = spec.points.iter().map(xy).collect();
        let Some(speed) = spec.speed else {
            // Times from the first point's: a path recorded from t = 30 s starts at once.
            let t0 = spec.points.first().map_or(0.0, |p| p[0]);
            let stations: Vec<f64> = spec.points.iter().map(|p| p[0] - t0).collect();
            let end = stations.last().copied().unwrap_or(0.0);
            return TimedPath {
                positions,
                stations,
                profile: None,
                end,
            };
        };
        let mut arc = vec![0.0];
        for w in positions.windows(2) {
            let last = *arc.last().expect("non-empty");
            arc.push(last + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
        }
        let length = *arc.last().expect("non-empty");
        let profile = SpeedProfile::new(length, speed, spec.accel);
        TimedPath {
            positions,
            stations: arc,
            end: if length > 0.0 { profile.duration } else { 0.0 },
            profile: Some(profile),
        }
    }

    /// The point of the path at time t. Before the start: the first point where the path
    /// starts from rest, else the first segment run backwards at its speed; after the end,
    /// the last point.
    fn at(&self, t: f64) -> [f64; 2] {
        // Where along the stations t falls: a time, or the distance travelled by t.
        let station = match &self.profile {
            None => t,
            Some(profile) if profile.accel.is_some() => profile.distance_at(t.max(0.0)),
            Some(profile) => profile.distance_at(t),
        };
        let (st, ps) = (&self.stations, &self.positions);
        let last = st.len() - 1;
        if station >= st[last] {
            return ps[last];
        }
        // Before the first station: along the first segment of non-zero extent, backwards.
        let k = if station <= st[0] {
            (1..st.len()).find(|&k| st[k] > st[0]).unwrap_or(1)
        } else {
            st.partition_point(|&s| s <= station).clamp(1, last)
        };
        let span = st[k] - st[k - 1];
        let u = if span > 0.0 {
            (station - st[k - 1]) / span
        } else {
            1.0
        };
        [
            ps[k - 1][0] + u * (ps[k][0] - ps[k - 1][0]),
            ps[k - 1][1] + u * (ps[k][1] - ps[k - 1][1]),
        ]
    }
}

/// Distance along the path against time: a trapezoid (ramps at `accel` from and to rest,
/// cruise at `speed`, or a triangle where the path is too short to reach it), or, without
/// `accel`, cruise from start to end.
struct SpeedProfile {
    accel: Option<f64>,
    /// The speed reached (m/s).
    peak: f64,
    /// Time of each ramp (s).
    ramp: f64,
    duration: f64,
}

impl SpeedProfile {
    fn new(length: f64, speed: f64, accel: Option<f64>) -> Self {
        match accel {
            None => SpeedProfile {
                accel,
                peak: speed,
                ramp: 0.0,
                duration: length / speed,
            },
            Some(a) => {
                let peak = speed.min((a * length).sqrt());
                let ramp = peak / a;
                SpeedProfile {
                    accel,
                    peak,
                    ramp,
                    duration: 2.0 * ramp + (length - peak * ramp) / peak,
                }
            }
        }
    }

    /// The distance travelled by time t: s = a t²/2 on the ramp up, then v t − v²/(2a) at
    /// the cruise, and L − a τ²/2 with τ the time left on the ramp down.
    fn distance_at(&self, t: f64) -> f64 {
        let Some(a) = self.accel else {
            return self.peak * t;
        };
        let ramp_length = 0.5 * self.peak * self.ramp;
        let length = 2.0 * ramp_length + self.peak * (self.duration - 2.0 * self.ramp);
        if t <= self.ramp {
            0.5 * a * t * t
        } else if t <= self.duration - self.ramp {
            ramp_length + self.peak * (t - self.ramp)
        } else {
            let left = (self.duration - t).max(0.0);
            length - 0.5 * a * left * left
        }
    }
}

/// Degree of the smoothing spline.
const DEGREE: usize = 5;

/// The smoothed path: a uniform quintic B-spline in time and its derivatives' control points.
#[derive(Debug, Clone)]
pub struct WaypointSpline {
    /// Control points of p and of its first three u-derivatives (differenced).
    control: [Vec<[f64; 2]>; 4],
    /// Time of control point 0 (s).
    start: f64,
    /// Knot interval h (s).
    h: f64,
}

impl WaypointSpline {
    /// The spline of a checked spec.
    pub fn new(spec: &WaypointsSpec) -> Self {
        let path = TimedPath::of(spec);
        let h = spec.smoothing;
        // Three knots before t = 0 (the spline needs five control points before its first
        // segment) and enough past the end that the last point is held at rest.
        let start = -3.0 * h;
        let count = ((path.end - start) / h).ceil() as usize + DEGREE + 2;
        let p: Vec<[f64; 2]> = (0..count).map(|m| path.at(start + m as f64 * h)).collect();
        let difference = |c: &Vec<[f64; 2]>| -> Vec<[f64; 2]> {
            let mut d = vec![[0.0, 0.0]];
            d.extend(c.windows(2).map(|w| [w[1][0] - w[0][0], w[1][1] - w[0][1]]));
            d
        };
        let d1 = difference(&p);
        let d2 = difference(&d1);
        let d3 = difference(&d2);
        WaypointSpline {
            control: [p, d1, d2, d3],
            start,
            h,
        }
    }

    /// Position and its first three time derivatives at t.
    pub fn jet(&self, t: f64) -> [[f64; 2]; 4] {
        let n = self.control[0].len();
        // u in the segments where all six control points exist; past the end, the held
        // last point (its derivatives zero).
        let u = ((t - self.start) / self.h + 3.0).clamp(DEGREE as f64, n as f64 - 1e-9);
        let segment = (u.floor() as usize).min(n - 1);
        let mut jet = [[0.0; 2]; 4];
        let mut scale = 1.0;
        for (order, control) in self.control.iter().enumerate() {
            jet[order] = de_boor(control, DEGREE - order, segment, u);
            jet[order] = [jet[order][0] * scale, jet[order][1] * scale];
            scale /= self.h;
        }
        jet
    }
}

/// The value at u of the uniform B-spline of `degree` with unit knots, control point m's
/// basis function supported on [m, m + degree + 1] (de Boor's algorithm on the segment
/// [segment, segment + 1), which the control points segment − degree ..= segment span).
fn de_boor(control: &[[f64; 2]], degree: usize, segment: usize, u: f64) -> [f64; 2] {
    // Shifted so that the points of this segment, for any degree ≤ DEGREE, are the last
    // degree + 1 of c_{segment−DEGREE ..= segment}.
    let mut d = [[0.0; 2]; DEGREE + 1];
    let first = segment - degree;
    d[..=degree].copy_from_slice(&control[first..=segment]);
    for r in 1..=degree {
        for j in (r..=degree).rev() {
            let knot = (first + j) as f64;
            let alpha = (u - knot) / (degree + 1 - r) as f64;
            d[j] = [
                (1.0 - alpha) * d[j - 1][0] + alpha * d[j][0],
                (1.0 - alpha) * d[j - 1][1] + alpha * d[j][1],
            ];
        }
    }
    d[degree]
}
