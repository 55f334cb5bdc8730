//! Unit meshes the renderer scales per instance: a cube of half extent 1, a cylinder of radius
//! 1 along z from -1 to 1, a sphere of radius 1, a cone with its base of radius 1 at z = 0 and
//! its apex at z = 1, and a ground quad.

use bytemuck::{Pod, Zeroable};
use std::f32::consts::TAU;

/// A scene's triangle mesh (a robot's STL visual) as vertex and index data.
pub fn from_tri_mesh(m: &crate::model::meshes::TriMesh) -> MeshData {
    MeshData {
        vertices: m
            .positions
            .iter()
            .zip(&m.normals)
            .map(|(&pos, &normal)| Vertex { pos, normal })
            .collect(),
        indices: m.indices.clone(),
    }
}

/// Position and normal.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Vertex {
    pub pos: [f32; 3],
    pub normal: [f32; 3],
}

fn v(pos: [f32; 3], normal: [f32; 3]) -> Vertex {
    Vertex { pos, normal }
}

/// Triangle list with counter-clockwise front faces.
pub struct MeshData {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

impl MeshData {
    fn quad(&mut self, a: Vertex, b: Vertex, c: Vertex, d: Vertex) {
        let i = self.vertices.len() as u32;
        self.vertices.extend([a, b, c, d]);
        self.indices.extend([i, i + 1, i + 2, i, i + 2, i + 3]);
    }
    fn tri(&mut self, a: Vertex, b: Vertex, c: Vertex) {
        let i = self.vertices.len() as u32;
        self.vertices.extend([a, b, c]);
        self.indices.extend([i, i + 1, i + 2]);
    }
}

pub fn cube() -> MeshData {
    let mut m = MeshData {
        vertices: vec![],
        indices: vec![],
    };
    // each face: normal n, in-plane axes u, w with u x w = n
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ];
    for (n, u, w) in faces {
        let p = |a: f32, b: f32| {
            [
                n[0] + a * u[0] + b * w[0],
                n[1] + a * u[1] + b * w[1],
                n[2] + a * u[2] + b * w[2],
            ]
        };
        m.quad(
            v(p(-1.0, -1.0), n),
            v(p(1.0, -1.0), n),
            v(p(1.0, 1.0), n),
            v(p(-1.0, 1.0), n),
        );
    }
    m
}

pub fn cylinder(segments: usize) -> MeshData {
    let mut m = MeshData {
        vertices: vec![],
        indices: vec![],
    };
    for k in 0..segments {
        let a0 = TAU * k as f32 / segments as f32;
        let a1 = TAU * (k + 1) as f32 / segments as f32;
        let (s0, c0) = a0.sin_cos();
        let (s1, c1) = a1.sin_cos();
        m.quad(
            v([c0, s0, -1.0], [c0, s0, 0.0]),
            v([c1, s1, -1.0], [c1, s1, 0.0]),
            v([c1, s1, 1.0], [c1, s1, 0.0]),
            v([c0, s0, 1.0], [c0, s0, 0.0]),
        );
        m.tri(
            v([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]),
            v([c0, s0, 1.0], [0.0, 0.0, 1.0]),
            v([c1, s1, 1.0], [0.0, 0.0, 1.0]),
        );
        m.tri(
            v([0.0, 0.0, -1.0], [0.0, 0.0, -1.0]),
            v([c1, s1, -1.0], [0.0, 0.0, -1.0]),
            v([c0, s0, -1.0], [0.0, 0.0, -1.0]),
        );
    }
    m
}

pub fn sphere(rings: usize, segments: usize) -> MeshData {
    let mut m = MeshData {
        vertices: vec![],
        indices: vec![],
    };
    for r in 0..=rings {
        let phi = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let th = TAU * s as f32 / segments as f32;
            let p = [phi.sin() * th.cos(), phi.sin() * th.sin(), phi.cos()];
            m.vertices.push(v(p, p));
        }
    }
    let row = segments as u32 + 1;
    for r in 0..rings as u32 {
        for s in 0..segments as u32 {
            let a = r * row + s;
            let b = a + row;
            m.indices.extend([a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    m
}

pub fn cone(segments: usize) -> MeshData {
    let mut m = MeshData {
        vertices: vec![],
        indices: vec![],
    };
    // side normal of a cone of radius 1 and height 1: (cos, sin, 1) / sqrt(2)
    let k = std::f32::consts::FRAC_1_SQRT_2;
    for i in 0..segments {
        let a0 = TAU * i as f32 / segments as f32;
        let a1 = TAU * (i + 1) as f32 / segments as f32;
        let am = 0.5 * (a0 + a1);
        let (s0, c0) = a0.sin_cos();
        let (s1, c1) = a1.sin_cos();
        let (sm, cm) = am.sin_cos();
        m.tri(
            v([c0, s0, 0.0], [c0 * k, s0 * k, k]),
            v([c1, s1, 0.0], [c1 * k, s1 * k, k]),
            v([0.0, 0.0, 1.0], [cm * k, sm * k, k]),
        );
        m.tri(
            v([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
            v([c1, s1, 0.0], [0.0, 0.0, -1.0]),
            v([c0, s0, 0.0], [0.0, 0.0, -1.0]),
        );
    }
    m
}

/// A square of half size 1 in the z = 0 plane, facing +z.
pub fn ground_quad() -> MeshData {
    let mut m = MeshData {
        vertices: vec![],
        indices: vec![],
    };
    let n = [0.0, 0.0, 1.0];
    m.quad(
        v([-1.0, -1.0, 0.0], n),
        v([1.0, -1.0, 0.0], n),
        v([1.0, 1.0, 0.0], n),
        v([-1.0, 1.0, 0.0], n),
    );
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle winds counter-clockwise seen from outside: its geometric normal agrees
    /// with the vertex normals.
    #[test]
    fn triangles_face_outwards() {
        for (name, m) in [
            ("cube", cube()),
            ("cylinder", cylinder(24)),
            ("sphere", sphere(8, 12)),
            ("cone", cone(16)),
        ] {
            for t in m.indices.chunks(3) {
                let [a, b, c] =
                    [t[0], t[1], t[2]].map(|i| glam::Vec3::from(m.vertices[i as usize].pos));
                let g = (b - a).cross(c - a);
                if g.length() < 1e-6 {
                    continue; // degenerate (sphere poles)
                }
                let n: glam::Vec3 = t
                    .iter()
                    .map(|&i| glam::Vec3::from(m.vertices[i as usize].normal))
                    .sum();
                assert!(
                    g.dot(n) > 0.0,
                    "{name}: an inward triangle {a} {b} {c} g {g} n {n}"
                );
            }
        }
    }
}
