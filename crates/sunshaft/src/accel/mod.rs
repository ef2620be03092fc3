//! Finding the beams a ray may cross: a bounding volume hierarchy over beam segments
//! ([`bvh`]), or the thesis's brute force over every beam (the reference).

pub mod bvh;

use crate::beam::Beam;
use crate::beam::intersect::Ray;
use crate::scene::Accel as AccelKind;
pub use bvh::Bvh;
use glam::DVec3;

/// The beam finder of a prepared scene.
#[derive(Debug)]
pub enum Accel {
    Bvh(Bvh),
    /// Every ray is tested against all `n` beams.
    None(usize),
}

/// A beam that a ray may cross, and the range of s in which it may (the brute force: all).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub beam: u32,
    pub s_lo: f64,
    pub s_hi: f64,
}

/// Per-thread query state: the beams found so far for the current ray.
#[derive(Debug, Default)]
pub struct Query {
    /// Per beam: the ray that last found it, and where in `hits` it is.
    stamp: Vec<u32>,
    slot: Vec<u32>,
    ray_id: u32,
    hits: Vec<Candidate>,
}

impl Accel {
    /// Builds the finder `kind` over `beams`, whose mean direction is `axis`.
    pub fn build(beams: &[Beam], kind: AccelKind, axis: DVec3) -> Self {
        match kind {
            AccelKind::Bvh => Accel::Bvh(Bvh::build(beams, axis)),
            AccelKind::None => Accel::None(beams.len()),
        }
    }

    /// The beams `ray` may cross, without repeats (in no particular order for the BVH: the
    /// sum over beams then differs from the brute force's only by rounding), each with the
    /// union of the s-ranges of its segments that the ray meets.
    #[inline(always)]
    pub fn candidates<'q>(&self, ray: &Ray, q: &'q mut Query) -> &'q [Candidate] {
        q.hits.clear();
        match self {
            Accel::None(n) => {
                q.hits.extend((0..*n as u32).map(|beam| Candidate { beam, s_lo: 0.0, s_hi: f64::INFINITY }))
            }
            Accel::Bvh(bvh) => {
                if q.stamp.len() != bvh.beam_count() {
                    q.stamp = vec![u32::MAX; bvh.beam_count()];
                    q.slot = vec![0; bvh.beam_count()];
                    q.ray_id = 0;
                }
                q.ray_id = q.ray_id.wrapping_add(1);
                if q.ray_id == u32::MAX {
                    q.stamp.fill(u32::MAX);
                    q.ray_id = 0;
                }
                let (stamp, slot, id, hits) = (&mut q.stamp, &mut q.slot, q.ray_id, &mut q.hits);
                bvh.traverse(ray, |beam, s0, s1| {
                    let b = beam as usize;
                    if stamp[b] != id {
                        stamp[b] = id;
                        slot[b] = hits.len() as u32;
                        hits.push(Candidate { beam, s_lo: s0 as f64, s_hi: s1 as f64 });
                    } else {
                        let c = &mut hits[slot[b] as usize];
                        c.s_lo = c.s_lo.min(s0 as f64);
                        c.s_hi = c.s_hi.max(s1 as f64);
                    }
                });
            }
        }
        &q.hits
    }
}
