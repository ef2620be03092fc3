//! Finding the beams a ray may cross: a bounding volume hierarchy over beam segments
//! ([`bvh`]), or the thesis's brute force over every beam (the reference).

pub mod bvh;

use crate::base::{AccelKind, Ray};
use crate::beam::Beam;
pub use bvh::Bvh;
use glam::{BVec4A, DVec3, Vec4};

/// The beam finder of a prepared scene.
#[derive(Debug)]
pub enum Accel {
    /// A hierarchy over beam segments (docs/model.md §7).
    Bvh(Bvh),
    /// Every ray is tested against all `n` beams.
    None(usize),
}

/// A beam that a ray may cross, and the range of s in which it may (the brute force: all).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Index of the beam in the prepared scene.
    pub beam: u32,
    /// Where the range of s begins.
    pub s_lo: f64,
    /// Where it ends (∞ from the brute force).
    pub s_hi: f64,
}

/// A beam that some of a packet's rays (up to [`PACKET`]) may cross: for each ray (lane), the
/// range of s in which it may (lo > hi for a ray that does not meet it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PacketCandidate {
    /// Index of the beam in the prepared scene.
    pub beam: u32,
    /// The lanes (bits) whose ray may cross it.
    pub lanes: u32,
    /// Per lane, the range of s (f32, as the hierarchy keeps it): lanes 0–3 in the first
    /// vector, 4–7 in the second.
    pub s_lo: [Vec4; 2],
    /// Per lane, where the range ends (as `s_lo`).
    pub s_hi: [Vec4; 2],
}

impl PacketCandidate {
    /// Lane `lane`'s range of s.
    pub fn s_range(&self, lane: usize) -> (f64, f64) {
        (self.s_lo[lane / 4][lane % 4] as f64, self.s_hi[lane / 4][lane % 4] as f64)
    }
}

/// The most rays in a packet ([`Accel::candidates_packet`]).
pub const PACKET: usize = 8;

/// The longest tile list that packets scan ([`Accel::begin_tile`]): a packet's own walk
/// meets ≈ 300 boxes on the production frame, where a 16×16 tile's list holds ≈ 1,000 at
/// 640×360 (scanning it: −4% against the walk) and far more on small images. Since the
/// packets scan their 8×8 block's narrower list ([`Accel::begin_block`]), 4,096 (from 1,536)
/// renders 320×180 6% faster and 960×540 as fast.
pub const MAX_TILE_LIST: usize = 4096;

/// Which boxes [`Accel::candidates_packet`] tests: one value, so that a block's list is
/// never used outside its tile's.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
enum Scope {
    /// No list (none begun, or the tile's was too long): the packets walk the hierarchy.
    #[default]
    Walk,
    /// The tile's list ([`Accel::begin_tile`]).
    Tile,
    /// The block's list, narrowed from the tile's ([`Accel::begin_block`]).
    Block,
}

/// Per-thread query state: the beams found so far for the current ray (or rays).
#[derive(Debug, Default)]
pub struct Query {
    /// Per beam: the ray that last found it, and where in `hits` it is.
    stamp: Vec<u32>,
    slot: Vec<u32>,
    ray_id: u32,
    hits: Vec<Candidate>,
    packet_hits: Vec<PacketCandidate>,
    /// The segment boxes that the rays of the current tile may meet ([`Accel::begin_tile`]).
    tile: Vec<u32>,
    /// The boxes of `tile` that the rays of the current block may meet ([`Accel::begin_block`]).
    block: Vec<u32>,
    /// Which of the lists the packets scan, if any.
    scope: Scope,
}

impl Query {
    /// A fresh stamp for a new query over `beams` beams.
    #[inline(always)]
    fn next_id(&mut self, beams: usize) -> u32 {
        if self.stamp.len() != beams {
            self.stamp = vec![u32::MAX; beams];
            self.slot = vec![0; beams];
            self.ray_id = 0;
        }
        self.ray_id = self.ray_id.wrapping_add(1);
        if self.ray_id == u32::MAX {
            self.stamp.fill(u32::MAX);
            self.ray_id = 0;
        }
        self.ray_id
    }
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
                let id = q.next_id(bvh.beam_count());
                let (stamp, slot, hits) = (&mut q.stamp, &mut q.slot, &mut q.hits);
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

    /// Prepares `q` for packets of rays among `rays` (a tile of pixels from one origin):
    /// [`Accel::candidates_packet`] then tests only the segment boxes that some of `rays` may meet
    /// instead of walking the hierarchy for every packet (the same candidates).
    ///
    /// A tile that spans a wide angle (a small image) meets so many boxes that testing them
    /// all for every packet costs more than the walk; above [`MAX_TILE_LIST`] boxes the
    /// packets walk the hierarchy.
    pub fn begin_tile(&self, rays: &[Ray], q: &mut Query) {
        q.scope = match self {
            Accel::Bvh(bvh) => {
                let listed = bvh.frustum(rays, &mut q.tile, MAX_TILE_LIST) && q.tile.len() <= MAX_TILE_LIST;
                if listed {
                    bvh.sort_by_beam(&mut q.tile);
                    Scope::Tile
                } else {
                    Scope::Walk
                }
            }
            Accel::None(_) => Scope::Walk,
        };
    }

    /// Ends [`Accel::begin_tile`]: packets walk the hierarchy again.
    pub fn end_tile(&self, q: &mut Query) {
        q.scope = Scope::Walk;
    }

    /// Within a tile's list ([`Accel::begin_tile`]), narrows it to the boxes that some of
    /// `rays` (a block of the tile's rays) may meet, in the same order (by beam), for the
    /// packets among `rays`: each then scans fewer boxes (and finds the same candidates).
    /// Nothing changes where the tile has no list.
    pub fn begin_block(&self, rays: &[Ray], q: &mut Query) {
        if let Accel::Bvh(bvh) = self
            && q.scope != Scope::Walk
        {
            bvh.narrow(&q.tile, rays, &mut q.block);
            q.scope = Scope::Block;
        }
    }

    /// Ends [`Accel::begin_block`]: packets scan the tile's list again.
    pub fn end_block(&self, q: &mut Query) {
        if q.scope == Scope::Block {
            q.scope = Scope::Tile;
        }
    }

    /// The beams that `rays` (1 to [`PACKET`], from one origin) may cross, without
    /// repeats: the union of [`Accel::candidates`] of each, with each ray's own s-range in
    /// its lane. The rays go to the hierarchy four at a time (lanes 0–3, then 4–7), so each
    /// four should be close together (a 2×2 block of pixels).
    #[inline(always)]
    pub fn candidates_packet<'q>(&self, rays: &[Ray], q: &'q mut Query) -> &'q [PacketCandidate] {
        q.packet_hits.clear();
        let n = rays.len().min(PACKET);
        let lanes = (1u32 << n) - 1;
        let on = |bits: u32| BVec4A::new(bits & 1 != 0, bits & 2 != 0, bits & 4 != 0, bits & 8 != 0);
        let (inf, ninf) = (Vec4::INFINITY, Vec4::NEG_INFINITY);
        match self {
            Accel::None(count) => {
                let half = |g: u32| {
                    let m = on(lanes >> (4 * g));
                    (Vec4::select(m, Vec4::ZERO, inf), Vec4::select(m, inf, ninf))
                };
                let ((lo0, hi0), (lo1, hi1)) = (half(0), half(1));
                let (s_lo, s_hi) = ([lo0, lo1], [hi0, hi1]);
                q.packet_hits.extend((0..*count as u32).map(|beam| PacketCandidate { beam, lanes, s_lo, s_hi }))
            }
            Accel::Bvh(bvh) if q.scope == Scope::Block => bvh.scan(&q.block, &rays[..n], &mut q.packet_hits),
            Accel::Bvh(bvh) if q.scope == Scope::Tile => bvh.scan(&q.tile, &rays[..n], &mut q.packet_hits),
            Accel::Bvh(bvh) => {
                let id = q.next_id(bvh.beam_count());
                let (stamp, slot, hits) = (&mut q.stamp, &mut q.slot, &mut q.packet_hits);
                for (g, group) in rays[..n].chunks(4).enumerate() {
                    let merge = |mask: u32, beam: u32, s0: f32, s1: f32| {
                        let b = beam as usize;
                        let m = on(mask);
                        if stamp[b] != id {
                            stamp[b] = id;
                            slot[b] = hits.len() as u32;
                            let (mut s_lo, mut s_hi) = ([inf; 2], [ninf; 2]);
                            s_lo[g] = Vec4::select(m, Vec4::splat(s0), inf);
                            s_hi[g] = Vec4::select(m, Vec4::splat(s1), ninf);
                            hits.push(PacketCandidate { beam, lanes: mask << (4 * g), s_lo, s_hi });
                        } else {
                            let c = &mut hits[slot[b] as usize];
                            c.lanes |= mask << (4 * g);
                            c.s_lo[g] = Vec4::select(m, c.s_lo[g].min(Vec4::splat(s0)), c.s_lo[g]);
                            c.s_hi[g] = Vec4::select(m, c.s_hi[g].max(Vec4::splat(s1)), c.s_hi[g]);
                        }
                    };
                    let mut four = [group[0]; 4];
                    four[..group.len()].copy_from_slice(group);
                    bvh.traverse4(&four, group.len(), merge);
                }
            }
        }
        &q.packet_hits
    }
}
