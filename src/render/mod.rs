//! The wgpu renderer: draws a [`Scene`] (the second rendering stage) into any colour target,
//! and off screen into an image for screenshots. Pipelines are made once; each frame uploads
//! one uniform block and the instance data. The WGSL lives in `shaders/scene.wgsl`.
//!
//! Off screen it picks an adapter by itself: a GPU if there is one, else a software adapter
//! (lavapipe through Vulkan, llvmpipe through GL).

pub mod aa;
pub mod lod;
pub mod mesh;

use crate::scene::{Layer, Primitive, Scene, MAX_PATCHES};
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use std::collections::HashMap;
use wgpu::util::DeviceExt;

const SHADER: &str = include_str!("../../shaders/scene.wgsl");

/// What went wrong with the GPU.
#[derive(Debug, Clone, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no graphics adapter found ({0}); with no GPU install a software driver: Debian's \
         mesa-vulkan-drivers (lavapipe) or libgl1-mesa-dri and libegl-mesa0 (llvmpipe)"
    )]
    NoAdapter(String),
    #[error("the graphics device could not be opened: {0}")]
    Device(String),
    #[error("reading the rendered image back failed: {0}")]
    Readback(String),
}

/// The adapter in use, for the metrics and the status bar.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
}

impl AdapterSummary {
    pub fn of(adapter: &wgpu::Adapter) -> Self {
        let i = adapter.get_info();
        AdapterSummary {
            name: i.name,
            backend: format!("{:?}", i.backend),
            device_type: format!("{:?}", i.device_type),
        }
    }
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct FrameUniform {
    clip_from_world: [[f32; 4]; 4],
    shadow_from_world: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
    light_color: [f32; 4],
    ambient: [f32; 4],
    ground_color: [f32; 4],
    sky_color: [f32; 4],
    counts: [f32; 4],
    patch_range: [[f32; 4]; MAX_PATCHES],
    patch_color: [[f32; 4]; MAX_PATCHES],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Instance {
    model: [[f32; 4]; 4],
    color: [f32; 4],
}

struct Mesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

/// A scene mesh's levels of detail on the GPU, finest first, and their errors in metres.
struct Levels {
    meshes: Vec<Mesh>,
    errors_m: Vec<f32>,
}

/// The shadow pass allows this many times the lit pass's error: a shadow is a translucent
/// blob (28 % dark), so an edge a pixel off changes that pixel by a quarter of the darkening.
const SHADOW_TOLERANCE_FACTOR: f32 = 4.0;

/// Meshes in the order of [`mesh_index`]; a scene's own meshes come after them.
const MESH_COUNT: usize = 5;
const GROUND_MESH: usize = 4;

fn mesh_index(p: &Primitive) -> usize {
    match p {
        Primitive::Box { .. } => 0,
        Primitive::Cylinder { .. } => 1,
        Primitive::Sphere { .. } => 2,
        Primitive::Cone { .. } => 3,
        Primitive::Mesh { index } => MESH_COUNT + *index as usize,
    }
}

fn unit_scale(p: &Primitive) -> Vec3 {
    match *p {
        Primitive::Box { half_extents } => half_extents,
        Primitive::Cylinder {
            radius,
            half_length,
        } => Vec3::new(radius, radius, half_length),
        Primitive::Sphere { radius } => Vec3::splat(radius),
        Primitive::Cone { radius, height } => Vec3::new(radius, radius, height),
        Primitive::Mesh { .. } => Vec3::ONE,
    }
}

/// The planar shadow projection onto z = `height` along `light_dir`.
pub fn shadow_matrix(light_dir: Vec3, height: f32) -> Mat4 {
    let l = if light_dir.z.abs() < 1e-3 {
        Vec3::new(light_dir.x, light_dir.y, -1e-3)
    } else {
        light_dir
    };
    // P' = P - L (P.z - h) / L.z
    Mat4::from_cols(
        Vec4::new(1.0, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 1.0, 0.0, 0.0),
        Vec4::new(-l.x / l.z, -l.y / l.z, 0.0, 0.0),
        Vec4::new(l.x / l.z * height, l.y / l.z * height, height, 1.0),
    )
}

/// Pipelines, meshes and buffers for one colour format, depth format and sample count.
pub struct Renderer {
    solid: wgpu::RenderPipeline,
    translucent: wgpu::RenderPipeline,
    /// The ghost's depth (its nearest surface), then its colour there, blended.
    ghost_depth: wgpu::RenderPipeline,
    ghost: wgpu::RenderPipeline,
    shadow: wgpu::RenderPipeline,
    ground: wgpu::RenderPipeline,
    /// The sky where nothing opaque was drawn: for a pass that was not cleared to it (the
    /// window's, shared with egui).
    sky: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    meshes: Vec<Mesh>,
    /// The scenes' own meshes (a robot's STL visuals) with their levels of detail, uploaded
    /// the first time a scene holds them, by [`crate::model::meshes::TriMesh::id`] and
    /// whether an instance mirrors it: once per file, however many links, robots and frames
    /// draw it.
    scene_meshes: HashMap<(u64, bool), Levels>,
    /// The error on screen, in pixels, a mesh's level of detail may have ([`lod::pick`]).
    lod_tolerance_px: f32,
    instances: wgpu::Buffer,
    instance_capacity: usize,
    /// Whether the depth format has a stencil (used to draw each shadow pixel once).
    stencil: bool,
}

/// The depth format off screen: with a stencil, so overlapping shadows darken once.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24PlusStencil8;

impl Renderer {
    /// Builds the pipelines for targets of `color_format`, depth `depth_format` and
    /// `sample_count` samples.
    pub fn new(
        device: &wgpu::Device,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        let (bgl, uniform, bind_group) = frame_binding(device);
        let stencil = depth_format.has_stencil_aspect();
        let factory = PipelineFactory::new(device, &bgl, color_format, depth_format, sample_count);
        let blend = Some(wgpu::BlendState::ALPHA_BLENDING);
        let opaque = PipelineSpec::opaque;
        let solid = factory.make(opaque("solid", "vs_solid", "fs_solid"));
        let translucent = factory.make(PipelineSpec {
            depth_write: false,
            blend,
            cull: false,
            ..opaque("translucent", "vs_solid", "fs_solid")
        });
        let (ghost_depth, ghost) = ghost_pipelines(&factory);
        let shadow = factory.make(PipelineSpec {
            depth_write: false,
            blend,
            cull: false,
            stencil: shadow_stencil(stencil),
            ..opaque("shadow", "vs_shadow", "fs_shadow")
        });
        let ground = factory.make(PipelineSpec {
            cull: false,
            ..opaque("ground", "vs_ground", "fs_ground")
        });
        // a triangle over the whole view at the far plane, depth-tested against what the
        // opaque passes left (LessEqual on a depth cleared to 1.0), written nowhere else
        let sky = factory.make(PipelineSpec {
            meshes: false,
            depth_write: false,
            cull: false,
            ..opaque("sky", "vs_sky", "fs_sky")
        });
        let meshes = [
            mesh::cube(),
            mesh::cylinder(40),
            mesh::sphere(16, 24),
            mesh::cone(32),
            mesh::ground_quad(),
        ]
        .into_iter()
        .map(|m| upload(device, &m.vertices, &m.indices))
        .collect();
        let instance_capacity = 256;
        let instances = Self::instance_buffer(device, instance_capacity);
        Renderer {
            solid,
            translucent,
            ghost_depth,
            ghost,
            shadow,
            ground,
            sky,
            uniform,
            bind_group,
            meshes,
            scene_meshes: HashMap::new(),
            lod_tolerance_px: lod::DEFAULT_TOLERANCE_PX,
            instances,
            instance_capacity,
            stencil,
        }
    }

    fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("instances"),
            size: (capacity * std::mem::size_of::<Instance>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// The error on screen, in pixels, a mesh's level of detail may have (default
    /// [`lod::DEFAULT_TOLERANCE_PX`]); 0 draws every mesh at the file's full detail.
    pub fn set_lod_tolerance_px(&mut self, tolerance_px: f32) {
        self.lod_tolerance_px = tolerance_px.max(0.0);
    }

    /// Uploads the frame's data for a view of `view_px` (width, height) pixels; call before
    /// [`Renderer::draw`] in the same submission.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        view_px: [f32; 2],
    ) -> DrawList {
        let aspect = view_px[0] / view_px[1].max(1.0);
        let u = frame_uniform(scene, aspect);
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        self.upload_meshes(device, scene);
        let detail = Detail {
            errors_m: scene
                .meshes
                .iter()
                .map(|m| self.scene_meshes[&(m.id, false)].errors_m.as_slice())
                .collect(),
            eye: scene.camera.eye(),
            fov_y_rad: scene.camera.fov_y_rad,
            height_px: view_px[1],
            tolerance_px: self.lod_tolerance_px,
        };
        let (all, mut list) = instances_in_passes(scene, &detail);
        let triangles = list
            .batches
            .iter()
            .map(|b| u64::from(self.mesh_of(&list, b).count / 3) * u64::from(b.count))
            .sum();
        list.triangles = triangles;
        if all.len() > self.instance_capacity {
            self.instance_capacity = all.len().next_power_of_two();
            self.instances = Self::instance_buffer(device, self.instance_capacity);
        }
        queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&all));
        list
    }

    /// Records the draws of `list` (from [`Renderer::prepare`]) into an open render pass.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, list: &DrawList) {
        self.draw_inner(pass, list, false);
    }

    /// [`Renderer::draw`] into a pass that was not cleared to the sky (the window's, shared
    /// with egui): the sky is drawn after the opaque passes, where they left the far plane.
    /// It replaced an egui rectangle under the view, which cost a third of the window's frame
    /// on a software rasteriser (blended and textured, and drawn over by the ground).
    pub fn draw_with_sky(&self, pass: &mut wgpu::RenderPass<'_>, list: &DrawList) {
        self.draw_inner(pass, list, true);
    }

    fn draw_inner(&self, pass: &mut wgpu::RenderPass<'_>, list: &DrawList, sky: bool) {
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.set_vertex_buffer(1, self.instances.slice(..));
        if self.stencil {
            pass.set_stencil_reference(0);
        }
        let mut sky_due = sky;
        for b in &list.batches {
            if sky_due && matches!(b.pass, Pass::Shadow | Pass::GhostDepth | Pass::Translucent) {
                self.draw_sky(pass);
                sky_due = false;
            }
            let pipeline = match b.pass {
                Pass::Ground => &self.ground,
                Pass::Solid => &self.solid,
                Pass::Shadow => &self.shadow,
                Pass::Translucent => &self.translucent,
                Pass::GhostDepth => &self.ghost_depth,
                Pass::Ghost => &self.ghost,
            };
            pass.set_pipeline(pipeline);
            let m = self.mesh_of(list, b);
            pass.set_vertex_buffer(0, m.vertices.slice(..));
            pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..m.count, 0, b.first..b.first + b.count);
        }
        if sky_due {
            self.draw_sky(pass);
        }
    }

    /// The mesh (and level) batch `b` of `list` draws.
    fn mesh_of(&self, list: &DrawList, b: &Batch) -> &Mesh {
        match b.mesh.checked_sub(MESH_COUNT) {
            None => &self.meshes[b.mesh],
            Some(k) => &self.scene_meshes[&(list.scene_meshes[k], b.mirrored)].meshes[b.level],
        }
    }

    /// Uploads the scene's meshes not uploaded yet, each with its levels of detail, and for a
    /// mesh that a solid draws mirrored the same levels wound the other way (their vertex
    /// buffers shared, their indices rewound); a mesh's levels are made once for both.
    fn upload_meshes(&mut self, device: &wgpu::Device, scene: &Scene) {
        let mut drawn_mirrored = vec![false; scene.meshes.len()];
        for s in scene.solids.iter().filter(|s| mirrors(s)) {
            if let Primitive::Mesh { index } = s.primitive {
                if let Some(m) = drawn_mirrored.get_mut(index as usize) {
                    *m = true;
                }
            }
        }
        for (m, drawn_mirrored) in scene.meshes.iter().zip(drawn_mirrored) {
            let plain = self.scene_meshes.get(&(m.id, false));
            let need_mirrored = drawn_mirrored && !self.scene_meshes.contains_key(&(m.id, true));
            if plain.is_some() && !need_mirrored {
                continue;
            }
            // a mesh first drawn mirrored after its plain levels were uploaded: made again
            let levels = lod::levels(m);
            let plain = match plain {
                Some(p) => p,
                None => {
                    let p = upload_levels(device, &levels);
                    self.scene_meshes.entry((m.id, false)).or_insert(p)
                }
            };
            if need_mirrored {
                let wound = mirrored_levels(device, &levels, plain);
                self.scene_meshes.insert((m.id, true), wound);
            }
        }
    }

    fn draw_sky(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.sky);
        pass.draw(0..3, 0..1);
    }
}

/// The frame's uniform block for `scene` in an image of `aspect` = width / height.
fn frame_uniform(scene: &Scene, aspect: f32) -> FrameUniform {
    let eye = scene.camera.eye();
    let mut u = FrameUniform {
        clip_from_world: scene.camera.view_proj(aspect).to_cols_array_2d(),
        shadow_from_world: shadow_matrix(scene.light_dir, 0.002).to_cols_array_2d(),
        eye: eye.extend(1.0).to_array(),
        light_dir: scene.light_dir.extend(0.0).to_array(),
        light_color: scene.light_color.extend(1.0).to_array(),
        ambient: scene.ambient.extend(1.0).to_array(),
        ground_color: scene.ground_color,
        sky_color: scene.sky_color,
        counts: [
            scene.patches.len().min(MAX_PATCHES) as f32,
            // the flat ground's lighting: ambient plus the sun on a +z normal
            scene.ambient.x + scene.light_color.x * (-scene.light_dir.z).max(0.0),
            0.0,
            0.0,
        ],
        patch_range: [[0.0; 4]; MAX_PATCHES],
        patch_color: [[0.0; 4]; MAX_PATCHES],
    };
    for (i, p) in scene.patches.iter().take(MAX_PATCHES).enumerate() {
        u.patch_range[i] = [p.from_x_m, p.to_x_m, 0.0, 0.0];
        u.patch_color[i] = p.color;
    }
    u
}

/// What picks each mesh instance's level of detail: the scene meshes' levels' errors (by
/// their index in the scene), the eye, the view's vertical field and height in pixels, and
/// the tolerance on screen.
struct Detail<'a> {
    errors_m: Vec<&'a [f32]>,
    eye: Vec3,
    fov_y_rad: f32,
    height_px: f32,
    tolerance_px: f32,
}

impl Detail<'_> {
    /// The levels of solid `s` in the lit pass and in the shadow pass (0 for the built-in
    /// shapes): from the size of a pixel at the nearest point of its mesh's bounding sphere.
    fn levels(&self, scene: &Scene, s: &crate::scene::Solid) -> (usize, usize) {
        let Primitive::Mesh { index } = s.primitive else {
            return (0, 0);
        };
        let (Some(m), Some(errors)) = (
            scene.meshes.get(index as usize),
            self.errors_m.get(index as usize),
        ) else {
            return (0, 0);
        };
        let (lo, hi) = (Vec3::from(m.bounds.0), Vec3::from(m.bounds.1));
        let centre = s.world_from_local.transform_point3(0.5 * (lo + hi));
        let scale = s
            .world_from_local
            .to_scale_rotation_translation()
            .0
            .max_element();
        let radius = 0.5 * (hi - lo).length() * scale;
        let px = lod::pixel_m(
            (centre - self.eye).length() - radius,
            self.fov_y_rad,
            self.height_px,
        );
        (
            lod::pick(errors, px, self.tolerance_px),
            lod::pick(errors, px, self.tolerance_px * SHADOW_TOLERANCE_FACTOR),
        )
    }
}

/// The instances of `scene` grouped by pass, mesh and level of detail (ground, opaque,
/// shadows, translucent) and the batches drawing them.
fn instances_in_passes(scene: &Scene, detail: &Detail<'_>) -> (Vec<Instance>, DrawList) {
    // one group per mesh, mirroring and level: slot = (2 * mesh + mirrored) * MAX_LEVELS + level
    let n = 2 * (MESH_COUNT + scene.meshes.len()) * lod::MAX_LEVELS;
    let mut opaque = vec![Vec::<Instance>::new(); n];
    let mut clear = vec![Vec::<Instance>::new(); n];
    let mut ghost = vec![Vec::<Instance>::new(); n];
    let mut shadow_casters = vec![Vec::<Instance>::new(); n];
    for s in &scene.solids {
        let model = s.world_from_local * Mat4::from_scale(unit_scale(&s.primitive));
        let inst = Instance {
            model: model.to_cols_array_2d(),
            color: s.color,
        };
        let k = (2 * mesh_index(&s.primitive) + usize::from(mirrors(s))) * lod::MAX_LEVELS;
        let (lit, shadow) = detail.levels(scene, s);
        match s.layer {
            Layer::Opaque => opaque[k + lit].push(inst),
            Layer::Translucent => clear[k + lit].push(inst),
            Layer::Ghost => ghost[k + lit].push(inst),
        }
        if s.casts_shadow {
            shadow_casters[k + shadow].push(inst);
        }
    }
    let ground_model =
        Mat4::from_translation(Vec3::new(scene.camera.target.x, scene.camera.target.y, 0.0))
            * Mat4::from_scale(Vec3::new(60.0, 60.0, 1.0));
    let mut all = vec![Instance {
        model: ground_model.to_cols_array_2d(),
        color: scene.ground_color,
    }];
    let mut list = DrawList {
        batches: vec![],
        triangles: 0,
        scene_meshes: scene.meshes.iter().map(|m| m.id).collect(),
    };
    list.batches.push(Batch {
        pass: Pass::Ground,
        mesh: GROUND_MESH,
        level: 0,
        mirrored: false,
        first: 0,
        count: 1,
    });
    for (pass, groups) in [
        (Pass::Solid, &opaque),
        (Pass::Shadow, &shadow_casters),
        (Pass::GhostDepth, &ghost),
        (Pass::Ghost, &ghost),
        (Pass::Translucent, &clear),
    ] {
        for (slot, g) in groups.iter().enumerate() {
            if g.is_empty() {
                continue;
            }
            list.batches.push(Batch {
                pass,
                mesh: slot / lod::MAX_LEVELS / 2,
                mirrored: (slot / lod::MAX_LEVELS) % 2 == 1,
                level: slot % lod::MAX_LEVELS,
                first: all.len() as u32,
                count: g.len() as u32,
            });
            all.extend_from_slice(g);
        }
    }
    (all, list)
}

/// The frame's uniform block: its bind group layout, buffer and bind group.
fn frame_binding(device: &wgpu::Device) -> (wgpu::BindGroupLayout, wgpu::Buffer, wgpu::BindGroup) {
    let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("frame"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let uniform = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("frame"),
        size: std::mem::size_of::<FrameUniform>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("frame"),
        layout: &bgl,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform.as_entire_binding(),
        }],
    });
    (bgl, uniform, bind_group)
}

/// Whether solid `s`'s transform mirrors it (a URDF's negative `<mesh scale>`, as one STL
/// made the left part and the right): its triangles then face the other way on screen, and
/// are drawn from a copy wound the other way, so that back faces are still culled.
fn mirrors(s: &crate::scene::Solid) -> bool {
    matches!(s.primitive, Primitive::Mesh { .. }) && s.world_from_local.determinant() < 0.0
}

/// A scene mesh's levels of detail ([`lod::levels`]) in GPU buffers.
fn upload_levels(device: &wgpu::Device, levels: &[lod::Level]) -> Levels {
    Levels {
        errors_m: levels.iter().map(|l| l.error_m).collect(),
        meshes: (levels.iter())
            .map(|l| upload(device, &l.mesh.vertices, &l.mesh.indices))
            .collect(),
    }
}

/// `levels` (uploaded as `plain`) for a mirroring transform: each triangle's second and third
/// vertices swapped, on `plain`'s vertex buffers (its normals kept: the shader's
/// inverse-transpose turns them with the mirror).
fn mirrored_levels(device: &wgpu::Device, levels: &[lod::Level], plain: &Levels) -> Levels {
    Levels {
        errors_m: plain.errors_m.clone(),
        meshes: (levels.iter().zip(&plain.meshes))
            .map(|(l, p)| {
                let mut wound = l.mesh.indices.clone();
                for t in wound.chunks_exact_mut(3) {
                    t.swap(1, 2);
                }
                Mesh {
                    vertices: p.vertices.clone(),
                    indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("indices, mirrored"),
                        contents: bytemuck::cast_slice(&wound),
                        usage: wgpu::BufferUsages::INDEX,
                    }),
                    count: p.count,
                }
            })
            .collect(),
    }
}

/// A mesh's vertices and indices in GPU buffers.
fn upload(device: &wgpu::Device, vertices: &[mesh::Vertex], indices: &[u32]) -> Mesh {
    Mesh {
        vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("vertices"),
            contents: bytemuck::cast_slice(vertices),
            usage: wgpu::BufferUsages::VERTEX,
        }),
        indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("indices"),
            contents: bytemuck::cast_slice(indices),
            usage: wgpu::BufferUsages::INDEX,
        }),
        count: indices.len() as u32,
    }
}

/// The shadow pass's stencil: each pixel darkened once where shadows overlap (none without a
/// stencil aspect).
fn shadow_stencil(stencil: bool) -> wgpu::StencilState {
    if !stencil {
        return wgpu::StencilState::default();
    }
    let face = wgpu::StencilFaceState {
        compare: wgpu::CompareFunction::Equal,
        fail_op: wgpu::StencilOperation::Keep,
        depth_fail_op: wgpu::StencilOperation::Keep,
        pass_op: wgpu::StencilOperation::IncrementClamp,
    };
    wgpu::StencilState {
        front: face,
        back: face,
        read_mask: 0xff,
        write_mask: 0xff,
    }
}

/// The ghost's pipelines: its depth first (no colour), then its colour only where its own
/// nearest surface is (Equal), blended: one translucent layer, hidden where B is in front.
fn ghost_pipelines(factory: &PipelineFactory<'_>) -> (wgpu::RenderPipeline, wgpu::RenderPipeline) {
    let depth = factory.make(PipelineSpec {
        color_writes: wgpu::ColorWrites::empty(),
        ..PipelineSpec::opaque("ghost depth", "vs_solid", "fs_solid")
    });
    let colour = factory.make(PipelineSpec {
        depth_write: false,
        depth_compare: wgpu::CompareFunction::Equal,
        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
        ..PipelineSpec::opaque("ghost", "vs_solid", "fs_solid")
    });
    (depth, colour)
}

/// How one of the renderer's pipelines differs from the others.
struct PipelineSpec {
    label: &'static str,
    vs: &'static str,
    fs: &'static str,
    /// Reads the mesh vertices and instances (the sky reads neither).
    meshes: bool,
    depth_write: bool,
    depth_compare: wgpu::CompareFunction,
    color_writes: wgpu::ColorWrites,
    blend: Option<wgpu::BlendState>,
    cull: bool,
    stencil: wgpu::StencilState,
}

impl PipelineSpec {
    /// Lit solids: meshes, depth written and tested, no blending, back faces culled.
    fn opaque(label: &'static str, vs: &'static str, fs: &'static str) -> Self {
        PipelineSpec {
            label,
            vs,
            fs,
            meshes: true,
            depth_write: true,
            depth_compare: wgpu::CompareFunction::LessEqual,
            color_writes: wgpu::ColorWrites::ALL,
            blend: None,
            cull: true,
            stencil: Default::default(),
        }
    }
}

/// What all of the renderer's pipelines share: the shader, the layout and the targets.
struct PipelineFactory<'a> {
    device: &'a wgpu::Device,
    shader: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    color_format: wgpu::TextureFormat,
    depth_format: wgpu::TextureFormat,
    sample_count: u32,
}

impl<'a> PipelineFactory<'a> {
    fn new(
        device: &'a wgpu::Device,
        frame: &wgpu::BindGroupLayout,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        PipelineFactory {
            device,
            shader: device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("scene.wgsl"),
                source: wgpu::ShaderSource::Wgsl(SHADER.into()),
            }),
            layout: device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("scene"),
                bind_group_layouts: &[Some(frame)],
                immediate_size: 0,
            }),
            color_format,
            depth_format,
            sample_count,
        }
    }

    fn make(&self, spec: PipelineSpec) -> wgpu::RenderPipeline {
        let vertex_layouts = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<mesh::Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &wgpu::vertex_attr_array![2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4],
            }),
        ];
        let buffers: &[_] = if spec.meshes { &vertex_layouts } else { &[] };
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(spec.label),
                layout: Some(&self.layout),
                vertex: wgpu::VertexState {
                    module: &self.shader,
                    entry_point: Some(spec.vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: spec.cull.then_some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: self.depth_format,
                    depth_write_enabled: Some(spec.depth_write),
                    depth_compare: Some(spec.depth_compare),
                    stencil: spec.stencil,
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: self.sample_count,
                    mask: !0,
                    alpha_to_coverage_enabled: false,
                },
                fragment: Some(wgpu::FragmentState {
                    module: &self.shader,
                    entry_point: Some(spec.fs),
                    // a non-sRGB target (eframe's window) gets the encoding in the shader
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &[(
                            "ENCODE_SRGB",
                            f64::from(u8::from(!self.color_format.is_srgb())),
                        )],
                        ..Default::default()
                    },
                    targets: &[Some(wgpu::ColorTargetState {
                        format: self.color_format,
                        blend: spec.blend,
                        write_mask: spec.color_writes,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    Ground,
    Solid,
    Shadow,
    GhostDepth,
    Ghost,
    Translucent,
}

#[derive(Debug, Clone, Copy)]
struct Batch {
    pass: Pass,
    mesh: usize,
    /// The level of detail of a scene mesh (0, the finest, for the built-in shapes).
    level: usize,
    /// A scene mesh drawn by instances that mirror it ([`mirrors`]): its triangles wound the
    /// other way.
    mirrored: bool,
    first: u32,
    count: u32,
}

/// The draws of one frame, in order.
pub struct DrawList {
    batches: Vec<Batch>,
    /// Triangles drawn, all passes (shadows and the ghost's two passes count).
    triangles: u64,
    /// The scene's meshes' ids, by their index in the scene (batches past the built-in
    /// meshes draw these).
    scene_meshes: Vec<u64>,
}

impl DrawList {
    /// Triangles the frame draws, all passes together (a shadow draws its solid again).
    pub fn triangles(&self) -> u64 {
        self.triangles
    }
}

/// An off-screen renderer: its own device, a colour and depth target of a fixed size, and a
/// read-back buffer. Anti-aliasing is [`aa::smooth_edges`] on the read-back pixels.
pub struct Headless {
    device: wgpu::Device,
    queue: wgpu::Queue,
    renderer: Renderer,
    pub adapter: AdapterSummary,
    width: u32,
    height: u32,
    depth: wgpu::TextureView,
    output: wgpu::Texture,
    readback: wgpu::Buffer,
    padded_row: u32,
    /// Triangles the last [`Headless::render`] drew.
    last_triangles: u64,
}

/// Colour format off screen: sRGB, as PNG stores it.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

impl Headless {
    /// Opens an adapter (a GPU, else a software one) and makes targets of `width` x `height`.
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle().with_env());
        let adapter = pollster::block_on(Self::pick_adapter(&instance))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("wlr-studio headless"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        let renderer = Renderer::new(&device, COLOR_FORMAT, DEPTH_FORMAT, 1);
        let tex = |format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: None,
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let depth = tex(DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT)
            .create_view(&Default::default());
        let output = tex(
            COLOR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (width * 4).div_ceil(align) * align;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: (padded_row * height) as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Headless {
            adapter: AdapterSummary::of(&adapter),
            device,
            queue,
            renderer,
            width,
            height,
            depth,
            output,
            readback,
            padded_row,
            last_triangles: 0,
        })
    }

    async fn pick_adapter(instance: &wgpu::Instance) -> Result<wgpu::Adapter, RenderError> {
        let mut why = String::new();
        for fallback in [false, true] {
            match instance
                .request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::HighPerformance,
                    force_fallback_adapter: fallback,
                    compatible_surface: None,
                    apply_limit_buckets: false,
                })
                .await
            {
                Ok(a) => return Ok(a),
                Err(e) => why = e.to_string(),
            }
        }
        // Last resort: any adapter the instance lists (a CPU one counts).
        let all = instance.enumerate_adapters(wgpu::Backends::all()).await;
        all.into_iter().next().ok_or(RenderError::NoAdapter(why))
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Triangles the last [`Headless::render`] drew, all passes together.
    pub fn last_triangles(&self) -> u64 {
        self.last_triangles
    }

    /// See [`Renderer::set_lod_tolerance_px`].
    pub fn set_lod_tolerance_px(&mut self, tolerance_px: f32) {
        self.renderer.set_lod_tolerance_px(tolerance_px);
    }

    /// Renders `scene` and returns the image as tightly packed RGBA8 (sRGB), top row first.
    pub fn render(&mut self, scene: &Scene) -> Result<Vec<u8>, RenderError> {
        let list = self.renderer.prepare(
            &self.device,
            &self.queue,
            scene,
            [self.width as f32, self.height as f32],
        );
        self.last_triangles = list.triangles();
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        self.draw_pass(&mut enc, scene.sky_color, &list);
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.output,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([enc.finish()]);
        let mut out = self.read_back()?;
        let region = solids_screen_box(scene, self.width, self.height);
        aa::smooth_edges(self.width as usize, self.height as usize, &mut out, region);
        Ok(out)
    }

    /// Records the scene's pass into the output target, cleared to `sky`.
    fn draw_pass(&self, enc: &mut wgpu::CommandEncoder, sky: [f32; 4], list: &DrawList) {
        let output_view = self.output.create_view(&Default::default());
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &output_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: sky[0] as f64,
                        g: sky[1] as f64,
                        b: sky[2] as f64,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0),
                    store: wgpu::StoreOp::Discard,
                }),
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        self.renderer.draw(&mut pass, list);
    }

    /// Waits for the submitted copy and returns the read-back pixels without the rows' padding.
    fn read_back(&self) -> Result<Vec<u8>, RenderError> {
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let mut out = Vec::with_capacity((self.width * self.height * 4) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            for row in 0..self.height as usize {
                let start = row * self.padded_row as usize;
                out.extend_from_slice(&data[start..start + self.width as usize * 4]);
            }
        }
        self.readback.unmap();
        Ok(out)
    }
}

/// The screen rectangle (pixels) that holds every solid of `scene`, from the corners of each
/// solid's bounding box; `None` if a corner is behind the camera (then the whole image).
pub fn solids_screen_box(scene: &Scene, width: u32, height: u32) -> Option<aa::Rect> {
    let vp = scene.camera.view_proj(width as f32 / height as f32);
    let (mut lo, mut hi) = (
        glam::Vec2::splat(f32::INFINITY),
        glam::Vec2::splat(f32::NEG_INFINITY),
    );
    for s in &scene.solids {
        let (a, b) = match s.primitive {
            Primitive::Cone { .. } => (Vec3::new(-1.0, -1.0, 0.0), Vec3::ONE),
            Primitive::Mesh { index } => match scene.meshes.get(index as usize) {
                Some(m) => (Vec3::from(m.bounds.0), Vec3::from(m.bounds.1)),
                None => continue,
            },
            _ => (-Vec3::ONE, Vec3::ONE),
        };
        let m = vp * s.world_from_local * Mat4::from_scale(unit_scale(&s.primitive));
        for k in 0..8 {
            let c = Vec3::new(
                if k & 1 == 0 { a.x } else { b.x },
                if k & 2 == 0 { a.y } else { b.y },
                if k & 4 == 0 { a.z } else { b.z },
            );
            let p = m * c.extend(1.0);
            if p.w <= 1e-4 {
                return None;
            }
            let ndc = p.truncate() / p.w;
            let px = glam::Vec2::new(
                (ndc.x * 0.5 + 0.5) * width as f32,
                (0.5 - ndc.y * 0.5) * height as f32,
            );
            lo = lo.min(px);
            hi = hi.max(px);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return Some(aa::Rect {
            x0: 0,
            y0: 0,
            x1: 0,
            y1: 0,
        });
    }
    let clamp = |v: f32, max: u32| (v.max(0.0) as usize).min(max as usize);
    Some(aa::Rect {
        x0: clamp(lo.x.floor() - 2.0, width),
        y0: clamp(lo.y.floor() - 2.0, height),
        x1: clamp(hi.x.ceil() + 2.0, width),
        y1: clamp(hi.y.ceil() + 2.0, height),
    })
}

/// Encodes RGBA8 pixels as PNG bytes (deterministic: same pixels, same bytes).
pub fn encode_png(width: u32, height: u32, rgba: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(&mut out)
            .write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
            .map_err(|e| e.to_string())?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shadow_matrix_projects_along_the_light_onto_the_plane() {
        let l = Vec3::new(0.3, 0.4, -1.0).normalize();
        let m = shadow_matrix(l, 0.0);
        let p = Vec3::new(1.0, 2.0, 3.0);
        let q = m.transform_point3(p);
        assert!(q.z.abs() < 1e-6);
        // q - p is parallel to the light
        assert!((q - p).normalize().dot(l) > 0.9999);
    }
}
