//! What the snapshot tests share: a picture that must fail egui_kittest's comparison.

use egui_kittest::{SnapshotError, SnapshotOptions};
use wlr_studio::scene::{palette, Scene};

/// Paints the torso red (from blue): a change a reviewer would see at a glance.
pub fn recolour_torso(scene: &mut Scene) {
    for solid in scene
        .solids
        .iter_mut()
        .filter(|s| s.color == palette::TORSO)
    {
        solid.color = [0.8, 0.1, 0.1, 1.0];
    }
}

/// How many pixels of `image` fail egui_kittest's comparison (dify's YIQ metric, the tolerance
/// in `kittest.toml`) against the reference `tests/snapshots/NAME.png`; panics if it passes.
/// The comparison runs on a copy of the reference in a temporary folder, so the reference
/// stays as it is. `None` with `UPDATE_SNAPSHOTS` set, where every comparison passes by
/// rewriting its reference.
pub fn failing_pixels(name: &str, image: &image::RgbaImage) -> Option<i32> {
    // the values egui_kittest reads as "update"
    let update = std::env::var("UPDATE_SNAPSHOTS")
        .is_ok_and(|v| matches!(v.as_str(), "true" | "1" | "yes" | "on" | "force"));
    if update {
        return None;
    }
    let options = SnapshotOptions::default();
    let dir = std::env::temp_dir().join(format!("wlr-snapshot-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = format!("{name}.png");
    std::fs::copy(options.output_path.join(&file), dir.join(&file)).unwrap();
    let result = egui_kittest::try_image_snapshot_options(image, name, &options.output_path(&dir));
    let _ = std::fs::remove_dir_all(&dir);
    match result {
        Err(SnapshotError::Diff { diff, .. }) => Some(diff),
        other => panic!("{name}: the changed picture should fail the comparison: {other:?}"),
    }
}
