//! Ray set-up, the slab test, the watertight triangle test and the stack traversal: the Rust
//! twin of the WGSL traversal. Keep every step expressible in WGSL (no recursion, no
//! infinities produced from finite input, a fixed-size stack).

use super::packed::{BoxSpace, decode_bounds, leaf_of};
use super::{Bvh, Hit, STACK_SIZE};
use glam::Vec3;

/// Direction components smaller in magnitude than this are replaced by `±DIR_EPS` (sign kept,
/// `-0.0` counts as negative) before `1 / d` is taken, so `inv_d` is always finite: WGSL
/// lets an implementation assume no infinities, and `0 * inf = NaN` is thereby avoided too.
/// The box-space ray ([`BoxRay`]) then deviates from the true ray by at most
/// `t * 1e-20 / |d|`, far inside the boxes' padding. WGSL, per component:
/// `select(x, select(DIR_EPS, -DIR_EPS, (bitcast<u32>(x) >> 31u) == 1u), abs(x) < DIR_EPS)`.
pub const DIR_EPS: f32 = 1e-20;

/// The slab test's exit distance is multiplied by this: `1 + 2^-20`, which is more than the
/// `1 + 2 gamma(3)` that makes the test conservative under correctly rounded arithmetic
/// (Ize 2013, pbrt), with room for a GPU's 2.5-ulp division. In WGSL: `1.00000095367431640625`.
pub const SLAB_EXIT_SCALE: f32 = 1.0 + 1.0 / 1_048_576.0;

/// The slab test's "no hit" answer (WGSL: `3.4028235e38`, the largest f32, never a real entry
/// distance since entries are at most the exit).
pub const NO_HIT: f32 = f32::MAX;

/// A ray with everything the box and triangle tests precompute.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    /// Watertight test: `kz` is the axis of the largest `|d|` component, `kx = (kz + 1) % 3`,
    /// `ky = (kx + 1) % 3`, with `kx` and `ky` swapped when `d[kz] < 0` (keeps the winding).
    pub k: [usize; 3],
    /// Shear constants `(d[kx] / d[kz], d[ky] / d[kz], 1 / d[kz])`.
    pub s: Vec3,
}

impl Ray {
    /// `None` for a non-finite origin or direction or a zero direction (such rays hit nothing).
    /// `d` need not be unit; `t` is measured in multiples of `d`.
    pub fn new(o: Vec3, d: Vec3) -> Option<Ray> {
        if !o.is_finite() || !d.is_finite() || d == Vec3::ZERO {
            return None;
        }
        let a = d.abs();
        // Largest component; ties go to the lower axis (x before y before z).
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let s = Vec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
        Some(Ray { o, d, k: [kx, ky, kz], s })
    }
}

/// The ray in [`BoxSpace`], where the packed boxes are: `(o - origin) * scale` and the
/// reciprocal of `d * scale` after the [`DIR_EPS`] substitution (so always finite). The scale
/// is a power of two, so `t` is the world ray's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxRay {
    pub o: Vec3,
    pub inv_d: Vec3,
}

impl BoxRay {
    pub fn new(ray: &Ray, space: &BoxSpace) -> BoxRay {
        let safe = |x: f32| {
            if x.abs() < DIR_EPS { DIR_EPS.copysign(x) } else { x }
        };
        let d = ray.d * space.scale;
        let inv_d = Vec3::new(1.0 / safe(d.x), 1.0 / safe(d.y), 1.0 / safe(d.z));
        BoxRay { o: (ray.o - space.origin) * space.scale, inv_d }
    }
}

/// Conservative ray/box test. Returns the entry distance `max(t_entry, 0)` if the ray meets the
/// box within `[0, t_max]`, else [`NO_HIT`]:
///
/// ```text
/// t0 = (min - o) * inv_d;  t1 = (max - o) * inv_d
/// entry = max(max(min(t0, t1)) over xyz, 0)
/// exit  = min(min(max(t0, t1)) over xyz, t_max) * SLAB_EXIT_SCALE
/// hit  <=> entry <= exit
/// ```
#[inline]
pub fn slab(ray: &BoxRay, min: Vec3, max: Vec3, t_max: f32) -> f32 {
    let t0 = (min - ray.o) * ray.inv_d;
    let t1 = (max - ray.o) * ray.inv_d;
    let lo = t0.min(t1);
    let hi = t0.max(t1);
    let entry = lo.x.max(lo.y).max(lo.z.max(0.0));
    let exit = hi.x.min(hi.y).min(hi.z.min(t_max)) * SLAB_EXIT_SCALE;
    if entry <= exit { entry } else { NO_HIT }
}

/// Watertight ray/triangle test (Woop, Benthin, Wald, JCGT 2013). Rays through a shared edge
/// or vertex hit at least one of the triangles sharing it: the 2D edge functions of a shared
/// edge are computed from the same sheared vertices in both triangles, and a zero edge
/// function counts as inside.
///
/// The paper recomputes an edge function in f64 when it comes out 0; WGSL has no f64, so
/// every edge function is instead computed with [`diff_of_products`], whose sign is exact. This
/// keeps the shared-edge signs exactly opposite (watertight) and also removes the f32 test's
/// false hits on triangles smaller than an ulp of their distance, whose rounded edge functions
/// are noise. Both windings hit (no culling).
///
/// Returns `(t, u, v)` for a hit with `0 < t < t_max`, barycentrics as in [`Hit`].
#[inline]
pub fn intersect_triangle(ray: &Ray, v0: Vec3, v1: Vec3, v2: Vec3, t_max: f32) -> Option<(f32, f32, f32)> {
    intersect_triangle_with::<true>(ray, v0, v1, v2, t_max)
}

/// [`intersect_triangle`] with the edge functions of [`diff_of_products_with`]`::<FUSED>`:
/// `FUSED = false` is the arithmetic of a device whose `fma` rounds twice (lavapipe), so tests
/// can compare the GPU bit for bit with this very code.
#[inline]
pub fn intersect_triangle_with<const FUSED: bool>(
    ray: &Ray,
    v0: Vec3,
    v1: Vec3,
    v2: Vec3,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    let [kx, ky, kz] = ray.k;
    let a = v0 - ray.o;
    let b = v1 - ray.o;
    let c = v2 - ray.o;
    let ax = a[kx] - ray.s.x * a[kz];
    let ay = a[ky] - ray.s.y * a[kz];
    let bx = b[kx] - ray.s.x * b[kz];
    let by = b[ky] - ray.s.y * b[kz];
    let cx = c[kx] - ray.s.x * c[kz];
    let cy = c[ky] - ray.s.y * c[kz];
    // Scaled barycentrics: u weights v0, v weights v1, w weights v2.
    let u = diff_of_products_with::<FUSED>(cx, by, cy, bx);
    let v = diff_of_products_with::<FUSED>(ax, cy, ay, cx);
    let w = diff_of_products_with::<FUSED>(bx, ay, by, ax);
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let az = ray.s.z * a[kz];
    let bz = ray.s.z * b[kz];
    let cz = ray.s.z * c[kz];
    let t = (u * az + v * bz + w * cz) / det;
    // Also rejects a NaN t (from non-finite vertices).
    if !(t > 0.0 && t < t_max) {
        return None;
    }
    // pbrt's conservative bound on the rounding error of t (Pharr et al., 3rd ed., 3.9.6): a
    // hit closer than it may be the surface the ray just left, seen through rounding of
    // coordinates as large as the triangle's, which an origin offset of a few ulps of the
    // hit point cannot cover.
    let max_x = ax.abs().max(bx.abs()).max(cx.abs());
    let max_y = ay.abs().max(by.abs()).max(cy.abs());
    let max_z = az.abs().max(bz.abs()).max(cz.abs());
    let delta_x = gamma(5) * (max_x + max_z);
    let delta_y = gamma(5) * (max_y + max_z);
    let delta_z = gamma(3) * max_z;
    let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
    let max_e = u.abs().max(v.abs()).max(w.abs());
    let delta_t = 3.0 * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e) / det.abs();
    if t <= delta_t {
        return None;
    }
    let rcp = 1.0 / det;
    Some((t, v * rcp, w * rcp))
}

/// pbrt's `gamma(n) = n u / (1 - n u)` with `u = 2^-24`, the unit roundoff of f32.
#[inline(always)]
pub fn gamma(n: u32) -> f32 {
    let nu = n as f32 * (f32::EPSILON * 0.5);
    nu / (1.0 - nu)
}

#[cfg(test)]
mod gamma_tests {
    /// The WGSL constants `GAMMA_2/3/5` in shaders/bvh.wgsl are these values.
    #[test]
    fn gamma_matches_the_wgsl_constants() {
        let names = [(2, "GAMMA_2"), (3, "GAMMA_3"), (5, "GAMMA_5")];
        let twins: Vec<_> = names.iter().map(|&(n, name)| ("bvh", name, super::gamma(n).into())).collect();
        assert_eq!(gpu::layout::constant_mismatches(&twins), Vec::<String>::new());
    }
}

/// `a * b - c * d` with Kahan's FMA algorithm: within 1.5 ulp of the exact value, so its sign
/// (and whether it is zero) is exact. WGSL:
/// `let cd = c * d; return fma(a, b, -cd) + fma(-c, d, cd);`
#[inline(always)]
pub fn diff_of_products(a: f32, b: f32, c: f32, d: f32) -> f32 {
    diff_of_products_with::<true>(a, b, c, d)
}

/// [`diff_of_products`] as a device evaluates the WGSL: with a fused `fma` (`FUSED`, the twin
/// itself), or with an `fma` that multiplies then adds, where `fma(-c, d, c * d)` is exactly
/// zero and the whole is `a * b - c * d` rounded twice (lavapipe's compiler folds it to that,
/// so even the sign of a zero result matches).
#[inline(always)]
pub fn diff_of_products_with<const FUSED: bool>(a: f32, b: f32, c: f32, d: f32) -> f32 {
    let cd = c * d;
    if FUSED { a.mul_add(b, -cd) + (-c).mul_add(d, cd) } else { a * b - cd }
}

impl Bvh {
    /// The nearest hit with `0 < t < t_max` (`t_max` may be `f32::INFINITY`), or `None`.
    /// A non-finite or zero-length ray hits nothing.
    ///
    /// The algorithm, step for step as in WGSL, over [`Bvh::records`] (boxes decoded from
    /// f16 and tested in box space, see [`super::packed`]):
    ///
    /// ```text
    /// (space, root) = records[0]; box_ray = BoxRay(ray, space)
    /// if slab(root.box, t_max) == NO_HIT: return miss
    /// link = root.link; sp = 0; closest = t_max
    /// loop:
    ///   if link is a leaf (first, count):
    ///     for i in first .. first + count: test triangle i against closest; keep nearer
    ///     if sp == 0: break
    ///     sp -= 1; link = stack[sp]; continue
    ///   (a, b) = records[link]                           // interior: both children at once
    ///   near = a.link; far = b.link
    ///   dn = slab(a.box, closest); df = slab(b.box, closest)
    ///   if df < dn: swap(near, far); swap(dn, df)        // ties keep child a first
    ///   if dn == NO_HIT:                                 // neither child hit
    ///     if sp == 0: break
    ///     sp -= 1; link = stack[sp]; continue
    ///   link = near
    ///   if df != NO_HIT: stack[sp] = far; sp += 1        // sp <= depth <= MAX_DEPTH
    /// ```
    ///
    /// A popped child is not re-tested against `closest` (the stack holds links only); its
    /// children are, at its own visit. An empty BVH's root is a leaf of no triangles.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
        self.intersect_with::<true>(o, d, t_max)
    }

    /// [`Bvh::intersect`] with [`intersect_triangle_with`]`::<FUSED>`: the traversal as a
    /// device with that `fma` runs it.
    pub fn intersect_with<const FUSED: bool>(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
        let ray = Ray::new(o, d)?;
        let mut closest = t_max;
        let mut best: Option<(u32, f32, f32)> = None;
        self.traverse::<FUSED>(&ray, &mut closest, |i, t, u, v, closest| {
            *closest = t;
            best = Some((i, u, v));
            false
        });
        best.map(|(i, u, v)| Hit { t: closest, prim: self.perm[i as usize], u, v })
    }

    /// Whether anything is hit with `0 < t < t_max`: [`Bvh::intersect`]'s traversal that stops
    /// at the first hit found.
    pub fn occluded(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        self.occluded_with::<true>(o, d, t_max)
    }

    /// [`Bvh::occluded`] with [`intersect_triangle_with`]`::<FUSED>`.
    pub fn occluded_with<const FUSED: bool>(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        let Some(ray) = Ray::new(o, d) else {
            return false;
        };
        let mut closest = t_max;
        let mut found = false;
        self.traverse::<FUSED>(&ray, &mut closest, |_, _, _, _, _| {
            found = true;
            true
        });
        found
    }

    /// The shared loop. `on_hit(reordered index, t, u, v, &mut closest)` returns `true` to stop.
    #[inline]
    fn traverse<const FUSED: bool>(
        &self,
        ray: &Ray,
        closest: &mut f32,
        mut on_hit: impl FnMut(u32, f32, f32, f32, &mut f32) -> bool,
    ) {
        let records = &self.records[..];
        let head = &records[0];
        let ray_b = BoxRay::new(ray, &super::packed::box_space(records));
        let slab_of = |bounds: [u32; 3], t_max: f32| {
            let (min, max) = decode_bounds(bounds);
            slab(&ray_b, min, max, t_max)
        };
        if slab_of(head.b.bounds, *closest) == NO_HIT {
            return;
        }
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 0usize;
        let mut link = head.b.link;
        loop {
            if let Some((first, count)) = leaf_of(link) {
                for i in first..first + count {
                    let [v0, v1, v2] = self.triangles[i as usize].vertices();
                    let hit = intersect_triangle_with::<FUSED>(ray, v0, v1, v2, *closest);
                    if hit.is_some_and(|(t, u, v)| on_hit(i, t, u, v, closest)) {
                        return;
                    }
                }
                if sp == 0 {
                    break;
                }
                sp -= 1;
                link = stack[sp];
                continue;
            }
            let pair = &records[link as usize];
            let (mut near, mut far) = (pair.a.link, pair.b.link);
            let mut dn = slab_of(pair.a.bounds, *closest);
            let mut df = slab_of(pair.b.bounds, *closest);
            if df < dn {
                std::mem::swap(&mut near, &mut far);
                std::mem::swap(&mut dn, &mut df);
            }
            if dn == NO_HIT {
                if sp == 0 {
                    break;
                }
                sp -= 1;
                link = stack[sp];
                continue;
            }
            link = near;
            if df != NO_HIT {
                stack[sp] = far;
                sp += 1;
            }
        }
    }
}
