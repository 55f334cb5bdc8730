//! What a recording holds once: the robot's links as shapes, the ground, the settings; for an
//! A/B comparison both robots' (A tinted as the window's ghost) and the plots' series named and
//! coloured so that each curve's A and B pair up.

use super::blueprint::{eye_entity, log_eye};
use super::{Layout, A_PREFIX, B_PREFIX};
use crate::model::description::{Link, RobotDescription, Shape};
use crate::panels::PANELS;
use crate::registry::{ParamId, Settings};
use crate::scene::Rgba;
use crate::sim::{leg_link, LegLink, LINK_NAMES, TORSO_LINK};
use rerun::RecordingStream;

/// Every registry parameter's value as a markdown table.
pub(super) fn settings_markdown(s: &Settings) -> String {
    let mut md = String::from("| parameter | symbol | value | paper |\n|---|---|---|---|\n");
    for id in ParamId::all() {
        let p = id.param();
        md.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            p.id,
            p.symbol,
            p.format(s.get(id)),
            p.equation
        ));
    }
    md
}

fn rgb(c: Rgba) -> [u8; 3] {
    let s = |v: f32| (v.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0) as u8;
    [s(c[0]), s(c[1]), s(c[2])]
}

/// A linear colour with its opacity as Rerun's sRGB and alpha.
fn rgba(c: Rgba) -> rerun::Color {
    let [r, g, b] = rgb(c);
    rerun::Color::from_unmultiplied_rgba(r, g, b, (c[3].clamp(0.0, 1.0) * 255.0) as u8)
}

fn log_link_shape(rec: &RecordingStream, path: &str, link: &Link, color: rerun::Color) {
    let origin = link.shape_origin_m.as_vec3().to_array();
    let _ = match link.shape {
        Shape::Box { size_m } => rec.log_static(
            path,
            &rerun::Boxes3D::from_centers_and_sizes([origin], [size_m.as_vec3().to_array()])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
        Shape::Cylinder { radius_m, length_m } => {
            // Rerun's cylinders run along +Z; the wheels' along +Y
            let q = if link.shape_axis_y {
                let h = std::f32::consts::FRAC_1_SQRT_2;
                rerun::Quaternion::from_xyzw([-h, 0.0, 0.0, h])
            } else {
                rerun::Quaternion::IDENTITY
            };
            rec.log_static(
                path,
                &rerun::Cylinders3D::from_lengths_and_radii([length_m as f32], [radius_m as f32])
                    .with_centers([origin])
                    .with_quaternions([q])
                    .with_colors([color])
                    .with_fill_mode(rerun::FillMode::Solid),
            )
        }
        Shape::Sphere { radius_m } => rec.log_static(
            path,
            &rerun::Ellipsoids3D::from_centers_and_radii([origin], [radius_m as f32])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
        ),
    };
}

/// A link's meshes as `Mesh3D`s, once (static), at `path/mesh/<k>`: each visual's vertices
/// and normals put into the link's frame (its placement and scale applied), in its colour
/// passed through `colour`.
fn log_link_meshes(rec: &RecordingStream, path: &str, link: &Link, colour: fn(Rgba) -> Rgba) {
    for (k, v) in link.visuals.iter().enumerate() {
        let at = v.link_from_mesh.as_affine3a();
        let normal_from = at.matrix3.inverse().transpose();
        let positions = v
            .mesh
            .positions
            .iter()
            .map(|&p| at.transform_point3(p.into()).to_array());
        let normals = v.mesh.normals.iter().map(|&n| {
            (normal_from * glam::Vec3A::from(n))
                .normalize_or_zero()
                .to_array()
        });
        // a mirroring placement (a negative `<mesh scale>`) turns the triangles inside out:
        // wound the other way, they face outwards again
        let mirrored = at.matrix3.determinant() < 0.0;
        let triangles = v.mesh.indices.chunks_exact(3).map(move |t| {
            if mirrored {
                [t[0], t[2], t[1]]
            } else {
                [t[0], t[1], t[2]]
            }
        });
        let _ = rec.log_static(
            format!("{path}/mesh/{k}"),
            &rerun::Mesh3D::new(positions)
                .with_vertex_normals(normals)
                .with_triangle_indices(triangles)
                .with_albedo_factor(rgba(colour(v.rgba)).0),
        );
    }
}

/// The robot's links under `prefix`: their meshes where the file has them
/// (`world/robot/<link>/mesh/<k>`), else their shapes (`world/robot/<link>/shape`), each
/// link's colour passed through `colour` (the ghost's for A).
fn log_robot(rec: &RecordingStream, prefix: &str, d: &RobotDescription, colour: fn(Rgba) -> Rgba) {
    use crate::scene::palette;
    let log = |index: usize, link: &Link, own: Rgba| {
        let path = format!("{prefix}world/robot/{}", LINK_NAMES[index]);
        if link.visuals.is_empty() {
            log_link_shape(rec, &format!("{path}/shape"), link, rgba(colour(own)));
        } else {
            log_link_meshes(rec, &path, link, colour);
        }
    };
    log(TORSO_LINK, &d.torso, palette::TORSO);
    for (i, leg) in d.legs.iter().enumerate() {
        for (part, link, own) in [
            (LegLink::Thigh, &leg.thigh, palette::THIGH),
            (LegLink::Crus, &leg.crus, palette::CRUS),
            (LegLink::Wheel, &leg.wheel, palette::WHEEL),
        ] {
            log(leg_link(i, part), link, own);
        }
    }
}

/// A robot's settings under `prefix`: as a table (`config/gains`, replaced at each change) and
/// as values (`config/gain_values`).
fn log_settings(rec: &RecordingStream, prefix: &str, settings: &Settings) {
    let _ = rec.log_static(
        format!("{prefix}config/gains"),
        &rerun::TextDocument::from_markdown(settings_markdown(settings)),
    );
    let mut any = rerun::AnyValues::default();
    for id in ParamId::all() {
        any = any.with_component::<rerun::components::Scalar>(id.param().id, [settings.get(id)]);
    }
    let _ = rec.log_static(format!("{prefix}config/gain_values"), &any);
}

/// Series colours of an A/B stream, by a curve's place in its panel (Rerun's own colours come
/// from each path, so A's and B's of one signal would differ): sRGB.
const SERIES_COLOURS: [[u8; 3]; 6] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
];

/// Each signal of an A/B stream's plots named "label (A)" and "label (B)", B drawn 2 points wide
/// in its curve's colour and A 1 point wide in the same colour at 45 % opacity, so a plot's
/// pairs read as the window's (A dashed beside B); a signal in several panels keeps its first
/// panel's colour.
fn log_series_pairs(rec: &RecordingStream) {
    let mut styled = std::collections::HashSet::new();
    for panel in PANELS.iter().filter(|p| p.rerun) {
        for (i, curve) in panel.curves.iter().enumerate() {
            let s = curve.sig.signal();
            if !styled.insert(s.path) {
                continue;
            }
            let [r, g, b] = SERIES_COLOURS[i % SERIES_COLOURS.len()];
            for (prefix, side, alpha, width) in
                [(A_PREFIX, "A", 115, 1.0f32), (B_PREFIX, "B", 255, 2.0)]
            {
                let _ = rec.log_static(
                    format!("{prefix}{}", s.path),
                    &rerun::SeriesLines::new()
                        .with_names([format!("{} ({side})", s.label)])
                        .with_colors([rerun::Color::from_unmultiplied_rgba(r, g, b, alpha)])
                        .with_widths([width]),
                );
            }
        }
    }
}

/// What `layout`'s robots hold once: their shapes, the ground, the follow camera, their
/// settings, and the plots' series styles.
pub(super) fn log_statics(rec: &RecordingStream, d: &RobotDescription, layout: &Layout) {
    use crate::scene::palette;
    let ab = matches!(layout, Layout::Ab { .. });
    match layout {
        Layout::Single(settings) => {
            log_robot(rec, "", d, |c| c);
            log_settings(rec, "", settings);
            let _ = rec.log_static(
                "tracking/speed",
                &rerun::SeriesLines::new().with_widths([1.5f32]),
            );
        }
        Layout::Ab { a, b, a_beside } => {
            // A's whole world (links, CoM, camera) moved to B's right, as the screenshots'
            // ghost beside: along the world's -y, the robots' right until they turn
            let shift_m = if *a_beside {
                crate::scene::GHOST_OFFSET_M
            } else {
                0.0
            };
            let _ = rec.log_static(
                format!("{A_PREFIX}world"),
                &rerun::Transform3D::from_translation([0.0, -shift_m, 0.0]),
            );
            log_robot(rec, A_PREFIX, d, crate::scene::ghost_colour);
            log_robot(rec, B_PREFIX, d, |c| c);
            log_settings(rec, A_PREFIX, a);
            log_settings(rec, B_PREFIX, b);
            log_series_pairs(rec);
        }
    }
    let _ = rec.log_static(
        "world/ground",
        &rerun::Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, -0.005]], [[60.0, 3.0, 0.005]])
            .with_colors([rgb(palette::GROUND)])
            .with_fill_mode(rerun::FillMode::Solid),
    );
    log_eye(rec, &eye_entity(ab), crate::scene::robot_scale(d));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_settings_table_names_every_parameter() {
        let s = Settings::defaults(&RobotDescription::paper());
        let md = settings_markdown(&s);
        for p in crate::registry::PARAMS {
            assert!(md.contains(&format!("| {} |", p.id)), "{}", p.id);
        }
    }
}
