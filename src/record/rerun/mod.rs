//! The Rerun recording of a run: static scene (ground coloured by μ, reference path, robot
//! geometry), body transforms, the travelled path, contact-force arrows and time series.
//!
//! Samples are buffered and sent as columns (`send_columns`) every [`FLUSH_EVERY`] samples:
//! per-sample `log` calls would cost more than the physics.

mod ground;
mod link_tree;
mod sinks;
mod static_scene;

use link_tree::LinkTree;
use sinks::{Layout, RrdFile, ViewerLink};
pub use sinks::{RerunSinks, RrdTarget};

use nalgebra::{UnitQuaternion, Vector3};
use rerun::{Color, RecordingStream, TimeColumn};

use super::RecordParams;
use super::columns::{Column, columns_with};
use crate::ground::{Ground, Terrain};
use crate::measurement::Side;
use crate::robot::{CHASSIS, RobotModel};
use crate::sample::Sample;
use crate::trajectory::Trajectory;
use static_scene::{p3, quat};

/// Timeline of the recording: simulated time.
pub const TIMELINE: &str = "sim_time";
/// Most points kept in the travelled path.
const PATH_POINTS: usize = 1500;
/// How far the travelled path is drawn over the ground (m).
const PATH_ABOVE: f64 = 0.005;

/// Samples buffered before they are sent.
pub const FLUSH_EVERY: usize = 500;

/// What a recording shows of its run, beside the robot and the ground.
#[derive(Debug, Clone)]
pub struct RecordingSetup {
    /// The recording's name (the scene's).
    pub name: String,
    /// The reference trajectory, drawn over `duration` (s).
    pub trajectory: Trajectory,
    /// Simulated duration (s).
    pub duration: f64,
    /// Where Q starts (m), so that the drawn ground covers it.
    pub start: [f64; 2],
    /// The analytic models run: record their columns and the twin's ghost.
    pub analytic: bool,
    /// The sensors' readings and odometry are in the samples.
    pub sensors: bool,
    /// The torque limiter is on: plot its bounds (±∞ otherwise).
    pub torque_limits: bool,
    /// Rate and arrow scale.
    pub params: RecordParams,
}

/// The twin's pose, buffered for the ghost.
struct Ghost {
    q_in_chassis: Vector3<f64>,
    q_height: f64,
    translations: Vec<[f32; 3]>,
    rotations: Vec<rerun::Quaternion>,
}

/// Buffered Rerun logging of one run.
pub struct RerunRecorder {
    ghost: Option<Ghost>,
    /// The ground's relief, that the path and the ghost follow; `None` on a plane (drawn at
    /// z = 0).
    relief: Option<Terrain>,
    stream: RecordingStream,
    rrd_file: Option<RrdFile>,
    viewer: Option<ViewerLink>,
    columns: Vec<Column>,
    plotted: Vec<usize>,
    links: LinkTree,
    times: Vec<f64>,
    values: Vec<Vec<f64>>,
    translations: Vec<Vec<[f32; 3]>>,
    rotations: Vec<Vec<rerun::Quaternion>>,
    arrow_origins: [Vec<[f32; 3]>; 2],
    arrow_vectors: [Vec<[f32; 3]>; 2],
    path: Vec<[f32; 3]>,
    path_every: usize,
    path_log_every: usize,
    samples_seen: usize,
    arrow_scale: f64,
    arrow_offset: f64,
    last_path_time: f64,
}

impl RerunRecorder {
    /// Opens the sinks and logs the static scene.
    pub fn new(
        sinks: &RerunSinks,
        setup: &RecordingSetup,
        model: &RobotModel,
        ground: &Ground,
    ) -> anyhow::Result<Self> {
        let layout = Layout {
            key: link_tree::chassis_entity(model).to_string(),
            make: static_scene::blueprint,
        };
        let (stream, rrd_file, viewer) = sinks.open(&setup.name, &layout)?;
        stream.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let n_path = ((setup.duration * 20.0) as usize).clamp(200, 20_000);
        let reference = setup.trajectory.polyline(setup.duration, n_path);
        static_scene::log_reference(&stream, &reference, ground)?;
        self::ground::log_ground(&stream, ground, &reference, setup.start)?;
        let links = LinkTree::log(&stream, model)?;
        static_scene::log_close_up_frame(&stream, model, &links.body_entities[CHASSIS])?;
        let ghost = if setup.analytic {
            static_scene::log_ghost(&stream, model)?;
            Some(Ghost {
                q_in_chassis: model.q_in_chassis,
                q_height: model.q_height(),
                translations: Vec::new(),
                rotations: Vec::new(),
            })
        } else {
            None
        };
        static_scene::log_spokes(&stream, model, &links.body_entities)?;

        let columns = columns_with(setup.analytic, setup.sensors);
        let plotted: Vec<usize> = columns
            .iter()
            .enumerate()
            .filter(|(_, c)| c.plot.is_some())
            // Limits are ±∞ with the limiter off: nothing to draw.
            .filter(|(_, c)| setup.torque_limits || !c.name.starts_with("torque_limit"))
            .map(|(i, _)| i)
            .collect();
        for &i in &plotted {
            let c = &columns[i];
            stream.log_static(
                format!("plots/{}/{}", c.plot.expect("filtered"), c.name),
                &rerun::SeriesLines::new().with_names([c.name.as_str()]),
            )?;
        }
        for side in Side::BOTH {
            stream.log_static(
                format!("world/contact_force/{}", side.name()),
                // Style only: static components shadow timed ones, so no vectors here.
                &rerun::Arrows3D::update_fields()
                    .with_radii([0.008])
                    .with_colors([Color::from_rgb(255, 190, 0)]),
            )?;
        }
        let bodies = model.bodies.len();
        let record_dt = 1.0 / setup.params.rate;
        Ok(RerunRecorder {
            ghost,
            relief: (!ground.terrain().is_plane()).then(|| ground.terrain().clone()),
            stream,
            rrd_file,
            viewer,
            values: vec![Vec::new(); plotted.len()],
            plotted,
            columns,
            links,
            times: Vec::new(),
            translations: vec![Vec::new(); bodies],
            rotations: vec![Vec::new(); bodies],
            arrow_origins: [Vec::new(), Vec::new()],
            arrow_vectors: [Vec::new(), Vec::new()],
            path: Vec::new(),
            path_every: ((0.1 / record_dt).round() as usize).max(1),
            path_log_every: ((1.0 / record_dt).round() as usize).max(1),
            samples_seen: 0,
            arrow_scale: setup.params.force_arrow_scale,
            arrow_offset: model.wheels.iter().map(|w| w.width).fold(0.0, f64::max) / 2.0 + 0.02,
            last_path_time: f64::NEG_INFINITY,
        })
    }

    /// Buffers one sample (with the bodies' world poses it carries); sends when the buffer is
    /// full.
    pub fn push(&mut self, sample: &Sample) -> anyhow::Result<()> {
        let body_poses = &sample.body_poses;
        self.times.push(sample.t);
        for (slot, &i) in self.values.iter_mut().zip(&self.plotted) {
            slot.push(self.columns[i].value(sample));
        }
        for b in 0..body_poses.len() {
            let pose = self.links.body_pose(b, body_poses);
            self.translations[b].push(p3(&pose.translation.vector));
            self.rotations[b].push(quat(&pose.rotation));
        }
        // Arrows start beside each wheel (outboard of its contact point), or the solid wheel
        // would hide them.
        let axle = body_poses
            .first()
            .map_or(Vector3::y(), |p| p.rotation * Vector3::y());
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            let w = &sample.measurement.wheels[i];
            let outward = side.y_sign() * self.arrow_offset;
            self.arrow_origins[i].push(p3(&(w.contact_point + axle * outward)));
            self.arrow_vectors[i].push(p3(&(w.contact_force * self.arrow_scale)));
        }
        if let Some(g) = self.ghost.as_mut() {
            let twin = sample.analytic.map(|a| a.twin).unwrap_or_default();
            let (q, rotation) = match &self.relief {
                None => (
                    Vector3::new(twin.x, twin.y, g.q_height),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), twin.theta),
                ),
                // Standing on the ground under Q: tilted to its normal n there, Q over (x, y)
                // at q_height from the ground's tangent plane.
                Some(terrain) => {
                    let under = terrain.under(twin.x, twin.y);
                    let height = under.map_or(0.0, |p| p.height);
                    let n = under.map_or(Vector3::z(), |p| p.normal);
                    let q_z = height + g.q_height / n.z.max(0.1);
                    (
                        Vector3::new(twin.x, twin.y, q_z),
                        static_scene::standing_on(&n, twin.theta),
                    )
                }
            };
            g.translations.push(p3(&(q - rotation * g.q_in_chassis)));
            g.rotations.push(quat(&rotation));
        }
        if self.samples_seen.is_multiple_of(self.path_every) {
            let m = &sample.measurement;
            self.path.push(match &self.relief {
                None => [m.x as f32, m.y as f32, PATH_ABOVE as f32],
                Some(terrain) => static_scene::on_relief(terrain, m.x, m.y, PATH_ABOVE),
            });
            // The whole path is logged again every second: keep it at most PATH_POINTS long
            // (halving its resolution when full) so a long run's recording grows linearly.
            if self.path.len() > PATH_POINTS {
                self.path = self.path.iter().step_by(2).copied().collect();
                self.path_every *= 2;
            }
        }
        if self.samples_seen.is_multiple_of(self.path_log_every) {
            self.log_path(sample.t)?;
        }
        self.samples_seen += 1;
        if self.times.len() >= FLUSH_EVERY {
            self.send()?;
        }
        Ok(())
    }

    /// Sends everything buffered.
    pub fn send(&mut self) -> anyhow::Result<()> {
        if self.times.is_empty() {
            return Ok(());
        }
        let time = TimeColumn::new_duration_secs(TIMELINE, self.times.iter().copied());
        for (slot, &i) in self.values.iter_mut().zip(&self.plotted) {
            let c = &self.columns[i];
            self.stream.send_columns(
                format!("plots/{}/{}", c.plot.expect("plotted"), c.name),
                [time.clone()],
                rerun::Scalars::new(slot.drain(..)).columns_of_unit_batches()?,
            )?;
        }
        for (b, entity) in self.links.body_entities.iter().enumerate() {
            self.stream.send_columns(
                entity.clone(),
                [time.clone()],
                rerun::Transform3D::update_fields()
                    .with_many_translation(self.translations[b].drain(..))
                    .with_many_quaternion(self.rotations[b].drain(..))
                    .columns_of_unit_batches()?,
            )?;
        }
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            self.stream.send_columns(
                format!("world/contact_force/{}", side.name()),
                [time.clone()],
                rerun::Arrows3D::update_fields()
                    .with_origins(self.arrow_origins[i].drain(..))
                    .with_vectors(self.arrow_vectors[i].drain(..))
                    .columns_of_unit_batches()?,
            )?;
        }
        if let Some(g) = self.ghost.as_mut() {
            self.stream.send_columns(
                "world/twin",
                [time.clone()],
                rerun::Transform3D::update_fields()
                    .with_many_translation(g.translations.drain(..))
                    .with_many_quaternion(g.rotations.drain(..))
                    .columns_of_unit_batches()?,
            )?;
        }
        let t_last = *self.times.last().expect("non-empty");
        if t_last > self.last_path_time {
            self.log_path(t_last)?;
        }
        self.times.clear();
        Ok(())
    }

    /// The travelled path so far (one point per 0.1 s), at time `t`.
    fn log_path(&mut self, t: f64) -> anyhow::Result<()> {
        self.stream.set_duration_secs(TIMELINE, t);
        self.stream.log(
            "world/path",
            &rerun::LineStrips3D::new([self.path.clone()])
                .with_radii([0.015])
                .with_colors([Color::from_rgb(40, 170, 60)]),
        )?;
        self.last_path_time = t;
        Ok(())
    }

    /// The error that ended the `.rrd` file, once a write to it has failed.
    pub fn file_error(&self) -> Option<String> {
        self.rrd_file.as_ref()?.error()
    }

    /// Sends what is buffered, flushes the sinks and finishes the `.rrd` file (its footer).
    /// Fails when the file could not be written; returns a warning for the user when a viewer
    /// did not take everything in time (the file has every message all the same).
    pub fn finish(mut self) -> anyhow::Result<Option<String>> {
        let sent = self.send();
        // A viewer that never answers must not hang the run.
        let flushed = self
            .stream
            .flush_with_timeout(std::time::Duration::from_secs(10));
        let missed = self.viewer.as_ref().map_or(0, ViewerLink::missed);
        let warning = (flushed.is_err() || missed > 0).then(|| {
            format!(
                "the Rerun viewer did not keep up and was let go: it missed {missed} messages \
                 and may lack the end of the run{}",
                if self.rrd_file.is_some() {
                    " (the .rrd file is complete)"
                } else {
                    ""
                }
            )
        });
        if let Some(file) = &self.rrd_file {
            file.finish()?;
        }
        if flushed.is_err() {
            // Dropping the stream would wait on the viewer for ever (its sink blocks on a
            // full buffer); let it go with the process instead.
            std::mem::forget(self.stream);
        }
        sent?;
        Ok(warning)
    }
}
