//! Seeded random streams and lattice noise.
//!
//! Two kinds of randomness live here, on purpose kept apart:
//! - [`SimRng`], a sequential stream (PCG32) for per-frame sensor noise and faults;
//! - [`lattice_noise`], a *stateless* hash of (seed, lattice cell), so a terrain is a pure
//!   function of its seed and position: the ground does not change when the vehicle
//!   drives faster, drops a frame or looks at it twice.

use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg32;

/// A seeded sequential random stream.
#[derive(Clone, Debug)]
pub struct SimRng {
    inner: Pcg32,
    // Box–Muller yields normals in pairs; the second one is kept for the next call.
    spare_normal: Option<f32>,
}

impl SimRng {
    /// A stream determined entirely by `seed` and `stream` (independent streams for
    /// independent purposes, so turning faults on does not change the range noise).
    pub fn new(seed: u64, stream: u64) -> Self {
        let mixed = splitmix64(seed ^ splitmix64(stream.wrapping_add(0x9E37_79B9_7F4A_7C15)));
        Self {
            inner: Pcg32::seed_from_u64(mixed),
            spare_normal: None,
        }
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f32 {
        // 24 random bits: every value is exactly representable and < 1.
        (self.inner.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// Uniform in [lo, hi).
    pub fn uniform_in(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in [0, n) (n > 0; returns 0 for n = 0).
    pub fn below(&mut self, n: u32) -> u32 {
        if n == 0 {
            return 0;
        }
        // Lemire's multiply-shift; the tiny bias (< n / 2^32) is irrelevant here.
        ((u64::from(self.inner.next_u32()) * u64::from(n)) >> 32) as u32
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f32) -> bool {
        p > 0.0 && self.uniform() < p
    }

    /// Standard normal N(0, 1) (Box–Muller).
    pub fn normal(&mut self) -> f32 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        // 1 - u is in (0, 1], so the logarithm is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (core::f32::consts::TAU * u2).sin_cos();
        self.spare_normal = Some(r * s);
        r * c
    }

    /// Exponential with the given mean.
    pub fn exponential(&mut self, mean: f32) -> f32 {
        -mean * (1.0 - self.uniform()).ln()
    }
}

/// SplitMix64 finaliser: a well-mixed 64-bit hash.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A hash of a lattice cell, distinct per `salt` (one salt per noise layer).
pub fn lattice_hash(seed: u64, salt: u32, i: i32, j: i32) -> u64 {
    let key = (u64::from(i as u32) << 32) | u64::from(j as u32);
    splitmix64(seed ^ splitmix64(key ^ (u64::from(salt) << 17).rotate_left(29)))
}

/// A value in [-1, 1] for a lattice cell.
pub fn lattice_value(seed: u64, salt: u32, i: i32, j: i32) -> f32 {
    ((lattice_hash(seed, salt, i, j) >> 40) as f32 * (2.0 / 16_777_216.0)) - 1.0
}

/// A value in [0, 1) for a lattice cell (further draws: vary `salt`).
pub fn lattice_unit(seed: u64, salt: u32, i: i32, j: i32) -> f32 {
    (lattice_hash(seed, salt, i, j) >> 40) as f32 * (1.0 / 16_777_216.0)
}

/// Smooth value noise in [-1, 1] with lattice spacing `scale_m`: bilinear blend of
/// lattice values with a quintic fade, so it is C² and its range stays within [-1, 1]
/// (the ray caster relies on that bound).
pub fn lattice_noise(seed: u64, salt: u32, x_m: f32, y_m: f32, scale_m: f32) -> f32 {
    let (i, j, tu, tv) = lattice_cell(x_m, y_m, scale_m);
    blend(corner_values(seed, salt, i, j), tu, tv)
}

/// The four lattice values of the last lattice cells one noise layer was evaluated in
/// (direct-mapped by the cell's index mod 8 in each direction, so neighbouring cells do
/// not evict each other): a ray march and its neighbours look up the same cells many
/// times, and the hashes are most of the cost of the noise.
#[derive(Clone, Copy, Debug)]
pub(crate) struct NoiseCell {
    slots: [NoiseSlot; 64],
    /// floor(u), floor(v) of the last look-up and its slot: the next look-up is most
    /// often in the same cell, which `last.0 <= u < last.0 + 1` (and for v) proves
    /// without a floor.
    last: (f32, f32, usize),
}

impl Default for NoiseCell {
    fn default() -> Self {
        Self {
            slots: [NoiseSlot::default(); 64],
            // NaN: no point is in this cell.
            last: (f32::NAN, f32::NAN, 0),
        }
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct NoiseSlot {
    key: Option<(i32, i32)>,
    values: [f32; 4],
}

/// [`lattice_noise`] through a [`NoiseCell`]: the same arithmetic on the same values, so
/// bit for bit the same result (the cell must only ever be used with one seed and salt).
#[inline(always)]
pub(crate) fn lattice_noise_cached(
    cell: &mut NoiseCell,
    seed: u64,
    salt: u32,
    x_m: f32,
    y_m: f32,
    scale_m: f32,
) -> f32 {
    let u = x_m / scale_m;
    let v = y_m / scale_m;
    let (fu, fv, k) = cell.last;
    // fu is an integer below 2^24 here, so fu + 1 is exact and floor(u) == fu.
    if u >= fu && u < fu + 1.0 && v >= fv && v < fv + 1.0 {
        return blend(cell.slots[k].values, fade(u - fu), fade(v - fv));
    }
    let fu = floor(u);
    let fv = floor(v);
    let (i, j) = (fu as i32, fv as i32);
    let k = ((i & 7) | ((j & 7) << 3)) as usize;
    let slot = &mut cell.slots[k];
    if slot.key != Some((i, j)) {
        fill_slot(slot, seed, salt, i, j);
    }
    // Remembered only while fu + 1 is exact; otherwise forgotten, as slot k may just
    // have been refilled under the cell `last` points to.
    cell.last = if fu.abs() < 16_777_216.0 && fv.abs() < 16_777_216.0 {
        (fu, fv, k)
    } else {
        (f32::NAN, f32::NAN, 0)
    };
    blend(slot.values, fade(u - fu), fade(v - fv))
}

// Out of line: the hashes are the rare path, and keeping them out keeps the hit path
// small enough to inline into the height functions.
#[cold]
#[inline(never)]
fn fill_slot(slot: &mut NoiseSlot, seed: u64, salt: u32, i: i32, j: i32) {
    slot.values = corner_values(seed, salt, i, j);
    slot.key = Some((i, j));
}

/// An upper bound of `lattice_noise(seed, salt, x, y, scale_m)` over every float point
/// with `x_lo <= x <= x_hi`, `y_lo <= y <= y_hi`: the noise is a convex blend of the
/// corner values of its cell, and `floor(x / scale)` is monotonic in `x`, so the largest
/// lattice value of the covered cells bounds it (up to a rounding of a few ulps, which
/// the caller's margin absorbs). Returns 1 when the box covers too many cells to be
/// worth it.
pub(crate) fn lattice_noise_max(
    seed: u64,
    salt: u32,
    (x_lo, x_hi): (f32, f32),
    (y_lo, y_hi): (f32, f32),
    scale_m: f32,
) -> f32 {
    let i_lo = floor(x_lo / scale_m) as i32;
    let i_hi = floor(x_hi / scale_m) as i32 + 1;
    let j_lo = floor(y_lo / scale_m) as i32;
    let j_hi = floor(y_hi / scale_m) as i32 + 1;
    if !(x_lo <= x_hi && y_lo <= y_hi) || (i_hi - i_lo + 1) * (j_hi - j_lo + 1) > 25 {
        return 1.0;
    }
    let mut m = -1.0f32;
    for i in i_lo..=i_hi {
        for j in j_lo..=j_hi {
            m = m.max(lattice_value(seed, salt, i, j));
        }
    }
    m
}

#[inline]
fn lattice_cell(x_m: f32, y_m: f32, scale_m: f32) -> (i32, i32, f32, f32) {
    let u = x_m / scale_m;
    let v = y_m / scale_m;
    let fu = floor(u);
    let fv = floor(v);
    (fu as i32, fv as i32, fade(u - fu), fade(v - fv))
}

#[inline]
fn corner_values(seed: u64, salt: u32, i: i32, j: i32) -> [f32; 4] {
    [
        lattice_value(seed, salt, i, j),
        lattice_value(seed, salt, i + 1, j),
        lattice_value(seed, salt, i, j + 1),
        lattice_value(seed, salt, i + 1, j + 1),
    ]
}

#[inline]
fn blend([a, b, c, d]: [f32; 4], tu: f32, tv: f32) -> f32 {
    let ab = a + (b - a) * tu;
    let cd = c + (d - c) * tu;
    ab + (cd - ab) * tv
}

/// `x.floor()`, bit for bit, without a library call: x86-64 without SSE4.1 has no
/// rounding instruction, and `floorf` was a tenth of the simulator's time.
#[inline(always)]
pub(crate) fn floor(x: f32) -> f32 {
    // Below 2^23 in magnitude, adding ±2^23 (same sign) leaves no fraction bits, so
    // (x + c) - c is x rounded to an integer, exactly; one step down if that rounded up.
    // From 2^23 on a float is an integer (or not finite) and its own floor; zero keeps
    // its sign that way too.
    if x.abs() < 8_388_608.0 && x != 0.0 {
        let c = 8_388_608.0f32.copysign(x);
        let r = (x + c) - c;
        if r > x {
            r - 1.0
        } else {
            r
        }
    } else {
        x
    }
}

fn fade(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream() {
        let mut a = SimRng::new(7, 1);
        let mut b = SimRng::new(7, 1);
        for _ in 0..100 {
            assert_eq!(a.uniform().to_bits(), b.uniform().to_bits());
        }
        let mut c = SimRng::new(7, 2);
        let same = (0..100).filter(|_| a.uniform() == c.uniform()).count();
        assert!(same < 5);
    }

    #[test]
    fn normal_moments() {
        // Reference: the standard normal's mean 0 and variance 1, f64 two-pass.
        let mut rng = SimRng::new(42, 0);
        let xs: Vec<f64> = (0..200_000).map(|_| f64::from(rng.normal())).collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "var {var}");
    }

    #[test]
    fn fast_floor_is_floor() {
        let specials = [
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            8_388_607.5,
            -8_388_607.5,
        ];
        let mut xs: Vec<f32> = specials.to_vec();
        xs.extend([
            8_388_608.0,
            -8_388_609.0,
            1e30,
            -1e30,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ]);
        xs.extend([f32::MIN_POSITIVE, -f32::MIN_POSITIVE, 1e-45, -1e-45]);
        for k in 0..200_000 {
            let x = (k as f32 - 100_000.0) * 0.003_7;
            let up = f32::from_bits(x.to_bits() + 1);
            let down = f32::from_bits(x.to_bits().saturating_sub(1));
            xs.extend([x, up, down]);
        }
        for x in xs {
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "{x:e}");
        }
        assert!(floor(f32::NAN).is_nan());
    }

    #[test]
    fn noise_is_bounded_and_continuous() {
        for k in 0..10_000 {
            let x = k as f32 * 0.0137 - 50.0;
            let y = k as f32 * -0.0071 + 3.0;
            let n = lattice_noise(3, 1, x, y, 0.05);
            assert!((-1.0..=1.0).contains(&n));
            let n2 = lattice_noise(3, 1, x + 1e-4, y, 0.05);
            assert!((n - n2).abs() < 0.02);
        }
    }
}
