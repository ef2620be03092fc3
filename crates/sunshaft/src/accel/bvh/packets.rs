//! Queries for many rays from one origin at once (a camera's): four rays walking the
//! hierarchy together ([`Bvh::traverse4`]), the list of segment boxes that a whole tile of
//! rays may meet ([`Bvh::frustum`]), and a packet of rays against such a list
//! ([`Bvh::scan`]). Each ray gets exactly the hits that [`Bvh::traverse`] gives it.

use super::{Aabb, Bvh, Diag, Node4, Prim, ray_range, shear_point};
use crate::accel::{PACKET, PacketCandidate};
use crate::base::Ray;
use glam::{BVec4A, Vec3A as Vec3, Vec4};

impl Bvh {
    /// [`Bvh::traverse`] for the first `n` (1 to 4) of four rays from one origin (a camera's)
    /// at once: `hit(lanes, beam, s0, s1)` for every segment box that some of them pass
    /// through, `lanes` the bits of those rays. Each ray's hits are exactly those
    /// [`Bvh::traverse`] gives it (the same f32 test at the boxes); the nodes are opened for
    /// the four together, by a test that cannot miss a node any of them would open: on each
    /// axis the slab distances of all four lie between those of the smallest and the
    /// largest inverse direction (rounding is monotone). Rays from different origins go
    /// one by one.
    #[inline(always)]
    pub fn traverse4(&self, rays: &[Ray; 4], n: usize, mut hit: impl FnMut(u32, u32, f32, f32)) {
        if self.prims.is_empty() || n == 0 {
            return;
        }
        if rays[1..n].iter().any(|r| r.origin != rays[0].origin) {
            for (lane, ray) in rays[..n].iter().enumerate() {
                self.traverse(ray, |beam, s0, s1| hit(1 << lane, beam, s0, s1));
            }
            return;
        }
        let packet = Packet4::new(self, rays, n);
        let cone = Cone::new(self, rays[..n].iter());
        self.walk(
            |node| cone.test(node),
            |first, count| {
                for p in &self.prims[first..first + count] {
                    let rays_in = packet.test(p);
                    if rays_in != 0 {
                        hit(rays_in, p.beam, p.s0, p.s1);
                    }
                }
            },
        );
    }
}

impl Bvh {
    /// The segment boxes (primitive indices) that some of `rays`, all from one origin, may
    /// pass through: a superset of every ray's hits (a tile of pixels shares one list, which
    /// [`Bvh::scan`] then tests ray by ray, once sorted by [`Bvh::sort_by_beam`]). False, with
    /// an empty list, if the rays do not share an origin. Past `limit` boxes the walk stops:
    /// a list longer than `limit` is incomplete, and only says that there are more.
    pub fn frustum(&self, rays: &[Ray], out: &mut Vec<u32>, limit: usize) -> bool {
        out.clear();
        if rays.iter().any(|r| r.origin != rays[0].origin) {
            return false;
        }
        if rays.is_empty() || self.prims.is_empty() {
            return true;
        }
        let cone = Cone::new(self, rays.iter());
        // Once the list is over `limit`, no more nodes are opened.
        let full = std::cell::Cell::new(false);
        self.walk(
            |node| if full.get() { 0 } else { cone.test(node) },
            |first, count| {
                out.extend((first..first + count).filter(|&k| cone.test_box(&self.prims[k].bounds)).map(|k| k as u32));
                full.set(out.len() > limit);
            },
        );
        true
    }

    /// The boxes of `list` (a [`Bvh::frustum`] list) that some of `rays` (from its origin)
    /// may pass through, in the list's order, into `out`: the list for a block of the tile
    /// (the cone test of [`Bvh::frustum`], so still a superset of every ray's hits).
    pub fn narrow(&self, list: &[u32], rays: &[Ray], out: &mut Vec<u32>) {
        out.clear();
        if rays.is_empty() {
            return;
        }
        let cone = Cone::new(self, rays.iter());
        out.extend(list.iter().copied().filter(|&k| cone.test_box(&self.prims[k as usize].bounds)));
    }

    /// Sorts a [`Bvh::frustum`] list by beam, as [`Bvh::scan`] needs it.
    pub fn sort_by_beam(&self, list: &mut [u32]) {
        list.sort_unstable_by_key(|&k| self.prims[k as usize].beam);
    }

    /// The candidates of `rays` (up to [`PACKET`], from one origin) over a [`Bvh::frustum`]
    /// list made for rays that include these and sorted by [`Bvh::sort_by_beam`], into `out`: per beam that some of them pass,
    /// the lanes and each lane's union of its segments' s-ranges (the hits of
    /// [`Bvh::traverse`] for each ray: the list holds all of them). The list is sorted by
    /// beam, so a beam's segments come one after another and merge into the last candidate,
    /// with no lookup by beam. With AVX2, all the rays are tested against a box at once.
    #[inline(always)]
    pub fn scan(&self, prims: &[u32], rays: &[Ray], out: &mut Vec<PacketCandidate>) {
        let n = rays.len().min(PACKET);
        if n == 0 {
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if let Some(isa) = crate::simd::path().avx2() {
            // SAFETY: the token proves the CPU has AVX2 and FMA, the features of `scan8`.
            return unsafe { self.scan8(isa, prims, &rays[..n], out) };
        }
        let four = |g: usize| {
            let group = &rays[4 * g..n.min(4 * g + 4)];
            let mut four = [group[0]; 4];
            four[..group.len()].copy_from_slice(group);
            Packet4::new(self, &four, group.len())
        };
        let (lo, hi) = (four(0), if n > 4 { Some(four(1)) } else { None });
        self.scan_with(prims, out, |p| lo.test(p) | hi.as_ref().map_or(0, |h| h.test(p)) << 4);
    }

    /// [`Bvh::scan`] with AVX2: the box test for eight rays in one register per quantity
    /// (the same f32 operations, lane = ray, as [`Packet4::test`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn scan8(&self, isa: crate::simd::Avx2, prims: &[u32], rays: &[Ray], out: &mut Vec<PacketCandidate>) {
        use crate::simd::{Isa, Narrow, avx2::F8};
        let n = rays.len();
        let o = shear_point(rays[0].origin, self.shear).as_vec3a();
        // Per ray: the inverse direction on the axes and on the diagonals, and the range.
        let mut q = [[0.0f32; 8]; 7];
        for k in 0..8 {
            let r = &rays[k.min(n - 1)];
            let dir = shear_point(r.dir, self.shear).as_vec3a();
            let (inv, diag, t) = (Vec3::ONE / dir, Diag::new(o, dir), ray_range(r));
            for (q, x) in q.iter_mut().zip([inv.x, inv.y, inv.z, diag.inv[0], diag.inv[1], t.0, t.1]) {
                q[k] = x;
            }
        }
        let [ix, iy, iz, ip, im, t0, t1] = q.map(|x| isa.load32(x));
        let (ox, oy, oz) = (isa.splat32(o.x), isa.splat32(o.y), isa.splat32(o.z));
        let (op, om) = (isa.splat32(o.x + o.z), isa.splat32(o.x - o.z));
        let active = (1u32 << n) - 1;
        self.scan_with(prims, out, |p| {
            let b = &p.bounds;
            let axis = |lo: f32, hi: f32, o: F8, i: F8| {
                let (a, c) = ((isa.splat32(lo) - o) * i, (isa.splat32(hi) - o) * i);
                (a.min(c).max(t0), a.max(c).min(t1))
            };
            let (nx, fx) = axis(b.lo.x, b.hi.x, ox, ix);
            let (ny, fy) = axis(b.lo.y, b.hi.y, oy, iy);
            let (nz, fz) = axis(b.lo.z, b.hi.z, oz, iz);
            let (mut near, mut far) = (nx.max(ny).max(nz), fx.min(fy).min(fz));
            for (k, (o, i)) in [(op, ip), (om, im)].into_iter().enumerate() {
                let (a, c) = ((isa.splat32(p.diag_lo[k]) - o) * i, (isa.splat32(p.diag_hi[k]) - o) * i);
                (near, far) = (a.min(c).max(near), a.max(c).min(far));
            }
            near.le_bits(far) & active
        });
    }

    /// The loop of [`Bvh::scan`] with the box test `test` (the lanes, bits 0–7, whose ray
    /// passes through the box).
    #[inline(always)]
    fn scan_with(&self, prims: &[u32], out: &mut Vec<PacketCandidate>, test: impl Fn(&Prim) -> u32) {
        let (inf, ninf) = (Vec4::INFINITY, Vec4::NEG_INFINITY);
        let on = |bits: u32| BVec4A::new(bits & 1 != 0, bits & 2 != 0, bits & 4 != 0, bits & 8 != 0);
        let mut last = u32::MAX;
        for &k in prims {
            let p = &self.prims[k as usize];
            let lanes = test(p);
            if lanes == 0 {
                continue;
            }
            let masks = [lanes & 15, lanes >> 4];
            let (s0, s1) = (Vec4::splat(p.s0), Vec4::splat(p.s1));
            if p.beam != last {
                last = p.beam;
                let m = masks.map(on);
                out.push(PacketCandidate {
                    beam: p.beam,
                    lanes,
                    s_lo: m.map(|m| Vec4::select(m, s0, inf)),
                    s_hi: m.map(|m| Vec4::select(m, s1, ninf)),
                });
            } else if let Some(c) = out.last_mut() {
                c.lanes |= lanes;
                for (g, &mask) in masks.iter().enumerate() {
                    if mask != 0 {
                        let m = on(mask);
                        c.s_lo[g] = Vec4::select(m, c.s_lo[g].min(s0), c.s_lo[g]);
                        c.s_hi[g] = Vec4::select(m, c.s_hi[g].max(s1), c.s_hi[g]);
                    }
                }
            }
        }
    }
}

/// Four rays from one origin in the hierarchy's frame, lane = ray, for the boxes of
/// segments.
struct Packet4 {
    /// Origin (x, y, z), inverse direction (x, y, z) and range (t0, t1), in lanes.
    lanes: [Vec4; 8],
    /// Origin and inverse direction on the two diagonal axes ([`Diag`]), in lanes.
    diag: [Vec4; 4],
    /// The lanes (bits) that hold rays.
    active: u32,
}

impl Packet4 {
    /// The first `n` of `rays` (the others repeat the last).
    #[inline(always)]
    fn new(bvh: &Bvh, rays: &[Ray; 4], n: usize) -> Self {
        let o = shear_point(rays[0].origin, bvh.shear).as_vec3a();
        let dir: [Vec3; 4] = std::array::from_fn(|k| shear_point(rays[k.min(n - 1)].dir, bvh.shear).as_vec3a());
        let inv = dir.map(|d| Vec3::ONE / d);
        let t: [(f32, f32); 4] = std::array::from_fn(|k| ray_range(&rays[k.min(n - 1)]));
        let d = dir.map(|dir| Diag::new(o, dir));
        let lanes = |f: &dyn Fn(usize) -> f32| Vec4::new(f(0), f(1), f(2), f(3));
        Packet4 {
            lanes: [
                Vec4::splat(o.x),
                Vec4::splat(o.y),
                Vec4::splat(o.z),
                lanes(&|k| inv[k].x),
                lanes(&|k| inv[k].y),
                lanes(&|k| inv[k].z),
                lanes(&|k| t[k].0),
                lanes(&|k| t[k].1),
            ],
            diag: [
                Vec4::splat(d[0].o[0]),
                Vec4::splat(d[0].o[1]),
                Vec4::new(d[0].inv[0], d[1].inv[0], d[2].inv[0], d[3].inv[0]),
                Vec4::new(d[0].inv[1], d[1].inv[1], d[2].inv[1], d[3].inv[1]),
            ],
            active: (1u32 << n) - 1,
        }
    }

    /// The rays (bits) that pass through `b`: the parent module's `slab` for each, the same
    /// operations, lane = ray (so the same answers).
    #[inline(always)]
    fn test(&self, p: &Prim) -> u32 {
        let b = &p.bounds;
        let [ox, oy, oz, ix, iy, iz, t0, t1] = self.lanes;
        let axis = |lo: f32, hi: f32, o: Vec4, i: Vec4| {
            let (a, c) = ((Vec4::splat(lo) - o) * i, (Vec4::splat(hi) - o) * i);
            (a.min(c).max(t0), a.max(c).min(t1))
        };
        let (nx, fx) = axis(b.lo.x, b.hi.x, ox, ix);
        let (ny, fy) = axis(b.lo.y, b.hi.y, oy, iy);
        let (nz, fz) = axis(b.lo.z, b.hi.z, oz, iz);
        let (mut near, mut far) = (nx.max(ny).max(nz), fx.min(fy).min(fz));
        let [op, om, ip, im] = self.diag;
        for (k, (o, i)) in [(op, ip), (om, im)].into_iter().enumerate() {
            let (a, c) = ((Vec4::splat(p.diag_lo[k]) - o) * i, (Vec4::splat(p.diag_hi[k]) - o) * i);
            (near, far) = (a.min(c).max(near), a.max(c).min(far));
        }
        near.cmple(far).bitmask() & self.active
    }
}

/// Any number of rays from one origin, as a cone for box tests: on each axis the least and
/// largest inverse direction, and the union of their ranges. A box that one of them passes
/// through passes the cone's test: on each axis that ray's slab distances lie between those
/// of the two extreme inverse directions (rounding is monotone).
struct Cone {
    origin: Vec3,
    inv: (Vec3, Vec3),
    range: (f32, f32),
}

impl Cone {
    #[inline(always)]
    fn new<'a>(bvh: &Bvh, rays: impl Iterator<Item = &'a Ray>) -> Self {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let (mut t0, mut t1) = (f32::INFINITY, f32::NEG_INFINITY);
        let mut origin = Vec3::ZERO;
        for r in rays {
            origin = shear_point(r.origin, bvh.shear).as_vec3a();
            let inv = Vec3::ONE / shear_point(r.dir, bvh.shear).as_vec3a();
            (lo, hi) = (lo.min(inv), hi.max(inv));
            let (a, b) = ray_range(r);
            (t0, t1) = (t0.min(a), t1.max(b));
        }
        Cone { origin, inv: (lo, hi), range: (t0, t1) }
    }

    /// The children (bits) of `node` that some ray may pass through.
    #[inline(always)]
    fn test(&self, node: &Node4) -> u32 {
        let (mut near, mut far) = (Vec4::splat(self.range.0), Vec4::splat(self.range.1));
        let (il, ih) = self.inv;
        let (o, il, ih) = (self.origin.to_array(), il.to_array(), ih.to_array());
        for axis in 0..3 {
            let (a, c) = (node.lo[axis] - Vec4::splat(o[axis]), node.hi[axis] - Vec4::splat(o[axis]));
            let (il, ih) = (Vec4::splat(il[axis]), Vec4::splat(ih[axis]));
            let (a0, a1, c0, c1) = (a * il, a * ih, c * il, c * ih);
            // A NaN (0·∞: a ray in a face plane) leaves the bound as it was (maxps and
            // minps return their second operand then): no box is lost to it.
            near = a0.min(a1).min(c0.min(c1)).max(near);
            far = a0.max(a1).max(c0.max(c1)).min(far);
        }
        near.cmple(far).bitmask()
    }

    /// Whether some ray may pass through `b` (the test of [`Cone::test`] for one box).
    #[inline(always)]
    fn test_box(&self, b: &Aabb) -> bool {
        let (a, c) = (b.lo - self.origin, b.hi - self.origin);
        let (il, ih) = self.inv;
        let (a0, a1, c0, c1) = (a * il, a * ih, c * il, c * ih);
        let near = a0.min(a1).min(c0.min(c1)).max(Vec3::splat(self.range.0));
        let far = a0.max(a1).max(c0.max(c1)).min(Vec3::splat(self.range.1));
        near.max_element() <= far.min_element()
    }
}
