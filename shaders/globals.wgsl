// The uniform both pipelines share (one buffer, `Globals` in renderer.rs); the renderer
// puts this in front of mesh.wgsl and line.wgsl.

struct Globals {
    view_proj: mat4x4<f32>,
    // xyz: direction towards the light (world), w: ambient term.
    light: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;
