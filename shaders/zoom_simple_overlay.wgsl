// The paper's baseline and its Fig. 5c diagnostic: the view at t magnified in 2-D by s about c
// (sampled bilinearly at c + (q − c)/s, clamped to the border, as eval::simple_magnify), and
// the 50 % blend of that with the close-up.
#import common
#import zoom_params

@group(0) @binding(0) var<uniform> params: ZoomPassParams;
@group(0) @binding(1) var<storage, read> view: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> closeup: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> simple: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> overlay: array<vec4<f32>>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h {
        return;
    }
    let i = id.y * w + id.x;
    let c = vec2<f32>(params.cx, params.cy);
    let q = vec2<f32>(f32(id.x) + 0.5, f32(id.y) + 0.5);
    let s = c + (q - c) / params.zoom - vec2<f32>(0.5);
    let s0 = floor(s);
    let a = s - s0;
    let x0 = i32(s0.x);
    let y0 = i32(s0.y);
    let c00 = view[clamp_xy(x0, y0, w, h)];
    let c10 = view[clamp_xy(x0 + 1, y0, w, h)];
    let c01 = view[clamp_xy(x0, y0 + 1, w, h)];
    let c11 = view[clamp_xy(x0 + 1, y0 + 1, w, h)];
    let top = c00 + (c10 - c00) * a.x;
    let bottom = c01 + (c11 - c01) * a.x;
    let v = top + (bottom - top) * a.y;
    simple[i] = v;
    overlay[i] = 0.5 * (v + closeup[i]);
}
