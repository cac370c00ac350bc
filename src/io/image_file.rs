//! PNG/JPEG/TIFF decoding into [`Image`], encoding from it (PNG, JPEG or TIFF by the output's
//! extension), and masks.

use std::io::Cursor;
use std::path::Path;

use image::codecs::jpeg::JpegEncoder;
use image::codecs::png::PngEncoder;
use image::codecs::tiff::TiffEncoder;
use image::{DynamicImage, ExtendedColorType, ImageDecoder, ImageEncoder, ImageReader};

use super::{write_bytes_atomic, IoError};
use crate::types::{Image, Mask};

/// Bits per channel of a PNG to write, or of the file an image was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BitDepth {
    Eight,
    Sixteen,
    /// 32-bit float sources (only reachable through formats the `image` crate decodes to f32).
    /// Written back as 16-bit PNG, the deepest PNG holds.
    Float32,
}

impl BitDepth {
    /// The depth to write outputs made from inputs of these depths with: 16-bit where any of
    /// them is deeper than 8 bits (PNG holds no float), so their precision is kept; else 8-bit.
    pub fn for_outputs_of(inputs: &[BitDepth]) -> BitDepth {
        if inputs.iter().any(|&d| d != BitDepth::Eight) {
            BitDepth::Sixteen
        } else {
            BitDepth::Eight
        }
    }
}

/// What the source file looked like, so that outputs can keep its precision.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImageInfo {
    pub bit_depth: BitDepth,
    /// The file had an alpha channel (values are carried in [`Image::pixels`] either way).
    pub has_alpha: bool,
    /// The file was greyscale (its value was replicated to R, G and B).
    pub grey: bool,
}

/// Reads a PNG, JPEG or TIFF (format detected from the content, not the extension) into RGBA
/// `f32`.
///
/// 8-bit values become `v / 255`, 16-bit `v / 65535`; grey is replicated to RGB; alpha is 1 when
/// the file has none. Zero-sized images are rejected.
pub fn read_image(path: impl AsRef<Path>) -> Result<Image, IoError> {
    read_image_with_info(path).map(|(img, _)| img)
}

/// The bit depth of an image file, from its header alone (nothing is decoded), e.g. to choose
/// the depth of outputs before the image itself is read.
pub fn read_bit_depth(path: impl AsRef<Path>) -> Result<BitDepth, IoError> {
    let path = path.as_ref();
    let decode_err = |message: String| IoError::Decode {
        path: path.to_path_buf(),
        message,
    };
    let colour = ImageReader::open(path)
        .map_err(|cause| IoError::Read {
            path: path.to_path_buf(),
            cause,
        })?
        .with_guessed_format()
        .map_err(|e| decode_err(e.to_string()))?
        .into_decoder()
        .map_err(|e| decode_err(e.to_string()))?
        .color_type();
    Ok(match colour.bytes_per_pixel() / colour.channel_count() {
        1 => BitDepth::Eight,
        2 => BitDepth::Sixteen,
        _ => BitDepth::Float32,
    })
}

/// [`read_image`], also returning the source's bit depth and channels, e.g. so that a 16-bit
/// input can produce a 16-bit output (see [`write_png_with_depth`]).
pub fn read_image_with_info(path: impl AsRef<Path>) -> Result<(Image, ImageInfo), IoError> {
    let path = path.as_ref();
    // Read the bytes ourselves so that "cannot open" and "cannot decode" are distinct errors.
    let bytes = std::fs::read(path).map_err(|cause| IoError::Read {
        path: path.to_path_buf(),
        cause,
    })?;
    let decode_err = |message: String| IoError::Decode {
        path: path.to_path_buf(),
        message,
    };
    let dynamic = ImageReader::new(Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|e| decode_err(e.to_string()))?
        .decode()
        .map_err(|e| decode_err(e.to_string()))?;
    let (width, height) = (dynamic.width(), dynamic.height());
    if width == 0 || height == 0 {
        return Err(IoError::InvalidImage {
            path: path.to_path_buf(),
            message: format!("zero-sized image ({width}x{height})"),
        });
    }
    let (pixels, info) = convert(&dynamic).ok_or_else(|| IoError::InvalidImage {
        path: path.to_path_buf(),
        message: format!("unsupported colour type {:?}", dynamic.color()),
    })?;
    Ok((
        Image {
            width,
            height,
            pixels,
        },
        info,
    ))
}

/// Converts every layout the PNG and JPEG decoders produce. The `image` crate has its own
/// `to_rgba32f`, but its exact rounding is not part of its contract; doing it here pins the
/// conversion to exactly `v / 255` and `v / 65535`.
fn convert(dynamic: &DynamicImage) -> Option<(Vec<[f32; 4]>, ImageInfo)> {
    const S8: f32 = 255.0;
    const S16: f32 = 65535.0;
    let info = |bit_depth, has_alpha, grey| ImageInfo {
        bit_depth,
        has_alpha,
        grey,
    };
    Some(match dynamic {
        DynamicImage::ImageLuma8(b) => (
            b.pixels()
                .map(|p| {
                    let g = p.0[0] as f32 / S8;
                    [g, g, g, 1.0]
                })
                .collect(),
            info(BitDepth::Eight, false, true),
        ),
        DynamicImage::ImageLumaA8(b) => (
            b.pixels()
                .map(|p| {
                    let g = p.0[0] as f32 / S8;
                    [g, g, g, p.0[1] as f32 / S8]
                })
                .collect(),
            info(BitDepth::Eight, true, true),
        ),
        DynamicImage::ImageRgb8(b) => (
            b.pixels()
                .map(|p| {
                    [
                        p.0[0] as f32 / S8,
                        p.0[1] as f32 / S8,
                        p.0[2] as f32 / S8,
                        1.0,
                    ]
                })
                .collect(),
            info(BitDepth::Eight, false, false),
        ),
        DynamicImage::ImageRgba8(b) => (
            b.pixels().map(|p| p.0.map(|v| v as f32 / S8)).collect(),
            info(BitDepth::Eight, true, false),
        ),
        DynamicImage::ImageLuma16(b) => (
            b.pixels()
                .map(|p| {
                    let g = p.0[0] as f32 / S16;
                    [g, g, g, 1.0]
                })
                .collect(),
            info(BitDepth::Sixteen, false, true),
        ),
        DynamicImage::ImageLumaA16(b) => (
            b.pixels()
                .map(|p| {
                    let g = p.0[0] as f32 / S16;
                    [g, g, g, p.0[1] as f32 / S16]
                })
                .collect(),
            info(BitDepth::Sixteen, true, true),
        ),
        DynamicImage::ImageRgb16(b) => (
            b.pixels()
                .map(|p| {
                    [
                        p.0[0] as f32 / S16,
                        p.0[1] as f32 / S16,
                        p.0[2] as f32 / S16,
                        1.0,
                    ]
                })
                .collect(),
            info(BitDepth::Sixteen, false, false),
        ),
        DynamicImage::ImageRgba16(b) => (
            b.pixels().map(|p| p.0.map(|v| v as f32 / S16)).collect(),
            info(BitDepth::Sixteen, true, false),
        ),
        // Float sources may hold HDR or NaN values; the pipeline's contract is [0, 1].
        DynamicImage::ImageRgb32F(b) => (
            b.pixels()
                .map(|p| {
                    let c = p.0.map(clamp_unit);
                    [c[0], c[1], c[2], 1.0]
                })
                .collect(),
            info(BitDepth::Float32, false, false),
        ),
        DynamicImage::ImageRgba32F(b) => (
            b.pixels().map(|p| p.0.map(clamp_unit)).collect(),
            info(BitDepth::Float32, true, false),
        ),
        _ => return None,
    })
}

/// Clamps to [0, 1], mapping NaN to 0 (`f32::clamp` would keep NaN).
fn clamp_unit(v: f32) -> f32 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 1.0)
    }
}

/// Quantises to 8 bits as `round(v * 255)` after clamping to [0, 1]; NaN becomes 0. This is the
/// one rule every 8-bit output and every metric uses.
pub fn quantise8(v: f32) -> u8 {
    (clamp_unit(v) * 255.0).round() as u8
}

/// Quantises to 16 bits as `round(v * 65535)` after clamping to [0, 1]; NaN becomes 0.
pub fn quantise16(v: f32) -> u16 {
    (clamp_unit(v) * 65535.0).round() as u16
}

fn check_len(path: &Path, width: u32, height: u32, len: usize) -> Result<(), IoError> {
    let expected = width as usize * height as usize;
    if width == 0 || height == 0 || len != expected {
        return Err(IoError::Encode {
            path: path.to_path_buf(),
            message: format!("{width}x{height} image with {len} pixels"),
        });
    }
    Ok(())
}

/// The file format of an image output, chosen by the path's extension (case-insensitive).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OutputFormat {
    /// `.png`, and paths without an extension: 8 or 16 bits, RGB or RGBA.
    Png,
    /// `.jpg` or `.jpeg`: 8-bit RGB at quality 95 (lossy; JPEG holds neither alpha nor 16 bits).
    Jpeg,
    /// `.tif` or `.tiff`: 8 or 16 bits, RGB or RGBA, uncompressed.
    Tiff,
}

impl OutputFormat {
    /// The format `path` asks for; an extension that names none of them is an error, so that
    /// `-o out.bmp` does not silently write a PNG under that name.
    pub fn of_path(path: impl AsRef<Path>) -> Result<Self, IoError> {
        let path = path.as_ref();
        let Some(ext) = path.extension() else {
            return Ok(OutputFormat::Png);
        };
        match ext.to_string_lossy().to_ascii_lowercase().as_str() {
            "png" => Ok(OutputFormat::Png),
            "jpg" | "jpeg" => Ok(OutputFormat::Jpeg),
            "tif" | "tiff" => Ok(OutputFormat::Tiff),
            other => Err(IoError::UnknownFormat {
                path: path.to_path_buf(),
                ext: other.to_string(),
            }),
        }
    }
}

fn encode(
    path: &Path,
    format: OutputFormat,
    data: &[u8],
    width: u32,
    height: u32,
    colour: ExtendedColorType,
) -> Result<Vec<u8>, IoError> {
    let mut out = Vec::new();
    let result = match format {
        OutputFormat::Png => PngEncoder::new(&mut out).write_image(data, width, height, colour),
        OutputFormat::Jpeg => {
            JpegEncoder::new_with_quality(&mut out, 95).write_image(data, width, height, colour)
        }
        OutputFormat::Tiff => {
            TiffEncoder::new(Cursor::new(&mut out)).write_image(data, width, height, colour)
        }
    };
    result.map_err(|e| IoError::Encode {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(out)
}

/// Writes an 8-bit PNG, atomically. Channels are quantised as `round(clamp(v, 0, 1) * 255)`.
///
/// The file is RGB when every alpha quantises to 255 (the alpha channel would carry nothing, and
/// dropping it makes the file smaller), RGBA otherwise.
pub fn write_png(path: impl AsRef<Path>, image: &Image) -> Result<(), IoError> {
    write_png_with_depth(path, image, BitDepth::Eight)
}

/// Writes a 16-bit PNG, atomically, quantising as `round(clamp(v, 0, 1) * 65535)`; RGB or RGBA
/// as for [`write_png`].
pub fn write_png16(path: impl AsRef<Path>, image: &Image) -> Result<(), IoError> {
    write_png_with_depth(path, image, BitDepth::Sixteen)
}

/// Writes a PNG with the given bit depth ([`BitDepth::Float32`] is written as 16-bit), e.g. the
/// depth reported by [`read_image_with_info`] for the input.
pub fn write_png_with_depth(
    path: impl AsRef<Path>,
    image: &Image,
    depth: BitDepth,
) -> Result<(), IoError> {
    write_image_as(path.as_ref(), image, depth, OutputFormat::Png)
}

/// Writes `image` in the format its extension names ([`OutputFormat::of_path`]), atomically:
/// PNG and TIFF at `depth` ([`BitDepth::Float32`] as 16-bit), RGB when every alpha is opaque
/// and RGBA otherwise; JPEG 8-bit RGB, an error for an image with transparency.
pub fn write_image(path: impl AsRef<Path>, image: &Image, depth: BitDepth) -> Result<(), IoError> {
    let path = path.as_ref();
    write_image_as(path, image, depth, OutputFormat::of_path(path)?)
}

fn write_image_as(
    path: &Path,
    image: &Image,
    depth: BitDepth,
    format: OutputFormat,
) -> Result<(), IoError> {
    check_len(path, image.width, image.height, image.pixels.len())?;
    let depth = if format == OutputFormat::Jpeg {
        BitDepth::Eight
    } else {
        depth
    };
    let bytes = match depth {
        BitDepth::Eight => {
            let opaque = image.pixels.iter().all(|p| quantise8(p[3]) == u8::MAX);
            if !opaque && format == OutputFormat::Jpeg {
                return Err(IoError::Encode {
                    path: path.to_path_buf(),
                    message: "JPEG has no alpha channel and this image has transparent pixels; \
                              write .png or .tif"
                        .into(),
                });
            }
            let channels = if opaque { 3 } else { 4 };
            let data: Vec<u8> = image
                .pixels
                .iter()
                .flat_map(|p| p[..channels].iter().map(|&v| quantise8(v)))
                .collect();
            let colour = if opaque {
                ExtendedColorType::Rgb8
            } else {
                ExtendedColorType::Rgba8
            };
            encode(path, format, &data, image.width, image.height, colour)?
        }
        BitDepth::Sixteen | BitDepth::Float32 => {
            let opaque = image.pixels.iter().all(|p| quantise16(p[3]) == u16::MAX);
            let channels = if opaque { 3 } else { 4 };
            // The PNG and TIFF encoders take 16-bit samples in native byte order.
            let data: Vec<u8> = image
                .pixels
                .iter()
                .flat_map(|p| p[..channels].iter().map(|&v| quantise16(v)))
                .flat_map(u16::to_ne_bytes)
                .collect();
            let colour = if opaque {
                ExtendedColorType::Rgb16
            } else {
                ExtendedColorType::Rgba16
            };
            encode(path, format, &data, image.width, image.height, colour)?
        }
    };
    write_bytes_atomic(path, &bytes)
}

/// Writes a mask as an 8-bit greyscale PNG, atomically: `true` is 255 (white), `false` is 0.
pub fn write_mask_png(path: impl AsRef<Path>, mask: &Mask) -> Result<(), IoError> {
    write_mask_as(path.as_ref(), mask, OutputFormat::Png)
}

/// [`write_mask_png`] in the format the extension names ([`OutputFormat::of_path`]).
pub fn write_mask(path: impl AsRef<Path>, mask: &Mask) -> Result<(), IoError> {
    let path = path.as_ref();
    write_mask_as(path, mask, OutputFormat::of_path(path)?)
}

fn write_mask_as(path: &Path, mask: &Mask, format: OutputFormat) -> Result<(), IoError> {
    check_len(path, mask.width, mask.height, mask.values.len())?;
    let data: Vec<u8> = mask
        .values
        .iter()
        .map(|&b| if b { 255 } else { 0 })
        .collect();
    let bytes = encode(
        path,
        format,
        &data,
        mask.width,
        mask.height,
        ExtendedColorType::L8,
    )?;
    write_bytes_atomic(path, &bytes)
}

/// Reads a mask from any image [`read_image`] accepts: a pixel is `true` when its Rec. 601 luma
/// is at least 0.5, so 0/255 masks round-trip exactly and anti-aliased or colour masks are read
/// sensibly. Alpha is ignored.
pub fn read_mask_png(path: impl AsRef<Path>) -> Result<Mask, IoError> {
    let image = read_image(path)?;
    Ok(Mask {
        width: image.width,
        height: image.height,
        values: image.luma().into_iter().map(|l| l >= 0.5).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::atomic::tests::TempDir;
    use image::{ImageBuffer, Luma, LumaA, Rgb, Rgba};

    fn gradient(w: u32, h: u32, alpha: bool) -> Image {
        let mut img = Image::filled(w, h, [0.0; 4]);
        for y in 0..h {
            for x in 0..w {
                let a = if alpha {
                    (x + y) as f32 / (w + h) as f32
                } else {
                    1.0
                };
                img.set(x, y, [x as f32 / w as f32, y as f32 / h as f32, 0.25, a]);
            }
        }
        img
    }

    #[test]
    fn png8_roundtrip_is_quantised_exactly() {
        let dir = TempDir::new("png8");
        let img = gradient(13, 7, true);
        let p = dir.join("a.png");
        write_png(&p, &img).unwrap();
        let (back, info) = read_image_with_info(&p).unwrap();
        assert_eq!(
            info,
            ImageInfo {
                bit_depth: BitDepth::Eight,
                has_alpha: true,
                grey: false
            }
        );
        for (a, b) in img.pixels.iter().zip(&back.pixels) {
            for c in 0..4 {
                assert_eq!(quantise8(a[c]) as f32 / 255.0, b[c]);
            }
        }
    }

    #[test]
    fn opaque_image_is_written_as_rgb() {
        let dir = TempDir::new("rgb");
        let p = dir.join("a.png");
        write_png(&p, &gradient(8, 8, false)).unwrap();
        let dynamic = image::open(&p).unwrap();
        assert_eq!(dynamic.color(), image::ColorType::Rgb8);
        let (_, info) = read_image_with_info(&p).unwrap();
        assert!(!info.has_alpha);
    }

    #[test]
    fn png16_roundtrip() {
        let dir = TempDir::new("png16");
        let img = gradient(9, 5, true);
        let p = dir.join("a.png");
        write_png16(&p, &img).unwrap();
        let dynamic = image::open(&p).unwrap();
        assert_eq!(dynamic.color(), image::ColorType::Rgba16);
        let (back, info) = read_image_with_info(&p).unwrap();
        assert_eq!(info.bit_depth, BitDepth::Sixteen);
        for (a, b) in img.pixels.iter().zip(&back.pixels) {
            for c in 0..4 {
                assert_eq!(quantise16(a[c]) as f32 / 65535.0, b[c]);
            }
        }
    }

    #[test]
    fn reads_grey_grey_alpha_and_16_bit_layouts() {
        let dir = TempDir::new("layouts");
        let p = dir.join("g.png");
        ImageBuffer::from_fn(3, 2, |x, y| Luma([(x * 100 + y) as u8]))
            .save(&p)
            .unwrap();
        let (img, info) = read_image_with_info(&p).unwrap();
        assert!(info.grey && !info.has_alpha);
        assert_eq!(
            img.get(2, 1),
            [201.0 / 255.0, 201.0 / 255.0, 201.0 / 255.0, 1.0]
        );

        let p = dir.join("ga.png");
        ImageBuffer::from_fn(3, 2, |x, _| LumaA([10u8, (x * 50) as u8]))
            .save(&p)
            .unwrap();
        let (img, info) = read_image_with_info(&p).unwrap();
        assert!(info.grey && info.has_alpha);
        assert_eq!(img.get(1, 0)[3], 50.0 / 255.0);

        let p = dir.join("g16.png");
        ImageBuffer::from_fn(2, 2, |x, y| Luma([(x * 40000 + y * 7) as u16]))
            .save(&p)
            .unwrap();
        let (img, info) = read_image_with_info(&p).unwrap();
        assert_eq!(info.bit_depth, BitDepth::Sixteen);
        assert_eq!(img.get(1, 1)[1], 40007.0 / 65535.0);

        let p = dir.join("rgb16.png");
        ImageBuffer::from_fn(2, 1, |x, _| Rgb([65535u16, x as u16, 1]))
            .save(&p)
            .unwrap();
        assert_eq!(
            read_image(&p).unwrap().get(1, 0),
            [1.0, 1.0 / 65535.0, 1.0 / 65535.0, 1.0]
        );

        let p = dir.join("rgba16.png");
        ImageBuffer::from_fn(1, 1, |_, _| Rgba([0u16, 1, 2, 3]))
            .save(&p)
            .unwrap();
        assert_eq!(
            read_image(&p).unwrap().get(0, 0),
            [0.0, 1.0 / 65535.0, 2.0 / 65535.0, 3.0 / 65535.0]
        );
    }

    #[test]
    fn reads_jpeg() {
        let dir = TempDir::new("jpeg");
        // A .png extension on JPEG data: the content decides the format.
        let p = dir.join("photo.png");
        ImageBuffer::from_fn(16, 16, |_, _| Rgb([200u8, 100, 50]))
            .save_with_format(&p, image::ImageFormat::Jpeg)
            .unwrap();
        let img = read_image(&p).unwrap();
        assert_eq!((img.width, img.height), (16, 16));
        let px = img.get(8, 8);
        assert!((px[0] - 200.0 / 255.0).abs() < 0.03, "{px:?}");
        assert_eq!(px[3], 1.0);
    }

    #[test]
    fn bad_inputs_give_one_line_errors_naming_the_file() {
        let dir = TempDir::new("bad");
        let missing = dir.join("missing.png");
        let e = read_image(&missing).unwrap_err();
        assert!(matches!(e, IoError::Read { .. }));
        let s = e.to_string();
        assert!(
            s.starts_with("cannot read '") && s.contains("missing.png"),
            "{s}"
        );

        let garbage = dir.join("garbage.png");
        std::fs::write(&garbage, b"this is not an image").unwrap();
        let e = read_image(&garbage).unwrap_err();
        assert!(matches!(e, IoError::Decode { .. }), "{e}");

        let truncated = dir.join("truncated.png");
        write_png(&truncated, &gradient(32, 32, false)).unwrap();
        let bytes = std::fs::read(&truncated).unwrap();
        std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
        let e = read_image(&truncated).unwrap_err();
        assert!(matches!(e, IoError::Decode { .. }), "{e}");

        for e in [
            read_image(&missing).unwrap_err(),
            read_image(&garbage).unwrap_err(),
            read_image(&truncated).unwrap_err(),
            read_image(&dir.0).unwrap_err(),
        ] {
            let s = e.to_string();
            assert!(!s.contains('\n'), "{s}");
            assert!(s.contains(&*e.path().to_string_lossy()), "{s}");
        }
    }

    #[test]
    fn writing_a_malformed_image_fails_cleanly() {
        let dir = TempDir::new("malformed");
        let mut img = gradient(4, 4, false);
        img.pixels.pop();
        let e = write_png(dir.join("a.png"), &img).unwrap_err();
        assert!(matches!(e, IoError::Encode { .. }), "{e}");
        let e = write_png(dir.join("b.png"), &Image::filled(0, 3, [0.0; 4])).unwrap_err();
        assert!(matches!(e, IoError::Encode { .. }), "{e}");
        assert!(dir.entries().is_empty());
    }

    #[test]
    fn quantisation_clamps_and_rounds() {
        assert_eq!(quantise8(-0.1), 0);
        assert_eq!(quantise8(1.5), 255);
        assert_eq!(quantise8(f32::NAN), 0);
        assert_eq!(quantise8(0.5), 128);
        assert_eq!(quantise8(127.4 / 255.0), 127);
        assert_eq!(quantise16(1.0), 65535);
    }

    #[test]
    fn mask_roundtrip() {
        let dir = TempDir::new("mask");
        let mask = Mask {
            width: 5,
            height: 3,
            values: (0..15).map(|i| i % 3 == 0).collect(),
        };
        let p = dir.join("m.png");
        write_mask_png(&p, &mask).unwrap();
        assert_eq!(image::open(&p).unwrap().color(), image::ColorType::L8);
        assert_eq!(read_mask_png(&p).unwrap(), mask);
    }

    #[test]
    fn output_format_follows_the_extension() {
        for (name, format) in [
            ("a.png", OutputFormat::Png),
            ("a.PNG", OutputFormat::Png),
            ("a", OutputFormat::Png),
            ("a.jpg", OutputFormat::Jpeg),
            ("a.JPEG", OutputFormat::Jpeg),
            ("a.tif", OutputFormat::Tiff),
            ("dir.v2/a.tiff", OutputFormat::Tiff),
        ] {
            assert_eq!(OutputFormat::of_path(name).unwrap(), format, "{name}");
        }
        let e = OutputFormat::of_path("out.bmp").unwrap_err();
        assert!(matches!(e, IoError::UnknownFormat { .. }), "{e}");
        assert_eq!(
            e.to_string(),
            "'out.bmp': cannot write '.bmp' images: use .png, .jpg or .tif"
        );
    }

    #[test]
    fn tiff_roundtrips_exactly_at_8_and_16_bits() {
        let dir = TempDir::new("tiff");
        for (depth, alpha) in [
            (BitDepth::Eight, false),
            (BitDepth::Eight, true),
            (BitDepth::Sixteen, false),
            (BitDepth::Sixteen, true),
        ] {
            let img = gradient(11, 6, alpha);
            let p = dir.join(&format!("a_{depth:?}_{alpha}.tif"));
            write_image(&p, &img, depth).unwrap();
            assert_eq!(
                &std::fs::read(&p).unwrap()[..2],
                b"II",
                "little-endian TIFF"
            );
            let (back, info) = read_image_with_info(&p).unwrap();
            assert_eq!((info.bit_depth, info.has_alpha), (depth, alpha));
            for (a, b) in img.pixels.iter().zip(&back.pixels) {
                for c in 0..4 {
                    let expected = match depth {
                        BitDepth::Eight => quantise8(a[c]) as f32 / 255.0,
                        _ => quantise16(a[c]) as f32 / 65535.0,
                    };
                    assert_eq!(b[c], expected);
                }
            }
        }
    }

    #[test]
    fn jpeg_output_is_jpeg_and_refuses_transparency() {
        let dir = TempDir::new("jpeg");
        let img = gradient(32, 16, false);
        let p = dir.join("a.jpg");
        write_image(&p, &img, BitDepth::Sixteen).unwrap();
        assert_eq!(&std::fs::read(&p).unwrap()[..2], &[0xFF, 0xD8]);
        let (back, info) = read_image_with_info(&p).unwrap();
        assert_eq!(info.bit_depth, BitDepth::Eight);
        let worst = img
            .pixels
            .iter()
            .zip(&back.pixels)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0f32, f32::max);
        assert!(worst < 0.05, "quality 95 JPEG off by {worst}");
        let e = write_image(dir.join("b.jpg"), &gradient(8, 8, true), BitDepth::Eight).unwrap_err();
        assert!(matches!(e, IoError::Encode { .. }), "{e}");
        assert!(!dir.join("b.jpg").exists());
    }

    #[test]
    fn masks_follow_the_extension_too() {
        let dir = TempDir::new("mask_tiff");
        let mask = Mask {
            width: 4,
            height: 3,
            values: (0..12).map(|i| i % 5 == 0).collect(),
        };
        let p = dir.join("m.tif");
        write_mask(&p, &mask).unwrap();
        assert_eq!(&std::fs::read(&p).unwrap()[..2], b"II");
        assert_eq!(read_mask_png(&p).unwrap(), mask);
        assert!(write_mask(dir.join("m.gif"), &mask).is_err());
        assert!(!dir.join("m.gif").exists());
    }
}
