// Lit, instanced triangle meshes (URDF link visuals). Follows globals.wgsl.

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // The instance's model matrix, column by column, and its colour.
    @location(2) model_0: vec4<f32>,
    @location(3) model_1: vec4<f32>,
    @location(4) model_2: vec4<f32>,
    @location(5) model_3: vec4<f32>,
    @location(6) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let model = mat4x4<f32>(v.model_0, v.model_1, v.model_2, v.model_3);
    var out: VertexOut;
    out.clip = globals.view_proj * model * vec4<f32>(v.position, 1.0);
    // Rigid transforms (plus uniform or mirrored scale baked into the mesh): the upper 3×3
    // rotates normals correctly.
    out.normal = normalize((model * vec4<f32>(v.normal, 0.0)).xyz);
    out.color = v.color;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    // Two-sided Lambert so meshes with inconsistent winding still read as solid.
    let diffuse = abs(dot(n, normalize(globals.light.xyz)));
    let shade = globals.light.w + (1.0 - globals.light.w) * diffuse;
    return vec4<f32>(in.color.rgb * shade, in.color.a);
}
