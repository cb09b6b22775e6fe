//! The core's ingest in wider vectors where the CPU has them (hosted x86-64 builds).
//!
//! ri-core is portable, `#![forbid(unsafe_code)]` and built for baseline targets
//! (x86-64 without AVX, a Cortex-M4F, wasm SIMD128): on x86-64 its block pass runs
//! in SSE2's four lanes. Its ingest forms are generic and inlined down to the
//! per-point code (`#[inline(always)]`), so a caller compiled with more target
//! features gets the whole hot loop in those instructions. Here those callers are
//! [`run_avx2`] (AVX2: eight `f32` lanes, three-operand instructions, 32-bit
//! multiplies) and [`run_avx512`] (x86-64-v4: sixteen lanes and mask registers, with
//! the roughness cell's update of scattered blocks in AVX-512 code of its own,
//! `avx512.rs`, through the core's `ingest_*_with` hook), both pushing each block
//! one block late on grids past the cache, the next block's cells prefetched
//! meanwhile (`ahead.rs`). The CPU's own answer (`is_x86_feature_detected!`, which
//! caches it) picks one per call, so one binary serves every x86-64 machine and
//! falls back to the portable code elsewhere.
//!
//! Same results, bit for bit: the transform keeps glam's order of operations, and
//! Rust never lets LLVM contract a multiply and an add into a fused one, so enabling
//! `fma` changes no rounding; the AVX-512 update does ri-core's scalar step lane by
//! lane (the tests below compare every cell's bits with the portable path's). Only
//! speed differs.

use ri_core::grid::INGEST_BLOCK;
#[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
use ri_core::CellsOwn;
use ri_core::{CellStorage, Grid, IngestError, IngestStats, PushBlock, Welford};

use crate::StridedPoints;

/// Which code the dispatched ingest forms ([`ingest_xyz`] and its siblings) run.
/// Non-exhaustive: another may follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum IngestIsa {
    /// The portable build (SSE2 on x86-64).
    Baseline,
    /// Compiled for AVX2 (x86-64-v3), taken when the CPU has AVX2 and FMA.
    Avx2,
    /// Compiled for AVX-512 (x86-64-v4: F, CD, BW, DQ, VL, with AVX2 and FMA), the
    /// Welford cell's update sixteen points at a time (see `avx512.rs`); taken when
    /// the CPU has them all.
    Avx512,
}

/// The code the dispatched ingest forms take on this machine, on an x86-64 host
/// (with the `std` feature, not under Miri): [`IngestIsa::Avx512`] where the CPU has
/// x86-64-v4's AVX-512 set, else [`IngestIsa::Avx2`] where it has AVX2 and FMA;
/// [`IngestIsa::Baseline`] elsewhere.
pub fn ingest_isa() -> IngestIsa {
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    {
        use std::is_x86_feature_detected as has;
        if has!("avx2") && has!("fma") {
            let v4 = has!("avx512f")
                && has!("avx512cd")
                && has!("avx512bw")
                && has!("avx512dq")
                && has!("avx512vl");
            return if v4 {
                IngestIsa::Avx512
            } else {
                IngestIsa::Avx2
            };
        }
    }
    IngestIsa::Baseline
}

/// One call of a core ingest form, run by [`wide`]. `run` must be `#[inline(always)]`
/// (and call an `#[inline(always)]` ingest form), so that the whole loop lands in
/// the function that [`wide`] picks.
pub(crate) trait Job {
    /// What the ingest returns.
    type Out;
    /// The call.
    fn run(self) -> Self::Out;
    /// The call as [`run_avx2`] makes it: the cells' own update, one block late on
    /// grids larger than the cache ([`Ahead`]).
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    fn run_ahead(self) -> Self::Out;
    /// The call with the cells' AVX-512 update ([`WideCell::push_block_avx512`]),
    /// one block late on grids larger than the cache ([`Ahead`]).
    ///
    /// # Safety
    /// The CPU must have AVX-512 F, CD and VL.
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    unsafe fn run_avx512(self) -> Self::Out;
}

/// Runs `job` in the widest code this CPU supports; see the module's documentation.
#[inline(always)]
pub(crate) fn wide<J: Job>(job: J) -> J::Out {
    // The widest there is: `wide_as` asks the CPU once and runs the widest it has.
    wide_as(IngestIsa::Avx512, job)
}

/// [`wide`] with the choice made by the caller; an ISA the CPU does not have runs
/// the widest code below it that it has.
#[inline(always)]
pub(crate) fn wide_as<J: Job>(isa: IngestIsa, job: J) -> J::Out {
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    {
        let here = ingest_isa();
        if isa == IngestIsa::Avx512 && here == IngestIsa::Avx512 {
            // SAFETY: the CPU has x86-64-v4's AVX-512 set, AVX2 and FMA (asked at run
            // time just above): `run_avx512`'s features, and `run_avx512`'s own
            // requirement (AVX-512 F, CD and VL).
            return unsafe { run_avx512(job) };
        }
        if isa != IngestIsa::Baseline && here != IngestIsa::Baseline {
            // SAFETY: the CPU has AVX2 and FMA (asked at run time just above), the
            // only requirement of a `target_feature` function.
            return unsafe { run_avx2(job) };
        }
    }
    let _ = isa;
    job.run()
}

/// `job.run()`, compiled for AVX2 and FMA: everything inlined into it (the core's
/// ingest down to the per-point code) is generated with 256-bit vectors.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
#[target_feature(enable = "avx,avx2,fma")]
#[inline(never)]
unsafe fn run_avx2<J: Job>(job: J) -> J::Out {
    job.run_ahead()
}

/// `job.run_avx512()`, compiled for x86-64-v4 (AVX-512 F, CD, BW, DQ, VL with AVX2
/// and FMA): the binning in 512-bit vectors, and the cells' update in the AVX-512
/// code of [`WideCell`].
///
/// # Safety
/// The CPU must support those features.
#[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
#[target_feature(enable = "avx,avx2,fma,avx512f,avx512cd,avx512bw,avx512dq,avx512vl")]
#[inline(never)]
unsafe fn run_avx512<J: Job>(job: J) -> J::Out {
    // SAFETY: this function's features include AVX-512 F, CD and VL.
    unsafe { job.run_avx512() }
}

#[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
use crate::ahead::{Ahead, AHEAD_ABOVE_CELLS};

/// `$run`, an expression that ingests with the cell update `$push` (a variable it
/// names), on a grid of `$cells` cells: past the cache with `$push` wrapped to push
/// one block late ([`Ahead`]), otherwise with `$push` as it is. Chosen once per call, each branch
/// its own copy of the ingest loop, so that a grid in cache runs exactly the plain
/// update's code (choosing per block instead cost the small grid about 9 %).
#[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
macro_rules! now_or_late {
    ($cells:expr, $push:ident => $run:expr) => {{
        if $cells > AHEAD_ABOVE_CELLS {
            let late = Ahead::new($push);
            let $push = &late;
            $run
        } else {
            $run
        }
    }};
}
#[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
use avx512_push::Avx512Push;

/// In a module of its own, so that nothing else can make one (its field is private).
#[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
mod avx512_push {
    use ri_core::Accumulator;

    /// The cells' AVX-512 block update (`crate::avx512::push_block`) as the core's
    /// ingest takes it. Made only by [`Avx512Push::new`], whose caller promises the
    /// CPU.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx512Push(());

    impl Avx512Push {
        /// # Safety
        /// The CPU must have AVX-512 F, CD and VL: the value calls code compiled for
        /// them.
        #[inline(always)]
        pub(crate) unsafe fn new() -> Self {
            Self(())
        }
    }

    impl<A: Accumulator + 'static> ri_core::PushBlock<A> for Avx512Push {
        #[inline(always)]
        fn push_block(
            &self,
            cells: &mut [A],
            slots: &[u32],
            x_m: &[f32],
            y_m: &[f32],
            z_m: &[f32],
        ) -> (u64, u64) {
            // SAFETY: a value of this type exists only where the CPU has AVX-512 F,
            // CD and VL (`Avx512Push::new`'s contract).
            unsafe { crate::avx512::push_block(cells, slots, x_m, y_m, z_m) }
        }
    }
}

/// [`Grid::ingest_xyz`] as a [`Job`].
struct Xyz<'a, S: CellStorage> {
    grid: &'a mut Grid<S>,
    xyz_m: &'a [f32],
}

impl<S: CellStorage<Cell: 'static>> Job for Xyz<'_, S> {
    type Out = Result<IngestStats, IngestError>;
    #[inline(always)]
    fn run(self) -> Self::Out {
        self.grid.ingest_xyz(self.xyz_m)
    }
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    #[inline(always)]
    fn run_ahead(self) -> Self::Out {
        let push = CellsOwn;
        now_or_late!(self.grid.geometry().cell_count(), push =>
            self.grid.ingest_xyz_with(self.xyz_m, push))
    }
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    #[inline(always)]
    unsafe fn run_avx512(self) -> Self::Out {
        // SAFETY: the caller's promise, passed on.
        let push = unsafe { Avx512Push::new() };
        now_or_late!(self.grid.geometry().cell_count(), push =>
            self.grid.ingest_xyz_with(self.xyz_m, push))
    }
}

/// [`Grid::ingest_xyz`] in the widest code this CPU supports: AVX-512 or AVX2 on an
/// x86-64 host that has it (see [`ingest_isa`]), the portable code elsewhere. The
/// cells come out bit for bit as `grid.ingest_xyz(xyz_m)` leaves them, and so do the
/// stats. Any cell type (`'static`, as every cell of ri-core is); only the roughness
/// cell ([`Welford`]) has an AVX-512 update of its own.
pub fn ingest_xyz<S: CellStorage<Cell: 'static>>(
    grid: &mut Grid<S>,
    xyz_m: &[f32],
) -> Result<IngestStats, IngestError> {
    wide(Xyz { grid, xyz_m })
}

/// [`ingest_xyz`] in the code `isa` says (an ISA the CPU does not have: the widest
/// below it that it has, e.g. [`IngestIsa::Avx512`] on an AVX2-only CPU runs the AVX2
/// code): to compare the paths, or to time one.
pub fn ingest_xyz_as<S: CellStorage<Cell: 'static>>(
    isa: IngestIsa,
    grid: &mut Grid<S>,
    xyz_m: &[f32],
) -> Result<IngestStats, IngestError> {
    wide_as(isa, Xyz { grid, xyz_m })
}

/// [`Grid::ingest_planar`] as a [`Job`].
struct Planar<'a, S: CellStorage> {
    grid: &'a mut Grid<S>,
    xyz_m: [&'a [f32]; 3],
}

impl<S: CellStorage<Cell: 'static>> Job for Planar<'_, S> {
    type Out = Result<IngestStats, IngestError>;
    #[inline(always)]
    fn run(self) -> Self::Out {
        let [x, y, z] = self.xyz_m;
        self.grid.ingest_planar(x, y, z)
    }
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    #[inline(always)]
    fn run_ahead(self) -> Self::Out {
        let [x, y, z] = self.xyz_m;
        let push = CellsOwn;
        now_or_late!(self.grid.geometry().cell_count(), push =>
            self.grid.ingest_planar_with(x, y, z, push))
    }
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    #[inline(always)]
    unsafe fn run_avx512(self) -> Self::Out {
        let [x, y, z] = self.xyz_m;
        // SAFETY: the caller's promise, passed on.
        let push = unsafe { Avx512Push::new() };
        now_or_late!(self.grid.geometry().cell_count(), push =>
            self.grid.ingest_planar_with(x, y, z, push))
    }
}

/// [`Grid::ingest_planar`] in the widest code this CPU supports (see
/// [`ingest_xyz`]); the same cells and stats, bit for bit.
pub fn ingest_planar<S: CellStorage<Cell: 'static>>(
    grid: &mut Grid<S>,
    x_m: &[f32],
    y_m: &[f32],
    z_m: &[f32],
) -> Result<IngestStats, IngestError> {
    wide(Planar {
        grid,
        xyz_m: [x_m, y_m, z_m],
    })
}

/// [`Grid::ingest_points`] as a [`Job`].
struct Points<'a, S: CellStorage, I> {
    grid: &'a mut Grid<S>,
    points: I,
}

impl<S: CellStorage<Cell: 'static>, I: IntoIterator<Item = [f32; 3]>> Job for Points<'_, S, I> {
    type Out = IngestStats;
    #[inline(always)]
    fn run(self) -> IngestStats {
        self.grid.ingest_points(self.points)
    }
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    #[inline(always)]
    fn run_ahead(self) -> IngestStats {
        let push = CellsOwn;
        now_or_late!(self.grid.geometry().cell_count(), push =>
            self.grid.ingest_points_with(self.points, push))
    }
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    #[inline(always)]
    unsafe fn run_avx512(self) -> IngestStats {
        // SAFETY: the caller's promise, passed on.
        let push = unsafe { Avx512Push::new() };
        now_or_late!(self.grid.geometry().cell_count(), push =>
            self.grid.ingest_points_with(self.points, push))
    }
}

/// [`Grid::ingest_points`] in the widest code this CPU supports (see
/// [`ingest_xyz`]); the same cells and stats, bit for bit. The iterator's own code
/// is compiled for that CPU too where the compiler inlines it (a simple adapter
/// over a slice is).
pub fn ingest_points<S: CellStorage<Cell: 'static>, I: IntoIterator<Item = [f32; 3]>>(
    grid: &mut Grid<S>,
    points_sensor_m: I,
) -> IngestStats {
    wide(Points {
        grid,
        points: points_sensor_m,
    })
}

/// [`push_blocks`] as a [`Job`].
struct Blocks<'a> {
    cells: &'a mut [Welford],
    slots: &'a [u32],
    z_m: &'a [f32],
}

impl Blocks<'_> {
    /// The job with the cell update `push`, one ingest block at a time.
    #[inline(always)]
    fn run_with(self, push: impl PushBlock<Welford>) -> (u64, u64) {
        let (mut accepted, mut full) = (0, 0);
        let chunks = self.slots.chunks(INGEST_BLOCK);
        for (slots, z_m) in chunks.zip(self.z_m.chunks(INGEST_BLOCK)) {
            // The roughness cell reads only the elevations.
            let (a, f) = push.push_block(self.cells, slots, z_m, z_m, z_m);
            accepted += a;
            full += f;
        }
        let (a, f) = push.finish(self.cells);
        (accepted + a, full + f)
    }
}

impl Job for Blocks<'_> {
    type Out = (u64, u64);
    #[inline(always)]
    fn run(self) -> Self::Out {
        self.run_with(ri_core::CellsOwn)
    }
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    #[inline(always)]
    fn run_ahead(self) -> Self::Out {
        let push = CellsOwn;
        now_or_late!(self.cells.len(), push => self.run_with(push))
    }
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    #[inline(always)]
    unsafe fn run_avx512(self) -> Self::Out {
        // SAFETY: the caller's promise, passed on.
        let push = unsafe { Avx512Push::new() };
        now_or_late!(self.cells.len(), push => self.run_with(push))
    }
}

/// The roughness cells' update alone, in the widest code this CPU supports:
/// elevation `z_m[i]` (metres) into `cells[slots[i]]`, in order, block by block of
/// [`INGEST_BLOCK`] as a grid's ingest does, each block by [`Welford`]'s
/// [`ri_core::Accumulator::push_block`]. A slot outside `cells` is no cell (and, as
/// in the grid's codes, so are slots from 2³² − 3 up, which only a slice of 64 GiB
/// could hold). Returns `(accepted, cell_full)`; the same cells, bit for bit, as the
/// portable code. For a caller that has binned its points itself, and for the
/// bench's floor of the update.
pub fn push_blocks(cells: &mut [Welford], slots: &[u32], z_m: &[f32]) -> (u64, u64) {
    wide(Blocks { cells, slots, z_m })
}

/// Points `start..end` of a caller's strided buffers into `grid`, as a [`Job`].
struct Strided<'a, S: CellStorage> {
    grid: &'a mut Grid<S>,
    points: &'a StridedPoints,
    start: usize,
    end: usize,
}

impl<S: CellStorage<Cell: 'static>> Strided<'_, S> {
    /// The job with the cell update `push`.
    #[inline(always)]
    fn run_with(self, push: impl PushBlock<S::Cell> + Copy) -> IngestStats {
        let (points, start, end) = (self.points, self.start, self.end);
        // The common layouts as slices, so that a block is filled by vector loads
        // (the same points into the same blocks: the same cells, the same stats);
        // any other stride one float at a time. Hosted builds only: on bare metal
        // the two extra ingest loops would cost 4.4 KiB of flash in the C library
        // (thumbv7em, opt-level "s").
        #[cfg(feature = "std")]
        if let Some(xyz) = points.as_xyz(start, end) {
            if let Ok(stats) = self.grid.ingest_xyz_with(xyz, push) {
                return stats;
            }
        } else if let Some([x, y, z]) = points.as_planar(start, end) {
            if let Ok(stats) = self.grid.ingest_planar_with(x, y, z, push) {
                return stats;
            }
        }
        self.grid.ingest_points_with(points.range(start, end), push)
    }
}

impl<S: CellStorage<Cell: 'static>> Job for Strided<'_, S> {
    type Out = IngestStats;
    #[inline(always)]
    fn run(self) -> IngestStats {
        self.run_with(ri_core::CellsOwn)
    }
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    #[inline(always)]
    fn run_ahead(self) -> IngestStats {
        let push = CellsOwn;
        now_or_late!(self.grid.geometry().cell_count(), push => self.run_with(push))
    }
    #[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
    #[inline(always)]
    unsafe fn run_avx512(self) -> IngestStats {
        // SAFETY: the caller's promise, passed on.
        let push = unsafe { Avx512Push::new() };
        now_or_late!(self.grid.geometry().cell_count(), push => self.run_with(push))
    }
}

/// The C ABI's ingest of points `start..end` (clamped to the buffers' `n`), in the
/// widest code this CPU supports.
pub(crate) fn ingest_strided<S: CellStorage<Cell: 'static>>(
    grid: &mut Grid<S>,
    points: &StridedPoints,
    start: usize,
    end: usize,
) -> IngestStats {
    wide(Strided {
        grid,
        points,
        start,
        end,
    })
}

#[cfg(all(test, feature = "std"))]
pub(crate) mod tests {
    use super::*;
    use ri_core::glam::Vec3A;
    use ri_core::{Config, GridView, Pose, Welford};

    /// xorshift64: the tests' own points, reproducible (avx512.rs's tests too).
    pub(crate) struct Rng(pub(crate) u64);
    impl Rng {
        pub(crate) fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        pub(crate) fn unit(&mut self) -> f32 {
            (self.next() >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// `v` moved by `steps` ulps (toward +∞ for positive `steps`).
    fn ulps(v: f32, steps: i32) -> f32 {
        let mut v = v;
        for _ in 0..steps.unsigned_abs() {
            let up = steps > 0;
            v = if v == 0.0 {
                f32::from_bits(1) * if up { 1.0 } else { -1.0 }
            } else if (v > 0.0) == up {
                f32::from_bits(v.to_bits() + 1)
            } else {
                f32::from_bits(v.to_bits() - 1)
            };
        }
        v
    }

    /// Map-frame points over a grid and its margin: a third on cell edges (as `f32`
    /// arithmetic puts them) or a few ulps off, a few non-finite or beyond the
    /// elevation limit; in camera order (runs of one cell) when `runs`.
    fn map_points(rng: &mut Rng, n: usize, g: &ri_core::GridGeometry, runs: bool) -> Vec<[f32; 3]> {
        let s = g.cell_size_m();
        let [ox, oy] = g.origin_m();
        let axis = |rng: &mut Rng, o: f32, cells: u32| {
            let k = (rng.next() % u64::from(cells + 2)) as f32 - 1.0;
            match rng.next() % 3 {
                0 => ulps(o + k * s, (rng.next() % 7) as i32 - 3),
                1 => o + (k + 0.5) * s,
                _ => o + (1.1 * rng.unit() - 0.05) * cells as f32 * s,
            }
        };
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            let (x, y) = (axis(rng, ox, g.cols()), axis(rng, oy, g.rows()));
            let repeat = if runs { 1 + rng.next() % 12 } else { 1 };
            for _ in 0..repeat {
                let z = match rng.next() % 97 {
                    0 => f32::NAN,
                    1 => f32::INFINITY,
                    2 => 3e4,
                    _ => 0.3 + 0.05 * (rng.unit() - 0.5) + 1e-3 * x,
                };
                let jitter = if runs { 1e-4 * s * rng.unit() } else { 0.0 };
                out.push([x + jitter, y, z]);
            }
        }
        out.truncate(n);
        out
    }

    /// Every field of every cell, as bits.
    pub(crate) fn bits(cells: &[Welford]) -> Vec<(u32, u32, u32, u32)> {
        cells
            .iter()
            .map(|c| {
                let (n, s, m, m2) = c.parts();
                (n, s.to_bits(), m.to_bits(), m2.to_bits())
            })
            .collect()
    }

    #[test]
    fn this_machine_takes_the_wide_path_where_it_can() {
        // Not a proof of anything on a CPU without AVX2 (both paths are then the
        // portable one), so say which path the comparisons below exercised.
        let isa = ingest_isa();
        eprintln!("ingest_isa() = {isa:?}");
        #[cfg(all(target_arch = "x86_64", not(miri)))]
        {
            use std::is_x86_feature_detected as has;
            let v3 = has!("avx2") && has!("fma");
            let v4 = v3
                && has!("avx512f")
                && has!("avx512cd")
                && has!("avx512bw")
                && has!("avx512dq")
                && has!("avx512vl");
            let want = match (v3, v4) {
                (_, true) => IngestIsa::Avx512,
                (true, false) => IngestIsa::Avx2,
                _ => IngestIsa::Baseline,
            };
            assert_eq!(isa, want);
        }
    }

    #[test]
    #[cfg_attr(
        miri,
        ignore = "hundreds of thousands of points; make rust-test runs it"
    )]
    fn the_wide_path_leaves_every_cell_bit_for_bit_as_the_portable_one() {
        let yawed = Pose::from_translation_rpy([0.37, -1.1, 0.25], 0.03, -0.02, 0.52).unwrap();
        let far = Pose::from_translation_rpy([1234.5, -987.6, 0.5], 0.0, 0.01, 2.9).unwrap();
        let mut rng = Rng(0x5EED_CAFE_F00D_1234);
        // Small grids, an odd cell size, and one past the cache-touching size
        // (300 × 250 = 75 000 cells).
        let shapes = [
            (0.2_f32, 50_u32, 50_u32),
            (1.0 / 3.0, 37, 23),
            (0.07, 300, 250),
        ];
        let mut compared = 0;
        for (cell_m, cols, rows) in shapes {
            for pose in [Pose::IDENTITY, yawed, far] {
                for runs in [false, true] {
                    // Lengths around the block size, so short and partial blocks too.
                    for n in [1_usize, 7, 128, 129, 1000, 40_000] {
                        let config = Config {
                            cell_size_m: cell_m,
                            ..Config::PAPER
                        };
                        let origin = [pose.affine().translation.x - 1.0, -3.0];
                        let cells_n = (cols * rows) as usize;
                        let mut a = vec![Welford::EMPTY; cells_n];
                        let (mut b, mut c) = (a.clone(), a.clone());
                        let mut ga =
                            GridView::with_storage(&mut a[..], cols, rows, config, origin).unwrap();
                        let mut gb =
                            GridView::with_storage(&mut b[..], cols, rows, config, origin).unwrap();
                        let mut gc =
                            GridView::with_storage(&mut c[..], cols, rows, config, origin).unwrap();
                        for g in [&mut ga, &mut gb, &mut gc] {
                            assert!(g.scroll(2, -3));
                            g.set_pose(pose);
                        }
                        // Points made in the map frame, taken back to the sensor's.
                        let inverse = pose.affine().inverse();
                        let xyz: Vec<f32> = map_points(&mut rng, n, ga.geometry(), runs)
                            .into_iter()
                            .flat_map(|[x, y, z]| {
                                inverse.transform_point3a(Vec3A::new(x, y, z)).to_array()
                            })
                            .collect();
                        let sa = ingest_xyz_as(IngestIsa::Baseline, &mut ga, &xyz).unwrap();
                        let sb = ingest_xyz_as(IngestIsa::Avx2, &mut gb, &xyz).unwrap();
                        let sc = ingest_xyz_as(IngestIsa::Avx512, &mut gc, &xyz).unwrap();
                        assert_eq!(sa, sb);
                        assert_eq!(sa, sc);
                        if n >= 1000 {
                            assert!(sa.accepted > 0 && sa.non_finite > 0 && sa.out_of_grid > 0);
                        }
                        assert!(bits(&a) == bits(&b), "{cell_m} {cols}x{rows} n {n}");
                        assert!(bits(&a) == bits(&c), "avx512 {cell_m} {cols}x{rows} n {n}");
                        compared += a.iter().filter(|c| c.count() > 1).count();
                    }
                }
            }
        }
        assert!(compared > 30_000, "{compared} cells with points compared");
    }

    #[test]
    #[cfg_attr(miri, ignore = "thousands of points; make rust-test runs it")]
    fn the_wide_transform_rounds_as_glam_does() {
        // One point per cell, so the cell's shift is the point's map-frame elevation
        // as the wide path computed it: it must be glam's `transform_point3a`, bit
        // for bit (a fused multiply-add would round differently).
        for isa in [IngestIsa::Avx2, IngestIsa::Avx512] {
            transform_rounds_as_glam_does(isa);
        }
    }

    fn transform_rounds_as_glam_does(isa: IngestIsa) {
        let pose = Pose::from_translation_rpy([0.1, 0.2, 0.3], 0.31, -0.27, 1.1).unwrap();
        let mut rng = Rng(77);
        let mut cells = vec![Welford::EMPTY; 100 * 100];
        let mut grid =
            GridView::with_storage(&mut cells[..], 100, 100, Config::PAPER, [-10.0, -10.0])
                .unwrap();
        grid.set_pose(pose);
        let mut want = vec![None; 100 * 100];
        let mut xyz = Vec::new();
        for _ in 0..2000 {
            let p = Vec3A::new(
                16.0 * rng.unit() - 8.0,
                16.0 * rng.unit() - 8.0,
                3.0 * rng.unit() - 1.5,
            );
            let m = pose.affine().transform_point3a(p);
            if let Some((c, r)) = grid.geometry().cell_of(m.x, m.y) {
                let slot = &mut want[(r * 100 + c) as usize];
                if slot.is_none() {
                    *slot = Some(m.z);
                    xyz.extend_from_slice(&p.to_array());
                }
            }
        }
        let stats = ingest_xyz_as(isa, &mut grid, &xyz).unwrap();
        assert!(stats.accepted > 1000, "{stats:?}");
        assert_eq!(stats.accepted as usize, xyz.len() / 3);
        for (cell, want) in cells.iter().zip(&want) {
            let (n, shift, _, _) = cell.parts();
            match want {
                Some(z) => assert!(n == 1 && shift.to_bits() == z.to_bits(), "{shift} {z}"),
                None => assert_eq!(n, 0),
            }
        }
    }

    #[test]
    #[cfg_attr(miri, ignore = "tens of thousands of points; make rust-test runs it")]
    fn the_c_abi_strided_ingest_leaves_the_cells_as_the_portable_xyz_ingest() {
        // PCL's 16-byte PointXYZ records through the strided job on the wide path
        // against ri-core's interleaved ingest (portable): same cells, same stats.
        let pose = Pose::from_translation_rpy([0.2, -0.1, 0.6], 0.0, 0.35, 0.1).unwrap();
        let mut rng = Rng(0xABCD);
        let (mut a, mut b) = (vec![Welford::EMPTY; 2500], vec![Welford::EMPTY; 2500]);
        let config = Config::PAPER;
        let mut ga = GridView::with_storage(&mut a[..], 50, 50, config, [0.0, -5.0]).unwrap();
        ga.set_pose(pose);
        let inverse = pose.affine().inverse();
        let map = map_points(&mut rng, 20_000, ga.geometry(), true);
        let mut xyz = Vec::new();
        let mut pcl = Vec::new();
        for [x, y, z] in map {
            let p = inverse.transform_point3a(Vec3A::new(x, y, z)).to_array();
            xyz.extend_from_slice(&p);
            pcl.extend_from_slice(&[p[0], p[1], p[2], f32::NAN]);
        }
        let want = ga.ingest_xyz(&xyz).unwrap();
        let base = pcl.as_ptr();
        let points = StridedPoints {
            x: base,
            // SAFETY: within `pcl` (offsets 1 and 2 of the first record).
            y: unsafe { base.add(1) },
            // SAFETY: as above.
            z: unsafe { base.add(2) },
            n: pcl.len() / 4,
            stride_bytes: 16,
        };
        assert!(want.accepted > 10_000 && want.non_finite > 0, "{want:?}");
        for isa in [IngestIsa::Avx2, IngestIsa::Avx512] {
            b.fill(Welford::EMPTY);
            let mut gb = GridView::with_storage(&mut b[..], 50, 50, config, [0.0, -5.0]).unwrap();
            gb.set_pose(pose);
            let job = Strided {
                grid: &mut gb,
                points: &points,
                start: 0,
                end: usize::MAX,
            };
            let got = wide_as(isa, job);
            assert_eq!(got, want);
            assert!(bits(&a) == bits(&b), "{isa:?}");
        }
    }

    #[test]
    fn every_c_layout_leaves_the_cells_as_the_portable_xyz_ingest() {
        // Interleaved (aligned: read as a slice; one float off alignment, in a byte
        // buffer: read float by float), planar, and PCL records, whole and in the
        // chunks a parallel ingest takes, through ri_grid_ingest's job on both paths.
        let pose = Pose::from_translation_rpy([0.2, -0.1, 0.6], 0.01, 0.35, 0.1).unwrap();
        let mut rng = Rng(0x1234_5678);
        let config = Config::PAPER;
        let fresh = |cells: &mut Vec<Welford>| {
            cells.fill(Welford::EMPTY);
        };
        let mut cells = vec![Welford::EMPTY; 2500];
        let mut reference = cells.clone();
        let inverse = pose.affine().inverse();
        // Under Miri (which checks the slices' bounds and alignment) fewer points.
        let n = if cfg!(miri) { 400 } else { 5_000 };
        let geometry = *GridView::with_storage(&mut cells[..], 50, 50, config, [0.0, -5.0])
            .unwrap()
            .geometry();
        let xyz: Vec<f32> = map_points(&mut rng, n, &geometry, true)
            .into_iter()
            .flat_map(|[x, y, z]| inverse.transform_point3a(Vec3A::new(x, y, z)).to_array())
            .collect();
        let want = {
            let mut g =
                GridView::with_storage(&mut reference[..], 50, 50, config, [0.0, -5.0]).unwrap();
            g.set_pose(pose);
            g.ingest_xyz(&xyz).unwrap()
        };
        let planes: Vec<Vec<f32>> = (0..3)
            .map(|k| xyz.iter().skip(k).step_by(3).copied().collect())
            .collect();
        let pcl: Vec<f32> = xyz
            .chunks(3)
            .flat_map(|p| [p[0], p[1], p[2], 0.0])
            .collect();
        let mut bytes = vec![0_u8; 4 * xyz.len() + 2];
        // One or two bytes in: off a float's alignment either way.
        let skew = if !(bytes.as_ptr() as usize + 1).is_multiple_of(4) {
            1
        } else {
            2
        };
        for (dst, v) in bytes[skew..].chunks_exact_mut(4).zip(&xyz) {
            dst.copy_from_slice(&v.to_ne_bytes());
        }
        let odd = bytes[skew..].as_ptr().cast::<f32>();
        let layouts = [(xyz.as_ptr(), 12), (odd, 12), (pcl.as_ptr(), 16)];
        for isa in [IngestIsa::Baseline, IngestIsa::Avx2, IngestIsa::Avx512] {
            let mut all: Vec<StridedPoints> = layouts
                .iter()
                .map(|&(base, stride_bytes)| StridedPoints {
                    x: base,
                    // Offsets 1 and 2 of the first record: within the buffer.
                    y: base.wrapping_add(1),
                    z: base.wrapping_add(2),
                    n,
                    stride_bytes,
                })
                .collect();
            all.push(StridedPoints {
                x: planes[0].as_ptr(),
                y: planes[1].as_ptr(),
                z: planes[2].as_ptr(),
                n,
                stride_bytes: 4,
            });
            assert!(all[0].as_xyz(0, n).is_some() && all[1].as_xyz(0, n).is_none());
            assert!(all[3].as_planar(0, n).is_some() && all[2].as_planar(0, n).is_none());
            for points in &all {
                for cuts in [&[0, n][..], &[0, 1, 130, n / 2 + 7, n][..]] {
                    fresh(&mut cells);
                    let mut g = GridView::with_storage(&mut cells[..], 50, 50, config, [0.0, -5.0])
                        .unwrap();
                    g.set_pose(pose);
                    let mut got = ri_core::IngestStats::default();
                    for w in cuts.windows(2) {
                        got += wide_as(
                            isa,
                            Strided {
                                grid: &mut g,
                                points,
                                start: w[0],
                                end: w[1],
                            },
                        );
                    }
                    assert_eq!(got, want);
                    if cuts.len() == 2 {
                        assert!(
                            bits(&cells) == bits(&reference),
                            "stride {}",
                            points.stride_bytes
                        );
                    } else {
                        // Chunks are separate calls, so runs across a cut fold in
                        // twice: the counts are the reference's, the rest to rounding.
                        for (a, b) in cells.iter().zip(&reference) {
                            assert_eq!(a.count(), b.count());
                        }
                    }
                }
            }
        }
    }

    #[test]
    #[cfg_attr(miri, ignore = "tens of thousands of points; make rust-test runs it")]
    fn planar_and_iterator_forms_on_the_wide_path_leave_the_cells_as_the_portable_xyz_ingest() {
        let pose = Pose::from_translation_rpy([0.4, 0.3, 0.5], -0.02, 0.3, -0.4).unwrap();
        let mut rng = Rng(0xFEED);
        let config = Config {
            cell_size_m: 0.1,
            ..Config::PAPER
        };
        let mut grids = [(); 5].map(|_| vec![Welford::EMPTY; 60 * 40]);
        let geometry = *GridView::with_storage(&mut grids[0][..], 60, 40, config, [-1.0, -2.0])
            .unwrap()
            .geometry();
        let inverse = pose.affine().inverse();
        let xyz: Vec<f32> = map_points(&mut rng, 30_000, &geometry, false)
            .into_iter()
            .flat_map(|[x, y, z]| inverse.transform_point3a(Vec3A::new(x, y, z)).to_array())
            .collect();
        let planes: Vec<Vec<f32>> = (0..3)
            .map(|k| xyz.iter().skip(k).step_by(3).copied().collect())
            .collect();
        let mut stats = Vec::new();
        for (k, cells) in grids.iter_mut().enumerate() {
            let mut g =
                GridView::with_storage(&mut cells[..], 60, 40, config, [-1.0, -2.0]).unwrap();
            g.set_pose(pose);
            let isa = [IngestIsa::Avx2, IngestIsa::Avx512][k / 3];
            stats.push(match k {
                0 => g.ingest_xyz(&xyz).unwrap(),
                1 | 3 => wide_as(
                    isa,
                    Planar {
                        grid: &mut g,
                        xyz_m: [&planes[0], &planes[1], &planes[2]],
                    },
                )
                .unwrap(),
                _ => wide_as(
                    isa,
                    Points {
                        grid: &mut g,
                        points: xyz.chunks_exact(3).map(|p| [p[0], p[1], p[2]]),
                    },
                ),
            });
        }
        assert!(stats[0].accepted > 10_000, "{:?}", stats[0]);
        for k in 1..5 {
            assert_eq!(stats[k], stats[0], "{k}");
            assert!(bits(&grids[k]) == bits(&grids[0]), "{k}");
        }
    }

    #[test]
    fn the_dispatched_update_alone_is_the_portable_block_update() {
        // ri::push_blocks against ri-core's block update, block by block: the same
        // cells bit for bit and the same counts, with codes, repeats (a few: the
        // scattered code; many: runs) and a non-finite elevation.
        // 300 cells, and 70 000 (past `AHEAD_ABOVE_CELLS`: the update one block late).
        for cells_n in [300, 70_000] {
            update_alone_is_the_portable_block_update(cells_n);
        }
    }

    fn update_alone_is_the_portable_block_update(cells_n: usize) {
        let mut rng = Rng(0x00D1_5EA5);
        let n = if cfg!(miri) { 300 } else { 20_000 };
        let mut slots: Vec<u32> = (0..n)
            .map(|_| (rng.next() % (cells_n as u64 + 30)) as u32)
            .collect();
        for k in (0..n / 2).step_by(7) {
            slots[k + 1] = slots[k];
        }
        let mut z: Vec<f32> = (0..n).map(|_| 2.0 + 0.1 * rng.unit()).collect();
        z[n / 3] = f32::NAN;
        let mut want = vec![Welford::EMPTY; cells_n];
        let mut counts = (0, 0);
        for (s, z) in slots.chunks(128).zip(z.chunks(128)) {
            let (a, f) = <Welford as ri_core::Accumulator>::push_block(&mut want, s, z, z, z);
            counts = (counts.0 + a, counts.1 + f);
        }
        let mut got = vec![Welford::EMPTY; cells_n];
        assert_eq!(push_blocks(&mut got, &slots, &z), counts);
        assert!(counts.0 > (n as u64) * 8 / 10, "{counts:?}");
        assert!(bits(&got) == bits(&want));
    }

    #[test]
    #[cfg_attr(miri, ignore = "tens of thousands of points; make rust-test runs it")]
    fn a_grid_past_the_cache_counts_full_cells_and_every_call_as_the_portable_path() {
        // 300 × 250 cells: the wide paths push each block one block late (`Ahead`),
        // the last by the core's `finish`. Calls of every length around the block
        // size, one after another into the same grid, and a fifth of the cells one
        // push short of full, so that the counts of a late block (accepted and
        // full) must come back with the call that pushed it.
        let (cols, rows) = (300_u32, 250_u32);
        let config = Config {
            cell_size_m: 0.07,
            ..Config::PAPER
        };
        let origin = [-1.0, -3.0];
        let pose = Pose::from_translation_rpy([0.3, -0.2, 0.1], 0.01, 0.02, 0.4).unwrap();
        let mut rng = Rng(0xF011_CE11);
        let geometry = ri_core::GridGeometry::new(cols, rows, 0.07, origin).unwrap();
        let inverse = pose.affine().inverse();
        let lengths = [0_usize, 1, 127, 128, 129, 256, 5_000, 0, 300, 40_000];
        let calls: Vec<Vec<f32>> = lengths
            .iter()
            .enumerate()
            .map(|(k, &n)| {
                map_points(&mut rng, n, &geometry, k % 2 == 1)
                    .into_iter()
                    .flat_map(|[x, y, z]| inverse.transform_point3a(Vec3A::new(x, y, z)).to_array())
                    .collect()
            })
            .collect();
        let near_full = Welford::from_parts(u32::MAX - 1, 0.3, 0.0, 0.0).unwrap();
        let mut results = Vec::new();
        for isa in [IngestIsa::Baseline, IngestIsa::Avx2, IngestIsa::Avx512] {
            let mut cells = vec![Welford::EMPTY; (cols * rows) as usize];
            let mut grid =
                GridView::with_storage(&mut cells[..], cols, rows, config, origin).unwrap();
            grid.set_pose(pose);
            for row in 0..rows {
                for col in (row % 5..cols).step_by(5) {
                    *grid.accumulator_mut(col, row).unwrap() = near_full;
                }
            }
            let stats: Vec<IngestStats> = calls
                .iter()
                .map(|xyz| ingest_xyz_as(isa, &mut grid, xyz).unwrap())
                .collect();
            results.push((stats, bits(&cells)));
        }
        let total = results[0]
            .0
            .iter()
            .fold(IngestStats::default(), |mut a, &b| {
                a += b;
                a
            });
        assert!(
            total.accepted > 10_000 && total.cell_full > 100,
            "{total:?}"
        );
        assert!(total.non_finite > 0 && total.out_of_grid > 0, "{total:?}");
        for (stats, cells) in &results[1..] {
            assert_eq!(stats, &results[0].0);
            assert!(cells == &results[0].1);
        }
    }

    #[test]
    #[cfg_attr(miri, ignore = "tens of thousands of points; make rust-test runs it")]
    fn a_rolling_map_cell_on_the_wide_path_is_the_portable_one_bit_for_bit() {
        // ri_tracked_grid_ingest takes the wide path too, with the rolling map's cell:
        // a grid in cache, and one past it (300 × 250, pushed one block late, which
        // must leave the cells' ages as the portable path does), with a frame end
        // between the two ingests.
        for (cols, rows) in [(40_u32, 30_u32), (300, 250)] {
            rolling_map_cell_is_the_portable_one(cols, rows);
        }
    }

    fn rolling_map_cell_is_the_portable_one(cols: u32, rows: u32) {
        use ri_core::{Forgetting, Tracked};
        let pose = Pose::from_translation_rpy([0.3, -0.2, 0.4], 0.02, 0.3, 0.7).unwrap();
        let mut rng = Rng(0xC0FFEE);
        let config = Config::PAPER;
        let cells_n = (cols * rows) as usize;
        let (mut a, mut b) = (vec![Tracked::EMPTY; cells_n], vec![Tracked::EMPTY; cells_n]);
        let mut c = a.clone();
        let mut ga = GridView::with_storage(&mut a[..], cols, rows, config, [-1.0, -3.0]).unwrap();
        let mut gb = GridView::with_storage(&mut b[..], cols, rows, config, [-1.0, -3.0]).unwrap();
        let mut gc = GridView::with_storage(&mut c[..], cols, rows, config, [-1.0, -3.0]).unwrap();
        for g in [&mut ga, &mut gb, &mut gc] {
            g.set_pose(pose);
        }
        let inverse = pose.affine().inverse();
        let forgetting = Forgetting {
            factor: 0.9,
            max_age_frames: 3,
        };
        for runs in [false, true] {
            let xyz: Vec<f32> = map_points(&mut rng, 20_000, ga.geometry(), runs)
                .into_iter()
                .flat_map(|[x, y, z]| inverse.transform_point3a(Vec3A::new(x, y, z)).to_array())
                .collect();
            let sa = ingest_xyz_as(IngestIsa::Baseline, &mut ga, &xyz).unwrap();
            let sb = ingest_xyz_as(IngestIsa::Avx2, &mut gb, &xyz).unwrap();
            let sc = ingest_xyz_as(IngestIsa::Avx512, &mut gc, &xyz).unwrap();
            assert_eq!(sa, sb);
            assert_eq!(sa, sc);
            assert!(sa.accepted > 5_000, "{sa:?}");
            if !runs {
                let ends = [&mut ga, &mut gb, &mut gc].map(|g| g.end_frame(&forgetting));
                assert!(ends[0] == ends[1] && ends[0] == ends[2]);
            }
        }
        let live = |c: &Tracked| {
            let (n, s, m, m2) = c.parts().live;
            (n, s.to_bits(), m.to_bits(), m2.to_bits())
        };
        assert!(a.iter().map(live).eq(b.iter().map(live)));
        assert!(a.iter().filter(|c| c.parts().live.0 > 1).count() > 500.min(cells_n / 10));
        assert!(a.iter().filter(|c| c.age_frames() == Some(0)).count() > 1000);
        assert!(a == b && a == c);
    }
}
