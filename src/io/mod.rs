//! Reading and writing the files the pipeline consumes and produces: images (PNG, JPEG or TIFF
//! in and out), occlusion masks, Middlebury `.flo` flow fields, the flow colour visualisation, and the
//! small argument parsers the CLI shares.
//!
//! Every error is an [`IoError`] whose `Display` is a single line naming the file and the problem,
//! so the CLI can print it as is. Every writer goes through [`write_atomic`]: an output file is
//! either written whole or left untouched, never half-written.

mod atomic;
mod flo;
mod flow_colour;
mod image_file;
mod parse;

use std::path::{Path, PathBuf};

pub use atomic::{check_output_folder, write_atomic, write_bytes_atomic};
pub use flo::{
    flo_from_bytes, flo_from_bytes_with_unknown, flo_to_bytes, read_flo, read_flo_with_unknown,
    write_flo, FloError, FLO_MAGIC, FLO_MAX_SIDE, FLO_UNKNOWN_THRESHOLD,
};
pub use flow_colour::{flow_colour_wheel, flow_to_colour};
pub use image_file::{
    quantise16, quantise8, read_bit_depth, read_image, read_image_with_info, read_mask_png,
    write_image, write_mask, write_mask_png, write_png, write_png16, write_png_with_depth,
    BitDepth, ImageInfo, OutputFormat,
};
pub use parse::{parse_point, parse_size};

/// Why reading or writing a file failed. `Display` is one line that names the file.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The file could not be opened or read (missing, unreadable, a directory, ...).
    #[error("cannot read '{}': {}", path.display(), os_message(cause))]
    Read {
        path: PathBuf,
        cause: std::io::Error,
    },
    /// The output could not be created, written or renamed into place.
    #[error("cannot write '{}': {}", path.display(), os_message(cause))]
    Write {
        path: PathBuf,
        cause: std::io::Error,
    },
    /// The folder an output should go into does not exist. Reported separately because the bare
    /// OS message ("No such file or directory") does not say which part of the path is missing.
    #[error("cannot write '{}': folder '{}' does not exist", path.display(), dir.display())]
    MissingDirectory { path: PathBuf, dir: PathBuf },
    /// The file was read but is not a decodable image (unknown format, corrupt, truncated).
    #[error("'{}': cannot decode image: {message}", path.display())]
    Decode { path: PathBuf, message: String },
    /// The image decoded but cannot be used (zero-sized, or a colour type we do not handle).
    #[error("'{}': {message}", path.display())]
    InvalidImage { path: PathBuf, message: String },
    /// The image could not be encoded (e.g. its pixel count does not match its size).
    #[error("'{}': cannot encode image: {message}", path.display())]
    Encode { path: PathBuf, message: String },
    /// An output's extension names no image format closeup writes.
    #[error("'{}': cannot write '.{ext}' images: use .png, .jpg or .tif", path.display())]
    UnknownFormat { path: PathBuf, ext: String },
    /// The `.flo` file is malformed; `error` says how.
    #[error("'{}': {error}", path.display())]
    Flo { path: PathBuf, error: FloError },
}

impl IoError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            IoError::Read { path, .. }
            | IoError::Write { path, .. }
            | IoError::MissingDirectory { path, .. }
            | IoError::Decode { path, .. }
            | IoError::InvalidImage { path, .. }
            | IoError::Encode { path, .. }
            | IoError::UnknownFormat { path, .. }
            | IoError::Flo { path, .. } => path,
        }
    }
}

/// `std::io::Error` displays as "No such file or directory (os error 2)"; the errno adds nothing
/// for a user, so it is dropped to keep messages short.
fn os_message(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.rfind(" (os error ") {
        Some(i) if s.ends_with(')') => s[..i].to_string(),
        _ => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_error_is_one_line_without_errno() {
        let e = IoError::Read {
            path: PathBuf::from("a.png"),
            cause: std::io::Error::from_raw_os_error(2),
        };
        let s = e.to_string();
        assert!(s.starts_with("cannot read 'a.png': "), "{s}");
        assert!(!s.contains("os error"), "{s}");
        assert!(!s.contains('\n'));
        assert_eq!(e.path(), Path::new("a.png"));
    }

    #[test]
    fn flo_error_names_path() {
        let e = IoError::Flo {
            path: PathBuf::from("x.flo"),
            error: FloError::Truncated {
                expected: 1228812,
                found: 1000,
            },
        };
        assert_eq!(
            e.to_string(),
            "'x.flo': truncated: expected 1228812 bytes, found 1000"
        );
    }
}
