//! The per-sample quantities, named once: the CSV's columns and the recording's time series
//! are both made from this table.

mod analytic;
mod robot;
mod sensors;
mod wheel;

use crate::measurement::Side;
use crate::sample::Sample;

/// How a column reads its value from a sample.
#[derive(Clone, Copy)]
pub enum Accessor {
    /// A robot-wide quantity.
    Robot(fn(&Sample) -> f64),
    /// A per-wheel quantity; the index is 0 = right, 1 = left.
    Wheel(fn(&Sample, usize) -> f64),
}

/// One per-sample quantity.
#[derive(Clone)]
pub struct Column {
    /// Name (snake_case), unique: e.g. `slip_long_right`.
    pub name: String,
    /// SI unit, `1` for dimensionless.
    pub unit: &'static str,
    /// The plot it belongs to in the recording (`plots/<plot>/<name>`), if any.
    pub plot: Option<&'static str>,
    /// What it means.
    pub description: &'static str,
    accessor: Accessor,
    wheel: usize,
}

impl Column {
    /// Its value in a sample.
    pub fn value(&self, s: &Sample) -> f64 {
        match self.accessor {
            Accessor::Robot(f) => f(s),
            Accessor::Wheel(f) => f(s, self.wheel),
        }
    }

    /// The CSV header: `name [unit]`.
    pub fn header(&self) -> String {
        format!("{} [{}]", self.name, self.unit)
    }
}

/// One column's name, unit, plot, description and accessor (per wheel: before the side is
/// appended to the name).
type Spec = (
    &'static str,
    &'static str,
    Option<&'static str>,
    &'static str,
    Accessor,
);

/// All columns, in CSV order: robot-wide first, then each wheel quantity for right and left;
/// with `analytic`, the analytic models' columns too; with `sensors`, the sensors' readings
/// and odometry.
pub fn columns_with(analytic: bool, sensors: bool) -> Vec<Column> {
    let mut out = columns();
    if analytic {
        out.extend(expand(analytic::ANALYTIC));
        out.push(Column {
            name: "twin_x".into(),
            unit: "m",
            plot: None,
            description: "open-loop twin: Q",
            accessor: Accessor::Robot(|s| s.analytic.map_or(f64::NAN, |a| a.twin.x)),
            wheel: 0,
        });
        out.push(Column {
            name: "twin_y".into(),
            unit: "m",
            plot: None,
            description: "open-loop twin: Q",
            accessor: Accessor::Robot(|s| s.analytic.map_or(f64::NAN, |a| a.twin.y)),
            wheel: 0,
        });
    }
    if sensors {
        out.extend(robot_wide(sensors::SENSORS));
        out.extend(expand(sensors::SENSOR_WHEEL));
    }
    out
}

/// Robot-wide columns, one per spec.
fn robot_wide(specs: &[Spec]) -> Vec<Column> {
    (specs.iter())
        .map(|&(name, unit, plot, description, accessor)| Column {
            name: name.to_string(),
            unit,
            plot,
            description,
            accessor,
            wheel: 0,
        })
        .collect()
}

fn expand(specs: &[Spec]) -> Vec<Column> {
    let mut out = Vec::new();
    for &(name, unit, plot, description, accessor) in specs {
        for (wheel, side) in Side::BOTH.iter().enumerate() {
            out.push(Column {
                name: format!("{name}_{}", side.name()),
                unit,
                plot,
                description,
                accessor,
                wheel,
            });
        }
    }
    out
}

/// All columns, in CSV order: robot-wide first, then each wheel quantity for right and left.
pub fn columns() -> Vec<Column> {
    let mut out = robot_wide(robot::ROBOT);
    out.extend(expand(wheel::WHEEL));
    out
}
