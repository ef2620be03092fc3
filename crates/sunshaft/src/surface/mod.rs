//! The water surface: a triangle mesh with per-vertex unit normals, read from an OBJ file or
//! generated procedurally.

pub mod obj;
pub mod ocean;
pub mod waves;

use glam::DVec3;

/// A triangle mesh. Each vertex has one position and one unit normal (an OBJ corner `v//vn`
/// with a distinct pair of indices becomes its own vertex).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions (m).
    pub positions: Vec<DVec3>,
    /// Unit normals, one per position. Orientation is not yet fixed here: the beam builder
    /// flips each normal to face the sun (docs/model.md §2).
    pub normals: Vec<DVec3>,
    /// Vertex indices, three per triangle.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// Area-weighted vertex normals from the faces (docs/model.md §2: missing normals are
    /// computed), oriented to +y. Vertices in no face get +y.
    pub fn compute_normals(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
        let mut acc = vec![DVec3::ZERO; positions.len()];
        for t in triangles {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            // |cross| is twice the area, so the sum is area-weighted.
            let mut n = (b - a).cross(c - a);
            if n.y < 0.0 {
                n = -n;
            }
            for &i in t {
                acc[i as usize] += n;
            }
        }
        acc.into_iter().map(|n| n.try_normalize().unwrap_or(DVec3::Y)).collect()
    }
}
