//! The normal force N each wheel is assumed to carry, for whoever needs one without measuring
//! it (the torque limiter, the analytic predictor): one rule that resolves N from the latest
//! measurement and the robot's loads.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::ground::Ground;
use crate::measurement::Measurement;
use crate::robot::{LoadModel, in_body_frame};

/// Where N comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalForceSource {
    /// The paper's constant (Table 1: N_r = 98.1 N, in fact the whole robot's weight;
    /// docs/design.md#item-7).
    Paper,
    /// The statics of the URDF (≈ 40 N per wheel for robots/twmr.urdf on level ground; on a
    /// slope with its pull's pitch and roll transfer, [`LoadModel::at_on_slope`]).
    Static,
    /// The contact normal force measured at the latest physics step (statics before the first
    /// contact is solved).
    Measured,
    /// Statics plus the load transfer of the measured centripetal acceleration u·ω.
    Model,
}

impl NormalForceSource {
    /// Its name in scene files.
    pub fn name(self) -> &'static str {
        match self {
            NormalForceSource::Paper => "paper",
            NormalForceSource::Static => "static",
            NormalForceSource::Measured => "measured",
            NormalForceSource::Model => "model",
        }
    }
}

/// Resolves N per wheel `[right, left]` from a measurement.
#[derive(Debug, Clone)]
pub struct NormalForces {
    source: NormalForceSource,
    paper_value: f64,
    loads: LoadModel,
    /// The ground, for its pull along itself under the robot (a slope's g sin α).
    ground: Arc<Ground>,
}

impl NormalForces {
    /// N from `source`; `paper_value` (N) is the constant of [`NormalForceSource::Paper`].
    /// `loads` on `ground`.
    pub fn new(
        source: NormalForceSource,
        paper_value: f64,
        loads: LoadModel,
        ground: Arc<Ground>,
    ) -> Self {
        NormalForces {
            source,
            paper_value,
            loads,
            ground,
        }
    }

    /// N `[right, left]` (N, ≥ 0) at the instant of `m`.
    pub fn resolve(&self, m: &Measurement) -> [f64; 2] {
        let source = match self.source {
            // Before the first physics step no contact has been solved: statics.
            NormalForceSource::Measured if !m.contact_known() => NormalForceSource::Static,
            s => s,
        };
        let along = || {
            let world = pull_on_robot(&self.loads, &self.ground, (m.x, m.y, m.theta));
            in_body_frame(world, m.theta)
        };
        let wheels = |l: [f64; 3]| [l[0], l[1]];
        let ground = &self.ground;
        match source {
            NormalForceSource::Paper => [self.paper_value; 2],
            NormalForceSource::Measured => [0, 1].map(|i| m.wheels[i].normal_force.max(0.0)),
            NormalForceSource::Model => {
                let loads = loads_on_terrain(&self.loads, ground, (m.x, m.y, m.theta), m.v);
                wheels(loads.at_on_slope(0.0, m.v * m.omega, along()))
            }
            NormalForceSource::Static => {
                let loads = loads_on_terrain(&self.loads, ground, (m.x, m.y, m.theta), 0.0);
                wheels(loads.at_on_slope(0.0, 0.0, along()))
            }
        }
    }
}

/// Where the three contacts of a robot at pose (x, y, θ) touch the ground, `[right, left,
/// caster]` (x, y) (m): the wheels half a track either side of Q, the caster `caster_x` along
/// the heading.
fn contacts(loads: &LoadModel, (x, y, theta): (f64, f64, f64)) -> [(f64, f64); 3] {
    let (s, c) = theta.sin_cos();
    let a = loads.half_track;
    [
        (x + s * a, y - c * a),
        (x - s * a, y + c * a),
        (x + c * loads.caster_x, y + s * loads.caster_x),
    ]
}

/// Gravity along the ground on a robot at pose (x, y, θ) (world x, y; m/s²), as
/// [`crate::ground::Terrain::gravity_at`] gives it under one point: on a relief, the mean of
/// its splits under the three contacts weighted by their static loads (a robot whose wheels are
/// on a ramp and whose caster is still on the level feels their shares of each grade). On the
/// plane, the split under Q.
pub fn pull_on_robot(loads: &LoadModel, ground: &Ground, pose: (f64, f64, f64)) -> [f64; 2] {
    let terrain = ground.terrain();
    let (x, y, theta) = pose;
    if terrain.is_plane() {
        return terrain.gravity_at(x, y, theta).0;
    }
    let total: f64 = loads.static_loads.iter().sum();
    let mut pull = [0.0; 2];
    for ((px, py), load) in contacts(loads, pose).into_iter().zip(loads.static_loads) {
        let along = terrain.gravity_at(px, py, theta).0;
        for j in 0..2 {
            pull[j] += along[j] * load / total;
        }
    }
    pull
}

/// `loads` (taken under the gravity into the ground at the start) where the robot is on a
/// relief, at pose (x, y, θ) moving at `speed` (m/s) along its heading: each contact's static
/// load scaled by the gravity into the ground under it less the centripetal v² κ of the
/// ground's curvature κ along the heading there, (−g·n − v² κ) / g₀ (over a crest of radius ρ,
/// m (g − v²/ρ)); 0 where v² κ exceeds it (the contact leaves the ground). On the plane:
/// `loads` as they are.
pub fn loads_on_terrain(
    loads: &LoadModel,
    ground: &Ground,
    pose: (f64, f64, f64),
    speed: f64,
) -> LoadModel {
    let terrain = ground.terrain();
    if terrain.is_plane() {
        return *loads;
    }
    let theta = pose.2;
    let g0 = loads.gravity_into_ground();
    let factors = contacts(loads, pose).map(|(x, y)| {
        let into = terrain.gravity_at(x, y, theta).1;
        // A curvature sharper than a wheel (a step's edge) is not one the robot's centre
        // follows: there the models' smooth-ground assumption does not hold, and they take none.
        let curvature = terrain.curvature_along(x, y, theta);
        let curvature = if curvature.abs() * loads.wheel_radius > 1.0 {
            0.0
        } else {
            curvature
        };
        (into - speed * speed * curvature).max(0.0) / g0
    });
    // The wheels take the mean of theirs: the open-loop twin climbing with its centre of mass
    // behind the axle is unstable in yaw, and the grid's rounding (1e-7 between the two
    // wheels' triangles) would start it weaving (measured: 0.16 m sideways after 5 s on a 10°
    // ramp).
    let wheels = (factors[0] + factors[1]) / 2.0;
    loads.scaled_each([wheels, wheels, factors[2]])
}
