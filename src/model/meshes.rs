//! Where a URDF's mesh files are: `package://NAME/x` against the package path (ROS's: each
//! `--package-path DIR` holds packages, `DIR/NAME/x`), then against the file's own folders
//! (a folder named NAME among the URDF's ancestors, or holding NAME); `file://` and absolute
//! paths as they are; relative paths from the URDF's folder. ROS itself is never asked (urdf-rs'
//! `expand_package_path` calls `rospack`, absent here, and panics).

use super::urdf::UrdfError;
use std::path::{Path, PathBuf};

/// Each mesh the file names (visual and collision), resolved; an error naming the link and
/// the places looked in for the first that is not found.
pub fn resolve_all(
    robot: &urdf_rs::Robot,
    urdf_path: &Path,
    package_paths: &[PathBuf],
) -> Result<Vec<(String, PathBuf)>, UrdfError> {
    let mut found = Vec::new();
    for link in &robot.links {
        let geometries = link
            .visual
            .iter()
            .map(|v| &v.geometry)
            .chain(link.collision.iter().map(|c| &c.geometry));
        for g in geometries {
            if let urdf_rs::Geometry::Mesh { filename, .. } = g {
                let tried = candidates(filename, urdf_path, package_paths);
                let Some(hit) = tried.iter().find(|p| p.is_file()) else {
                    let places: Vec<String> =
                        tried.iter().map(|p| p.display().to_string()).collect();
                    return Err(UrdfError::Link(
                        link.name.clone(),
                        format!(
                            "mesh `{filename}` not found (looked for {}){}",
                            places.join(", "),
                            if filename.starts_with("package://") {
                                "; give the folder that holds the package with --package-path DIR"
                            } else {
                                ""
                            }
                        ),
                    ));
                };
                found.push((link.name.clone(), hit.clone()));
            }
        }
    }
    Ok(found)
}

/// The paths `filename` may mean, in the order they are tried.
pub fn candidates(filename: &str, urdf_path: &Path, package_paths: &[PathBuf]) -> Vec<PathBuf> {
    let folder = urdf_path.parent().unwrap_or(Path::new("."));
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inside) = rest.split_once('/').unwrap_or((rest, ""));
        let mut out: Vec<PathBuf> = package_paths
            .iter()
            .map(|dir| dir.join(package).join(inside))
            .collect();
        for ancestor in folder.ancestors() {
            if ancestor.file_name().is_some_and(|n| n == package) {
                out.push(ancestor.join(inside));
            }
            out.push(ancestor.join(package).join(inside));
        }
        return out;
    }
    let path = filename.strip_prefix("file://").unwrap_or(filename);
    let path = Path::new(path);
    if path.is_absolute() {
        vec![path.to_path_buf()]
    } else {
        vec![folder.join(path)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_paths_come_before_the_files_own_folders() {
        let urdf = Path::new("/robots/wl_description/urdf/wl.urdf");
        let c = candidates(
            "package://wl_description/meshes/a.STL",
            urdf,
            &[PathBuf::from("/opt/ws/src")],
        );
        assert_eq!(c[0], Path::new("/opt/ws/src/wl_description/meshes/a.STL"));
        // the URDF inside its own package: that ancestor
        assert!(c.contains(&PathBuf::from("/robots/wl_description/meshes/a.STL")));
        assert_eq!(
            candidates("../meshes/b.stl", urdf, &[]),
            [PathBuf::from("/robots/wl_description/urdf/../meshes/b.stl")]
        );
        assert_eq!(
            candidates("file:///m/c.stl", urdf, &[]),
            [PathBuf::from("/m/c.stl")]
        );
    }
}
