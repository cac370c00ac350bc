//! Offline frame generation: N−1 interpolated frames between each pair of input frames, from a
//! folder of numbered frames or a video (through the system ffmpeg), to a folder or a video.
//!
//! Decoding, GPU work and encoding run on separate threads joined by small bounded queues, so
//! memory stays flat however long the sequence is. Folder outputs are resumable (a pair whose
//! frames all exist is skipped) and can be split into slices of pairs (`range`) that join
//! without gaps or duplicates.

mod video;

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::time::Instant;

use crate::error::{Error, Result};
use crate::Image;

pub use video::{ffmpeg_available, probe_video, VideoInfo};

/// What the interpolator found for one pair.
pub struct Interpolated {
    /// One frame per requested t (empty when `cut` is set: the sequence fills them per policy).
    pub frames: Vec<Image>,
    /// The pair straddles a scene cut: no motion relates the two frames.
    pub cut: bool,
}

/// Produces the in-between frames of one pair. The real one runs flow and view synthesis on the
/// GPU; tests plug in cheap ones.
pub trait PairInterpolator {
    fn interpolate(&mut self, a: &Image, b: &Image, ts: &[f32]) -> Result<Interpolated>;
}

/// What to output across a scene cut.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CutPolicy {
    /// Repeat the frame before the cut until the cut.
    Hold,
    /// Cross-fade between the two frames.
    Blend,
}

/// Where frames come from.
pub enum Input {
    /// Numbered image files, in numeric order of the digits in their names.
    Frames(Vec<PathBuf>),
    Video {
        path: PathBuf,
        info: VideoInfo,
    },
}

/// Where frames go.
pub enum Output {
    /// `frame_{index:06}.png` in this folder.
    Folder(PathBuf),
    /// A video file encoded by ffmpeg (written to a temporary name, renamed when complete).
    Video(PathBuf),
}

pub struct SequenceOptions {
    pub factor: u32,
    /// Pairs to process (pair i joins input frames i and i + 1); `None` = all.
    pub range: Option<Range<usize>>,
    pub overwrite: bool,
    pub on_cut: CutPolicy,
    pub progress: bool,
    /// Frame rate of a folder input, for a video output (a video input brings its own).
    pub fps: (u32, u32),
}

/// What a run did.
#[derive(Debug, Default, serde::Serialize)]
pub struct SequenceSummary {
    /// Input frames decoded (those the processed range needs).
    pub input_frames: usize,
    pub pairs_processed: usize,
    pub pairs_skipped_existing: usize,
    pub frames_written: usize,
    /// Pairs (index of the first frame) detected as scene cuts.
    pub cuts: Vec<usize>,
    pub seconds: f64,
    /// Resident memory (bytes) when the 100th and the 1000th output frame were queued, where
    /// the run got that far (Linux only): the figures that show memory stays flat.
    pub rss_at_100: Option<u64>,
    pub rss_at_1000: Option<u64>,
}

const VIDEO_EXTENSIONS: &[&str] = &["mp4", "mkv", "mov", "avi", "webm", "m4v", "mpg", "mpeg"];

/// Does `path` name a video file (by extension)?
pub fn is_video_path(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| VIDEO_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// The input at `path`: a folder of numbered frames, or a video file.
pub fn open_input(path: &Path) -> Result<Input> {
    if path.is_dir() {
        return Ok(Input::Frames(numbered_frames(path)?));
    }
    if !path.exists() {
        return Err(Error::Invalid(format!(
            "'{}': no such file or folder",
            path.display()
        )));
    }
    let info = probe_video(path)?;
    Ok(Input::Video {
        path: path.to_path_buf(),
        info,
    })
}

/// Image files in `dir` sorted by the number in their names (`frame_9` before `frame_10`).
pub fn numbered_frames(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| Error::Invalid(format!("cannot read folder '{}': {e}", dir.display())))?;
    let mut frames: Vec<(u64, String, PathBuf)> = Vec::new();
    for entry in entries {
        let entry =
            entry.map_err(|e| Error::Invalid(format!("cannot read '{}': {e}", dir.display())))?;
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().to_string();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        if name.starts_with('.')
            || !matches!(
                ext.as_deref(),
                Some("png" | "jpg" | "jpeg" | "tif" | "tiff")
            )
        {
            continue;
        }
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        let digits: String = stem
            .chars()
            .rev()
            .skip_while(|c| !c.is_ascii_digit())
            .take_while(|c| c.is_ascii_digit())
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        let Ok(number) = digits.parse::<u64>() else {
            continue;
        };
        frames.push((number, name, path));
    }
    frames.sort();
    for pair in frames.windows(2) {
        if pair[0].0 == pair[1].0 {
            return Err(Error::Invalid(format!(
                "'{}': frames '{}' and '{}' have the same number",
                dir.display(),
                pair[0].1,
                pair[1].1
            )));
        }
    }
    if frames.is_empty() {
        return Err(Error::Invalid(format!(
            "'{}': no numbered PNG, JPEG or TIFF frames",
            dir.display()
        )));
    }
    Ok(frames.into_iter().map(|(_, _, p)| p).collect())
}

/// Output frame file name for index `i` in a folder output.
pub fn output_frame_name(i: usize) -> String {
    format!("frame_{i:06}.png")
}

/// The t values of the in-between frames of one pair.
pub fn pair_ts(factor: u32) -> Vec<f32> {
    (1..factor).map(|j| j as f32 / factor as f32).collect()
}

enum Work {
    Frame(usize, Image),
    Done,
}

/// Runs the whole sequence.
pub fn run_sequence(
    input: &Input,
    output: &Output,
    options: &SequenceOptions,
    interpolator: &mut dyn PairInterpolator,
) -> Result<SequenceSummary> {
    let started = Instant::now();
    if options.factor < 1 {
        return Err(Error::Invalid("--factor must be at least 1".into()));
    }
    let factor = options.factor as usize;
    let known_frames = match input {
        Input::Frames(p) => Some(p.len()),
        Input::Video { info, .. } => info.frames,
    };
    if let Output::Video(path) = output {
        if options.range.is_some() {
            return Err(Error::Invalid(
                "--range needs a folder output (slices of a video cannot be joined)".into(),
            ));
        }
        if path.exists() && !options.overwrite {
            return Err(Error::Invalid(format!(
                "'{}' exists; pass --overwrite to replace it",
                path.display()
            )));
        }
    }
    if let Output::Folder(dir) = output {
        if !dir.is_dir() {
            std::fs::create_dir(dir)
                .map_err(|e| Error::Invalid(format!("cannot create '{}': {e}", dir.display())))?;
        }
    }
    let range = options.range.clone().unwrap_or(0..usize::MAX);
    // Frames deeper than 8 bits give 16-bit output frames; decided by the input's first frame so
    // that slices written by separate `--range` runs agree.
    let depth = match input {
        Input::Frames(paths) => match paths.first() {
            Some(first) => {
                crate::io::BitDepth::for_outputs_of(&[crate::io::read_bit_depth(first)?])
            }
            None => crate::io::BitDepth::Eight,
        },
        Input::Video { .. } => crate::io::BitDepth::Eight,
    };

    // Decoder thread → this thread (GPU) → writer thread; queues are small and bounded.
    let (frame_tx, frame_rx) = sync_channel::<Result<(usize, Image)>>(3);
    let (out_tx, out_rx) = sync_channel::<Work>(2 * factor + 2);
    let mut summary = SequenceSummary::default();

    std::thread::scope(|scope| -> Result<()> {
        let decoder = scope.spawn(|| decode_frames(input, &range, frame_tx));
        let fps = match input {
            Input::Video { info, .. } => info.fps,
            Input::Frames(_) => options.fps,
        };
        let writer = scope.spawn(move || write_frames(output, out_rx, fps, factor, depth));
        let result = drive(
            frame_rx,
            &out_tx,
            output,
            options,
            &range,
            factor,
            known_frames,
            interpolator,
            &mut summary,
        );
        let _ = out_tx.send(Work::Done);
        drop(out_tx);
        let written = writer.join().expect("writer thread")?;
        // The decoder may still be blocked on a full queue after an early error; dropping the
        // receiver inside `drive` ends it.
        let decoded = decoder.join().expect("decoder thread");
        result?;
        decoded?;
        summary.frames_written = written;
        Ok(())
    })?;
    summary.seconds = started.elapsed().as_secs_f64();
    Ok(summary)
}

#[allow(clippy::too_many_arguments)]
fn drive(
    frames: Receiver<Result<(usize, Image)>>,
    out: &SyncSender<Work>,
    output: &Output,
    options: &SequenceOptions,
    range: &Range<usize>,
    factor: usize,
    known_frames: Option<usize>,
    interpolator: &mut dyn PairInterpolator,
    summary: &mut SequenceSummary,
) -> Result<()> {
    let ts = pair_ts(factor as u32);
    let progress = make_progress(options, known_frames, range);
    let mut queued = 0usize;
    let mut send = |index: usize, image: Image, summary: &mut SequenceSummary| -> Result<()> {
        queued += 1;
        if queued == 100 {
            summary.rss_at_100 = resident_bytes();
        } else if queued == 1000 {
            summary.rss_at_1000 = resident_bytes();
        }
        out.send(Work::Frame(index, image))
            .map_err(|_| Error::Invalid("the frame writer stopped".into()))
    };
    let mut previous: Option<(usize, Image)> = None;
    let mut count = 0usize;
    for item in frames.iter() {
        let (i, frame) = item?;
        count += 1;
        if let Some((p, prev)) = &previous {
            let pair = *p;
            if pair >= range.start && pair < range.end {
                if prev.width != frame.width || prev.height != frame.height {
                    return Err(Error::Invalid(format!(
                        "frame {} is {}x{} but frame {} is {}x{}",
                        pair + 1,
                        frame.width,
                        frame.height,
                        pair,
                        prev.width,
                        prev.height
                    )));
                }
                let indices: Vec<usize> = (0..factor).map(|j| pair * factor + j).collect();
                if !options.overwrite && folder_has_all(output, &indices) {
                    summary.pairs_skipped_existing += 1;
                } else {
                    send(pair * factor, prev.clone(), summary)?;
                    let result = interpolator.interpolate(prev, &frame, &ts)?;
                    let in_between = if result.cut {
                        summary.cuts.push(pair);
                        fill_cut(prev, &frame, &ts, options.on_cut)
                    } else {
                        result.frames
                    };
                    for (j, image) in in_between.into_iter().enumerate() {
                        send(pair * factor + j + 1, image, summary)?;
                    }
                    summary.pairs_processed += 1;
                }
                if let Some(pb) = &progress {
                    pb.inc(1);
                }
            }
        }
        previous = Some((i, frame));
    }
    // The last input frame closes the sequence; it belongs to the slice holding the last pair.
    // Decoding stops at frame range.end + 1, whose pair (range.end) is the next slice's, so a
    // slice that ends before the input does never writes it.
    if let Some((last, frame)) = previous {
        let closes_this_slice = match last {
            0 => range.start == 0,
            _ => range.contains(&(last - 1)),
        };
        if closes_this_slice {
            let index = last * factor;
            if options.overwrite || !folder_has_all(output, &[index]) {
                send(index, frame, summary)?;
            }
        }
    }
    if let Some(pb) = progress {
        pb.finish_and_clear();
    }
    summary.input_frames = count;
    Ok(())
}

fn fill_cut(a: &Image, b: &Image, ts: &[f32], policy: CutPolicy) -> Vec<Image> {
    ts.iter()
        .map(|&t| match policy {
            CutPolicy::Hold => a.clone(),
            CutPolicy::Blend => crate::eval::cross_fade(a, b, t),
        })
        .collect()
}

fn folder_has_all(output: &Output, indices: &[usize]) -> bool {
    match output {
        Output::Folder(dir) => indices
            .iter()
            .all(|&i| dir.join(output_frame_name(i)).is_file()),
        Output::Video(_) => false,
    }
}

fn make_progress(
    options: &SequenceOptions,
    known_frames: Option<usize>,
    range: &Range<usize>,
) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !options.progress || !std::io::stderr().is_terminal() {
        return None;
    }
    let pairs = known_frames
        .map(|k| k.saturating_sub(1))
        .map(|p| p.min(range.end).saturating_sub(range.start));
    let pb = match pairs {
        Some(n) => indicatif::ProgressBar::new(n as u64),
        None => indicatif::ProgressBar::new_spinner(),
    };
    pb.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} pairs  {per_sec}  ETA {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    Some(pb)
}

/// Decodes the frames that pairs `range` need (frames `range.start ..= range.end`), plus one
/// more where it exists, which tells the driver that the slice's last frame is not the input's.
fn decode_frames(
    input: &Input,
    range: &Range<usize>,
    tx: SyncSender<Result<(usize, Image)>>,
) -> Result<()> {
    let needed = range.end.saturating_add(2);
    match input {
        Input::Frames(paths) => {
            for (i, path) in paths.iter().enumerate().take(needed).skip(range.start) {
                let item = crate::io::read_image(path).map_err(Error::from);
                let failed = item.is_err();
                if tx.send(item.map(|img| (i, img))).is_err() || failed {
                    break;
                }
            }
            Ok(())
        }
        Input::Video { path, info } => video::decode(path, info, range.start, needed, &tx),
    }
}

fn write_frames(
    output: &Output,
    rx: Receiver<Work>,
    fps: (u32, u32),
    factor: usize,
    depth: crate::io::BitDepth,
) -> Result<usize> {
    match output {
        Output::Folder(dir) => {
            let mut written = 0;
            for work in rx.iter() {
                match work {
                    Work::Frame(i, image) => {
                        crate::io::write_png_with_depth(
                            dir.join(output_frame_name(i)),
                            &image,
                            depth,
                        )?;
                        written += 1;
                    }
                    Work::Done => break,
                }
            }
            Ok(written)
        }
        Output::Video(path) => video::encode(path, rx_frames(rx), fps, factor),
    }
}

/// Frames in order until `Done`, for the video encoder.
fn rx_frames(rx: Receiver<Work>) -> impl Iterator<Item = (usize, Image)> {
    rx.into_iter().map_while(|w| match w {
        Work::Frame(i, img) => Some((i, img)),
        Work::Done => None,
    })
}

/// Resident set size of this process, where the OS tells it.
pub fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Parses `START..END`, `START..` or `..END` (pair indices, END exclusive).
pub fn parse_range(s: &str) -> std::result::Result<Range<usize>, String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("'{s}' is not START..END"))?;
    let start = if a.is_empty() {
        0
    } else {
        a.parse::<usize>()
            .map_err(|_| format!("'{a}' is not a pair index"))?
    };
    let end = if b.is_empty() {
        usize::MAX
    } else {
        b.parse::<usize>()
            .map_err(|_| format!("'{b}' is not a pair index"))?
    };
    if end <= start {
        return Err(format!("empty range '{s}'"));
    }
    Ok(start..end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse() {
        assert_eq!(parse_range("2..5").unwrap(), 2..5);
        assert_eq!(parse_range("3..").unwrap(), 3..usize::MAX);
        assert_eq!(parse_range("..4").unwrap(), 0..4);
        assert!(parse_range("5..5").is_err());
        assert!(parse_range("x..2").is_err());
        assert!(parse_range("7").is_err());
    }

    #[test]
    fn ts_exclude_the_ends() {
        assert_eq!(pair_ts(2), vec![0.5]);
        assert_eq!(pair_ts(4), vec![0.25, 0.5, 0.75]);
        assert!(pair_ts(1).is_empty());
    }
}
