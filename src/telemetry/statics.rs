//! What a recording holds once: the robot's links as shapes, the ground, the settings.

use super::blueprint::log_eye;
use crate::model::description::{Link, RobotDescription, Shape};
use crate::registry::{ParamId, Settings};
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

fn rgb(c: [f32; 4]) -> [u8; 3] {
    let s = |v: f32| (v.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0) as u8;
    [s(c[0]), s(c[1]), s(c[2])]
}

fn log_link_shape(rec: &RecordingStream, path: &str, link: &Link, color: [u8; 3]) {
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
    };
}

pub(super) fn log_statics(rec: &RecordingStream, d: &RobotDescription, settings: &Settings) {
    use crate::scene::palette;
    log_link_shape(
        rec,
        &format!("world/robot/{}/shape", LINK_NAMES[TORSO_LINK]),
        &d.torso,
        rgb(palette::TORSO),
    );
    for (i, leg) in d.legs.iter().enumerate() {
        for (part, link, colour) in [
            (LegLink::Thigh, &leg.thigh, palette::THIGH),
            (LegLink::Crus, &leg.crus, palette::CRUS),
            (LegLink::Wheel, &leg.wheel, palette::WHEEL),
        ] {
            let path = format!("world/robot/{}/shape", LINK_NAMES[leg_link(i, part)]);
            log_link_shape(rec, &path, link, rgb(colour));
        }
    }
    let _ = rec.log_static(
        "world/ground",
        &rerun::Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, -0.005]], [[60.0, 3.0, 0.005]])
            .with_colors([rgb(palette::GROUND)])
            .with_fill_mode(rerun::FillMode::Solid),
    );
    log_eye(rec);
    let _ = rec.log_static(
        "config/gains",
        &rerun::TextDocument::from_markdown(settings_markdown(settings)),
    );
    let mut any = rerun::AnyValues::default();
    for id in ParamId::all() {
        any = any.with_component::<rerun::components::Scalar>(id.param().id, [settings.get(id)]);
    }
    let _ = rec.log_static("config/gain_values", &any);
    let _ = rec.log_static(
        "tracking/speed",
        &rerun::SeriesLines::new().with_widths([1.5f32]),
    );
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
