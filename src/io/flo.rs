//! Middlebury `.flo` optical-flow files (Baker et al., "A Database and Evaluation Methodology for
//! Optical Flow"): the float 202021.25 (bytes `PIEH`), width and height as 32-bit integers, then
//! `width * height` pairs `(u, v)` of 32-bit floats, row-major, all little-endian. Vectors are
//! displacements of pixel centres in pixels, as in [`FlowField`].

use std::path::Path;

use super::{write_bytes_atomic, IoError};
use crate::types::{FlowField, Mask};

/// The magic number opening every `.flo` file; as little-endian bytes it spells `PIEH`, which
/// also catches files written with the wrong byte order.
pub const FLO_MAGIC: f32 = 202021.25;

/// The largest width or height accepted. A header beyond this is garbage rather than a real flow
/// field, and rejecting it early avoids attempting a multi-gigabyte allocation.
pub const FLO_MAX_SIDE: u32 = (1 << 15) - 1;

/// Middlebury's convention: a component with magnitude above this marks "unknown flow" (the
/// ground-truth files store 1e10 where no truth exists).
pub const FLO_UNKNOWN_THRESHOLD: f32 = 1e9;

const HEADER_LEN: u64 = 12;

/// How a `.flo` byte stream is malformed. [`IoError::Flo`] adds the file name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FloError {
    #[error("bad magic (not a Middlebury .flo file)")]
    BadMagic,
    #[error("implausible size {width}x{height} (each side must be 1 to {FLO_MAX_SIDE})")]
    BadSize { width: i64, height: i64 },
    #[error("truncated: expected {expected} bytes, found {found}")]
    Truncated { expected: u64, found: u64 },
    #[error("trailing data: expected {expected} bytes, found {found}")]
    TrailingData { expected: u64, found: u64 },
    #[error("non-finite flow value at pixel ({x}, {y})")]
    NonFinite { x: u32, y: u32 },
    /// Only from the strict readers; [`read_flo_with_unknown`] turns these into a mask.
    #[error("unknown-flow marker (|value| > 1e9) at pixel ({x}, {y})")]
    Unknown { x: u32, y: u32 },
    /// Raised when writing a [`FlowField`] whose vector count does not match its size.
    #[error("{width}x{height} flow field with {len} vectors")]
    Inconsistent { width: u32, height: u32, len: usize },
}

/// Parses `.flo` bytes strictly: every value must be finite and known (see
/// [`FLO_UNKNOWN_THRESHOLD`]); use [`flo_from_bytes_with_unknown`] for ground truth with holes.
pub fn flo_from_bytes(bytes: &[u8]) -> Result<FlowField, FloError> {
    let (flow, unknown) = flo_from_bytes_with_unknown(bytes)?;
    if let Some(i) = unknown.values.iter().position(|&u| u) {
        let w = flow.width as usize;
        return Err(FloError::Unknown {
            x: (i % w) as u32,
            y: (i / w) as u32,
        });
    }
    Ok(flow)
}

/// Parses `.flo` bytes, accepting Middlebury's unknown-flow markers: such pixels get the vector
/// `[0, 0]` and `true` in the returned mask (the same convention as occlusion masks, so it can be
/// passed to [`crate::eval::flow_errors`] as the exclusion mask). NaN and infinity are still
/// errors: they are not part of the format and mean the writer was broken.
pub fn flo_from_bytes_with_unknown(bytes: &[u8]) -> Result<(FlowField, Mask), FloError> {
    let found = bytes.len() as u64;
    if bytes.len() >= 4 && bytes[..4] != FLO_MAGIC.to_le_bytes() {
        return Err(FloError::BadMagic);
    }
    if found < HEADER_LEN {
        return Err(FloError::Truncated {
            expected: HEADER_LEN,
            found,
        });
    }
    let int = |at: usize| i32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as i64;
    let (width, height) = (int(4), int(8));
    let max = FLO_MAX_SIDE as i64;
    if !(1..=max).contains(&width) || !(1..=max).contains(&height) {
        return Err(FloError::BadSize { width, height });
    }
    let (width, height) = (width as u32, height as u32);
    let expected = HEADER_LEN + 8 * width as u64 * height as u64;
    if found < expected {
        return Err(FloError::Truncated { expected, found });
    }
    if found > expected {
        return Err(FloError::TrailingData { expected, found });
    }

    let n = width as usize * height as usize;
    let mut vectors = Vec::with_capacity(n);
    let mut unknown = Vec::with_capacity(n);
    for (i, pair) in bytes[HEADER_LEN as usize..].chunks_exact(8).enumerate() {
        let u = f32::from_le_bytes(pair[..4].try_into().unwrap());
        let v = f32::from_le_bytes(pair[4..].try_into().unwrap());
        if !u.is_finite() || !v.is_finite() {
            return Err(FloError::NonFinite {
                x: (i % width as usize) as u32,
                y: (i / width as usize) as u32,
            });
        }
        let is_unknown = u.abs() > FLO_UNKNOWN_THRESHOLD || v.abs() > FLO_UNKNOWN_THRESHOLD;
        vectors.push(if is_unknown { [0.0, 0.0] } else { [u, v] });
        unknown.push(is_unknown);
    }
    Ok((
        FlowField {
            width,
            height,
            vectors,
        },
        Mask {
            width,
            height,
            values: unknown,
        },
    ))
}

/// Serialises a flow field as `.flo` bytes. Rejects fields whose vector count does not match
/// their size, sizes beyond [`FLO_MAX_SIDE`], and non-finite values (which [`flo_from_bytes`]
/// would refuse to read back).
pub fn flo_to_bytes(flow: &FlowField) -> Result<Vec<u8>, FloError> {
    let (width, height) = (flow.width, flow.height);
    if flow.vectors.len() != width as usize * height as usize {
        return Err(FloError::Inconsistent {
            width,
            height,
            len: flow.vectors.len(),
        });
    }
    if !(1..=FLO_MAX_SIDE).contains(&width) || !(1..=FLO_MAX_SIDE).contains(&height) {
        return Err(FloError::BadSize {
            width: width as i64,
            height: height as i64,
        });
    }
    let mut out = Vec::with_capacity(HEADER_LEN as usize + 8 * flow.vectors.len());
    out.extend_from_slice(&FLO_MAGIC.to_le_bytes());
    out.extend_from_slice(&(width as i32).to_le_bytes());
    out.extend_from_slice(&(height as i32).to_le_bytes());
    for (i, [u, v]) in flow.vectors.iter().enumerate() {
        if !u.is_finite() || !v.is_finite() {
            return Err(FloError::NonFinite {
                x: (i % width as usize) as u32,
                y: (i / width as usize) as u32,
            });
        }
        out.extend_from_slice(&u.to_le_bytes());
        out.extend_from_slice(&v.to_le_bytes());
    }
    Ok(out)
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    std::fs::read(path).map_err(|cause| IoError::Read {
        path: path.to_path_buf(),
        cause,
    })
}

fn flo_err(path: &Path) -> impl FnOnce(FloError) -> IoError + '_ {
    move |error| IoError::Flo {
        path: path.to_path_buf(),
        error,
    }
}

/// Reads a `.flo` file strictly (see [`flo_from_bytes`]): unknown-flow markers are an error.
pub fn read_flo(path: impl AsRef<Path>) -> Result<FlowField, IoError> {
    let path = path.as_ref();
    flo_from_bytes(&read_bytes(path)?).map_err(flo_err(path))
}

/// Reads a `.flo` file that may contain unknown-flow markers, returning them as a mask (see
/// [`flo_from_bytes_with_unknown`]).
pub fn read_flo_with_unknown(path: impl AsRef<Path>) -> Result<(FlowField, Mask), IoError> {
    let path = path.as_ref();
    flo_from_bytes_with_unknown(&read_bytes(path)?).map_err(flo_err(path))
}

/// Writes a `.flo` file atomically (see [`flo_to_bytes`] for what is rejected).
pub fn write_flo(path: impl AsRef<Path>, flow: &FlowField) -> Result<(), IoError> {
    let path = path.as_ref();
    let bytes = flo_to_bytes(flow).map_err(flo_err(path))?;
    write_bytes_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::atomic::tests::TempDir;

    fn sample(w: u32, h: u32) -> FlowField {
        FlowField {
            width: w,
            height: h,
            vectors: (0..w * h)
                .map(|i| [i as f32 * 0.25 - 3.0, -(i as f32) / 7.0])
                .collect(),
        }
    }

    #[test]
    fn magic_is_pieh() {
        assert_eq!(&FLO_MAGIC.to_le_bytes(), b"PIEH");
    }

    #[test]
    fn bytes_roundtrip() {
        let flow = sample(5, 3);
        let bytes = flo_to_bytes(&flow).unwrap();
        assert_eq!(bytes.len(), 12 + 8 * 15);
        assert_eq!(&bytes[..4], b"PIEH");
        assert_eq!(&bytes[4..12], &[5, 0, 0, 0, 3, 0, 0, 0]);
        assert_eq!(flo_from_bytes(&bytes).unwrap(), flow);
    }

    #[test]
    fn file_roundtrip_and_errors_name_the_file() {
        let dir = TempDir::new("flo");
        let p = dir.join("x.flo");
        let flow = sample(4, 4);
        write_flo(&p, &flow).unwrap();
        assert_eq!(read_flo(&p).unwrap(), flow);

        let mut bytes = std::fs::read(&p).unwrap();
        bytes.truncate(100);
        std::fs::write(&p, &bytes).unwrap();
        let e = read_flo(&p).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "'{}': truncated: expected 140 bytes, found 100",
                p.display()
            )
        );

        let e = read_flo(dir.join("missing.flo")).unwrap_err();
        assert!(e.to_string().starts_with("cannot read '"), "{e}");
    }

    #[test]
    fn rejects_bad_magic() {
        let mut bytes = flo_to_bytes(&sample(2, 2)).unwrap();
        bytes[0] = b'X';
        assert_eq!(flo_from_bytes(&bytes), Err(FloError::BadMagic));
        // Big-endian writers produce the magic reversed.
        let mut be = bytes.clone();
        be[..4].copy_from_slice(&FLO_MAGIC.to_be_bytes());
        assert_eq!(flo_from_bytes(&be), Err(FloError::BadMagic));
        assert_eq!(flo_from_bytes(b"\x89PNG\r\n"), Err(FloError::BadMagic));
    }

    #[test]
    fn rejects_short_headers_and_bad_sizes() {
        assert_eq!(
            flo_from_bytes(b""),
            Err(FloError::Truncated {
                expected: 12,
                found: 0
            })
        );
        assert_eq!(
            flo_from_bytes(b"PIEH\x01\x00"),
            Err(FloError::Truncated {
                expected: 12,
                found: 6
            })
        );
        let header = |w: i32, h: i32| {
            let mut b = b"PIEH".to_vec();
            b.extend_from_slice(&w.to_le_bytes());
            b.extend_from_slice(&h.to_le_bytes());
            b
        };
        for (w, h) in [(0, 5), (5, 0), (-1, 5), (1 << 15, 1), (1, i32::MAX)] {
            assert_eq!(
                flo_from_bytes(&header(w, h)),
                Err(FloError::BadSize {
                    width: w as i64,
                    height: h as i64
                })
            );
        }
        // A 640x480 header with almost no data: reported with the expected length.
        let mut b = header(640, 480);
        b.resize(1000, 0);
        assert_eq!(
            flo_from_bytes(&b),
            Err(FloError::Truncated {
                expected: 2_457_612,
                found: 1000
            })
        );
        let mut b = flo_to_bytes(&sample(2, 2)).unwrap();
        b.push(0);
        assert_eq!(
            flo_from_bytes(&b),
            Err(FloError::TrailingData {
                expected: 44,
                found: 45
            })
        );
    }

    #[test]
    fn rejects_non_finite_naming_the_pixel() {
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let flow = sample(5, 6);
            let mut bytes = flo_to_bytes(&flow).unwrap();
            // Pixel (3, 4) is index 23; its v component follows u.
            let at = 12 + 8 * 23 + 4;
            bytes[at..at + 4].copy_from_slice(&bad.to_le_bytes());
            assert_eq!(
                flo_from_bytes(&bytes),
                Err(FloError::NonFinite { x: 3, y: 4 })
            );
            assert_eq!(
                flo_from_bytes_with_unknown(&bytes).unwrap_err().to_string(),
                "non-finite flow value at pixel (3, 4)"
            );
        }
    }

    #[test]
    fn unknown_flow_is_an_error_or_a_mask() {
        let mut flow = sample(3, 2);
        flow.vectors[4] = [1e10, 1e10];
        let bytes = flo_to_bytes(&flow).unwrap();
        assert_eq!(
            flo_from_bytes(&bytes),
            Err(FloError::Unknown { x: 1, y: 1 })
        );
        let (read, unknown) = flo_from_bytes_with_unknown(&bytes).unwrap();
        assert_eq!(read.vectors[4], [0.0, 0.0]);
        assert_eq!(read.vectors[3], flow.vectors[3]);
        assert_eq!(
            unknown.values,
            vec![false, false, false, false, true, false]
        );
    }

    #[test]
    fn writer_rejects_what_the_reader_would() {
        let dir = TempDir::new("flo-write");
        let mut flow = sample(2, 2);
        flow.vectors[1][0] = f32::NAN;
        let p = dir.join("bad.flo");
        let e = write_flo(&p, &flow).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("'{}': non-finite flow value at pixel (1, 0)", p.display())
        );
        let mut flow = sample(2, 2);
        flow.vectors.pop();
        assert!(matches!(
            flo_to_bytes(&flow),
            Err(FloError::Inconsistent { len: 3, .. })
        ));
        assert!(matches!(
            flo_to_bytes(&FlowField::zeros(0, 0)),
            Err(FloError::BadSize { .. })
        ));
        assert!(dir.entries().is_empty());
    }
}
