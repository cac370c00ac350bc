//! Plain CPU-side image and flow containers shared by every module.
//!
//! Coordinates follow the project convention: (0, 0) is the top-left corner of the image, pixel
//! (i, j) has its centre at (i + 0.5, j + 0.5), and a flow vector is the displacement of a pixel
//! centre.

/// An RGBA image with `f32` channels in [0, 1], row-major, `width * height` pixels.
///
/// Values are the encoded (sRGB-like) values of the file, not linear light: every stage of the
/// pipeline works on them as stored. Alpha is 1 for images without an alpha channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 4]>,
}

impl Image {
    /// An image filled with one colour.
    pub fn filled(width: u32, height: u32, colour: [f32; 4]) -> Self {
        Self {
            width,
            height,
            pixels: vec![colour; width as usize * height as usize],
        }
    }

    pub fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    pub fn get(&self, x: u32, y: u32) -> [f32; 4] {
        self.pixels[self.index(x, y)]
    }

    pub fn set(&mut self, x: u32, y: u32, value: [f32; 4]) {
        let i = self.index(x, y);
        self.pixels[i] = value;
    }

    /// Luma (Rec. 601 weights) of every pixel, as the flow estimator sees the image.
    pub fn luma(&self) -> Vec<f32> {
        self.pixels
            .iter()
            .map(|p| 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2])
            .collect()
    }

    /// This image resampled to `width × height` with a triangle (bilinear, area-aware when
    /// shrinking) filter; the image itself when the size already matches.
    pub fn resized(&self, width: u32, height: u32) -> Image {
        if (self.width, self.height) == (width, height) {
            return self.clone();
        }
        let buf = image::Rgba32FImage::from_raw(
            self.width,
            self.height,
            self.pixels.iter().flatten().copied().collect(),
        )
        .expect("pixel count matches the size");
        let out =
            image::imageops::resize(&buf, width, height, image::imageops::FilterType::Triangle);
        Image {
            width,
            height,
            pixels: out
                .into_raw()
                .chunks_exact(4)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect(),
        }
    }

    /// Bilinear sample at a continuous position in pixel coordinates (centre of pixel (i, j) at
    /// (i + 0.5, j + 0.5)), clamping to the border.
    pub fn sample_bilinear(&self, x: f32, y: f32) -> [f32; 4] {
        let (w, h) = (self.width as i64, self.height as i64);
        let fx = x - 0.5;
        let fy = y - 0.5;
        let x0 = fx.floor();
        let y0 = fy.floor();
        let ax = fx - x0;
        let ay = fy - y0;
        let cx = |v: i64| v.clamp(0, w - 1) as u32;
        let cy = |v: i64| v.clamp(0, h - 1) as u32;
        let (x0, y0) = (x0 as i64, y0 as i64);
        let p00 = self.get(cx(x0), cy(y0));
        let p10 = self.get(cx(x0 + 1), cy(y0));
        let p01 = self.get(cx(x0), cy(y0 + 1));
        let p11 = self.get(cx(x0 + 1), cy(y0 + 1));
        let mut out = [0.0; 4];
        for c in 0..4 {
            let top = p00[c] + (p10[c] - p00[c]) * ax;
            let bottom = p01[c] + (p11[c] - p01[c]) * ax;
            out[c] = top + (bottom - top) * ay;
        }
        out
    }
}

/// A dense flow field: for every pixel centre, its displacement `[dx, dy]` in pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct FlowField {
    pub width: u32,
    pub height: u32,
    pub vectors: Vec<[f32; 2]>,
}

impl FlowField {
    pub fn zeros(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            vectors: vec![[0.0, 0.0]; width as usize * height as usize],
        }
    }

    pub fn get(&self, x: u32, y: u32) -> [f32; 2] {
        self.vectors[y as usize * self.width as usize + x as usize]
    }
}

/// A per-pixel boolean mask (e.g. occlusion: `true` = occluded / not valid).
#[derive(Clone, Debug, PartialEq)]
pub struct Mask {
    pub width: u32,
    pub height: u32,
    pub values: Vec<bool>,
}
