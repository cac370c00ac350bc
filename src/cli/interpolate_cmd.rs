//! `closeup interpolate A B -t 0.25,0.5,0.75 -o 'out_{t}.png' [--overlay fig4.png]`.

use std::path::PathBuf;

use clap::Args;
use closeup::io;
use closeup::views::{overlay_fig4, T_MAX, T_MIN};

use super::{CliResult, Failure, GlobalArgs, PipelineArgs};

#[derive(Args)]
pub struct InterpolateArgs {
    /// First image (view 0, t = 0).
    pub a: PathBuf,
    /// Second image (view 1, t = 1).
    pub b: PathBuf,
    /// Comma-separated view positions in [-0.5, 1.5] (0 = A, 1 = B, outside = extrapolated).
    #[arg(
        short = 't',
        long = "t",
        value_name = "T,T,...",
        allow_hyphen_values = true
    )]
    pub ts: String,
    /// Output image (PNG, or JPEG / TIFF by the extension); `{t}` becomes each t (e.g. out_0.25.png); required with several t.
    #[arg(short, long, value_name = "OUT_{t}.png")]
    pub output: String,
    /// Also write the paper's Fig. 4 overlay: the views tinted R, G, B and averaged.
    #[arg(long, value_name = "FIG4.png")]
    pub overlay: Option<PathBuf>,
    #[command(flatten)]
    pub pipeline: PipelineArgs,
}

/// Parses `0.25,0.5,0.75` into (t as typed-and-parsed f64, t as f32).
fn parse_ts(s: &str) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    for part in s.split(',') {
        let part = part.trim();
        let t: f64 = part
            .parse()
            .map_err(|_| format!("invalid t '{part}': expected numbers, e.g. -t 0.25,0.5,0.75"))?;
        if !(t.is_finite() && (T_MIN as f64..=T_MAX as f64).contains(&t)) {
            return Err(format!("t = {part} is outside [{T_MIN}, {T_MAX}]"));
        }
        out.push(t);
    }
    Ok(out)
}

fn output_path(template: &str, t: f64) -> PathBuf {
    PathBuf::from(template.replace("{t}", &format!("{t}")))
}

pub fn run(global: &GlobalArgs, args: InterpolateArgs) -> CliResult {
    let ts = parse_ts(&args.ts).map_err(Failure::Usage)?;
    if ts.len() > 1 && !args.output.contains("{t}") {
        return Err(Failure::Usage(format!(
            "-o '{}' has no {{t}} but {} values of t were given: each view needs its own file",
            args.output,
            ts.len()
        )));
    }
    let outputs: Vec<PathBuf> = ts.iter().map(|&t| output_path(&args.output, t)).collect();
    super::check_image_outputs(outputs.iter().chain(&args.overlay).map(PathBuf::as_path))?;
    let options = args.pipeline.options()?;
    let super::Pair { a, b, output_depth } = super::read_pair(&args.a, &args.b)?;
    let renderer = global.renderer()?;
    let started = std::time::Instant::now();
    let ts32: Vec<f32> = ts.iter().map(|&t| t as f32).collect();
    let views = renderer.synthesize_views(&a, &b, &ts32, &options)?;
    let overlay = match &args.overlay {
        Some(_) => Some(overlay_fig4(&views)?),
        None => None,
    };
    for (path, view) in outputs.iter().zip(&views) {
        io::write_image(path, view, output_depth).map_err(anyhow::Error::from)?;
    }
    if let (Some(path), Some(img)) = (&args.overlay, &overlay) {
        io::write_image(path, img, output_depth).map_err(anyhow::Error::from)?;
    }
    if !global.quiet {
        eprintln!(
            "{} view(s) of {}x{} in {:.0} ms",
            views.len(),
            a.width,
            a.height,
            started.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_lists() {
        assert_eq!(parse_ts("0.25,0.5, 1"), Ok(vec![0.25, 0.5, 1.0]));
        assert_eq!(parse_ts("-0.5,1.5"), Ok(vec![-0.5, 1.5]));
        for bad in ["", "a", "0.5,", "2", "-0.6", "nan", "inf"] {
            assert!(parse_ts(bad).is_err(), "{bad}");
        }
        assert_eq!(output_path("v_{t}.png", 1.0), PathBuf::from("v_1.png"));
        assert_eq!(output_path("v_{t}.png", 0.25), PathBuf::from("v_0.25.png"));
    }
}
