//! The Welford cell update in AVX-512, sixteen or eight points at a time (hosted
//! x86-64).
//!
//! ri-core's portable update of a block of scattered points (finite elevations,
//! fewer than 8 neighbours in one cell) is a scalar loop: per point a bounds check, a full-count
//! check, the first-sample shift and Welford's step, about 25 instructions. Here a
//! vector of sixteen points (eight for a grid that fits in the cache: see
//! [`WIDE_ABOVE_CELLS`]) does the same work:
//!
//! 1. The sixteen 16-byte cells are loaded whole, four to a 512-bit register, and a
//!    4 × 4 transpose in each 128-bit lane turns them into four registers of counts,
//!    shifts, means and M2s, in the points' order (cell `j` goes to lane `j`).
//! 2. Welford's step runs in sixteen lanes: the same operations in the same order as
//!    ri-core's scalar step (`vdivps` and `vcvtudq2ps` round as `divss` and `u32 as
//!    f32` do, and nothing is fused), so every lane's result is the scalar one, bit
//!    for bit.
//! 3. The transpose back, and sixteen 16-byte stores.
//!
//! [`push_block`] sends the roughness cell's scattered blocks here (any other cell,
//! and any other block, take ri-core's own code). Two points of one vector in one
//! cell would each start from the cell's old state.
//! `vpconflictd` finds them: a lane whose cell an earlier lane also holds is
//! *deferred*, left unchanged in the vector step and pushed afterwards, in order, by
//! the scalar [`Welford::push`]. The stores go from the last lane to the first, so a
//! deferred lane's unchanged copy is overwritten by the earlier lane's update of the
//! same cell. A lane with no cell (a code at or above the cell count) reads and
//! writes a scratch cell of its own instead; a cell whose count is `u32::MAX` is
//! stored back unchanged and counted as full, as the scalar loop counts it.

use core::any::TypeId;
use core::arch::x86_64::*;

use ri_core::{Accumulator, BlockOutcome, Welford};

/// `A`'s [`Accumulator::push_block`], the same cells and counts bit for bit: for the
/// roughness cell ([`Welford`]) the AVX-512 update of scattered blocks, for any
/// other cell its own portable code.
///
/// # Safety
/// The CPU must have AVX-512 F, CD and VL.
#[inline(always)]
pub(crate) unsafe fn push_block<A: Accumulator + 'static>(
    cells: &mut [A],
    slots: &[u32],
    x_m: &[f32],
    y_m: &[f32],
    z_m: &[f32],
) -> (u64, u64) {
    // Decided at compile time for each `A` (the type ids are constants).
    if TypeId::of::<A>() != TypeId::of::<Welford>() {
        return A::push_block(cells, slots, x_m, y_m, z_m);
    }
    let (len, data) = (cells.len(), cells.as_mut_ptr().cast::<Welford>());
    // SAFETY: `A` is `Welford` (same type id), so this is the same slice, retyped.
    let cells = unsafe { core::slice::from_raw_parts_mut(data, len) };
    // Slots at or above 2³² − 3 are codes for "no cell" in ri-core's block pass; a
    // slice that long (64 GiB) has cells there: its portable code decides.
    if len >= (u32::MAX - 2) as usize {
        return Welford::push_block(cells, slots, x_m, y_m, z_m);
    }
    // ri-core picks the path (runs, non-finite elevations: its own code); only the
    // blocks of scattered, finite points come here.
    match Welford::push_block_unless_scattered(cells, slots, z_m) {
        BlockOutcome::Pushed(accepted, full) => (accepted, full),
        // SAFETY: the caller's promise: the CPU has AVX-512 F, CD and VL.
        BlockOutcome::Scattered { .. } if len > WIDE_ABOVE_CELLS => unsafe {
            push_scattered(cells, slots, z_m)
        },
        // SAFETY: as above.
        BlockOutcome::Scattered { .. } => unsafe { push_scattered_8(cells, slots, z_m) },
    }
}

// The loads and stores below read and write a `Welford` as its four 32-bit fields in
// declaration order (`#[repr(C)]`: count, shift, mean, M2); ri-core's layout.
const _: () = assert!(core::mem::size_of::<Welford>() == 16);
const _: () = assert!(core::mem::align_of::<Welford>() == 4);

/// Pushes `z_m[i]` into `cells[slots[i]]` in order (slots at or above `cells.len()`
/// are no cell), skipping full cells; returns `(accepted, cell_full)`. The contract
/// [`Welford::push_block_unless_scattered`] leaves to its caller, for elevations
/// that are finite.
///
/// # Safety
/// The CPU must have AVX-512 F and CD.
#[target_feature(enable = "avx512f,avx512cd")]
unsafe fn push_scattered(cells: &mut [Welford], slots: &[u32], z_m: &[f32]) -> (u64, u64) {
    let n = slots.len().min(z_m.len());
    // A slot is a cell below this (codes for "no cell" are near u32::MAX; the caller
    // sends no slice of 2³² − 3 cells or more).
    let len = u32::try_from(cells.len()).unwrap_or(u32::MAX);
    let mut scratch = [Welford::EMPTY; 16];
    let scratch_addr = scratch.as_mut_ptr().expose_provenance() as i64;
    let (mut accepted, mut full) = (0_u64, 0_u64);
    let mut addrs = [0_u64; 16];
    // SAFETY (the whole body): intrinsics of the features this function is compiled
    // for; every pointer is into `cells` (a lane's cell, `slot < len`) or into
    // `scratch` (a lane's own), or within `slots` / `z_m` (`i + 16 <= n`).
    unsafe {
        let lane_bytes = _mm512_set_epi64(112, 96, 80, 64, 48, 32, 16, 0);
        let scratch_lo = _mm512_add_epi64(_mm512_set1_epi64(scratch_addr), lane_bytes);
        let scratch_hi = _mm512_add_epi64(scratch_lo, _mm512_set1_epi64(128));
        let len_v = _mm512_set1_epi32(len as i32);
        let mut i = 0;
        while i + 16 <= n {
            // The cells' address, taken (and exposed) afresh for each vector: the
            // deferred lanes below reborrow `cells`, which ends an older pointer's
            // right to them.
            let base_v = _mm512_set1_epi64(cells.as_mut_ptr().expose_provenance() as i64);
            let slot = _mm512_loadu_si512(slots.as_ptr().add(i).cast());
            let z = _mm512_loadu_ps(z_m.as_ptr().add(i));
            let in_cell: __mmask16 = _mm512_cmplt_epu32_mask(slot, len_v);
            // Lanes whose cell an earlier lane of this vector also holds (codes
            // repeat, and are no cell: masked out).
            let earlier = _mm512_and_si512(
                _mm512_conflict_epi32(slot),
                _mm512_set1_epi32(i32::from(in_cell)),
            );
            let deferred = _mm512_test_epi32_mask(earlier, earlier) & in_cell;
            // Each lane's address: its cell, or its own scratch cell.
            let lo = _mm512_slli_epi64::<4>(_mm512_cvtepu32_epi64(_mm512_castsi512_si256(slot)));
            let hi =
                _mm512_slli_epi64::<4>(_mm512_cvtepu32_epi64(_mm512_extracti64x4_epi64::<1>(slot)));
            let lo = _mm512_mask_add_epi64(scratch_lo, in_cell as u8, base_v, lo);
            let hi = _mm512_mask_add_epi64(scratch_hi, (in_cell >> 8) as u8, base_v, hi);
            _mm512_storeu_si512(addrs.as_mut_ptr().cast(), lo);
            _mm512_storeu_si512(addrs.as_mut_ptr().add(8).cast(), hi);
            let at = |j: usize| core::ptr::with_exposed_provenance_mut::<f32>(addrs[j] as usize);
            // Register k holds the cells of lanes k, k + 4, k + 8, k + 12 in its four
            // 128-bit lanes, so that after the in-lane transposes lane j is point j.
            let mut r = [_mm512_setzero_ps(); 4];
            for (k, r) in r.iter_mut().enumerate() {
                let v = _mm512_castps128_ps512(_mm_loadu_ps(at(k)));
                let v = _mm512_insertf32x4::<1>(v, _mm_loadu_ps(at(k + 4)));
                let v = _mm512_insertf32x4::<2>(v, _mm_loadu_ps(at(k + 8)));
                *r = _mm512_insertf32x4::<3>(v, _mm_loadu_ps(at(k + 12)));
            }
            let [count, shift, mean, m2] = transpose(r);
            let count = _mm512_castps_si512(count);
            let live = in_cell & !deferred;
            let is_full = _mm512_mask_cmpeq_epi32_mask(live, count, _mm512_set1_epi32(-1));
            let step = live & !is_full;
            // Welford's step, as ri-core's `add_unchecked`: the first sample becomes
            // the shift (an empty cell's shift is +0.0: OR-ing the sample's bits in).
            let empty = _mm512_cmpeq_epi32_mask(count, _mm512_setzero_si512());
            let first = _mm512_maskz_mov_epi32(empty, _mm512_castps_si512(z));
            let shift_new = _mm512_castsi512_ps(_mm512_or_si512(_mm512_castps_si512(shift), first));
            let x = _mm512_sub_ps(z, shift_new);
            let count_new = _mm512_add_epi32(count, _mm512_set1_epi32(1));
            let delta = _mm512_sub_ps(x, mean);
            let mean_new = _mm512_add_ps(mean, _mm512_div_ps(delta, _mm512_cvtepu32_ps(count_new)));
            let m2_new = _mm512_add_ps(m2, _mm512_mul_ps(delta, _mm512_sub_ps(x, mean_new)));
            let out = transpose([
                _mm512_mask_mov_ps(
                    _mm512_castsi512_ps(count),
                    step,
                    _mm512_castsi512_ps(count_new),
                ),
                _mm512_mask_mov_ps(shift, step, shift_new),
                _mm512_mask_mov_ps(mean, step, mean_new),
                _mm512_mask_mov_ps(m2, step, m2_new),
            ]);
            // Last lane first: a cell's earliest lane (the one that stepped) stores
            // last.
            for q in (0..4).rev() {
                for k in (0..4).rev() {
                    let cell = match q {
                        0 => _mm512_castps512_ps128(out[k]),
                        1 => _mm512_extractf32x4_ps::<1>(out[k]),
                        2 => _mm512_extractf32x4_ps::<2>(out[k]),
                        _ => _mm512_extractf32x4_ps::<3>(out[k]),
                    };
                    _mm_storeu_ps(at(k + 4 * q), cell);
                }
            }
            accepted += u64::from(step.count_ones());
            full += u64::from(is_full.count_ones());
            let (a, f) = push_lanes(cells, slots, z_m, i, u32::from(deferred));
            accepted += a;
            full += f;
            i += 16;
        }
        // The tail, one point at a time.
        let (a, f) = push_lanes(cells, slots, z_m, i, (1_u32 << (n - i)) - 1);
        (accepted + a, full + f)
    }
}

/// Cells (16 B each) above which a scattered block goes sixteen points at a time
/// ([`push_scattered`]), at or below eight ([`push_scattered_8`]): 1 MiB, half of a
/// core's L2 on the machines measured. In cache, eight lanes are faster (their
/// in-lane shuffles and 128-bit inserts use two ports, a 512-bit shuffle one: about
/// 800 against 650 M points/s for the update alone over 2 500 cells); beyond it,
/// sixteen (more misses in flight: about 200 against 150 over a million cells).
const WIDE_ABOVE_CELLS: usize = 1 << 16;

/// [`push_scattered`] eight points at a time, in 256-bit registers: the same
/// steps, with two cells to a register, each 128-bit half a cell.
///
/// # Safety
/// The CPU must have AVX-512 F, CD and VL.
#[target_feature(enable = "avx2,avx512f,avx512cd,avx512vl")]
unsafe fn push_scattered_8(cells: &mut [Welford], slots: &[u32], z_m: &[f32]) -> (u64, u64) {
    let n = slots.len().min(z_m.len());
    let len = u32::try_from(cells.len()).unwrap_or(u32::MAX);
    let mut scratch = [Welford::EMPTY; 8];
    let (mut accepted, mut full) = (0_u64, 0_u64);
    let mut at = [core::ptr::null_mut::<f32>(); 8];
    // SAFETY (the whole body): intrinsics of the features this function is compiled
    // for; every pointer is into `cells` (a lane's cell, `slot < len`) or into
    // `scratch` (a lane's own), or within `slots` / `z_m` (`i + 8 <= n`).
    unsafe {
        let len_v = _mm256_set1_epi32(len as i32);
        let mut i = 0;
        while i + 8 <= n {
            // Taken afresh for each vector (see `push_scattered`).
            let base = cells.as_mut_ptr().cast::<f32>();
            let own = scratch.as_mut_ptr().cast::<f32>();
            let slot = _mm256_loadu_si256(slots.as_ptr().add(i).cast());
            let z = _mm256_loadu_ps(z_m.as_ptr().add(i));
            let in_cell: __mmask8 = _mm256_cmplt_epu32_mask(slot, len_v);
            let earlier = _mm256_and_si256(
                _mm256_conflict_epi32(slot),
                _mm256_set1_epi32(i32::from(in_cell)),
            );
            let deferred = _mm256_test_epi32_mask(earlier, earlier) & in_cell;
            // Each lane's address, in general registers (a vector's lanes would go
            // out through the one 512-bit shuffle port).
            for (j, at) in at.iter_mut().enumerate() {
                let s = *slots.get_unchecked(i + j);
                *at = if s < len {
                    base.add(4 * s as usize)
                } else {
                    own.add(4 * j)
                };
            }
            // Register k holds the cells of lanes k and k + 4, so that after the
            // in-lane transposes lane j is point j.
            let load = |k: usize| {
                let low = _mm256_castps128_ps256(_mm_loadu_ps(at[k]));
                _mm256_insertf128_ps::<1>(low, _mm_loadu_ps(at[k + 4]))
            };
            let [count, shift, mean, m2] = transpose_8([load(0), load(1), load(2), load(3)]);
            let count = _mm256_castps_si256(count);
            let live = in_cell & !deferred;
            let is_full = _mm256_mask_cmpeq_epi32_mask(live, count, _mm256_set1_epi32(-1));
            let step = live & !is_full;
            let empty = _mm256_cmpeq_epi32_mask(count, _mm256_setzero_si256());
            let first = _mm256_maskz_mov_epi32(empty, _mm256_castps_si256(z));
            let shift_new = _mm256_castsi256_ps(_mm256_or_si256(_mm256_castps_si256(shift), first));
            let x = _mm256_sub_ps(z, shift_new);
            let count_new = _mm256_add_epi32(count, _mm256_set1_epi32(1));
            // (u32 → f32 rounds to nearest in the 512-bit form; the upper half is
            // zeros and dropped.)
            let count_f =
                _mm512_castps512_ps256(_mm512_cvtepu32_ps(_mm512_zextsi256_si512(count_new)));
            let delta = _mm256_sub_ps(x, mean);
            let mean_new = _mm256_add_ps(mean, _mm256_div_ps(delta, count_f));
            let m2_new = _mm256_add_ps(m2, _mm256_mul_ps(delta, _mm256_sub_ps(x, mean_new)));
            let out = transpose_8([
                _mm256_mask_mov_ps(
                    _mm256_castsi256_ps(count),
                    step,
                    _mm256_castsi256_ps(count_new),
                ),
                _mm256_mask_mov_ps(shift, step, shift_new),
                _mm256_mask_mov_ps(mean, step, mean_new),
                _mm256_mask_mov_ps(m2, step, m2_new),
            ]);
            // Last lane first.
            for k in (0..4).rev() {
                _mm_storeu_ps(at[k + 4], _mm256_extractf128_ps::<1>(out[k]));
            }
            for k in (0..4).rev() {
                _mm_storeu_ps(at[k], _mm256_castps256_ps128(out[k]));
            }
            accepted += u64::from(step.count_ones());
            full += u64::from(is_full.count_ones());
            let (a, f) = push_lanes(cells, slots, z_m, i, u32::from(deferred));
            accepted += a;
            full += f;
            i += 8;
        }
        // The tail, one point at a time.
        let (a, f) = push_lanes(cells, slots, z_m, i, (1_u32 << (n - i)) - 1);
        (accepted + a, full + f)
    }
}

/// [`transpose`] in 256-bit registers.
#[target_feature(enable = "avx")]
#[inline]
fn transpose_8(r: [__m256; 4]) -> [__m256; 4] {
    let pd = _mm256_castps_pd;
    let ps = _mm256_castpd_ps;
    let t0 = _mm256_unpacklo_ps(r[0], r[1]);
    let t1 = _mm256_unpackhi_ps(r[0], r[1]);
    let t2 = _mm256_unpacklo_ps(r[2], r[3]);
    let t3 = _mm256_unpackhi_ps(r[2], r[3]);
    [
        ps(_mm256_unpacklo_pd(pd(t0), pd(t2))),
        ps(_mm256_unpackhi_pd(pd(t0), pd(t2))),
        ps(_mm256_unpacklo_pd(pd(t1), pd(t3))),
        ps(_mm256_unpackhi_pd(pd(t1), pd(t3))),
    ]
}

/// Points `start + j` for each bit `j` of `lanes` (in order), one by one by the
/// scalar step: the deferred lanes of a vector, or the tail after the last one.
#[inline(always)]
fn push_lanes(
    cells: &mut [Welford],
    slots: &[u32],
    z_m: &[f32],
    start: usize,
    lanes: u32,
) -> (u64, u64) {
    let (mut accepted, mut full) = (0, 0);
    let mut rest = lanes;
    while rest != 0 {
        let j = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        if let (Some(&slot), Some(&z)) = (slots.get(start + j), z_m.get(start + j)) {
            let (a, f) = push_one(cells, slot, z);
            accepted += a;
            full += f;
        }
    }
    (accepted, full)
}

/// One point by the scalar step: `(1, 0)` accepted, `(0, 1)` full, `(0, 0)` no cell.
#[inline(always)]
fn push_one(cells: &mut [Welford], slot: u32, z_m: f32) -> (u64, u64) {
    match cells.get_mut(slot as usize).map(|cell| cell.push(z_m)) {
        Some(true) => (1, 0),
        // The elevation is finite (the caller's contract), so a refusal is a full cell.
        Some(false) => (0, 1),
        None => (0, 0),
    }
}

/// A 4 × 4 transpose of 32-bit elements within each 128-bit lane of four registers
/// (its own inverse).
#[target_feature(enable = "avx512f")]
#[inline]
fn transpose(r: [__m512; 4]) -> [__m512; 4] {
    let pd = _mm512_castps_pd;
    let ps = _mm512_castpd_ps;
    let t0 = _mm512_unpacklo_ps(r[0], r[1]);
    let t1 = _mm512_unpackhi_ps(r[0], r[1]);
    let t2 = _mm512_unpacklo_ps(r[2], r[3]);
    let t3 = _mm512_unpackhi_ps(r[2], r[3]);
    [
        ps(_mm512_unpacklo_pd(pd(t0), pd(t2))),
        ps(_mm512_unpackhi_pd(pd(t0), pd(t2))),
        ps(_mm512_unpacklo_pd(pd(t1), pd(t3))),
        ps(_mm512_unpackhi_pd(pd(t1), pd(t3))),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wide::tests::{bits, Rng};

    fn has_avx512() -> bool {
        std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512cd")
            && std::is_x86_feature_detected!("avx512vl")
    }

    /// The scalar definition: each point pushed in order.
    fn one_by_one(cells: &mut [Welford], slots: &[u32], z: &[f32]) -> (u64, u64) {
        let (mut accepted, mut full) = (0, 0);
        for (&slot, &z) in slots.iter().zip(z) {
            let (a, f) = push_one(cells, slot, z);
            accepted += a;
            full += f;
        }
        (accepted, full)
    }

    #[test]
    fn sixteen_and_eight_lanes_push_as_one_point_at_a_time_does() {
        if !has_avx512() {
            eprintln!("this CPU has no AVX-512 F, CD and VL: nothing to compare");
            return;
        }
        let mut rng = Rng(0xA5A5_1234_5678_9ABC);
        let mut compared = 0;
        for cells_n in [1_usize, 3, 17, 64, 2500] {
            for n in [0_usize, 1, 15, 16, 17, 31, 128, 1000] {
                let mut a = vec![Welford::EMPTY; cells_n];
                // Some cells a few points from full, some already full, some with a
                // history far from zero.
                for (k, cell) in a.iter_mut().enumerate() {
                    *cell = match k % 5 {
                        0 => Welford::from_parts(u32::MAX - (k % 3) as u32, 10.0, 0.01, 0.5),
                        1 => Welford::from_parts(40, 1234.5, -0.02, 0.003),
                        _ => Some(Welford::EMPTY),
                    }
                    .unwrap();
                }
                let mut b = a.clone();
                // Repeats within a vector (neighbours too), codes of every kind.
                let slots: Vec<u32> = (0..n)
                    .map(|_| match rng.next() % 10 {
                        0 => u32::MAX - (rng.next() % 3) as u32,
                        1 => cells_n as u32,
                        _ => (rng.next() % cells_n as u64) as u32,
                    })
                    .collect();
                let z: Vec<f32> = (0..n)
                    .map(|_| 1234.0 + (rng.next() >> 40) as f32 * 1e-6)
                    .collect();
                let mut c = a.clone();
                let want = one_by_one(&mut a, &slots, &z);
                // SAFETY: the CPU has AVX-512 F, CD and VL (asked above).
                let got = unsafe { push_scattered(&mut b, &slots, &z) };
                assert_eq!(got, want, "{cells_n} cells, {n} points");
                assert!(bits(&a) == bits(&b), "{cells_n} cells, {n} points");
                // SAFETY: as above.
                let got = unsafe { push_scattered_8(&mut c, &slots, &z) };
                assert_eq!(got, want, "eight lanes, {cells_n} cells, {n} points");
                assert!(
                    bits(&a) == bits(&c),
                    "eight lanes, {cells_n} cells, {n} points"
                );
                compared += want.0 + want.1;
            }
        }
        assert!(compared > 4_000, "{compared}");
    }

    #[test]
    fn the_block_update_is_the_portable_one_on_every_path() {
        if !has_avx512() {
            eprintln!("this CPU has no AVX-512 F, CD and VL: nothing to compare");
            return;
        }
        // Scattered blocks (the vector code), blocks with runs and with a non-finite
        // elevation (ri-core's run path), through the whole block update; slots past
        // the cells are codes.
        let mut rng = Rng(0x0BAD_CAFE);
        for kind in 0..3 {
            let cells_n = 700;
            let mut a = vec![Welford::EMPTY; cells_n];
            let mut b = a.clone();
            for _ in 0..50 {
                let mut slots: Vec<u32> = (0..128)
                    .map(|_| (rng.next() % (cells_n as u64 + 40)) as u32)
                    .collect();
                let mut z: Vec<f32> = (0..128).map(|_| (rng.next() >> 41) as f32 * 1e-6).collect();
                match kind {
                    // A few neighbours in one cell (still scattered: the vector
                    // code), or many (runs).
                    0 => slots[7] = slots[6],
                    1 => {
                        for k in (10..40).step_by(3) {
                            slots[k + 1] = slots[k];
                        }
                    }
                    _ => z[9] = f32::NAN,
                }
                let want = Welford::push_block(&mut a, &slots, &z, &z, &z);
                // SAFETY: as above.
                let got = unsafe { push_block(&mut b, &slots, &z, &z, &z) };
                assert_eq!(got, want);
            }
            assert!(bits(&a) == bits(&b), "kind {kind}");
            assert!(a.iter().filter(|c| c.count() > 2).count() > 300);
        }
    }
}
