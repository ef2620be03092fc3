//! Writing images: OpenEXR float RGBA (linear radiance) and a PNG preview.

pub mod atomic;
pub mod band;
pub mod deep;
pub mod exr;
pub mod png;

/// A linear-radiance RGB image, row-major, pixel (0,0) at the top-left.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Columns, in pixels.
    pub width: usize,
    /// Rows, in pixels.
    pub height: usize,
    /// Linear RGB, row after row: pixel (x, y) at `y * width + x`.
    pub pixels: Vec<[f32; 3]>,
}

impl Image {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Self {
        Image { width, height, pixels: vec![[0.0; 3]; width * height] }
    }

    /// The pixel at column `x`, row `y`.
    pub fn get(&self, x: usize, y: usize) -> [f32; 3] {
        self.pixels[y * self.width + x]
    }
}
