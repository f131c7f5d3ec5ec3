//! The static part of a recording: the default layout (blueprint), the ground coloured by μ,
//! the reference path, the robot's URDF geometry, the twin's ghost and the wheels' spokes.

use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};
use rerun::blueprint::{
    Blueprint, ContainerLike, Grid, Horizontal, Spatial3DView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{Color, EntityPath, EntityPathPart, RecordingStream};

use super::TIMELINE;
use crate::ground::{Ground, Terrain};
use crate::robot::{RobotModel, Shape, VisualGeometry};

/// Plots of the recording: (entity under `plots/`, view title).
pub const PLOTS: [(&str, &str); 11] = [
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
    ("grade", "Grade rad"),
];

/// The default layout: the scene and a robot close-up on the left, the plots on the right.
pub(super) fn blueprint(chassis_entity: &str) -> Blueprint {
    // `chassis_entity`: the chassis link's entity path, as written (`/world/robot/base_link`).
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
    let chassis = chassis_entity;
    Blueprint::new(
        Horizontal::new([
            Vertical::new([
                Spatial3DView::new("Scene").with_origin("/world").into(),
                Spatial3DView::new("Robot (follows the chassis)")
                    .with_origin(chassis)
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

pub(super) fn color(rgba: [f32; 4]) -> Color {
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

/// An invisible box around the robot, twice its size, under the chassis: the close-up view frames
/// its content, so that the robot sits in the middle with room for its contact-force arrows
/// whatever its size.
pub(super) fn log_close_up_frame(
    stream: &RecordingStream,
    model: &RobotModel,
    chassis_entity: &EntityPath,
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
        chassis_entity.join(&EntityPath::from(vec![EntityPathPart::new(
            "close_up_frame",
        )])),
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
                &EntityPath::from(format!("world/twin/body_{b}_{k}")),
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
    body_entities: &[EntityPath],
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
            body_entities[w.body].join(&EntityPath::from(vec![EntityPathPart::new("spoke")])),
            &rerun::LineStrips3D::new(strips)
                .with_radii([0.006])
                .with_colors([Color::from_rgb(245, 245, 245)]),
        )?;
    }
    Ok(())
}

/// How far the reference path is drawn over the ground (m).
const REFERENCE_ABOVE: f64 = 0.003;

/// The reference path, static, in red, [`REFERENCE_ABOVE`] over the ground.
pub(super) fn log_reference(
    stream: &RecordingStream,
    reference: &[[f64; 2]],
    ground: &Ground,
) -> anyhow::Result<()> {
    let terrain = ground.terrain();
    let points: Vec<[f32; 3]> = if terrain.is_plane() {
        reference
            .iter()
            .map(|p| [p[0] as f32, p[1] as f32, REFERENCE_ABOVE as f32])
            .collect()
    } else {
        reference
            .iter()
            .map(|p| on_relief(terrain, p[0], p[1], REFERENCE_ABOVE))
            .collect()
    };
    stream.log_static(
        "world/reference",
        &rerun::LineStrips3D::new([points])
            .with_radii([0.02])
            .with_colors([Color::from_rgb(230, 60, 60)]),
    )?;
    Ok(())
}

/// The height of the ground under (x, y) (m), 0 off it.
pub(super) fn height_under(terrain: &Terrain, x: f64, y: f64) -> f64 {
    terrain.under(x, y).map_or(0.0, |p| p.height)
}

/// The point `above` (m) over the ground under (x, y).
pub(super) fn on_relief(terrain: &Terrain, x: f64, y: f64, above: f64) -> [f32; 3] {
    [
        x as f32,
        y as f32,
        (height_under(terrain, x, y) + above) as f32,
    ]
}

/// A chassis frame standing on ground of unit normal `n`, heading `theta` (rad) seen from
/// above: x along the heading projected vertically on the ground's tangent plane, z along
/// `n`; the yaw about z for `n` = z.
pub(super) fn standing_on(n: &Vector3<f64>, theta: f64) -> UnitQuaternion<f64> {
    let (s, c) = theta.sin_cos();
    let n = n.try_normalize(1e-12).unwrap_or_else(Vector3::z);
    // The ground's tangent along (c, s) from above; n.z > 0 for a ground seen from above.
    let forward = Vector3::new(c, s, -(n.x * c + n.y * s) / n.z.max(1e-6)).normalize();
    let lateral = n.cross(&forward);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[forward, lateral, n],
    )))
}

/// A visual: a primitive, or a mesh file drawn as an `Asset3D` under its own transform.
pub(super) fn log_visual(
    stream: &RecordingStream,
    entity: &EntityPath,
    geometry: &VisualGeometry,
    pose: &Isometry3<f64>,
    color: Color,
) -> anyhow::Result<()> {
    match geometry {
        VisualGeometry::Shape(shape) => log_shape(stream, entity, shape, pose, color),
        VisualGeometry::Mesh(mesh) => {
            stream.log_static(
                entity.clone(),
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
            stream.log_static(entity.clone(), &asset)?;
            Ok(())
        }
    }
}

fn log_shape(
    stream: &RecordingStream,
    entity: &EntityPath,
    shape: &Shape,
    pose: &Isometry3<f64>,
    color: Color,
) -> anyhow::Result<()> {
    let centre = p3(&pose.translation.vector);
    let q = quat(&pose.rotation);
    match *shape {
        Shape::ConvexHull { ref points } => stream.log_static(
            entity.clone(),
            &rerun::Points3D::new(
                points
                    .iter()
                    .map(|p| p3(&(pose * nalgebra::Point3::from(*p)).coords)),
            )
            .with_radii([0.004])
            .with_colors([color]),
        )?,
        Shape::Box { half_extents } => stream.log_static(
            entity.clone(),
            &rerun::Boxes3D::from_half_sizes([p3(&half_extents)])
                .with_centers([centre])
                .with_quaternions([q])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        )?,
        Shape::Sphere { radius } => stream.log_static(
            entity.clone(),
            &rerun::Ellipsoids3D::from_centers_and_radii([centre], [radius as f32])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        )?,
        // Rerun's cylinders run along +z, as URDF's do.
        Shape::Cylinder {
            radius,
            half_length,
        } => stream.log_static(
            entity.clone(),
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
            entity.clone(),
            &rerun::Capsules3D::from_lengths_and_radii([2.0 * half_length as f32], [radius as f32])
                .with_translations([centre])
                .with_quaternions([q])
                .with_colors([color]),
        )?,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::ground::tests::ramp_ground;
    use super::*;

    #[test]
    fn the_ghost_stands_on_the_ground_heading_theta_from_above() {
        for theta in [0.0, 0.7, -2.5, std::f64::consts::PI] {
            let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta);
            assert!(standing_on(&Vector3::z(), theta).angle_to(&yaw) < 1e-12);
            let alpha = 10f64.to_radians();
            let n = Vector3::new(-alpha.sin(), 0.0, alpha.cos());
            let r = standing_on(&n, theta);
            assert!((r * Vector3::z() - n).norm() < 1e-12);
            let forward = r * Vector3::x();
            assert!(forward.dot(&n).abs() < 1e-12);
            let heading = forward.y.atan2(forward.x);
            assert!((heading - theta).sin().abs() < 1e-12 && (heading - theta).cos() > 0.0);
        }
    }

    #[test]
    fn points_on_the_relief_lie_over_its_surface() {
        let ground = ramp_ground(8.0, 0.05);
        let tan = 10f64.to_radians().tan();
        for x in [-1.0, 0.5, 1.5, 2.99, 4.0] {
            let p = on_relief(ground.terrain(), x, 0.3, 0.005);
            let expected = x.clamp(0.0, 3.0) * tan + 0.005;
            assert!((p[2] as f64 - expected).abs() < 1e-5, "{p:?}");
        }
        // Off the ground: over z = 0.
        assert_eq!(on_relief(ground.terrain(), 9.0, 0.0, 0.005)[2], 0.005);
    }
}
