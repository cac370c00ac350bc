// One separable step of the grey-scale closing of the layer labels (dilate along x, along y,
// then erode along x, along y). Labels are nested (label ≥ k is layer k and everything nearer),
// so closing the label image closes every "nearer than k" region at once: the area enclosed by
// a near object's edge joins the object even where the flow read it as far (paper §3).
// Taps outside the image are skipped, so regions touching the border are not eaten away.
#import zoom_params

@group(0) @binding(0) var<uniform> params: ZoomPassParams;
@group(0) @binding(1) var<storage, read> labels_in: array<u32>;
@group(0) @binding(2) var<storage, read_write> labels_out: array<u32>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let w = params.width;
    let h = params.height;
    if id.x >= w || id.y >= h || id.z > 1u {
        return;
    }
    let base = id.z * w * h;
    let along_x = (params.op & 1u) == 0u;
    let dilate = params.op < 2u;
    let r = i32(params.radius);
    var v = labels_in[base + id.y * w + id.x];
    for (var d = -r; d <= r; d++) {
        var x = i32(id.x);
        var y = i32(id.y);
        if along_x {
            x += d;
        } else {
            y += d;
        }
        if x < 0 || y < 0 || x >= i32(w) || y >= i32(h) {
            continue;
        }
        let l = labels_in[base + u32(y) * w + u32(x)];
        v = select(min(v, l), max(v, l), dilate);
    }
    labels_out[base + id.y * w + id.x] = v;
}
