//! The default blueprint of a recording: the 3D view through the follow camera beside one
//! time-series view per panel of the panel catalogue (`crate::panels`), each listing its
//! signals' entity paths; for an A/B comparison each path under both robots' prefixes, so A
//! and B share each plot, and both robots in the 3D view.

use super::{TelemetryError, APP_ID, A_PREFIX, B_PREFIX};
use crate::panels::PANELS;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial3DView, TimePanel,
    TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
use rerun::log::LogMsg;
use rerun::RecordingStream;

/// The prefixes of the robots' paths: none for one robot, A's and B's for a comparison.
fn prefixes(ab: bool) -> &'static [&'static str] {
    if ab {
        &[A_PREFIX, B_PREFIX]
    } else {
        &[""]
    }
}

/// Each Rerun panel's title and the query expressions of its contents: one `+ /path` per
/// curve's signal and robot (`ab`: under A's prefix and B's, A's first). Explicit paths, since
/// Rerun's queries take `*` only as a trailing `/**` (`/joints/*/torque` matches nothing).
pub fn panel_contents(ab: bool) -> Vec<(&'static str, Vec<String>)> {
    PANELS
        .iter()
        .filter(|p| p.rerun)
        .map(|p| {
            let rules = p
                .curves
                .iter()
                .flat_map(|c| {
                    let path = c.sig.signal().path;
                    prefixes(ab)
                        .iter()
                        .map(move |pre| format!("+ /{pre}{path}"))
                })
                .collect();
            (p.title, rules)
        })
        .collect()
}

/// The follow camera's entity: on the single robot, or on B in a comparison.
pub(super) fn eye_entity(ab: bool) -> String {
    let pre = if ab { B_PREFIX } else { "" };
    format!("{pre}{EYE_ENTITY}")
}

/// The 3D view's follow camera: a pinhole fixed to the torso (so it follows the robot along its
/// path; it pitches with the torso, a few hundredths of a radian in the paper's scenarios),
/// `EYE_DISTANCE_M` to the robot's right looking along +y (the paper's side view), tilted
/// `EYE_TILT_RAD` down at a point `EYE_AIM_BELOW_TORSO_M` below the torso (about mid-height of
/// the 1.3 m robot), each distance times the robot's size against the paper's
/// ([`crate::scene::robot_scale`]). The default blueprint's 3D view looks through it; orbiting
/// the view leaves it.
pub const EYE_ENTITY: &str = "world/robot/torso/eye";
const EYE_DISTANCE_M: f32 = 3.5;
const EYE_TILT_RAD: f32 = 0.2;
const EYE_AIM_BELOW_TORSO_M: f32 = 0.55;
/// Vertical field of view: 0.7 rad at 3.5 m spans 2.5 m, twice the robot's height.
const EYE_FOV_Y_RAD: f32 = 0.7;

/// The default blueprint: the 3D view of `/world` beside the Rerun panels of [`PANELS`], each
/// listing its paths explicitly ([`panel_contents`]); for a comparison (`ab`) the 3D view
/// shows the ground and both robots (`/ab/a/world/**`, `/ab/b/world/**`: not the single
/// robot's `/world/robot`, which a window's stream left where A was pinned). Also returns the
/// 3D view's blueprint path, which `send_blueprint` needs to set its eye.
pub fn blueprint(ab: bool) -> (Blueprint, String) {
    let view_3d: ContainerLike = if ab {
        Spatial3DView::new("A (ghost) and B")
            .with_origin("/")
            .with_contents([
                "+ /world/ground".to_string(),
                format!("+ /{A_PREFIX}world/**"),
                format!("+ /{B_PREFIX}world/**"),
            ])
            .into()
    } else {
        Spatial3DView::new("Robot").with_origin("/world").into()
    };
    let view_3d_path = match &view_3d {
        ContainerLike::View(v) => v.blueprint_path().to_string(),
        _ => unreachable!("a Spatial3DView converts to ContainerLike::View"),
    };
    let panels: Vec<ContainerLike> = panel_contents(ab)
        .into_iter()
        .map(|(title, rules)| TimeSeriesView::new(title).with_contents(rules).into())
        .collect();
    let bp = Blueprint::new(
        Horizontal::new([view_3d, Vertical::new(panels).into()]).with_column_shares([0.55, 0.45]),
    )
    .with_time_panel(TimePanel::new().with_timeline("sim_time"));
    (bp, view_3d_path)
}

/// Sends the default blueprint ([`blueprint`]) to `rec` as the active one, with the 3D
/// view's eye tracking [`eye_entity`]. Rerun 0.36's Rust blueprint API cannot set a 3D view's
/// `EyeControls3D`, so the blueprint's messages are taken from a memory stream, the eye property
/// is added into the same blueprint store, and all are sent before the activation command.
pub(super) fn send_blueprint(rec: &RecordingStream, ab: bool) -> Result<(), TelemetryError> {
    let other = |e: rerun::RecordingStreamError| TelemetryError::Other(e.to_string());
    let (bp, view_3d) = blueprint(ab);
    let (mem, storage) = rerun::RecordingStreamBuilder::new(APP_ID)
        .memory()
        .map_err(other)?;
    bp.send(
        &mem,
        BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )
    .map_err(other)?;
    let mut msgs: Vec<LogMsg> = storage
        .take()
        .into_iter()
        .filter(|m| m.store_id().is_blueprint())
        .collect();
    let Some(LogMsg::BlueprintActivationCommand(activation)) = msgs.pop() else {
        return Err(TelemetryError::Other(
            "the blueprint has no activation command".into(),
        ));
    };
    let (eye, eye_storage) = rerun::RecordingStreamBuilder::new(APP_ID)
        .blueprint()
        .memory()
        .map_err(other)?;
    eye.set_time_sequence("blueprint", 0);
    eye.log(
        format!("{view_3d}/EyeControls3D"),
        &EyeControls3D::new().with_tracking_entity(format!("/{}", eye_entity(ab))),
    )
    .map_err(other)?;
    for m in eye_storage.take() {
        if let LogMsg::ArrowMsg(_, arrow) = m {
            msgs.push(LogMsg::ArrowMsg(activation.blueprint_id.clone(), arrow));
        }
    }
    rec.send_blueprint(msgs, activation);
    Ok(())
}

/// The follow camera at `path` (an [`eye_entity`]), in the torso's frame: the camera's axes
/// are right, forward, up (RFU) = the torso's x, y, z before the tilt about x.
pub(super) fn log_eye(rec: &RecordingStream, path: &str, scale: f32) {
    let (sin, cos) = (-EYE_TILT_RAD).sin_cos();
    let (distance, below) = (EYE_DISTANCE_M * scale, EYE_AIM_BELOW_TORSO_M * scale);
    let eye_in_torso = [0.0, -distance * cos, -below - distance * sin];
    let _ = rec.log_static(
        path,
        &rerun::Transform3D::from_translation_rotation(
            eye_in_torso,
            rerun::RotationAxisAngle::new(
                [1.0, 0.0, 0.0],
                rerun::Angle::from_radians(-EYE_TILT_RAD),
            ),
        ),
    );
    let _ = rec.log_static(
        path,
        &rerun::Pinhole::from_fov_and_aspect_ratio(EYE_FOV_Y_RAD, 1.5)
            .with_camera_xyz(rerun::components::ViewCoordinates::RFU)
            // the frustum is drawn in the 3D view: 1 mm long, inside the eye's 10 mm near plane
            .with_image_plane_distance(0.001),
    );
}
