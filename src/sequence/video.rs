//! Video in and out through the system ffmpeg, as raw RGBA frames over pipes.

use std::io::{Read, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc::SyncSender;

use crate::error::{Error, Result};
use crate::Image;

/// What ffprobe says about a video's first video stream.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct VideoInfo {
    pub width: u32,
    pub height: u32,
    /// Frame rate as a fraction (numerator, denominator).
    pub fps: (u32, u32),
    /// Frame count, where the container records it.
    pub frames: Option<usize>,
}

const MISSING: &str =
    "ffmpeg/ffprobe not found on PATH: install ffmpeg (Debian: apt-get install ffmpeg) \
                       or pass a folder of frames";

/// Are ffmpeg and ffprobe runnable?
pub fn ffmpeg_available() -> bool {
    ["ffmpeg", "ffprobe"].iter().all(|tool| {
        Command::new(tool)
            .arg("-version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    })
}

pub fn probe_video(path: &Path) -> Result<VideoInfo> {
    let out = Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=width,height,r_frame_rate,nb_frames",
            "-of",
            "default=noprint_wrappers=1",
        ])
        .arg(path)
        .output()
        .map_err(|_| Error::Invalid(MISSING.into()))?;
    if !out.status.success() {
        let msg = String::from_utf8_lossy(&out.stderr);
        let first = msg.lines().next().unwrap_or("not a video");
        return Err(Error::Invalid(format!("'{}': {first}", path.display())));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let field = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("{key}=")))
            .map(str::trim)
    };
    let bad = || Error::Invalid(format!("'{}': no video stream", path.display()));
    let width: u32 = field("width")
        .and_then(|v| v.parse().ok())
        .ok_or_else(bad)?;
    let height: u32 = field("height")
        .and_then(|v| v.parse().ok())
        .ok_or_else(bad)?;
    let fps = field("r_frame_rate")
        .and_then(|v| {
            let (n, d) = v.split_once('/')?;
            Some((n.parse().ok()?, d.parse().ok()?))
        })
        .filter(|&(n, d): &(u32, u32)| n > 0 && d > 0)
        .unwrap_or((25, 1));
    let frames = field("nb_frames").and_then(|v| v.parse().ok());
    if width == 0 || height == 0 {
        return Err(bad());
    }
    Ok(VideoInfo {
        width,
        height,
        fps,
        frames,
    })
}

/// Streams frames `first .. first + needed` of the video as RGBA images.
pub fn decode(
    path: &Path,
    info: &VideoInfo,
    first: usize,
    needed: usize,
    tx: &SyncSender<Result<(usize, Image)>>,
) -> Result<()> {
    let mut child = Command::new("ffmpeg")
        .args(["-v", "error", "-nostdin", "-i"])
        .arg(path)
        // Passthrough timing: the default constant-rate mode duplicates frames to fill a stream
        // whose timestamps do not start at zero, which would break frame-count parity.
        .args(["-vsync", "0", "-f", "rawvideo", "-pix_fmt", "rgba", "-"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|_| Error::Invalid(MISSING.into()))?;
    let mut stdout = child.stdout.take().expect("piped stdout");
    let frame_bytes = info.width as usize * info.height as usize * 4;
    let mut buf = vec![0u8; frame_bytes];
    let mut index = 0usize;
    let mut receiver_gone = false;
    while index < needed {
        match read_full(&mut stdout, &mut buf) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                let _ = child.kill();
                return Err(Error::Invalid(format!("'{}': {e}", path.display())));
            }
        }
        if index >= first {
            let image = Image {
                width: info.width,
                height: info.height,
                pixels: buf
                    .chunks_exact(4)
                    .map(|p| [p[0], p[1], p[2], p[3]].map(|v| v as f32 / 255.0))
                    .collect(),
            };
            if tx.send(Ok((index, image))).is_err() {
                receiver_gone = true;
                break;
            }
        }
        index += 1;
    }
    drop(stdout);
    if index >= needed || receiver_gone {
        let _ = child.kill();
        let _ = child.wait();
        return Ok(());
    }
    let output = child
        .wait_with_output()
        .map_err(|e| Error::Invalid(format!("'{}': ffmpeg: {e}", path.display())))?;
    if !output.status.success() {
        let msg = String::from_utf8_lossy(&output.stderr);
        let first = msg.lines().next().unwrap_or("decoding failed");
        return Err(Error::Invalid(format!(
            "'{}': ffmpeg: {first}",
            path.display()
        )));
    }
    Ok(())
}

/// Fills `buf` completely; `Ok(false)` at a clean end of stream.
fn read_full(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<bool> {
    let mut filled = 0;
    while filled < buf.len() {
        let n = r.read(&mut buf[filled..])?;
        if n == 0 {
            if filled == 0 {
                return Ok(false);
            }
            return Err(std::io::Error::new(
                std::io::ErrorKind::UnexpectedEof,
                "truncated frame",
            ));
        }
        filled += n;
    }
    Ok(true)
}

/// Encodes frames (arriving in index order) to `path` with ffmpeg at `fps` × `factor`.
/// The file is written under a temporary name and renamed only when ffmpeg succeeds.
pub fn encode(
    path: &Path,
    frames: impl Iterator<Item = (usize, Image)>,
    fps: (u32, u32),
    factor: usize,
) -> Result<usize> {
    let mut frames = frames.peekable();
    let Some((_, first)) = frames.peek() else {
        return Ok(0);
    };
    let (width, height) = (first.width, first.height);
    let rate = format!("{}/{}", fps.0 as u64 * factor as u64, fps.1);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out.mp4".into());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}.{}", std::process::id(), ext(path)));
    let mut child = Command::new("ffmpeg")
        .args([
            "-v", "error", "-nostdin", "-y", "-f", "rawvideo", "-pix_fmt", "rgba",
        ])
        .args(["-s", &format!("{width}x{height}"), "-r", &rate])
        .args(["-i", "-", "-pix_fmt", "yuv420p"])
        .arg(&tmp)
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|_| Error::Invalid(MISSING.into()))?;
    let mut stdin = child.stdin.take().expect("piped stdin");
    let mut written = 0;
    let mut bytes = Vec::with_capacity(width as usize * height as usize * 4);
    let mut failure = None;
    for (_, image) in frames {
        bytes.clear();
        bytes.extend(
            image
                .pixels
                .iter()
                .flat_map(|p| p.map(crate::io::quantise8)),
        );
        if let Err(e) = stdin.write_all(&bytes) {
            failure = Some(e.to_string());
            break;
        }
        written += 1;
    }
    drop(stdin);
    let output = child
        .wait_with_output()
        .map_err(|e| Error::Invalid(format!("'{}': ffmpeg: {e}", path.display())))?;
    if failure.is_some() || !output.status.success() {
        let _ = std::fs::remove_file(&tmp);
        let msg = String::from_utf8_lossy(&output.stderr);
        let first = msg
            .lines()
            .next()
            .map(str::to_string)
            .or(failure)
            .unwrap_or_else(|| "encoding failed".into());
        return Err(Error::Invalid(format!(
            "'{}': ffmpeg: {first}",
            path.display()
        )));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::Invalid(format!("cannot write '{}': {e}", path.display()))
    })?;
    Ok(written)
}

fn ext(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_string())
        .unwrap_or_else(|| "mp4".into())
}
