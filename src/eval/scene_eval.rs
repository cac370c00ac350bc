//! Scoring on a scene folder (`closeup eval DIR`): every method beside the baselines, on the
//! scene's ground truth.

use std::path::Path;

use serde::Serialize;

use crate::error::Result;
use crate::io::{read_flo, read_image, read_mask_png};
use crate::scene::{load_scene_meta, SceneMeta};
use crate::{FlowField, Image, Mask};

/// One line of the table. Fields that do not apply to a task are left out of the JSON.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EvalRow {
    /// `flow`, `view` or `zoom`.
    pub task: String,
    pub method: String,
    /// Flow direction: `01` (A→B) or `10` (B→A).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cx: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cy: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psnr: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ssim: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aepe: Option<f64>,
    /// Fraction of non-occluded pixels with endpoint error above 3 px.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub outliers_3px: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub occlusion_precision: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub occlusion_recall: Option<f64>,
    /// Wall time of the method for this row, where it was timed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seconds: Option<f64>,
}

impl EvalRow {
    pub fn new(task: &str, method: &str) -> Self {
        Self {
            task: task.into(),
            method: method.into(),
            direction: None,
            t: None,
            s: None,
            cx: None,
            cy: None,
            psnr: None,
            ssim: None,
            aepe: None,
            outliers_3px: None,
            occlusion_precision: None,
            occlusion_recall: None,
            seconds: None,
        }
    }
}

/// Mean of one metric over the rows of one task and method.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EvalSummary {
    pub task: String,
    pub method: String,
    pub rows: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_psnr: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_ssim: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_aepe: Option<f64>,
}

/// The whole evaluation of one scene.
#[derive(Clone, Debug, Serialize)]
pub struct EvalReport {
    pub scene: String,
    pub width: u32,
    pub height: u32,
    pub rows: Vec<EvalRow>,
    pub summary: Vec<EvalSummary>,
}

/// The scene's ground truth, loaded once.
pub struct SceneData {
    pub meta: SceneMeta,
    /// Views in the order of `meta.views` (t = 0 first, t = 1 last).
    pub views: Vec<Image>,
    pub flow_01: FlowField,
    pub flow_10: FlowField,
    pub occ_01: Mask,
    pub occ_10: Mask,
    /// Close-up ground truth in the order of `meta.zooms`.
    pub zooms: Vec<Image>,
}

impl SceneData {
    pub fn load(dir: &Path) -> Result<Self> {
        let meta = load_scene_meta(dir)?;
        let views = meta
            .views
            .iter()
            .map(|v| read_image(dir.join(&v.file)))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        let zooms = meta
            .zooms
            .iter()
            .map(|z| read_image(dir.join(&z.file)))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        Ok(Self {
            flow_01: read_flo(dir.join(&meta.flow.flow_01))?,
            flow_10: read_flo(dir.join(&meta.flow.flow_10))?,
            occ_01: read_mask_png(dir.join(&meta.flow.occ_01))?,
            occ_10: read_mask_png(dir.join(&meta.flow.occ_10))?,
            meta,
            views,
            zooms,
        })
    }

    pub fn view_a(&self) -> &Image {
        &self.views[0]
    }

    pub fn view_b(&self) -> &Image {
        self.views.last().expect("a scene has views")
    }

    /// Ground-truth views strictly between A and B, with their t.
    pub fn inner_views(&self) -> impl Iterator<Item = (f64, &Image)> {
        self.meta
            .views
            .iter()
            .zip(&self.views)
            .filter(|(v, _)| v.t > 0.0 && v.t < 1.0)
            .map(|(v, img)| (v.t, img))
    }

    /// The ground-truth view at `t`, if the scene has one.
    pub fn view_at(&self, t: f64) -> Option<&Image> {
        self.meta
            .views
            .iter()
            .zip(&self.views)
            .find(|(v, _)| (v.t - t).abs() < 1e-9)
            .map(|(_, img)| img)
    }
}

/// A flow row: AEPE and outliers of `estimate` against the ground truth of `direction`.
pub fn flow_row(data: &SceneData, method: &str, direction: &str, estimate: &FlowField) -> EvalRow {
    let (gt, occ) = if direction == "01" {
        (&data.flow_01, &data.occ_01)
    } else {
        (&data.flow_10, &data.occ_10)
    };
    let errors = super::flow_errors(estimate, gt, Some(occ));
    let mut row = EvalRow::new("flow", method);
    row.direction = Some(direction.into());
    row.aepe = Some(errors.aepe);
    row.outliers_3px = Some(errors.outlier_rate);
    row
}

/// A view row: PSNR and SSIM of `estimate` against the ground-truth view at `t`.
pub fn view_row(method: &str, t: f64, estimate: &Image, truth: &Image) -> EvalRow {
    let mut row = EvalRow::new("view", method);
    row.t = Some(t);
    row.psnr = Some(super::psnr(estimate, truth, None));
    row.ssim = Some(super::ssim(estimate, truth));
    row
}

/// The rows of the trivial baselines: zero flow, cross-fade, simple magnification of the true
/// view at the zoom's t.
pub fn baseline_rows(data: &SceneData) -> Vec<EvalRow> {
    let mut rows = Vec::new();
    let (w, h) = (data.meta.width, data.meta.height);
    let zero = FlowField::zeros(w, h);
    rows.push(flow_row(data, "zero flow", "01", &zero));
    rows.push(flow_row(data, "zero flow", "10", &zero));
    for (t, truth) in data.inner_views() {
        let fade = super::cross_fade(data.view_a(), data.view_b(), t as f32);
        rows.push(view_row("cross-fade", t, &fade, truth));
    }
    for (z, truth) in data.meta.zooms.iter().zip(&data.zooms) {
        let Some(view) = data.view_at(z.t) else {
            continue;
        };
        let simple = super::simple_magnify(view, z.s as f32, z.cx as f32, z.cy as f32);
        let mut row = EvalRow::new("zoom", "simple magnification");
        row.t = Some(z.t);
        row.s = Some(z.s);
        row.cx = Some(z.cx);
        row.cy = Some(z.cy);
        row.psnr = Some(super::psnr(&simple, truth, None));
        row.ssim = Some(super::ssim(&simple, truth));
        rows.push(row);
    }
    rows
}

/// Means per (task, method), in the order methods first appear.
pub fn summarise(rows: &[EvalRow]) -> Vec<EvalSummary> {
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows {
        let key = (r.task.clone(), r.method.clone());
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    let mean = |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    keys.into_iter()
        .map(|(task, method)| {
            let group: Vec<&EvalRow> = rows
                .iter()
                .filter(|r| r.task == task && r.method == method)
                .collect();
            // PSNR is averaged in dB, capped at 100 so an exact reproduction stays finite.
            EvalSummary {
                rows: group.len(),
                mean_psnr: mean(
                    group
                        .iter()
                        .filter_map(|r| r.psnr.map(|p| p.min(100.0)))
                        .collect(),
                ),
                mean_ssim: mean(group.iter().filter_map(|r| r.ssim).collect()),
                mean_aepe: mean(group.iter().filter_map(|r| r.aepe).collect()),
                task,
                method,
            }
        })
        .collect()
}

impl EvalReport {
    pub fn new(data: &SceneData, rows: Vec<EvalRow>) -> Self {
        Self {
            scene: data.meta.name.clone(),
            width: data.meta.width,
            height: data.meta.height,
            summary: summarise(&rows),
            rows,
        }
    }

    /// The table as text, one line per row, then the means.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "scene {} ({}x{})", self.scene, self.width, self.height);
        let _ = writeln!(
            s,
            "{:<5} {:<28} {:<22} {:>8} {:>7} {:>8} {:>8}",
            "task", "method", "case", "PSNR dB", "SSIM", "AEPE px", ">3px %"
        );
        for r in &self.rows {
            let case = match r.task.as_str() {
                "flow" => format!("dir {}", r.direction.as_deref().unwrap_or("?")),
                "view" => format!("t={}", r.t.unwrap_or(f64::NAN)),
                _ => format!(
                    "s={} c=({},{}) t={}",
                    r.s.unwrap_or(f64::NAN),
                    r.cx.unwrap_or(0),
                    r.cy.unwrap_or(0),
                    r.t.unwrap_or(f64::NAN)
                ),
            };
            let f = |v: Option<f64>, scale: f64, prec: usize| {
                v.map(|v| format!("{:.*}", prec, (v * scale).min(999.0)))
                    .unwrap_or_else(|| "-".into())
            };
            let _ = writeln!(
                s,
                "{:<5} {:<28} {:<22} {:>8} {:>7} {:>8} {:>8}",
                r.task,
                r.method,
                case,
                f(r.psnr, 1.0, 2),
                f(r.ssim, 1.0, 4),
                f(r.aepe, 1.0, 3),
                f(r.outliers_3px, 100.0, 2)
            );
        }
        let _ = writeln!(s, "means:");
        for m in &self.summary {
            let mut parts = Vec::new();
            if let Some(p) = m.mean_psnr {
                parts.push(format!("PSNR {p:.2} dB"));
            }
            if let Some(v) = m.mean_ssim {
                parts.push(format!("SSIM {v:.4}"));
            }
            if let Some(a) = m.mean_aepe {
                parts.push(format!("AEPE {a:.3} px"));
            }
            let _ = writeln!(
                s,
                "  {:<5} {:<28} {} ({} rows)",
                m.task,
                m.method,
                parts.join(", "),
                m.rows
            );
        }
        s
    }
}

/// The pipeline's rows: estimated flow against the truth (with the occlusion it detects), views
/// from estimated flow, views from the exact flow (the ceiling of the view synthesis), and the
/// close-ups from both.
pub fn pipeline_rows(
    renderer: &crate::Renderer,
    data: &SceneData,
    options: &crate::pipeline::PipelineOptions,
) -> Result<Vec<EvalRow>> {
    let mut rows = Vec::new();
    let (a, b) = (data.view_a(), data.view_b());
    let started = std::time::Instant::now();
    // The close-up rows below take their parallax from the depth fill; the views and the flow
    // rows see the flows as ever.
    let pair = renderer.prepare_pair(a, b, &options.clone().with_depth_fill())?;
    let flow_seconds = started.elapsed().as_secs_f64();
    let flow = &pair.flow;
    for (direction, estimate, occlusion, truth) in [
        ("01", &flow.forward, &flow.occlusion_forward, &data.occ_01),
        ("10", &flow.backward, &flow.occlusion_backward, &data.occ_10),
    ] {
        let mut row = flow_row(data, "closeup", direction, estimate);
        let (precision, recall) = super::mask_precision_recall(occlusion, truth);
        row.occlusion_precision = Some(precision);
        row.occlusion_recall = Some(recall);
        row.seconds = Some(flow_seconds);
        rows.push(row);
    }
    let inner: Vec<(f64, &Image)> = data.inner_views().collect();
    let ts: Vec<f32> = inner.iter().map(|(t, _)| *t as f32).collect();
    if ts.is_empty() {
        return Ok(rows);
    }
    let started = std::time::Instant::now();
    let views = renderer.views_of_pair(&pair, &ts, options)?;
    let view_seconds = started.elapsed().as_secs_f64() / ts.len() as f64;
    for ((t, truth), view) in inner.iter().zip(&views) {
        let mut row = view_row("closeup", *t, view, truth);
        row.seconds = Some(view_seconds);
        rows.push(row);
    }
    let exact = renderer.views_from_flow(
        a,
        b,
        &data.flow_01,
        &data.flow_10,
        None,
        None,
        &ts,
        &options.views,
    )?;
    for ((t, truth), view) in inner.iter().zip(&exact) {
        rows.push(view_row("closeup (true flow)", *t, view, truth));
    }
    rows.extend(crate::zoom::zoom_rows(
        renderer,
        data,
        Some(flow),
        &options.flow,
        &options.views,
    )?);
    Ok(rows)
}
