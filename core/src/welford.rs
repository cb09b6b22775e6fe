//! Streaming accumulators: the per-cell state of a grid.

use glam::Vec3A;

use crate::grid::INGEST_BLOCK;

/// What a grid cell accumulates. A grid is generic over this trait so that the
/// roughness cell ([`Welford`]) and other cells (e.g. plane moments for slope)
/// share one grid implementation.
pub trait Accumulator: Copy {
    /// The state of a cell that has seen no point.
    const EMPTY: Self;

    /// Adds one map-frame point (metres). Returns `false`, changing nothing, when the
    /// point cannot be taken (a non-finite coordinate, or the cell's count is full).
    fn push_point(&mut self, point_m: Vec3A) -> bool;

    /// Folds `other` into `self`, as if every point of `other` had been pushed here.
    /// Returns `false`, changing nothing, if the combined count would overflow.
    fn merge(&mut self, other: &Self) -> bool;

    /// Number of points accumulated.
    fn count(&self) -> u32;

    /// Mean elevation (map-frame z, metres), `None` when empty.
    fn mean_elevation_m(&self) -> Option<f32>;

    /// The spread that defines roughness (metres): for [`Welford`] the sample standard
    /// deviation of elevation. `None` below 2 points.
    fn roughness_std_m(&self) -> Option<f32>;

    /// Adds a block of map-frame points (metres) in order: point `i` goes to
    /// `cells[slots[i]]`. Returns `(accepted, cell_full)`; a slot outside `cells` is
    /// neither (the grid counts it). The grid's ingest calls this once per block of
    /// [`crate::grid::INGEST_BLOCK`] points; the default is one [`Accumulator::push_point`]
    /// each, and an accumulator may do better (see [`Welford`]'s).
    fn push_block(
        cells: &mut [Self],
        slots: &[u32],
        x_m: &[f32],
        y_m: &[f32],
        z_m: &[f32],
    ) -> (u64, u64) {
        let (mut accepted, mut full) = (0, 0);
        for (((&slot, &x), &y), &z) in slots.iter().zip(x_m).zip(y_m).zip(z_m) {
            if let Some(cell) = cells.get_mut(slot as usize) {
                if cell.push_point(Vec3A::new(x, y, z)) {
                    accepted += 1;
                } else {
                    full += 1;
                }
            }
        }
        (accepted, full)
    }
}

/// Welford's streaming mean and variance of elevations (one grid cell).
///
/// Values are accumulated relative to a *shift*, the first value the cell received.
/// Welford's update is stable against cancellation, but in `f32` the running mean of
/// values near 1000 m is only resolved to ~60 µm, and that rounding leaks into M2 when
/// the spread is millimetres. Shifting by a sample keeps every stored quantity of the
/// order of the spread itself (the "shifted data" variance algorithm), so precision
/// does not depend on where the map origin is.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Welford {
    count: u32,
    shift_m: f32,
    mean_rel_m: f32,
    m2_m2: f32,
}

impl Default for Welford {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Welford {
    /// No samples.
    pub const EMPTY: Self = Self {
        count: 0,
        shift_m: 0.0,
        mean_rel_m: 0.0,
        m2_m2: 0.0,
    };

    /// An empty accumulator.
    pub const fn new() -> Self {
        Self::EMPTY
    }

    /// Adds one elevation (metres). Returns `false`, changing nothing, for a non-finite
    /// value or when the count is already `u32::MAX`.
    #[inline]
    pub fn push(&mut self, elevation_m: f32) -> bool {
        matches!(self.push_counted(elevation_m), Pushed::Accepted)
    }

    /// [`Welford::push`], saying why a sample was refused.
    #[inline(always)]
    fn push_counted(&mut self, elevation_m: f32) -> Pushed {
        if !elevation_m.is_finite() {
            return Pushed::NonFinite;
        }
        if self.count == u32::MAX {
            return Pushed::Full;
        }
        self.add_unchecked(elevation_m);
        Pushed::Accepted
    }

    /// Welford's update without [`Welford::push`]'s checks: the caller knows that
    /// `elevation_m` is finite and that the count has room. The first sample becomes
    /// the shift without a branch: with the shift equal to the sample, `x`, `delta`
    /// and the updates are all zero, exactly the empty cell's fields.
    #[inline(always)]
    fn add_unchecked(&mut self, elevation_m: f32) {
        // No branch (nor a select, which the compiler turns back into one): a branch
        // here is mispredicted on the first point of every cell of a large grid, and
        // a mispredict also drops the cache misses in flight. An empty cell's fields
        // are all +0.0 (`EMPTY`, and `from_parts` refuses anything else), so OR-ing
        // the sample's bits in under a mask sets the shift exactly when empty.
        let first = 0_u32.wrapping_sub(u32::from(self.count == 0));
        let shift_m = f32::from_bits(self.shift_m.to_bits() | (elevation_m.to_bits() & first));
        let x = elevation_m - shift_m;
        let count = self.count.wrapping_add(1);
        let delta = x - self.mean_rel_m;
        let mean_rel_m = self.mean_rel_m + delta / count as f32;
        self.m2_m2 += delta * (x - mean_rel_m);
        self.mean_rel_m = mean_rel_m;
        self.shift_m = shift_m;
        self.count = count;
    }

    /// Chan et al.'s pairwise combination: the result equals pushing every sample of
    /// `other` into `self` (to rounding). Computed in `f64`: merges are rare (tiles,
    /// threads, map scrolls), so precision is cheap here. Returns `false`, changing
    /// nothing, if the combined count would overflow `u32`.
    pub fn merge(&mut self, other: &Self) -> bool {
        if other.count == 0 {
            return true;
        }
        if self.count == 0 {
            *self = *other;
            return true;
        }
        self.merge_parts(
            other.count,
            f64::from(other.shift_m),
            f64::from(other.mean_rel_m),
            f64::from(other.m2_m2),
        )
    }

    /// Chan's combination with a non-empty `self` and a group of `n_b` samples whose
    /// mean is `shift_b + mean_rel_b` and whose M2 is `m2_b`, all in `f64`.
    fn merge_parts(&mut self, n_b: u32, shift_b: f64, mean_rel_b: f64, m2_b: f64) -> bool {
        let Some(total) = self.count.checked_add(n_b) else {
            return false;
        };
        let n_a = f64::from(self.count);
        let n_b = f64::from(n_b);
        let n = f64::from(total);
        // Other's mean, expressed relative to our shift.
        let mean_b = (shift_b - f64::from(self.shift_m)) + mean_rel_b;
        let mean_a = f64::from(self.mean_rel_m);
        let delta = mean_b - mean_a;
        let mean = mean_a + delta * (n_b / n);
        let m2 = f64::from(self.m2_m2) + m2_b + delta * delta * (n_a * n_b / n);
        self.count = total;
        self.mean_rel_m = mean as f32;
        self.m2_m2 = m2 as f32;
        true
    }

    /// Folds in a run of samples bound for this cell the careful way (see
    /// [`push_runs`], which takes it for a run with a non-finite sample or one past a
    /// full count): non-finite samples are skipped, samples past a full count are
    /// refused, the others are summed about the first accepted one in `f64` and
    /// folded in once. Returns `(accepted, full)`.
    #[inline(never)]
    fn push_run(&mut self, run: &[f32]) -> (u32, u32) {
        let room = u32::MAX - self.count;
        let (mut k, mut full) = (0_u32, 0_u32);
        let (mut first_m, mut s1, mut s2) = (0.0_f32, 0.0_f64, 0.0_f64);
        for &z in run {
            if !z.is_finite() {
                continue;
            }
            if k == room {
                full += 1;
                continue;
            }
            if k == 0 {
                first_m = z;
            }
            let d = f64::from(z) - f64::from(first_m);
            k += 1;
            s1 += d;
            s2 += d * d;
        }
        self.fold_run(k, first_m, s1, s2);
        (k, full)
    }

    /// Folds `k` samples, the first `first_m`, whose differences from the first sum
    /// to `s1` and whose squared differences sum to `s2` (the caller has checked that
    /// the count has room and that the samples are finite).
    fn fold_run(&mut self, k: u32, first_m: f32, s1: f64, s2: f64) {
        if k > 0 {
            self.fold_sums(k, first_m, s1, s2);
        }
    }

    /// Adds `k` ≥ 1 finite samples given as sums about the first of them, `first_m`:
    /// `s1 = Σ (xᵢ − first)` and `s2 = Σ (xᵢ − first)²`; the count has room for them.
    ///
    /// With eᵢ = xᵢ − ē the deviations of the new samples from the cell's mean ē,
    /// the combined mean is ē + Σe / n and M2 grows by Σe² − (Σe)² / n (Chan et
    /// al.'s pairwise formula, written with the group's sums instead of its mean, so
    /// one division serves the mean and M2). Σe and Σe² follow from `s1`, `s2` and
    /// D = first − ē: Σe = kD + s1, Σe² = kD² + 2D·s1 + s2. All in `f64`, about the
    /// cell's shift; an empty cell takes `first_m` as its shift (OR-ed in under a
    /// mask, as in [`Welford::add_unchecked`]), where D = 0 and this is the run's
    /// own mean and M2.
    #[inline(always)]
    fn fold_sums(&mut self, k: u32, first_m: f32, s1: f64, s2: f64) {
        let first = 0_u32.wrapping_sub(u32::from(self.count == 0));
        let shift_m = f32::from_bits(self.shift_m.to_bits() | (first_m.to_bits() & first));
        let count = self.count.wrapping_add(k);
        let mean_a = f64::from(self.mean_rel_m);
        let d = (f64::from(first_m) - f64::from(shift_m)) - mean_a;
        let kf = f64::from(k);
        let e1 = kf * d + s1;
        let e2 = (kf * d + 2.0 * s1) * d + s2;
        let inv_n = 1.0 / f64::from(count);
        let mean = mean_a + e1 * inv_n;
        let m2 = f64::from(self.m2_m2) + (e2 - e1 * (e1 * inv_n));
        self.count = count;
        self.shift_m = shift_m;
        self.mean_rel_m = mean as f32;
        // M2 only grows in exact arithmetic; clamp rounding.
        self.m2_m2 = m2.max(0.0) as f32;
    }

    /// Number of samples.
    #[inline]
    pub const fn count(&self) -> u32 {
        self.count
    }

    /// Mean (metres), `None` when empty.
    pub fn mean(&self) -> Option<f32> {
        (self.count > 0).then_some(self.shift_m + self.mean_rel_m)
    }

    /// Sample variance with Bessel's correction, Σ(e − ē)² / (n − 1) (m²);
    /// `None` below 2 samples.
    pub fn variance(&self) -> Option<f32> {
        if self.count < 2 {
            return None;
        }
        // M2 is a sum of non-negative terms in exact arithmetic; clamp rounding.
        Some((self.m2_m2 / (self.count - 1) as f32).max(0.0))
    }

    /// Sample standard deviation (metres); `None` below 2 samples.
    pub fn std(&self) -> Option<f32> {
        self.variance().map(libm::sqrtf)
    }
}

impl Accumulator for Welford {
    const EMPTY: Self = Welford::EMPTY;

    #[inline]
    fn push_point(&mut self, point_m: Vec3A) -> bool {
        self.push(point_m.z)
    }

    fn merge(&mut self, other: &Self) -> bool {
        Welford::merge(self, other)
    }

    #[inline]
    fn count(&self) -> u32 {
        self.count
    }

    fn mean_elevation_m(&self) -> Option<f32> {
        self.mean()
    }

    fn roughness_std_m(&self) -> Option<f32> {
        self.std()
    }

    /// Two paths, chosen per block by a vectorised scan for neighbours in the same
    /// cell and for non-finite elevations. Blocks with neither, or with only a few
    /// neighbours in one cell (scattered points: a survey, a random cloud), take a
    /// per-point update whose only check is the full count, a branch that is never
    /// taken in practice; it has no branch on the data, so on a grid larger than the
    /// cache the misses of many points overlap. Blocks with many consecutive points
    /// in one cell (an SR4000 frame in row order puts several neighbouring pixels in
    /// one cell), and blocks with a non-finite elevation, sum each run in registers
    /// and fold it into its cell once, by Chan's combination; that removes the
    /// store-to-load chain through the cell (and its divide) from every point of a
    /// run.
    // Inlined into the grid's ingest (see `Grid::ingest_points`).
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    fn push_block(
        cells: &mut [Self],
        slots: &[u32],
        _x_m: &[f32],
        _y_m: &[f32],
        z_m: &[f32],
    ) -> (u64, u64) {
        match Welford::push_block_unless_scattered(cells, slots, z_m) {
            BlockOutcome::Pushed(accepted, full) => (accepted, full),
            BlockOutcome::Scattered { in_cells } => push_scattered(cells, slots, z_m, in_cells),
        }
    }
}

impl Welford {
    /// [`Accumulator::push_block`] for every block but a scattered one, which it
    /// leaves to the caller: the hook for a hosted crate's vector code (the `ri`
    /// crate's AVX-512 update), which then shares this function's choice of path.
    ///
    /// A block is scattered when every slot below `cells.len()` has a finite
    /// elevation, fewer than 8 of them repeat the slot before them, and its first two
    /// points are not in one cell. For such a block nothing is
    /// done, and the caller must do what the portable update does, bit for bit: push
    /// each point into `cells[slot]` in order with Welford's step ([`Welford::push`]'s
    /// arithmetic), skip a cell whose count is `u32::MAX`, and count `(accepted,
    /// cell_full)`. Any other block (runs of one cell, a non-finite elevation) is
    /// pushed here.
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    pub fn push_block_unless_scattered(
        cells: &mut [Self],
        slots: &[u32],
        z_m: &[f32],
    ) -> BlockOutcome {
        let pushed = |(accepted, full)| BlockOutcome::Pushed(accepted, full);
        let n = slots.len().min(z_m.len());
        let (slots, z_m) = (slots.get(..n).unwrap_or(&[]), z_m.get(..n).unwrap_or(&[]));
        // Slots at or above `len` are no cell (codes for "no cell" often neighbour
        // each other and do not count). A `u32` bound keeps the scan in 32-bit lanes;
        // a grid with more cells than that never passes codes here.
        let len = u32::try_from(cells.len()).unwrap_or(u32::MAX);
        // A block that starts with a run (a camera row) has runs: skip the scans.
        if let [a, b, ..] = *slots {
            if a == b && a < len {
                return pushed(push_runs(cells, slots, z_m));
            }
        }
        // One scan, in 32-bit lanes (a count in `u32`: a call of 2³² points or more
        // takes the run path, which takes any length).
        let (Some((&last, firsts)), Some(&last_z)) = (slots.split_last(), z_m.last()) else {
            return pushed((0, 0));
        };
        if u32::try_from(slots.len()).is_err() {
            return pushed(push_runs(cells, slots, z_m));
        }
        let last_cell = last < len;
        let mut in_cells = u32::from(last_cell);
        let mut non_finite = u32::from(last_cell & !last_z.is_finite());
        let mut repeats = 0_u32;
        let nexts = slots.get(1..).unwrap_or(&[]);
        for ((&slot, &next), &z) in firsts.iter().zip(nexts).zip(z_m) {
            let cell = slot < len;
            in_cells += u32::from(cell);
            non_finite |= u32::from(cell & !z.is_finite());
            repeats += u32::from(cell & (slot == next));
        }
        if non_finite != 0 || repeats >= RUNS_FROM_REPEATS {
            return pushed(push_runs(cells, slots, z_m));
        }
        BlockOutcome::Scattered {
            in_cells: u64::from(in_cells),
        }
    }
}

/// Points in the same cell as the point before them, from which a block takes the run
/// path. A few such pairs (a random cloud over a small grid has one every twenty
/// blocks) cost a store-to-load wait each on the per-point path, less than the run
/// path's scan; a camera row has dozens. (The two paths round differently in the last
/// bits, both well within the tests' tolerances against an f64 two-pass reference; 1
/// until 2026-12-15, so cells of blocks with 1 to 7 such pairs changed in their last
/// bits then.)
const RUNS_FROM_REPEATS: u32 = 8;

/// What [`Welford::push_block_unless_scattered`] did with a block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlockOutcome {
    /// Pushed (runs of one cell, or a non-finite elevation): `(accepted, cell_full)`.
    Pushed(u64, u64),
    /// Scattered, and nothing done: `in_cells` of its slots are cells (the others
    /// are codes, no cell); the caller pushes it point by point.
    Scattered {
        /// Slots below the cell count.
        in_cells: u64,
    },
}

/// The portable update of a scattered block (see
/// [`Welford::push_block_unless_scattered`]).
#[cfg_attr(target_arch = "x86_64", inline(always))]
fn push_scattered(cells: &mut [Welford], slots: &[u32], z_m: &[f32], in_cells: u64) -> (u64, u64) {
    let len = u32::try_from(cells.len()).unwrap_or(u32::MAX);
    if len > TOUCH_ABOVE_CELLS {
        // A grid larger than the cache: touch every cell of the block first. The
        // loads are independent, so their misses overlap (the updates' chains
        // would let fewer be in flight); the updates then hit L1. What the loads
        // find also rules out a full count for the whole block.
        // (`usize`, so that the index is provably in bounds: no check per slot.)
        let last = cells.len().saturating_sub(1);
        // The OR of the counts bounds the largest from above, for one
        // instruction a cell.
        let mut most = 0_u32;
        for &slot in slots {
            // Codes touch the last cell: no branch on them here.
            if let Some(cell) = cells.get((slot as usize).min(last)) {
                most |= cell.count;
            }
        }
        if u64::from(most) + (slots.len() as u64) < u64::from(u32::MAX) {
            for (&slot, &z) in slots.iter().zip(z_m) {
                if let Some(cell) = cells.get_mut(slot as usize) {
                    cell.add_unchecked(z);
                }
            }
            return (in_cells, 0);
        }
    }
    let mut full = 0_u64;
    for (&slot, &z) in slots.iter().zip(z_m) {
        // Besides the codes, every slot is a cell here.
        if let Some(cell) = cells.get_mut(slot as usize) {
            if cell.count == u32::MAX {
                full += 1;
            } else {
                cell.add_unchecked(z);
            }
        }
    }
    (in_cells - full, full)
}

/// Cells (16 B each) above which [`Welford::push_block`] touches a block's cells
/// before updating them: 1 MiB, half of a core's L2 on the machines measured; below
/// it the cells stay in cache and the touch would only cost instructions.
const TOUCH_ABOVE_CELLS: u32 = 1 << 16;

/// [`Welford::push_block`] of a block with runs: each maximal run of one slot is
/// summed in registers as the scan goes, and folded into its cell once.
///
/// No store to a cell inside a run: the differences from the run's first sample and
/// their squares add up in `f64` registers (an `f32` difference squared is exact
/// there), four samples at a time while all four are in the run, and at its end
/// [`Welford::fold_sums`] merges them into the cell with a single division. A run with
/// a non-finite sample, or one that does not fit in the cell's count, takes
/// [`Welford::push_run`]'s careful path instead; both show in the sums (a non-finite
/// sample makes them non-finite), so the common case pays no check per sample.
#[inline(never)]
fn push_runs(cells: &mut [Welford], slots: &[u32], z_m: &[f32]) -> (u64, u64) {
    let (mut accepted, mut full) = (0_u64, 0_u64);
    // Chunks of a block (the grid's calls are one chunk): a run's length fits `u32`.
    for (s, z) in slots.chunks(INGEST_BLOCK).zip(z_m.chunks(INGEST_BLOCK)) {
        let (a, f) = push_runs_chunk(cells, s, z);
        accepted += a;
        full += f;
    }
    (accepted, full)
}

/// [`push_runs`] over at most [`INGEST_BLOCK`] samples.
#[inline(always)]
fn push_runs_chunk(cells: &mut [Welford], slots: &[u32], z_m: &[f32]) -> (u64, u64) {
    let n = slots.len().min(z_m.len());
    let (slots, z_m) = (slots.get(..n).unwrap_or(&[]), z_m.get(..n).unwrap_or(&[]));
    let (mut accepted, mut full) = (0_u64, 0_u64);
    let mut i = 0;
    while let (Some(&slot), Some(&first_m)) = (slots.get(i), z_m.get(i)) {
        let first = f64::from(first_m);
        // Two lanes of sums (even and odd samples of the run), so that neighbouring
        // samples do not wait for each other; written lane by lane, so that the
        // compiler keeps each pair in one vector register (a pair's two slots
        // compare as one `u64`, its elevations widen with one conversion).
        // (A sample alone, common in a scattered block with one pair of neighbours,
        // skips the pair loop.)
        let (j_pairs, [s1a, s1b, s2a, s2b]) = if slots.get(i + 1) == Some(&slot) {
            run_pairs(slots, z_m, i + 1, slot, first)
        } else {
            (i + 1, [0.0; 4])
        };
        let mut j = j_pairs;
        // The pair that ended the run may still begin with one of its samples.
        let mut s1 = s1a + s1b;
        let mut s2 = s2a + s2b;
        if let (Some(&a), Some(&u)) = (slots.get(j), z_m.get(j)) {
            if a == slot {
                let du = f64::from(u) - first;
                s1 += du;
                s2 += du * du;
                j += 1;
            }
        }
        let start = i;
        i = j;
        let Some(cell) = cells.get_mut(slot as usize) else {
            continue;
        };
        // At most a block: exact in `u32`.
        let k = j.wrapping_sub(start) as u32;
        // Finite sums of finite differences mean every sample is finite (an infinite
        // or NaN sample leaves an infinite or NaN sum; squares of `f32` differences
        // cannot overflow `f64`).
        let t = first + s1 + s2;
        if t.is_finite() && k <= u32::MAX - cell.count {
            cell.fold_sums(k, first_m, s1, s2);
            accepted += u64::from(k);
        } else {
            let (a, f) = cell.push_run(z_m.get(start..j).unwrap_or(&[]));
            accepted += u64::from(a);
            full += u64::from(f);
        }
    }
    (accepted, full)
}

/// The pairs of a run from `j` on: sums of differences from `first` and of their
/// squares, two lanes (even and odd samples); returns where the pairs end and
/// `[Σ even, Σ odd, Σ² even, Σ² odd]`.
///
/// Written lane by lane, so that the compiler holds each pair in one vector register:
/// a pair's two slots compare as one `u64` and its elevations widen with one
/// conversion.
#[inline(always)]
fn run_pairs(slots: &[u32], z_m: &[f32], j: usize, slot: u32, first: f64) -> (usize, [f64; 4]) {
    let (mut s1, mut s2) = ([0.0_f64; 2], [0.0_f64; 2]);
    let pair_key = u64::from(slot) | (u64::from(slot) << 32);
    let mut end = j;
    let slot_pairs = slots.get(j..).unwrap_or(&[]).chunks_exact(2);
    let z_pairs = z_m.get(j..).unwrap_or(&[]).chunks_exact(2);
    for (sp, zp) in slot_pairs.zip(z_pairs) {
        let (&[a, b], &[u, v]) = (sp, zp) else {
            break;
        };
        if (u64::from(a) | (u64::from(b) << 32)) != pair_key {
            break;
        }
        let (du, dv) = (f64::from(u) - first, f64::from(v) - first);
        s1[0] += du;
        s1[1] += dv;
        s2[0] += du * du;
        s2[1] += dv * dv;
        end += 2;
    }
    // Through `black_box`, an identity: without it the compiler pairs each lane's Σ
    // with its Σ² (the shape the fold after the loop uses) and the loop goes back to
    // one sample at a time, 17 instructions a pair instead of 8 (callgrind). Only
    // speed depends on it.
    (end, core::hint::black_box([s1[0], s1[1], s2[0], s2[1]]))
}

/// What [`Welford::push_counted`] did with a sample.
#[derive(Clone, Copy)]
enum Pushed {
    Accepted,
    Full,
    NonFinite,
}

/// Welford's mean and variance in `f64`: the cell of file maps (surveys), where one
/// cell may hold millions of points at UTM-sized coordinates and the result must agree
/// with an `f64` two-pass reference to 1e-6. The vehicle keeps the smaller [`Welford`].
///
/// Like [`Welford`], values are accumulated relative to the first sample; in `f64`
/// that keeps ~1e-12 m of resolution at any elevation on Earth.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Welford64 {
    count: u32,
    shift_m: f64,
    mean_rel_m: f64,
    m2_m2: f64,
}

impl Default for Welford64 {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Welford64 {
    /// No samples.
    pub const EMPTY: Self = Self {
        count: 0,
        shift_m: 0.0,
        mean_rel_m: 0.0,
        m2_m2: 0.0,
    };

    /// Adds one elevation (metres). Returns `false`, changing nothing, for a non-finite
    /// value or when the count is already `u32::MAX`.
    #[inline]
    pub fn push(&mut self, elevation_m: f64) -> bool {
        if !elevation_m.is_finite() || self.count == u32::MAX {
            return false;
        }
        if self.count == 0 {
            self.shift_m = elevation_m;
        }
        let x = elevation_m - self.shift_m;
        self.count += 1;
        let delta = x - self.mean_rel_m;
        self.mean_rel_m += delta / f64::from(self.count);
        self.m2_m2 += delta * (x - self.mean_rel_m);
        true
    }

    /// Chan et al.'s pairwise combination (see [`Welford::merge`]). Returns `false`,
    /// changing nothing, if the combined count would overflow `u32`.
    pub fn merge(&mut self, other: &Self) -> bool {
        if other.count == 0 {
            return true;
        }
        if self.count == 0 {
            *self = *other;
            return true;
        }
        let Some(total) = self.count.checked_add(other.count) else {
            return false;
        };
        let n_a = f64::from(self.count);
        let n_b = f64::from(other.count);
        let n = f64::from(total);
        let mean_b = (other.shift_m - self.shift_m) + other.mean_rel_m;
        let delta = mean_b - self.mean_rel_m;
        self.mean_rel_m += delta * (n_b / n);
        self.m2_m2 += other.m2_m2 + delta * delta * (n_a * n_b / n);
        self.count = total;
        true
    }

    /// Number of samples.
    #[inline]
    pub const fn count(&self) -> u32 {
        self.count
    }

    /// Mean (metres), `None` when empty.
    pub fn mean(&self) -> Option<f64> {
        (self.count > 0).then_some(self.shift_m + self.mean_rel_m)
    }

    /// Sample variance (n − 1, m²); `None` below 2 samples.
    pub fn variance(&self) -> Option<f64> {
        if self.count < 2 {
            return None;
        }
        Some((self.m2_m2 / f64::from(self.count - 1)).max(0.0))
    }

    /// Sample standard deviation (metres); `None` below 2 samples.
    pub fn std(&self) -> Option<f64> {
        self.variance().map(libm::sqrt)
    }
}

impl Accumulator for Welford64 {
    const EMPTY: Self = Welford64::EMPTY;

    #[inline]
    fn push_point(&mut self, point_m: Vec3A) -> bool {
        self.push(f64::from(point_m.z))
    }

    fn merge(&mut self, other: &Self) -> bool {
        Welford64::merge(self, other)
    }

    #[inline]
    fn count(&self) -> u32 {
        self.count
    }

    fn mean_elevation_m(&self) -> Option<f32> {
        self.mean().map(|m| m as f32)
    }

    fn roughness_std_m(&self) -> Option<f32> {
        self.std().map(|s| s as f32)
    }
}

/// A cell's stored state as plain numbers, for front ends that move cells between
/// processes (Python pickles, Dask partial grids): `count`, `shift_m` (the first
/// sample, the shift every value is taken relative to), `mean_rel_m` (the mean relative
/// to the shift) and `m2_m2` (Σ (x − mean)²). [`Welford::from_parts`] and
/// [`Welford64::from_parts`] rebuild exactly the accumulator that gave them.
macro_rules! welford_parts {
    ($name:ident, $float:ty) => {
        impl $name {
            /// The stored state `(count, shift_m, mean_rel_m, m2_m2)`; see
            /// [`Self::from_parts`].
            pub const fn parts(&self) -> (u32, $float, $float, $float) {
                (self.count, self.shift_m, self.mean_rel_m, self.m2_m2)
            }

            /// Rebuilds an accumulator from [`Self::parts`], bit for bit. `None` for parts
            /// no sequence of pushes and merges can produce — a non-finite value, a
            /// negative M2, or a count of 0 with any other field non-zero — so that state
            /// read from a file or the network cannot turn into a NaN roughness.
            pub fn from_parts(
                count: u32,
                shift_m: $float,
                mean_rel_m: $float,
                m2_m2: $float,
            ) -> Option<Self> {
                let finite = shift_m.is_finite() && mean_rel_m.is_finite() && m2_m2.is_finite();
                if !finite || m2_m2 < 0.0 {
                    return None;
                }
                // An empty cell is all +0.0 bits: the first push ORs its sample's bits
                // into the shift, so a -0.0 there would hold the cell about -first.
                let zero_bits =
                    shift_m.to_bits() == 0 && mean_rel_m.to_bits() == 0 && m2_m2.to_bits() == 0;
                if count == 0 && !zero_bits {
                    return None;
                }
                Some(Self {
                    count,
                    shift_m,
                    mean_rel_m,
                    m2_m2,
                })
            }
        }
    };
}

welford_parts!(Welford, f32);
welford_parts!(Welford64, f64);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn below_two_samples_has_no_variance() {
        let mut w = Welford::new();
        assert_eq!(w.mean(), None);
        assert_eq!(w.std(), None);
        assert!(w.push(3.0));
        assert_eq!(w.mean(), Some(3.0));
        assert_eq!(w.variance(), None);
        assert!(w.push(5.0));
        // (3 - 4)² + (5 - 4)² over n − 1 = 1.
        assert_eq!(w.variance(), Some(2.0));
    }

    #[test]
    fn non_finite_is_refused_and_changes_nothing() {
        let mut w = Welford::new();
        w.push(1.0);
        w.push(2.0);
        let before = w;
        assert!(!w.push(f32::NAN));
        assert!(!w.push(f32::INFINITY));
        assert!(!w.push(f32::NEG_INFINITY));
        assert_eq!(w, before);
    }

    #[test]
    fn full_count_is_refused() {
        let mut w = Welford {
            count: u32::MAX,
            ..Welford::EMPTY
        };
        let before = w;
        assert!(!w.push(1.0));
        assert_eq!(w, before);
        let mut one = Welford::new();
        one.push(1.0);
        assert!(!w.merge(&one));
        assert_eq!(w, before);
    }

    #[test]
    fn a_run_stops_at_a_full_count() {
        // Two cells two and one short of full; a run of 5 into each, then one more.
        let near_full = |room: u32| Welford {
            count: u32::MAX - room,
            shift_m: 1.0,
            mean_rel_m: 0.0,
            m2_m2: 0.0,
        };
        let mut cells = [near_full(2), near_full(1)];
        let slots = [0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 0];
        let z = [1.0_f32; 11];
        let (accepted, full) = Welford::push_block(&mut cells, &slots, &z, &z, &z);
        assert_eq!((accepted, full), (3, 8));
        assert!(cells.iter().all(|c| c.count == u32::MAX));
        // A slot outside the cells is neither accepted nor full.
        let mut cells = [Welford::EMPTY];
        assert_eq!(Welford::push_block(&mut cells, &[7, 0], &z, &z, &z), (1, 0));
    }

    #[test]
    fn a_scattered_block_equals_pushing_each_sample() {
        // No neighbours in one cell: the check-free path. A full cell refuses its
        // point, a code is no cell, the first point of a cell becomes its shift.
        let mut cells = [
            Welford::EMPTY,
            Welford {
                count: u32::MAX,
                shift_m: 2.0,
                mean_rel_m: 0.0,
                m2_m2: 0.0,
            },
            Welford::EMPTY,
        ];
        let mut expected = cells;
        let slots = [0, 1, 2, u32::MAX, 0, 2, 0, u32::MAX - 1, 2];
        let z = [5.0, 1.0, -3.0, f32::NAN, 5.5, -3.25, 4.75, 9.0, -2.5];
        assert_eq!(Welford::push_block(&mut cells, &slots, &z, &z, &z), (6, 1));
        for (&slot, &v) in slots.iter().zip(&z) {
            if let Some(c) = expected.get_mut(slot as usize) {
                c.push(v);
            }
        }
        assert_eq!(cells, expected);
        // A non-finite elevation bound for a cell takes the careful path: skipped.
        let slots = [0, 2, 0];
        let z = [1.0, f32::INFINITY, 2.0];
        let before = cells;
        assert_eq!(Welford::push_block(&mut cells, &slots, &z, &z, &z), (2, 0));
        assert_eq!(cells[2], before[2]);
        assert_eq!(cells[0].count(), before[0].count() + 2);
        // The last sample is the non-finite one, or the last two are neighbours in
        // one cell (the scan's last lane is handled on its own).
        let before = cells;
        let z = [1.0, 2.0, f32::NAN];
        assert_eq!(
            Welford::push_block(&mut cells, &[2, 0, 2], &z, &z, &z),
            (2, 0)
        );
        assert_eq!(cells[2].count(), before[2].count() + 1);
        assert!(cells[2].std().is_some_and(f32::is_finite));
        let mut a = cells;
        let mut b = cells;
        let z = [1.5, 2.5, 3.5];
        assert_eq!(Welford::push_block(&mut a, &[0, 2, 2], &z, &z, &z), (3, 0));
        for (&slot, &v) in [0_usize, 2, 2].iter().zip(&z) {
            b[slot].push(v);
        }
        assert_eq!(a[2].count(), b[2].count());
        assert!((a[2].std().unwrap() - b[2].std().unwrap()).abs() < 1e-6);
        assert!((a[2].mean().unwrap() - b[2].mean().unwrap()).abs() < 1e-6);
        // A block that starts with a run, with a non-finite sample inside the run.
        let mut fresh = [Welford::EMPTY; 2];
        let slots = [1, 1, 1, 0];
        let z = [1.0, f32::NAN, 2.0, 3.0];
        assert_eq!(Welford::push_block(&mut fresh, &slots, &z, &z, &z), (3, 0));
        let mut one = Welford::new();
        assert!(one.push(1.0) && one.push(2.0));
        assert_eq!(fresh[1].count(), 2);
        assert!((fresh[1].std().unwrap() - one.std().unwrap()).abs() < 1e-7);
        assert_eq!(fresh[0].mean(), Some(3.0));
    }

    #[test]
    fn a_large_grid_touches_its_cells_and_still_equals_pushing_each_sample() {
        extern crate std;
        use std::vec;
        // More cells than TOUCH_ABOVE_CELLS: the touched path, and with a cell one
        // short of full among the block's, the checked path.
        let len = TOUCH_ABOVE_CELLS as usize + 1000;
        let mut cells = vec![Welford::EMPTY; len];
        let slots: [u32; 8] = [5, 66_000, 12, u32::MAX, 65_999, 5, 3, 66_000];
        let z = [0.5, -1.0, 2.0, 7.0, 3.5, 0.25, -0.5, -1.5];
        let mut expected = cells.clone();
        for (&slot, &v) in slots.iter().zip(&z) {
            if let Some(c) = expected.get_mut(slot as usize) {
                c.push(v);
            }
        }
        assert_eq!(Welford::push_block(&mut cells, &slots, &z, &z, &z), (7, 0));
        assert!(cells == expected);
        cells[12].count = u32::MAX - 1;
        expected[12].count = u32::MAX - 1;
        let twice = [12, 3, 12, 5];
        let z = [1.0, 2.0, 3.0, 4.0];
        for (&slot, &v) in twice.iter().zip(&z) {
            if let Some(c) = expected.get_mut(slot as usize) {
                c.push(v);
            }
        }
        assert_eq!(Welford::push_block(&mut cells, &twice, &z, &z, &z), (3, 1));
        assert!(cells == expected);
    }

    #[test]
    fn a_run_equals_pushing_each_sample() {
        let values: [f32; 9] = [
            350.01, 350.02, 349.99, 350.0, 350.04, 349.97, 350.0, 350.01, 350.03,
        ];
        let mut one_by_one = Welford::new();
        for &v in &values {
            assert!(one_by_one.push(v));
        }
        let mut cells = [Welford::EMPTY];
        // A first sample alone, then a run of the rest (the Chan fold of a run).
        assert_eq!(
            Welford::push_block(&mut cells, &[0], &values, &values, &values[..1]),
            (1, 0)
        );
        let rest = &values[1..];
        let slots = [0_u32; 8];
        assert_eq!(
            Welford::push_block(&mut cells, &slots, rest, rest, rest),
            (8, 0)
        );
        let (a, b) = (cells[0], one_by_one);
        assert_eq!(a.count(), b.count());
        assert!((a.mean().unwrap() - b.mean().unwrap()).abs() < 1e-4);
        assert!((a.std().unwrap() - b.std().unwrap()).abs() < 1e-6 * 0.03 + 1e-7);
    }

    #[test]
    fn merge_with_empty_is_identity() {
        let mut a = Welford::new();
        a.push(1.0);
        a.push(4.0);
        let before = a;
        assert!(a.merge(&Welford::EMPTY));
        assert_eq!(a, before);
        let mut e = Welford::EMPTY;
        assert!(e.merge(&before));
        assert_eq!(e, before);
    }

    #[test]
    fn welford64_keeps_micrometres_at_utm_elevations() {
        // Up to 10^6 elevations near 5 274 357 m with a 2 mm spread: f64 two-pass reference.
        let xs: [f64; 4] = [0.002, -0.002, 0.001, -0.001];
        let mut w = Welford64::EMPTY;
        let base = 5_274_357.123;
        // Reference: two passes over v − base, which is exact (Sterbenz), so its sums
        // do not lose the millimetres to the 5e6 offset as a plain sum of v would.
        // Miri interprets every instruction: 10^4 samples there, 10^6 natively.
        let n: usize = if cfg!(miri) { 10_000 } else { 1_000_000 };
        let mut d = [0.0_f64; 4];
        let mut sum_d = 0.0;
        for i in 0..n {
            let v = base + xs[i % 4];
            d[i % 4] = v - base;
            sum_d += v - base;
            assert!(w.push(v));
        }
        let mean_d = sum_d / n as f64;
        let ss: f64 = (0..n).map(|i| (d[i % 4] - mean_d).powi(2)).sum();
        let reference = (ss / (n - 1) as f64).sqrt();
        let mean = base + mean_d;
        let got = w.std().unwrap();
        assert!(
            ((got - reference) / reference).abs() < 1e-9,
            "{got} vs {reference}"
        );
        assert!((w.mean().unwrap() - mean).abs() < 1e-6);
    }

    #[test]
    fn welford64_merge_equals_one_stream() {
        let mut a = Welford64::EMPTY;
        let mut b = Welford64::EMPTY;
        let mut all = Welford64::EMPTY;
        for i in 0..1000 {
            let v = 789.0 + f64::from(i % 7) * 0.01;
            if i % 3 == 0 {
                a.push(v)
            } else {
                b.push(v)
            };
            all.push(v);
        }
        assert!(a.merge(&b));
        assert_eq!(a.count(), all.count());
        assert!((a.std().unwrap() - all.std().unwrap()).abs() < 1e-12);
        assert!((a.mean().unwrap() - all.mean().unwrap()).abs() < 1e-12);
    }
}

#[cfg(test)]
mod parts_tests {
    use super::*;

    #[test]
    fn parts_round_trip_bit_for_bit() {
        let mut w = Welford::new();
        let mut w64 = Welford64::EMPTY;
        for i in 0..57 {
            w.push(812.25 + 0.01 * (i % 5) as f32);
            w64.push(5_274_357.5 + 0.001 * f64::from(i % 7));
        }
        let (n, s, m, m2) = w.parts();
        assert_eq!(n, 57);
        assert_eq!(s, 812.25);
        assert_eq!(Welford::from_parts(n, s, m, m2), Some(w));
        let (n, s, m, m2) = w64.parts();
        let back = Welford64::from_parts(n, s, m, m2).unwrap();
        assert_eq!(back, w64);
        assert_eq!(back.std(), w64.std());
        assert_eq!(Welford::from_parts(0, 0.0, 0.0, 0.0), Some(Welford::EMPTY));
    }

    #[test]
    fn impossible_parts_are_refused() {
        assert_eq!(Welford::from_parts(3, f32::NAN, 0.0, 0.0), None);
        assert_eq!(Welford::from_parts(3, 1.0, f32::INFINITY, 0.0), None);
        assert_eq!(Welford::from_parts(3, 1.0, 0.0, -1e-3), None);
        assert_eq!(Welford::from_parts(0, 1.0, 0.0, 0.0), None);
        assert_eq!(Welford64::from_parts(2, 1.0, 0.0, f64::NAN), None);
        assert_eq!(Welford64::from_parts(0, 0.0, 0.0, 2.0), None);
        assert_eq!(
            Welford64::from_parts(9, 0.0, 0.5, -0.0),
            Welford64::from_parts(9, 0.0, 0.5, 0.0)
        );
    }
}
