//! Casting a pixel's ray onto the terrain.
//!
//! What the simulator sees is defined by [`cast_ray_reference`]: march the ray with the
//! terrain's fixed step ([`Terrain::march_step_m`]) through the slab between its height
//! bounds, and bisect the first step that ends below the surface. The step sets which
//! thin features (grass blades, root edges) a ray resolves.
//!
//! [`RayCaster`] gives the same answer, bit for bit, much faster. It visits the same
//! sample points, but skips evaluating the surface at a sample whenever the ray there is
//! above an upper bound of the surface over a small square tile around it; such a sample
//! is "above" in the reference too, so the first sample below the surface, the bisection
//! bracket and every bisection step are the same. Far from the surface (most of the slab)
//! a sample then costs a few multiplications; the bounds are kept per tile and reused by
//! neighbouring rays and later frames. Evaluations that remain go through
//! [`SurfaceCache`], which keeps hashes and roots and returns the same bits.

use crate::camera::MAX_TRACE_M;
use crate::rng::floor;
use crate::terrain::{LegacyCache, SurfaceCache, Terrain, TerrainKind};

type Vec3 = [f32; 3];

/// Tiles are grown by this on every side before they are bounded, so a sample whose
/// rounded position falls just outside its tile is still covered.
const TILE_PAD_M: f32 = 1e-4;

/// The reference caster: the first intersection (ray parameter, metres) of a ray with
/// the terrain's visible surface, or `None` within [`MAX_TRACE_M`]. Kept (slow) to test
/// and benchmark [`RayCaster`] against.
pub fn cast_ray_reference(terrain: &Terrain, origin: Vec3, dir: Vec3) -> Option<f32> {
    ReferenceCaster::default().cast(terrain, origin, dir)
}

/// [`cast_ray_reference`] with the one cache the original caster kept from ray to ray
/// (the roots of the last root cell), so that it also costs what it used to.
#[derive(Clone, Debug, Default)]
pub struct ReferenceCaster {
    cache: LegacyCache,
    terrain: Option<Terrain>,
}

impl ReferenceCaster {
    /// The same as [`cast_ray_reference`].
    pub fn cast(&mut self, terrain: &Terrain, origin: Vec3, dir: Vec3) -> Option<f32> {
        if self.terrain != Some(*terrain) {
            *self = Self {
                terrain: Some(*terrain),
                ..Self::default()
            };
        }
        let cache = &mut self.cache;
        march(terrain, origin, dir, |p| {
            p[2] - terrain.surface_legacy_m(cache, p[0], p[1]) > 0.0
        })
    }
}

/// The fixed-step march and bisection, given whether a point is above the surface.
/// Both casters run this one function, so they visit the same points in the same order.
#[inline(always)]
fn march(
    terrain: &Terrain,
    origin: Vec3,
    dir: Vec3,
    mut is_above: impl FnMut(Vec3) -> bool,
) -> Option<f32> {
    let (zmin, zmax) = terrain.height_bounds_m();
    if dir[2] >= -1e-6 {
        // Level or upward: a height field below the camera cannot be hit.
        return None;
    }
    let down = -dir[2];
    let t0 = ((origin[2] - zmax) / down).max(0.0);
    let t1 = ((origin[2] - zmin) / down).min(MAX_TRACE_M);
    if t0 >= t1 {
        return None;
    }
    let horizontal = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
    let dt = (terrain.march_step_m() / horizontal.max(1e-6)).min(0.05);
    let mut ta = t0;
    if !is_above(at(origin, dir, ta)) {
        return Some(ta);
    }
    loop {
        let tb = (ta + dt).min(t1);
        if !is_above(at(origin, dir, tb)) {
            // Bisect [ta, tb]: ta above, tb below.
            let (mut lo, mut hi) = (ta, tb);
            for _ in 0..10 {
                let mid = 0.5 * (lo + hi);
                if is_above(at(origin, dir, mid)) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(0.5 * (lo + hi));
        }
        if tb >= t1 {
            return None;
        }
        ta = tb;
    }
}

#[inline(always)]
fn at(origin: Vec3, dir: Vec3, t: f32) -> Vec3 {
    [
        origin[0] + dir[0] * t,
        origin[1] + dir[1] * t,
        origin[2] + dir[2] * t,
    ]
}

/// The fast caster (same hits as [`cast_ray_reference`]); keep one and reuse it, its
/// caches are what makes it fast.
#[derive(Clone, Debug, Default)]
pub struct RayCaster {
    cache: SurfaceCache,
}

/// The padded tile the last sample fell in and the surface's upper bound over it.
#[derive(Clone, Copy)]
struct Tile {
    x: (f32, f32),
    y: (f32, f32),
    bound_m: f32,
}

impl Tile {
    // Contains nothing (every comparison with NaN fails), so the first sample looks up.
    const NONE: Tile = Tile {
        x: (f32::NAN, f32::NAN),
        y: (f32::NAN, f32::NAN),
        bound_m: f32::NAN,
    };

    #[inline(always)]
    fn contains(&self, p: Vec3) -> bool {
        p[0] >= self.x.0 && p[0] <= self.x.1 && p[1] >= self.y.0 && p[1] <= self.y.1
    }
}

impl RayCaster {
    /// A caster with empty caches.
    pub fn new() -> Self {
        Self::default()
    }

    /// The first intersection of the ray with `terrain`'s visible surface, exactly as
    /// [`cast_ray_reference`] finds it.
    pub fn cast(&mut self, terrain: &Terrain, origin: Vec3, dir: Vec3) -> Option<f32> {
        self.cache.bind(terrain);
        // One copy of the march per terrain, each with its height function inlined (a
        // const parameter, since a closure is one type however often it is inlined).
        const PAVEMENT: u8 = 0;
        const GRAVEL: u8 = 1;
        const GRASS: u8 = 2;
        const ROOTS: u8 = 3;
        const STEP: u8 = 4;
        const RAMP: u8 = 5;
        const TREES: u8 = 6;
        match terrain.kind() {
            TerrainKind::Pavement => self.cast_as::<PAVEMENT>(terrain, origin, dir),
            TerrainKind::Gravel => self.cast_as::<GRAVEL>(terrain, origin, dir),
            TerrainKind::Grass => self.cast_as::<GRASS>(terrain, origin, dir),
            TerrainKind::Roots => self.cast_as::<ROOTS>(terrain, origin, dir),
            TerrainKind::SigmoidStep => self.cast_as::<STEP>(terrain, origin, dir),
            TerrainKind::Ramp => self.cast_as::<RAMP>(terrain, origin, dir),
            TerrainKind::Trees => self.cast_as::<TREES>(terrain, origin, dir),
        }
    }

    /// The march for `terrain`, whose kind is `TerrainKind::ALL[K]`.
    fn cast_as<const K: u8>(&mut self, terrain: &Terrain, origin: Vec3, dir: Vec3) -> Option<f32> {
        let cache = &mut self.cache;
        let side = terrain.bound_tile_m();
        let mut tile = Tile::NONE;
        march(terrain, origin, dir, |p| {
            if !tile.contains(p) {
                tile = lookup_tile(terrain, cache, side, p);
            }
            // p[2] > bound ≥ height, so p[2] - height > 0 in floats too: the reference
            // would call this point above. Otherwise (or NaN) ask the surface.
            p[2] > tile.bound_m || above_surface::<K>(terrain, cache, p)
        })
    }

    /// The surface cache (bound to the terrain of the last cast), for further look-ups
    /// near a hit.
    pub(crate) fn cache(&mut self, terrain: &Terrain) -> &mut SurfaceCache {
        self.cache.bind(terrain);
        &mut self.cache
    }
}

/// The surface look-up, out of line so that the march's loop, which mostly skips it,
/// stays small and keeps its state in registers.
#[inline(never)]
fn above_surface<const K: u8>(terrain: &Terrain, cache: &mut SurfaceCache, p: Vec3) -> bool {
    let kind = TerrainKind::ALL[K as usize];
    p[2] - terrain.surface_of_kind_m(kind, cache, p[0], p[1]) > 0.0
}

/// Bounds a tile not in the cache yet (rare once a drive is under way), out of line so
/// the look-up of a known tile stays small.
#[cold]
#[inline(never)]
fn new_tile(
    terrain: &Terrain,
    cache: &mut SurfaceCache,
    key: (i32, i32),
    x: (f32, f32),
    y: (f32, f32),
) -> f32 {
    let b = terrain.upper_bound_m(cache, x, y);
    *cache.tiles.slot(key.0, key.1) = Some((key, b));
    b
}

#[inline(never)]
fn lookup_tile(terrain: &Terrain, cache: &mut SurfaceCache, side: f32, p: Vec3) -> Tile {
    let i = floor(p[0] / side) as i32;
    let j = floor(p[1] / side) as i32;
    let x = (
        i as f32 * side - TILE_PAD_M,
        (i + 1) as f32 * side + TILE_PAD_M,
    );
    let y = (
        j as f32 * side - TILE_PAD_M,
        (j + 1) as f32 * side + TILE_PAD_M,
    );
    let bound_m = match *cache.tiles.slot(i, j) {
        Some((key, b)) if key == (i, j) => b,
        _ => new_tile(terrain, cache, (i, j), x, y),
    };
    let tile = Tile { x, y, bound_m };
    if tile.contains(p) {
        tile
    } else {
        // Only for absurd coordinates (beyond f32's integer range): never skip there.
        Tile {
            bound_m: f32::INFINITY,
            ..tile
        }
    }
}
