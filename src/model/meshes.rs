//! Where a URDF's mesh files are: `package://NAME/x` against the package path (ROS's: each
//! `--package-path DIR` holds packages, `DIR/NAME/x`), then against the file's own folders
//! (a folder named NAME among the URDF's ancestors, or holding NAME); `file://` and absolute
//! paths as they are; relative paths from the URDF's folder. ROS itself is never asked (urdf-rs'
//! `expand_package_path` calls `rospack`, absent here, and panics).
//!
//! And what they hold: STL files (binary or ASCII, read by `mesh-loader`) as [`TriMesh`]es,
//! each file loaded once and shared ([`MeshLibrary`]) by every link and view that draws it.

use super::urdf::UrdfError;
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A triangle mesh as drawn: one normal per vertex, counter-clockwise front faces, in the
/// file's own units and frame (the URDF's `<mesh scale>` is applied where it is placed).
#[derive(Clone)]
pub struct TriMesh {
    /// A hash of the geometry: the same file gives the same id in every run (the renderer's
    /// cache key).
    pub id: u64,
    /// Where it was read from, for messages.
    pub source: String,
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
    /// Smallest and largest corner of its bounding box.
    pub bounds: ([f32; 3], [f32; 3]),
}

impl std::fmt::Debug for TriMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "TriMesh({}, {} triangles, id {:016x})",
            self.source,
            self.triangles(),
            self.id
        )
    }
}

/// Meshes compare by their geometry's hash (their id), not vertex by vertex.
impl PartialEq for TriMesh {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id
    }
}

/// Why a mesh file gave no mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("mesh `{path}`: {reason}")]
pub struct MeshError {
    pub path: String,
    pub reason: String,
}

impl TriMesh {
    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }

    /// A mesh of indexed triangles; `normals` per vertex, or None (or any of length under
    /// 0.5, as STL writers leave them) for each triangle's own from its winding. Each triangle
    /// gets its own three vertices where normals are computed (flat shading, as CAD exports
    /// look). Errors: no triangles, an index out of range, a coordinate not finite.
    pub fn from_triangles(
        source: &str,
        positions: &[[f32; 3]],
        normals: Option<&[[f32; 3]]>,
        indices: &[u32],
    ) -> Result<TriMesh, MeshError> {
        let error = |reason: String| MeshError {
            path: source.to_string(),
            reason,
        };
        if indices.is_empty() || !indices.len().is_multiple_of(3) {
            return Err(error(format!(
                "{} indices: a mesh needs whole triangles, at least one",
                indices.len()
            )));
        }
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(error(format!(
                "index {bad} is past its {} vertices",
                positions.len()
            )));
        }
        if positions.iter().flatten().any(|c| !c.is_finite()) {
            return Err(error("a vertex coordinate is not finite".into()));
        }
        let given = normals.filter(|n| n.len() == positions.len());
        let (mut pos, mut nor, mut idx) = (vec![], vec![], vec![]);
        for t in indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| glam::Vec3::from(positions[i as usize]));
            let face = (b - a).cross(c - a).normalize_or_zero();
            for (k, &i) in t.iter().enumerate() {
                let own = given.map(|n| glam::Vec3::from(n[i as usize]));
                let n = match own {
                    Some(n) if n.length() > 0.5 => n.normalize(),
                    _ => face,
                };
                idx.push(pos.len() as u32);
                pos.push([a, b, c][k].to_array());
                nor.push(n.to_array());
            }
        }
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in &pos {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for v in pos.iter().chain(&nor).flatten() {
            v.to_bits().hash(&mut h);
        }
        Ok(TriMesh {
            id: h.finish(),
            source: source.to_string(),
            positions: pos,
            normals: nor,
            indices: idx,
            bounds: (lo, hi),
        })
    }

    /// A URDF `<box>`, `<cylinder>` (its axis z) or `<sphere>` visual made into triangles,
    /// centred on its origin: a box of full sides `size_m` with flat faces; a cylinder of
    /// [`PRIMITIVE_SEGMENTS`] sides, smooth, with flat caps; a sphere of half as many rings as
    /// segments, smooth. None for a degenerate one (a side or radius not positive and finite:
    /// a virtual link's 0 x 0 x 0 box) or another geometry (a mesh, a capsule).
    pub fn of_primitive(g: &urdf_rs::Geometry) -> Option<TriMesh> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        let (p, n, idx, what) = match *g {
            urdf_rs::Geometry::Box { ref size } if size.0.iter().all(|&v| ok(v)) => {
                let (p, n, i) = box_triangles(size.0.map(|v| v as f32 / 2.0));
                (p, n, i, format!("<box size {:?}>", size.0))
            }
            urdf_rs::Geometry::Cylinder { radius, length } if ok(radius) && ok(length) => {
                let (p, n, i) = cylinder_triangles(radius as f32, length as f32 / 2.0);
                (
                    p,
                    n,
                    i,
                    format!("<cylinder radius {radius} length {length}>"),
                )
            }
            urdf_rs::Geometry::Sphere { radius } if ok(radius) => {
                let (p, n, i) = sphere_triangles(radius as f32);
                (p, n, i, format!("<sphere radius {radius}>"))
            }
            _ => return None,
        };
        TriMesh::from_triangles(&what, &p, Some(&n), &idx).ok()
    }

    /// Binary or ASCII STL from its bytes.
    pub fn from_stl_bytes(source: &str, bytes: &[u8]) -> Result<TriMesh, MeshError> {
        let scene = mesh_loader::stl::from_slice(bytes).map_err(|e| MeshError {
            path: source.to_string(),
            reason: format!("not a readable STL file: {e}"),
        })?;
        let (mut positions, mut normals, mut indices) = (vec![], vec![], vec![]);
        for m in &scene.meshes {
            let base = positions.len() as u32;
            positions.extend_from_slice(&m.vertices);
            if m.normals.len() == m.vertices.len() {
                normals.extend_from_slice(&m.normals);
            } else {
                normals.extend(std::iter::repeat_n([0.0; 3], m.vertices.len()));
            }
            indices.extend(m.faces.iter().flatten().map(|i| base + i));
        }
        TriMesh::from_triangles(source, &positions, Some(&normals), &indices)
    }

    /// An STL file.
    pub fn load_stl(path: &Path) -> Result<TriMesh, MeshError> {
        let shown = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| MeshError {
            path: shown.clone(),
            reason: format!("cannot be read: {e}"),
        })?;
        TriMesh::from_stl_bytes(&shown, &bytes)
    }
}

/// Whether a mesh file is drawn: STL (`.stl`, any case, binary or ASCII). Others (COLLADA,
/// OBJ) are not read; their links are drawn by their collision shapes, and `robot` lists them.
pub fn is_drawn(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("stl"))
}

/// Each mesh file loaded once: a second link (or a second robot, the A/B ghost) naming the
/// same file gets the same [`Arc`].
#[derive(Debug, Default)]
pub struct MeshLibrary {
    loaded: HashMap<PathBuf, Arc<TriMesh>>,
}

impl MeshLibrary {
    /// The mesh at `path`, read the first time it is asked for; None for a file of a format
    /// not drawn (only STL is: [`is_drawn`]), whose link is drawn by its shapes instead.
    pub fn get(&mut self, path: &Path) -> Result<Option<Arc<TriMesh>>, MeshError> {
        if let Some(m) = self.loaded.get(path) {
            return Ok(Some(m.clone()));
        }
        if !is_drawn(path) {
            return Ok(None);
        }
        let mesh = Arc::new(TriMesh::load_stl(path)?);
        self.loaded.insert(path.to_path_buf(), mesh.clone());
        Ok(Some(mesh))
    }

    /// How many files were read.
    pub fn len(&self) -> usize {
        self.loaded.len()
    }

    pub fn is_empty(&self) -> bool {
        self.loaded.is_empty()
    }
}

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

/// The sides of a cylinder visual and the segments of a sphere's ([`TriMesh::of_primitive`]).
pub const PRIMITIVE_SEGMENTS: usize = 32;

/// Positions, normals and indices of triangles wound counter-clockwise seen from outside.
type Triangles = (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>);

/// A box of half sides `h`: each face two triangles, the face's normal at its corners.
fn box_triangles(h: [f32; 3]) -> Triangles {
    let (mut p, mut n, mut idx) = (vec![], vec![], vec![]);
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            // the face's normal, and two in-plane axes u, w with u x w along it
            let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut normal = [0.0; 3];
            normal[axis] = sign;
            let corner = |a: f32, b: f32| {
                let mut c = [0.0; 3];
                c[axis] = sign * h[axis];
                c[u] = a * h[u];
                c[w] = sign * b * h[w];
                c
            };
            let base = p.len() as u32;
            p.extend([
                corner(-1.0, -1.0),
                corner(1.0, -1.0),
                corner(1.0, 1.0),
                corner(-1.0, 1.0),
            ]);
            n.extend([normal; 4]);
            idx.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    (p, n, idx)
}

/// A cylinder of `radius` along z from `-half` to `half`.
fn cylinder_triangles(radius: f32, half: f32) -> Triangles {
    let (mut p, mut n, mut idx) = (vec![], vec![], vec![]);
    let at = |k: usize| {
        let a = std::f32::consts::TAU * k as f32 / PRIMITIVE_SEGMENTS as f32;
        (a.cos(), a.sin())
    };
    for k in 0..PRIMITIVE_SEGMENTS {
        let ((c0, s0), (c1, s1)) = (at(k), at(k + 1));
        let base = p.len() as u32;
        p.extend([
            [radius * c0, radius * s0, -half],
            [radius * c1, radius * s1, -half],
            [radius * c1, radius * s1, half],
            [radius * c0, radius * s0, half],
        ]);
        n.extend([[c0, s0, 0.0], [c1, s1, 0.0], [c1, s1, 0.0], [c0, s0, 0.0]]);
        idx.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        for z in [half, -half] {
            let base = p.len() as u32;
            let (a, b) = if z > 0.0 {
                ((c0, s0), (c1, s1))
            } else {
                ((c1, s1), (c0, s0))
            };
            p.extend([
                [0.0, 0.0, z],
                [radius * a.0, radius * a.1, z],
                [radius * b.0, radius * b.1, z],
            ]);
            n.extend([[0.0, 0.0, z.signum()]; 3]);
            idx.extend([base, base + 1, base + 2]);
        }
    }
    (p, n, idx)
}

/// A sphere of `radius`: rings from the +z pole to the -z pole.
fn sphere_triangles(radius: f32) -> Triangles {
    let (rings, segments) = (PRIMITIVE_SEGMENTS / 2, PRIMITIVE_SEGMENTS);
    let (mut p, mut n, mut idx) = (vec![], vec![], vec![]);
    for r in 0..=rings {
        let phi = std::f32::consts::PI * r as f32 / rings as f32;
        for k in 0..=segments {
            let th = std::f32::consts::TAU * k as f32 / segments as f32;
            let u = [phi.sin() * th.cos(), phi.sin() * th.sin(), phi.cos()];
            p.push(u.map(|c| c * radius));
            n.push(u);
        }
    }
    let row = segments as u32 + 1;
    for r in 0..rings as u32 {
        for k in 0..segments as u32 {
            let a = r * row + k;
            let b = a + row;
            // the pole rows' degenerate triangles are left out
            if r > 0 {
                idx.extend([a, b, a + 1]);
            }
            if r + 1 < rings as u32 {
                idx.extend([a + 1, b, b + 1]);
            }
        }
    }
    (p, n, idx)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One triangle in the z = 0 plane, counter-clockwise seen from +z, as binary STL with a
    /// zero normal (as many writers leave it).
    fn binary_triangle() -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b.extend(1u32.to_le_bytes());
        for v in [[0.0f32; 3], [0.0; 3], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]] {
            for c in v {
                b.extend(c.to_le_bytes());
            }
        }
        b.extend([0u8, 0]);
        b
    }

    #[test]
    fn binary_stl_gets_its_normals_from_the_winding() {
        let m = TriMesh::from_stl_bytes("t.stl", &binary_triangle()).unwrap();
        assert_eq!(m.triangles(), 1);
        assert_eq!(m.normals, vec![[0.0, 0.0, 1.0]; 3]);
        assert_eq!(m.bounds, ([0.0; 3], [1.0, 2.0, 0.0]));
    }

    #[test]
    fn ascii_stl_keeps_the_files_normals() {
        let text = "solid t\n facet normal 0 0 -1\n  outer loop\n   vertex 0 0 0\n   \
                    vertex 1 0 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid t\n";
        let m = TriMesh::from_stl_bytes("t.stl", text.as_bytes()).unwrap();
        assert_eq!(m.triangles(), 1);
        // the file's normal, though the winding says +z
        assert_eq!(m.normals[0], [0.0, 0.0, -1.0]);
        // the same geometry as binary STL is another mesh: its normals differ
        let b = TriMesh::from_stl_bytes("b.stl", &binary_triangle()).unwrap();
        assert_ne!(m.id, b.id);
    }

    #[test]
    fn bad_meshes_are_named() {
        let e = TriMesh::from_stl_bytes("broken.stl", b"not a mesh").unwrap_err();
        assert!(e.to_string().contains("broken.stl"), "{e}");
        let e = TriMesh::from_triangles("m", &[[0.0; 3]], None, &[0, 0, 1]).unwrap_err();
        assert!(e.reason.contains("past its 1 vertices"), "{e}");
        let e = TriMesh::from_triangles("m", &[[f32::NAN; 3]; 3], None, &[0, 1, 2]).unwrap_err();
        assert!(e.reason.contains("not finite"), "{e}");
        // a format not drawn is not read (the file need not even exist here)
        let mut lib = MeshLibrary::default();
        assert_eq!(lib.get(Path::new("/x/part.dae")), Ok(None));
        assert!(lib.is_empty());
        assert!(is_drawn(Path::new("a/B.STL")) && !is_drawn(Path::new("a/b.obj")));
    }

    #[test]
    fn a_file_is_loaded_once_and_shared() {
        let dir = std::env::temp_dir().join(format!("wlr-meshes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.STL");
        std::fs::write(&path, binary_triangle()).unwrap();
        let mut lib = MeshLibrary::default();
        let (a, b) = (
            lib.get(&path).unwrap().unwrap(),
            lib.get(&path).unwrap().unwrap(),
        );
        assert!(Arc::ptr_eq(&a, &b));
        assert_eq!(lib.len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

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

    /// A box, a cylinder and a sphere visual made into triangles: every triangle wound
    /// outwards (its winding's normal along its corners' normals), the bounds their sizes;
    /// a virtual link's 0 x 0 x 0 box and a mesh are none.
    #[test]
    fn primitives_are_closed_outward_solids_of_their_sizes() {
        use urdf_rs::{Geometry, Vec3};
        let cases = [
            (
                Geometry::Box {
                    size: Vec3([0.2, 0.1, 0.4]),
                },
                [0.1, 0.05, 0.2],
            ),
            (
                Geometry::Cylinder {
                    radius: 0.05,
                    length: 0.3,
                },
                [0.05, 0.05, 0.15],
            ),
            (Geometry::Sphere { radius: 0.08 }, [0.08, 0.08, 0.08]),
        ];
        for (g, half) in cases {
            let m = TriMesh::of_primitive(&g).unwrap();
            for t in m.indices.chunks_exact(3) {
                let [a, b, c] =
                    [t[0], t[1], t[2]].map(|i| glam::Vec3::from(m.positions[i as usize]));
                let wound = (b - a).cross(c - a);
                let given: glam::Vec3 = t
                    .iter()
                    .map(|&i| glam::Vec3::from(m.normals[i as usize]))
                    .sum();
                assert!(wound.dot(given) > 0.0, "{}: an inward triangle", m.source);
            }
            for (k, h) in half.iter().enumerate() {
                let (lo, hi) = (m.bounds.0[k], m.bounds.1[k]);
                assert!(
                    (hi - h).abs() < 1e-6 && (lo + h).abs() < 1e-6,
                    "{}: {:?}",
                    m.source,
                    m.bounds
                );
            }
        }
        assert!(TriMesh::of_primitive(&Geometry::Box {
            size: Vec3([0.0; 3])
        })
        .is_none());
        let mesh = Geometry::Mesh {
            filename: "a.stl".into(),
            scale: None,
        };
        assert!(TriMesh::of_primitive(&mesh).is_none());
    }
}
