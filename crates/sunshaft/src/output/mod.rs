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

    /// This image stretched to `width`×`height` by the nearest pixel: pixel (x, y) takes
    /// (x·w/width, y·h/height), rounded down (a draft's pixel fills the block of the full
    /// image it was rendered for: `render::preview::draft`). An empty image stays black.
    pub fn resized_nearest(&self, width: usize, height: usize) -> Image {
        if self.width == 0 || self.height == 0 {
            return Image::new(width, height);
        }
        let mut out = Vec::with_capacity(width * height);
        for y in 0..height {
            let row = y * self.height / height * self.width;
            out.extend((0..width).map(|x| self.pixels[row + x * self.width / width]));
        }
        Image { width, height, pixels: out }
    }
}

#[cfg(test)]
mod tests {
    use super::Image;

    #[test]
    fn resized_nearest_fills_blocks_and_keeps_its_own_size() {
        let v = |k: usize| [k as f32, 0.5 * k as f32, 1.0];
        let small = Image { width: 3, height: 2, pixels: (0..6).map(v).collect() };
        assert!(small.resized_nearest(3, 2) == small);
        // 3 columns over 7: 0,0,0,1,1,2,2 (x·3/7); 2 rows over 5: 0,0,0,1,1.
        let big = small.resized_nearest(7, 5);
        let cols = [0, 0, 0, 1, 1, 2, 2];
        let rows = [0, 0, 0, 1, 1];
        for (y, &row) in rows.iter().enumerate() {
            for (x, &col) in cols.iter().enumerate() {
                assert_eq!(big.get(x, y), small.get(col, row), "({x}, {y})");
            }
        }
        assert!(Image::new(0, 0).resized_nearest(2, 1) == Image::new(2, 1));
    }
}
