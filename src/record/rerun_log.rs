//! The Rerun recording of a run: static scene (ground coloured by μ, reference path, robot
//! geometry), body transforms, the travelled path, contact-force arrows and time series.
//!
//! Samples are buffered and sent as columns (`send_columns`) every [`FLUSH_EVERY`] samples:
//! per-sample `log` calls would cost more than the physics.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rerun::blueprint::{
    Blueprint, ContainerLike, Grid, Horizontal, Spatial3DView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{Color, RecordingStream, RecordingStreamBuilder, TimeColumn};

use super::columns::{Column, columns_with};
use crate::robot::{RobotModel, Shape};
use crate::scene::Scene;
use crate::sim::Sample;
use crate::surface::SurfaceMap;
use crate::trajectory::Trajectory;

/// Timeline of the recording: simulated time.
pub const TIMELINE: &str = "sim_time";
/// Most points kept in the travelled path.
const PATH_POINTS: usize = 1500;

/// Samples buffered before they are sent.
pub const FLUSH_EVERY: usize = 500;

/// Where the recording goes.
#[derive(Debug, Clone, Default)]
pub struct RerunSinks {
    /// Write this `.rrd` file.
    pub file: Option<std::path::PathBuf>,
    /// Stream to a running viewer at this gRPC URL.
    pub connect: Option<String>,
    /// Start a viewer and stream to it.
    pub spawn: bool,
}

/// Plots of the recording: (entity under `plots/`, view title).
pub const PLOTS: [(&str, &str); 9] = [
    ("tracking_error", "Error m"),
    ("heading_error", "θ_e rad"),
    ("linear_velocity", "v m/s"),
    ("angular_velocity", "ω rad/s"),
    ("torque", "τ N·m"),
    ("normal_force", "N (N)"),
    ("friction_force", "Friction N"),
    ("slip_velocity", "Slip m/s"),
    ("slip_ratio", "Slip ratio"),
];

fn blueprint(chassis_entity: &str) -> Blueprint {
    let plots: Vec<ContainerLike> = PLOTS
        .iter()
        .map(|(entity, title)| {
            TimeSeriesView::new(*title)
                .with_origin(format!("/plots/{entity}"))
                .into()
        })
        .collect();
    // Two 3D views: the whole scene, and one that rides with the chassis and shows only the
    // robot and its contact forces, so that it is framed at the robot's scale.
    let chassis = format!("/world/robot/{chassis_entity}");
    Blueprint::new(
        Horizontal::new([
            Vertical::new([
                Spatial3DView::new("Scene").with_origin("/world").into(),
                Spatial3DView::new("Robot (follows the chassis)")
                    .with_origin(chassis.as_str())
                    .with_contents(["/world/robot/**", "/world/contact_force/**"])
                    .into(),
            ])
            .with_row_shares([1.3, 1.0])
            .into(),
            Grid::new(plots).with_grid_columns(3).into(),
        ])
        .with_column_shares([1.0, 1.4]),
    )
    .with_time_panel(TimePanel::new().with_timeline(TIMELINE))
}

fn color(rgba: [f32; 4]) -> Color {
    let c = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    Color::from_unmultiplied_rgba(c(rgba[0]), c(rgba[1]), c(rgba[2]), c(rgba[3]))
}

/// Colour of a surface of friction μ: from icy blue (μ = 0) to asphalt brown (μ ≥ 1).
pub fn mu_color(mu: f64) -> Color {
    let t = mu.clamp(0.0, 1.0) as f32;
    color([0.75 - 0.35 * t, 0.88 - 0.55 * t, 0.98 - 0.78 * t, 1.0])
}

fn quat(q: &UnitQuaternion<f64>) -> rerun::Quaternion {
    let q = q.quaternion();
    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

fn p3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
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
    stream: RecordingStream,
    columns: Vec<Column>,
    plotted: Vec<usize>,
    body_entities: Vec<String>,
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
        scene: &Scene,
        model: &RobotModel,
        surface: &SurfaceMap,
    ) -> anyhow::Result<Self> {
        use anyhow::Context;
        let builder = RecordingStreamBuilder::new("twmr_sim")
            .recording_name(scene.name.clone())
            .with_blueprint(blueprint(&model.bodies[crate::robot::CHASSIS].name));
        if let (Some(url), false) = (&sinks.connect, sinks.spawn) {
            check_viewer_listening(url)?;
        }
        let mut file_sink: Vec<Box<dyn rerun::sink::LogSink>> = Vec::new();
        if let Some(path) = &sinks.file {
            file_sink
                .push(Box::new(rerun::sink::FileSink::new(path).with_context(
                    || format!("cannot create {}", path.display()),
                )?));
        }
        if sinks.spawn {
            rerun::spawn(&rerun::SpawnOptions::default()).context(
                "cannot spawn a Rerun viewer (is `rerun` on PATH? pip install rerun-sdk==0.36.3)",
            )?;
        }
        if sinks.connect.is_some() || sinks.spawn {
            let url = sinks
                .connect
                .clone()
                .unwrap_or_else(|| rerun::DEFAULT_CONNECT_URL.to_string());
            let uri: rerun::external::re_uri::ProxyUri = url.parse().with_context(|| {
                format!(
                    "--connect {url}: not a Rerun gRPC URL (expected e.g. {})",
                    rerun::DEFAULT_CONNECT_URL
                )
            })?;
            file_sink.push(Box::new(rerun::sink::GrpcSink::new(uri)));
        }
        let stream = builder.set_sinks(file_sink)?;

        stream.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let trajectory = Trajectory::new(&scene.trajectory);
        let n_path = ((scene.duration * 20.0) as usize).clamp(200, 20_000);
        let reference: Vec<[f64; 2]> = trajectory.polyline(scene.duration, n_path);
        stream.log_static(
            "world/reference",
            &rerun::LineStrips3D::new([reference
                .iter()
                .map(|p| [p[0] as f32, p[1] as f32, 0.003])
                .collect::<Vec<_>>()])
            .with_radii([0.02])
            .with_colors([Color::from_rgb(230, 60, 60)]),
        )?;
        log_ground(&stream, surface, &reference, scene)?;

        let mut body_entities = Vec::new();
        for body in &model.bodies {
            let entity = format!("world/robot/{}", body.name);
            for (k, visual) in body.visuals.iter().enumerate() {
                log_shape(
                    &stream,
                    &format!("{entity}/visual_{k}"),
                    &visual.shape,
                    &visual.pose,
                    color(visual.rgba),
                )?;
            }
            body_entities.push(entity);
        }
        // The analytic twin as a translucent ghost: every body drawn where it sits at rest in
        // the chassis frame, moved with the twin's planar pose.
        let ghost = if scene.analytic.enabled {
            for (b, body) in model.bodies.iter().enumerate() {
                for (k, visual) in body.visuals.iter().enumerate() {
                    let mut rgba = visual.rgba;
                    rgba[3] = 0.3;
                    log_shape(
                        &stream,
                        &format!("world/twin/body_{b}_{k}"),
                        &visual.shape,
                        &(body.pose_in_chassis * visual.pose),
                        color(rgba),
                    )?;
                }
            }
            Some(Ghost {
                q_in_chassis: model.q_in_chassis,
                q_height: model.q_height(),
                translations: Vec::new(),
                rotations: Vec::new(),
            })
        } else {
            None
        };
        // A white spoke on each wheel face, so that spin is visible.
        for w in &model.wheels {
            let axis = w.drive_axis_in_body.into_inner();
            let radial = axis.cross(&Vector3::z());
            let radial = if radial.norm() > 1e-6 {
                radial.normalize()
            } else {
                Vector3::x()
            };
            let half = (w.width / 2.0).max(0.005) + 0.002;
            let strips: Vec<Vec<[f32; 3]>> = [-1.0, 1.0]
                .iter()
                .map(|side| {
                    let c = axis * half * *side;
                    vec![
                        p3(&(c - radial * w.radius * 0.9)),
                        p3(&(c + radial * w.radius * 0.9)),
                    ]
                })
                .collect();
            stream.log_static(
                format!("{}/spoke", body_entities[w.body]),
                &rerun::LineStrips3D::new(strips)
                    .with_radii([0.006])
                    .with_colors([Color::from_rgb(245, 245, 245)]),
            )?;
        }

        let columns = columns_with(scene.analytic.enabled);
        let plotted: Vec<usize> = columns
            .iter()
            .enumerate()
            .filter(|(_, c)| c.plot.is_some())
            .filter(|(_, c)| {
                // Limits are ±∞ with the limiter off: nothing to draw.
                scene.limiter.mode != crate::scene::LimiterMode::Off
                    || !c.name.starts_with("torque_limit")
            })
            .map(|(i, _)| i)
            .collect();
        for &i in &plotted {
            let c = &columns[i];
            stream.log_static(
                format!("plots/{}/{}", c.plot.expect("filtered"), c.name),
                &rerun::SeriesLines::new().with_names([c.name.as_str()]),
            )?;
        }
        for name in ["right", "left"] {
            stream.log_static(
                format!("world/contact_force/{name}"),
                // Style only: static components shadow timed ones, so no vectors here.
                &rerun::Arrows3D::update_fields()
                    .with_radii([0.008])
                    .with_colors([Color::from_rgb(255, 190, 0)]),
            )?;
        }
        let bodies = model.bodies.len();
        let record_dt = 1.0 / scene.record.rate;
        Ok(RerunRecorder {
            ghost,
            stream,
            values: vec![Vec::new(); plotted.len()],
            plotted,
            columns,
            body_entities,
            times: Vec::new(),
            translations: vec![Vec::new(); bodies],
            rotations: vec![Vec::new(); bodies],
            arrow_origins: [Vec::new(), Vec::new()],
            arrow_vectors: [Vec::new(), Vec::new()],
            path: Vec::new(),
            path_every: ((0.1 / record_dt).round() as usize).max(1),
            path_log_every: ((1.0 / record_dt).round() as usize).max(1),
            samples_seen: 0,
            arrow_scale: scene.record.force_arrow_scale,
            arrow_offset: model.wheels.iter().map(|w| w.width).fold(0.0, f64::max) / 2.0 + 0.02,
            last_path_time: f64::NEG_INFINITY,
        })
    }

    /// Buffers one sample with the bodies' world poses; sends when the buffer is full.
    pub fn push(&mut self, sample: &Sample, body_poses: &[Isometry3<f64>]) -> anyhow::Result<()> {
        self.times.push(sample.t);
        for (slot, &i) in self.values.iter_mut().zip(&self.plotted) {
            slot.push(self.columns[i].value(sample));
        }
        for (b, pose) in body_poses.iter().enumerate() {
            self.translations[b].push(p3(&pose.translation.vector));
            self.rotations[b].push(quat(&pose.rotation));
        }
        // Arrows start beside each wheel (outboard of its contact point), or the solid wheel
        // would hide them.
        let axle = body_poses
            .first()
            .map_or(Vector3::y(), |p| p.rotation * Vector3::y());
        for i in 0..2 {
            let w = &sample.measurement.wheels[i];
            let outward = if i == 0 { -1.0 } else { 1.0 } * self.arrow_offset;
            self.arrow_origins[i].push(p3(&(w.contact_point + axle * outward)));
            self.arrow_vectors[i].push(p3(&(w.contact_force * self.arrow_scale)));
        }
        if let Some(g) = self.ghost.as_mut() {
            let twin = sample.analytic.map(|a| a.twin).unwrap_or_default();
            let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), twin.theta);
            let q = Vector3::new(twin.x, twin.y, g.q_height);
            g.translations.push(p3(&(q - yaw * g.q_in_chassis)));
            g.rotations.push(quat(&yaw));
        }
        if self.samples_seen.is_multiple_of(self.path_every) {
            let m = &sample.measurement;
            self.path.push([m.x as f32, m.y as f32, 0.005]);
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
        for (b, entity) in self.body_entities.iter().enumerate() {
            self.stream.send_columns(
                entity.as_str(),
                [time.clone()],
                rerun::Transform3D::update_fields()
                    .with_many_translation(self.translations[b].drain(..))
                    .with_many_quaternion(self.rotations[b].drain(..))
                    .columns_of_unit_batches()?,
            )?;
        }
        for (i, name) in ["right", "left"].iter().enumerate() {
            self.stream.send_columns(
                format!("world/contact_force/{name}"),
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

    /// Sends what is buffered and flushes the sinks; the file's footer is written on drop.
    pub fn finish(mut self) -> anyhow::Result<()> {
        self.send()?;
        // A viewer that never answers must not hang the run: the file sink is flushed on drop.
        if let Err(e) = self
            .stream
            .flush_with_timeout(std::time::Duration::from_secs(10))
        {
            eprintln!("warning: Rerun recording not fully flushed: {e}");
        }
        Ok(())
    }
}

/// Fails fast when nothing listens at a viewer URL: Rerun's gRPC sink would otherwise retry,
/// and block forever at the end of the run waiting to deliver.
fn check_viewer_listening(url: &str) -> anyhow::Result<()> {
    use std::net::{TcpStream, ToSocketAddrs};
    let authority = url
        .split("://")
        .nth(1)
        .unwrap_or(url)
        .split('/')
        .next()
        .unwrap_or("");
    let addrs: Vec<_> = authority
        .to_socket_addrs()
        .map_err(|e| anyhow::anyhow!("--connect {url}: cannot resolve `{authority}`: {e}"))?
        .collect();
    let timeout = std::time::Duration::from_secs(2);
    if addrs
        .iter()
        .any(|a| TcpStream::connect_timeout(a, timeout).is_ok())
    {
        Ok(())
    } else {
        anyhow::bail!(
            "--connect {url}: no Rerun viewer is listening there (start one with `rerun`, or use --spawn)"
        )
    }
}

fn log_shape(
    stream: &RecordingStream,
    entity: &str,
    shape: &Shape,
    pose: &Isometry3<f64>,
    color: Color,
) -> anyhow::Result<()> {
    let centre = p3(&pose.translation.vector);
    let q = quat(&pose.rotation);
    match *shape {
        Shape::Box { half_extents } => stream.log_static(
            entity,
            &rerun::Boxes3D::from_half_sizes([p3(&half_extents)])
                .with_centers([centre])
                .with_quaternions([q])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        )?,
        Shape::Sphere { radius } => stream.log_static(
            entity,
            &rerun::Ellipsoids3D::from_centers_and_radii([centre], [radius as f32])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        )?,
        // Rerun's cylinders run along +z, as URDF's do.
        Shape::Cylinder {
            radius,
            half_length,
        } => stream.log_static(
            entity,
            &rerun::Cylinders3D::from_lengths_and_radii(
                [2.0 * half_length as f32],
                [radius as f32],
            )
            .with_centers([centre])
            .with_quaternions([q])
            .with_colors([color])
            .with_fill_mode(rerun::FillMode::Solid),
        )?,
        Shape::Capsule {
            radius,
            half_length,
        } => stream.log_static(
            entity,
            &rerun::Capsules3D::from_lengths_and_radii([2.0 * half_length as f32], [radius as f32])
                .with_translations([centre])
                .with_quaternions([q])
                .with_colors([color]),
        )?,
    }
    Ok(())
}

/// The ground around the reference path (not the whole physical ground, so that the default
/// camera frames the run): cells coloured by μ, labelled with μ.
fn log_ground(
    stream: &RecordingStream,
    surface: &SurfaceMap,
    reference: &[[f64; 2]],
    scene: &Scene,
) -> anyhow::Result<()> {
    let margin = 2.0;
    let mut lo = [scene.initial.x, scene.initial.y];
    let mut hi = lo;
    for p in reference {
        for j in 0..2 {
            lo[j] = lo[j].min(p[j]);
            hi[j] = hi[j].max(p[j]);
        }
    }
    for j in 0..2 {
        lo[j] = (lo[j] - margin).max(-surface.half_size);
        hi[j] = (hi[j] + margin).min(surface.half_size);
    }
    let mut centres = Vec::new();
    let mut halves = Vec::new();
    let mut colors = Vec::new();
    let mut labels = Vec::new();
    for cell in surface.cells() {
        let min = [cell.min[0].max(lo[0]), cell.min[1].max(lo[1])];
        let max = [cell.max[0].min(hi[0]), cell.max[1].min(hi[1])];
        if max[0] <= min[0] || max[1] <= min[1] {
            continue;
        }
        centres.push([
            ((min[0] + max[0]) / 2.0) as f32,
            ((min[1] + max[1]) / 2.0) as f32,
            -0.007,
        ]);
        halves.push([
            ((max[0] - min[0]) / 2.0) as f32,
            ((max[1] - min[1]) / 2.0) as f32,
            0.005,
        ]);
        colors.push(mu_color(cell.mu));
        // Label the patches only; the base ground's μ is named once, in the entity's name.
        labels.push(if cell.mu == surface.base_mu {
            String::new()
        } else {
            format!("μ = {}", cell.mu)
        });
    }
    stream.log_static(
        "world/ground",
        &rerun::Boxes3D::from_centers_and_half_sizes(centres, halves)
            .with_colors(colors)
            .with_labels(labels)
            .with_fill_mode(rerun::FillMode::Solid),
    )?;
    Ok(())
}
