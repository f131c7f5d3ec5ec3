//! The static part of a recording: the default layout (blueprint), the ground coloured by μ,
//! the reference path, the robot's URDF geometry, the twin's ghost and the wheels' spokes.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rerun::blueprint::{
    Blueprint, ContainerLike, Grid, Horizontal, Spatial3DView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{Color, RecordingStream};

use super::TIMELINE;
use crate::ground::{Ground, slope_gravity};
use crate::robot::{RobotModel, Shape, VisualGeometry};

/// Plots of the recording: (entity under `plots/`, view title).
pub const PLOTS: [(&str, &str); 10] = [
    ("tracking_error", "Error m"),
    ("heading_error", "θ_e rad"),
    ("linear_velocity", "v m/s"),
    ("angular_velocity", "ω rad/s"),
    ("torque", "τ N·m"),
    ("normal_force", "N (N)"),
    ("friction_force", "Friction N"),
    ("slip_velocity", "Slip m/s"),
    ("slip_ratio", "Slip ratio"),
    ("artefacts", "Solver artefacts"),
];

/// The default layout: the scene and a robot close-up on the left, the plots on the right.
pub(super) fn blueprint(chassis_entity: &str) -> Blueprint {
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
            Grid::new(plots).with_grid_columns(4).into(),
        ])
        .with_column_shares([1.0, 1.6]),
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

pub(super) fn quat(q: &UnitQuaternion<f64>) -> rerun::Quaternion {
    let q = q.quaternion();
    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

pub(super) fn p3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// The robot's URDF visuals under `world/robot/<body>`; returns the body entities.
pub(super) fn log_robot(
    stream: &RecordingStream,
    model: &RobotModel,
) -> anyhow::Result<Vec<String>> {
    let mut body_entities = Vec::new();
    for body in &model.bodies {
        let entity = format!("world/robot/{}", body.name);
        for (k, visual) in body.visuals.iter().enumerate() {
            log_visual(
                stream,
                &format!("{entity}/visual_{k}"),
                &visual.geometry,
                &visual.pose,
                color(visual.rgba),
            )?;
        }
        body_entities.push(entity);
    }
    Ok(body_entities)
}

/// An invisible box around the robot, twice its size, under the chassis: the close-up view frames
/// its content, so that the robot sits in the middle with room for its contact-force arrows
/// whatever its size.
pub(super) fn log_close_up_frame(
    stream: &RecordingStream,
    model: &RobotModel,
    chassis_entity: &str,
) -> anyhow::Result<()> {
    let q = model.q_in_chassis;
    let reach = model
        .wheels
        .iter()
        .map(|w| (w.centre_in_chassis - q).norm() + w.radius)
        .chain(std::iter::once(
            (model.caster.contact_in_chassis - q).norm(),
        ))
        .fold(0.0, f64::max);
    let half = (2.0 * reach) as f32;
    stream.log_static(
        format!("{chassis_entity}/close_up_frame"),
        &rerun::Boxes3D::from_centers_and_half_sizes([p3(&q)], [[half, half, half / 2.0]])
            .with_colors([Color::from_unmultiplied_rgba(0, 0, 0, 0)])
            .with_fill_mode(rerun::FillMode::Solid),
    )?;
    Ok(())
}

/// The analytic twin as a translucent ghost under `world/twin`: every body drawn where it sits
/// at rest in the chassis frame, to be moved with the twin's planar pose.
pub(super) fn log_ghost(stream: &RecordingStream, model: &RobotModel) -> anyhow::Result<()> {
    for (b, body) in model.bodies.iter().enumerate() {
        for (k, visual) in body.visuals.iter().enumerate() {
            let mut rgba = visual.rgba;
            rgba[3] = 0.3;
            log_visual(
                stream,
                &format!("world/twin/body_{b}_{k}"),
                &visual.geometry,
                &(body.pose_in_chassis * visual.pose),
                color(rgba),
            )?;
        }
    }
    Ok(())
}

/// A white spoke on each wheel face, so that spin is visible.
pub(super) fn log_spokes(
    stream: &RecordingStream,
    model: &RobotModel,
    body_entities: &[String],
) -> anyhow::Result<()> {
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
    Ok(())
}

/// The reference path, static, in red.
pub(super) fn log_reference(
    stream: &RecordingStream,
    reference: &[[f64; 2]],
) -> anyhow::Result<()> {
    stream.log_static(
        "world/reference",
        &rerun::LineStrips3D::new([reference
            .iter()
            .map(|p| [p[0] as f32, p[1] as f32, 0.003])
            .collect::<Vec<_>>()])
        .with_radii([0.02])
        .with_colors([Color::from_rgb(230, 60, 60)]),
    )?;
    Ok(())
}

/// A visual: a primitive, or a mesh file drawn as an `Asset3D` under its own transform.
fn log_visual(
    stream: &RecordingStream,
    entity: &str,
    geometry: &VisualGeometry,
    pose: &Isometry3<f64>,
    color: Color,
) -> anyhow::Result<()> {
    match geometry {
        VisualGeometry::Shape(shape) => log_shape(stream, entity, shape, pose, color),
        VisualGeometry::Mesh(mesh) => {
            stream.log_static(
                entity,
                &rerun::Transform3D::from_translation_rotation_scale(
                    p3(&pose.translation.vector),
                    quat(&pose.rotation),
                    rerun::Scale3D::from(p3(&mesh.scale)),
                ),
            )?;
            // The bytes read and checked when the robot was loaded, not the file again: what is
            // embedded is what was checked.
            let asset = rerun::Asset3D::from_file_contents(
                mesh.contents.as_ref().clone(),
                Some(rerun::components::MediaType::from(mesh.format.media_type())),
            )
            .with_albedo_factor(color.0);
            stream.log_static(entity, &asset)?;
            Ok(())
        }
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
        Shape::ConvexHull { ref points } => stream.log_static(
            entity,
            &rerun::Points3D::new(
                points
                    .iter()
                    .map(|p| p3(&(pose * nalgebra::Point3::from(*p)).coords)),
            )
            .with_radii([0.004])
            .with_colors([color]),
        )?,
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
pub(super) fn log_ground(
    stream: &RecordingStream,
    ground: &Ground,
    reference: &[[f64; 2]],
    start: [f64; 2],
) -> anyhow::Result<()> {
    let margin = 2.0;
    let mut lo = start;
    let mut hi = lo;
    for p in reference {
        for j in 0..2 {
            lo[j] = lo[j].min(p[j]);
            hi[j] = hi[j].max(p[j]);
        }
    }
    for j in 0..2 {
        let half_size = ground.terrain().half_size();
        lo[j] = (lo[j] - margin).max(-half_size);
        hi[j] = (hi[j] + margin).min(half_size);
    }
    let mut centres = Vec::new();
    let mut halves = Vec::new();
    let mut colors = Vec::new();
    let mut labels = Vec::new();
    for cell in ground.friction_cells() {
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
        colors.push(mu_color(cell.friction.mu_static));
        // Label the patches only; the base ground's μ is named once, in the entity's name.
        labels.push(
            if cell.friction.mu_static == ground.friction().base.mu_static {
                String::new()
            } else {
                // A gradient's bands carry values like 0.6849999: two decimals say enough.
                format!("μ = {}", (cell.friction.mu_static * 100.0).round() / 100.0)
            },
        );
    }
    stream.log_static(
        "world/ground",
        &rerun::Boxes3D::from_centers_and_half_sizes(centres, halves)
            .with_colors(colors)
            .with_labels(labels)
            .with_fill_mode(rerun::FillMode::Solid),
    )?;
    // The ground is drawn level (the slope is in gravity): an arrow at the start shows which
    // way is downhill.
    if let Some(slope) = ground.terrain().slope() {
        let [gx, gy, _] = slope_gravity(Some(slope), 1.0);
        let norm = gx.hypot(gy).max(1e-12);
        stream.log_static(
            "world/downhill",
            &rerun::Arrows3D::from_vectors([[(gx / norm) as f32, (gy / norm) as f32, 0.0]])
                .with_origins([[start[0] as f32, start[1] as f32, 0.02]])
                .with_radii([0.02])
                .with_colors([rerun::Color::from_rgb(200, 60, 200)])
                .with_labels([format!("downhill: {}° slope", slope.angle_deg)]),
        )?;
    }
    Ok(())
}
