//! WGSL sources, embedded at compile time so the binary is self-contained, with a tiny
//! `#import name` that pastes `shaders/shared/name.wgsl` once (vello's convention).

/// Every pass shader (`shaders/*.wgsl`), by file stem.
pub const PASSES: &[(&str, &str)] = &[
    ("luma", include_str!("../../shaders/luma.wgsl")),
    (
        "pyramid_down",
        include_str!("../../shaders/pyramid_down.wgsl"),
    ),
    (
        "flow_gradients",
        include_str!("../../shaders/flow_gradients.wgsl"),
    ),
    (
        "flow_window_blur",
        include_str!("../../shaders/flow_window_blur.wgsl"),
    ),
    (
        "flow_residual",
        include_str!("../../shaders/flow_residual.wgsl"),
    ),
    ("flow_solve", include_str!("../../shaders/flow_solve.wgsl")),
    (
        "flow_upsample",
        include_str!("../../shaders/flow_upsample.wgsl"),
    ),
    (
        "flow_select",
        include_str!("../../shaders/flow_select.wgsl"),
    ),
    ("flow_final", include_str!("../../shaders/flow_final.wgsl")),
    (
        "flow_normalise",
        include_str!("../../shaders/flow_normalise.wgsl"),
    ),
    (
        "flow_window_blur2",
        include_str!("../../shaders/flow_window_blur2.wgsl"),
    ),
    (
        "flow_fb_check",
        include_str!("../../shaders/flow_fb_check.wgsl"),
    ),
    ("flow_fill", include_str!("../../shaders/flow_fill.wgsl")),
    (
        "flow_epipole",
        include_str!("../../shaders/flow_epipole.wgsl"),
    ),
    (
        "flow_epipolar_project",
        include_str!("../../shaders/flow_epipolar_project.wgsl"),
    ),
    (
        "flow_epipolar_search",
        include_str!("../../shaders/flow_epipolar_search.wgsl"),
    ),
    (
        "flow_occlusion_fill",
        include_str!("../../shaders/flow_occlusion_fill.wgsl"),
    ),
    (
        "flow_flat_cells",
        include_str!("../../shaders/flow_flat_cells.wgsl"),
    ),
    (
        "flow_flat_spread",
        include_str!("../../shaders/flow_flat_spread.wgsl"),
    ),
    (
        "flow_flat_apply",
        include_str!("../../shaders/flow_flat_apply.wgsl"),
    ),
    (
        "flow_variational_prepare",
        include_str!("../../shaders/flow_variational_prepare.wgsl"),
    ),
    (
        "flow_variational_relax",
        include_str!("../../shaders/flow_variational_relax.wgsl"),
    ),
    (
        "flow_variational_links",
        include_str!("../../shaders/flow_variational_links.wgsl"),
    ),
    (
        "flow_track_points",
        include_str!("../../shaders/flow_track_points.wgsl"),
    ),
    (
        "colour_histogram",
        include_str!("../../shaders/colour_histogram.wgsl"),
    ),
    (
        "colour_apply_lut",
        include_str!("../../shaders/colour_apply_lut.wgsl"),
    ),
    (
        "colour_joint_histogram",
        include_str!("../../shaders/colour_joint_histogram.wgsl"),
    ),
    (
        "register_corners",
        include_str!("../../shaders/register_corners.wgsl"),
    ),
    (
        "register_cell_best",
        include_str!("../../shaders/register_cell_best.wgsl"),
    ),
    (
        "register_warp",
        include_str!("../../shaders/register_warp.wgsl"),
    ),
    ("splat_keys", include_str!("../../shaders/splat_keys.wgsl")),
    (
        "splat_key_range",
        include_str!("../../shaders/splat_key_range.wgsl"),
    ),
    (
        "views_pack_images",
        include_str!("../../shaders/views_pack_images.wgsl"),
    ),
    (
        "splat_depth",
        include_str!("../../shaders/splat_depth.wgsl"),
    ),
    (
        "splat_accumulate",
        include_str!("../../shaders/splat_accumulate.wgsl"),
    ),
    ("fuse_views", include_str!("../../shaders/fuse_views.wgsl")),
    (
        "fuse_colour_transfer",
        include_str!("../../shaders/fuse_colour_transfer.wgsl"),
    ),
    ("holes_down", include_str!("../../shaders/holes_down.wgsl")),
    (
        "holes_radial",
        include_str!("../../shaders/holes_radial.wgsl"),
    ),
    ("holes_up", include_str!("../../shaders/holes_up.wgsl")),
    (
        "zoom_flow_direction",
        include_str!("../../shaders/zoom_flow_direction.wgsl"),
    ),
    (
        "zoom_parallax",
        include_str!("../../shaders/zoom_parallax.wgsl"),
    ),
    (
        "zoom_layers",
        include_str!("../../shaders/zoom_layers.wgsl"),
    ),
    (
        "zoom_layer_closing",
        include_str!("../../shaders/zoom_layer_closing.wgsl"),
    ),
    (
        "zoom_smooth_rows",
        include_str!("../../shaders/zoom_smooth_rows.wgsl"),
    ),
    (
        "zoom_smooth_columns",
        include_str!("../../shaders/zoom_smooth_columns.wgsl"),
    ),
    (
        "zoom_magnification",
        include_str!("../../shaders/zoom_magnification.wgsl"),
    ),
    (
        "zoom_simple_overlay",
        include_str!("../../shaders/zoom_simple_overlay.wgsl"),
    ),
];

/// Shared WGSL pulled in by `#import`.
pub const SHARED: &[(&str, &str)] = &[
    ("common", include_str!("../../shaders/shared/common.wgsl")),
    (
        "flow_params",
        include_str!("../../shaders/shared/flow_params.wgsl"),
    ),
    (
        "flow_sample",
        include_str!("../../shaders/shared/flow_sample.wgsl"),
    ),
    (
        "variational_params",
        include_str!("../../shaders/shared/variational_params.wgsl"),
    ),
    (
        "epipolar_params",
        include_str!("../../shaders/shared/epipolar_params.wgsl"),
    ),
    (
        "flat_params",
        include_str!("../../shaders/shared/flat_params.wgsl"),
    ),
    (
        "view_params",
        include_str!("../../shaders/shared/view_params.wgsl"),
    ),
    (
        "hole_params",
        include_str!("../../shaders/shared/hole_params.wgsl"),
    ),
    (
        "zoom_params",
        include_str!("../../shaders/shared/zoom_params.wgsl"),
    ),
];

/// The source of pass `name` with its imports resolved.
pub fn load(name: &str) -> Result<String, String> {
    let (_, src) = PASSES
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| format!("no shader named '{name}'"))?;
    resolve_imports(src, &|import| {
        SHARED
            .iter()
            .find(|(n, _)| *n == import)
            .map(|(_, s)| s.to_string())
    })
}

/// Replaces each `#import NAME` line by the named source, each at most once, recursively.
pub fn resolve_imports(
    src: &str,
    lookup: &dyn Fn(&str) -> Option<String>,
) -> Result<String, String> {
    let mut seen = Vec::new();
    let mut out = String::with_capacity(src.len() * 2);
    append_resolved(src, lookup, &mut seen, &mut out)?;
    Ok(out)
}

fn append_resolved(
    src: &str,
    lookup: &dyn Fn(&str) -> Option<String>,
    seen: &mut Vec<String>,
    out: &mut String,
) -> Result<(), String> {
    for line in src.lines() {
        if let Some(rest) = line.trim_start().strip_prefix("#import") {
            let name = rest.trim();
            if seen.iter().any(|s| s == name) {
                continue;
            }
            seen.push(name.to_string());
            let body = lookup(name).ok_or_else(|| format!("unknown #import '{name}'"))?;
            append_resolved(&body, lookup, seen, out)?;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imports_are_pasted_once() {
        let lookup = |n: &str| match n {
            "a" => Some("fn a() {}".to_string()),
            "b" => Some("#import a\nfn b() {}".to_string()),
            _ => None,
        };
        let out = resolve_imports("#import b\n#import a\nfn main() {}", &lookup).unwrap();
        assert_eq!(out, "fn a() {}\nfn b() {}\nfn main() {}\n");
        assert!(resolve_imports("#import nope", &lookup).is_err());
    }
}
