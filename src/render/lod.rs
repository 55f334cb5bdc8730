//! Levels of detail of a scene's triangle meshes (a robot's STL visuals): each mesh is
//! simplified by meshoptimizer's edge collapse into coarser levels, each with its geometric
//! error in metres, and every frame draws, per instance, the coarsest level whose error
//! covers less than [`DEFAULT_TOLERANCE_PX`] of a pixel where the instance stands.
//!
//! A CAD export of a few hundred thousand triangles draws a robot of a few hundred pixels:
//! most of its triangles are smaller than a pixel, and a software rasteriser (lavapipe)
//! pays for each of them, twice (the lit pass and the planar shadow). The picture does not
//! change by more than the tolerance: a silhouette moves by under half a pixel, which the
//! screenshot tests bound (`tests/snapshots.rs`).

use super::mesh::{MeshData, Vertex};
use crate::model::meshes::TriMesh;
use glam::Vec3;

/// The error, in pixels on screen, a level may have and still be drawn: under one pixel,
/// the coverage of a pixel changes, not which pixels are covered.
pub const DEFAULT_TOLERANCE_PX: f32 = 0.5;

/// How many levels at most (the first is the file's mesh itself).
pub const MAX_LEVELS: usize = 6;

/// Each level keeps about a quarter of the triangles of the one before.
const REDUCTION: usize = 4;

/// A mesh coarser than this is not simplified further (a simplified level of a few dozen
/// triangles saves nothing worth a buffer).
pub const MIN_TRIANGLES: usize = 64;

/// One level: its triangles (each with its own vertices and its face's normal, flat shaded as
/// CAD exports look) and the largest distance of its surface from the file's, in metres.
pub struct Level {
    pub mesh: MeshData,
    pub error_m: f32,
}

/// The levels of `m`, finest first: the first is `m` itself (error 0), each next one has
/// about a quarter of the triangles of the one before and a larger error; the chain stops at
/// [`MAX_LEVELS`], below [`MIN_TRIANGLES`], or where the simplifier cannot remove a fifth of
/// the triangles (its topology, or open borders, forbid it). Deterministic: the same mesh
/// gives the same levels.
pub fn levels(m: &TriMesh) -> Vec<Level> {
    let mut out = vec![Level {
        mesh: super::mesh::from_tri_mesh(m),
        error_m: 0.0,
    }];
    // the file's triangles own their vertices (each with its normal): weld equal positions so
    // the simplifier sees the surface's topology
    let (count, remap) = meshopt::generate_vertex_remap(&m.positions, Some(&m.indices));
    let welded: Vec<[f32; 3]> = meshopt::remap_vertex_buffer(&m.positions, count, &remap);
    let indices = meshopt::remap_index_buffer(Some(&m.indices), m.positions.len(), &remap);
    let bytes = meshopt::typed_to_bytes(&welded);
    let Ok(adapter) = meshopt::VertexDataAdapter::new(bytes, std::mem::size_of::<[f32; 3]>(), 0)
    else {
        return out;
    };
    let mut triangles = m.triangles();
    while out.len() < MAX_LEVELS && triangles / REDUCTION >= MIN_TRIANGLES {
        let target = triangles / REDUCTION;
        let mut error = 0.0f32;
        // from the file's mesh each time: the error is then against the file, not a sum
        let simplified = meshopt::simplify(
            &indices,
            &adapter,
            target * 3,
            f32::MAX,
            meshopt::SimplifyOptions::ErrorAbsolute,
            Some(&mut error),
        );
        let got = simplified.len() / 3;
        if got == 0 || got * 5 > triangles * 4 || !error.is_finite() {
            break;
        }
        out.push(Level {
            mesh: flat(&welded, &simplified),
            error_m: error.max(out.last().map_or(0.0, |l| l.error_m)),
        });
        triangles = got;
    }
    out
}

/// Triangles of `indices` into `positions`, each with its own three vertices and its face's
/// normal.
fn flat(positions: &[[f32; 3]], indices: &[u32]) -> MeshData {
    let mut m = MeshData {
        vertices: Vec::with_capacity(indices.len()),
        indices: (0..indices.len() as u32).collect(),
    };
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| Vec3::from(positions[i as usize]));
        let normal = (b - a).cross(c - a).normalize_or_zero().to_array();
        m.vertices.extend([a, b, c].map(|p| Vertex {
            pos: p.to_array(),
            normal,
        }));
    }
    m
}

/// The size of a pixel, in metres, at `distance_m` from the eye, for a view `height_px`
/// pixels high with a vertical field of view of `fov_y_rad`.
pub fn pixel_m(distance_m: f32, fov_y_rad: f32, height_px: f32) -> f32 {
    2.0 * distance_m.max(0.0) * (0.5 * fov_y_rad).tan() / height_px.max(1.0)
}

/// The coarsest of `errors_m` (finest first, non-decreasing) within `tolerance_px` pixels of
/// `pixel_m` metres: its index. A tolerance of 0 draws the finest.
pub fn pick(errors_m: &[f32], pixel_m: f32, tolerance_px: f32) -> usize {
    let allowed = pixel_m * tolerance_px;
    errors_m.iter().rposition(|&e| e <= allowed).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sphere of radius 1 m as a CAD export writes it: each triangle with its own vertices.
    fn fine_sphere(rings: usize) -> TriMesh {
        let s = super::super::mesh::sphere(rings, 2 * rings);
        let positions: Vec<[f32; 3]> = s.vertices.iter().map(|v| v.pos).collect();
        TriMesh::from_triangles("sphere", &positions, None, &s.indices).unwrap()
    }

    #[test]
    fn levels_get_coarser_with_a_growing_error_and_stay_on_the_surface() {
        let m = fine_sphere(96);
        let l = levels(&m);
        assert!(
            l.len() >= 3,
            "{} levels of {} triangles",
            l.len(),
            m.triangles()
        );
        assert_eq!(l[0].error_m, 0.0);
        assert_eq!(l[0].mesh.indices.len(), m.indices.len());
        for w in l.windows(2) {
            let (a, b) = (w[0].mesh.indices.len(), w[1].mesh.indices.len());
            // each level removes at least a fifth of the one before (the chain's rule)
            assert!(b * 5 <= a * 4, "{a} then {b} indices");
            assert!(w[1].error_m >= w[0].error_m);
        }
        for level in &l {
            for v in &level.mesh.vertices {
                // the simplifier keeps the file's vertices: all on the unit sphere (f32 rounding)
                assert!((Vec3::from(v.pos).length() - 1.0).abs() < 1e-5);
            }
            // the surface's distance from the sphere is at most the error reported: a
            // triangle's centroid is the point of it farthest inside a convex surface
            // (within its edges' sagitta, which the reported error bounds with slack of 2x,
            // the simplifier's quadric being an estimate of the distance, not the distance)
            for t in level.mesh.vertices.chunks_exact(3) {
                let c = (Vec3::from(t[0].pos) + Vec3::from(t[1].pos) + Vec3::from(t[2].pos)) / 3.0;
                let inside = 1.0 - c.length();
                assert!(
                    inside <= 2.0 * level.error_m + 1e-3,
                    "{inside} m inside at an error of {} m",
                    level.error_m
                );
            }
        }
        // the same mesh, the same levels
        let again = levels(&m);
        assert_eq!(again.len(), l.len());
        for (a, b) in l.iter().zip(&again) {
            assert_eq!(a.error_m.to_bits(), b.error_m.to_bits());
            assert_eq!(
                bytemuck::cast_slice::<Vertex, u8>(&a.mesh.vertices),
                bytemuck::cast_slice::<Vertex, u8>(&b.mesh.vertices)
            );
        }
    }

    #[test]
    fn a_small_mesh_is_one_level() {
        let m = fine_sphere(4);
        assert!(m.triangles() < MIN_TRIANGLES * REDUCTION);
        assert_eq!(levels(&m).len(), 1);
    }

    #[test]
    fn the_level_picked_is_the_coarsest_within_the_tolerance() {
        let errors = [0.0, 0.001, 0.004, 0.02];
        // a pixel of 4 mm at half a pixel of tolerance allows 2 mm: the second level
        assert_eq!(pick(&errors, 0.004, 0.5), 1);
        assert_eq!(pick(&errors, 0.01, 0.5), 2);
        assert_eq!(pick(&errors, 1.0, 0.5), 3);
        assert_eq!(pick(&errors, 0.004, 0.0), 0);
        // a pixel at 3 m in a 40 degree view 720 pixels high: 3.0 * 2 tan(20 deg) / 720
        let px = pixel_m(3.0, 40f32.to_radians(), 720.0);
        assert!((px - 0.003_033).abs() < 1e-6, "{px}");
    }
}
