//! The cell update of a grid larger than the cache, one block late: while a block's
//! points go into their cells, the cells of the block after it are already on their
//! way from memory.
//!
//! On a grid of a million 16-byte cells the update waits on memory for nearly every
//! point (each lands in a cell nobody touched for a long time). The core bins a
//! block, then pushes it: nothing overlaps that wait. [`Ahead`] holds each binned
//! block back, asks the cache for its cells (`prefetcht0`, which never faults and
//! changes nothing but the cache), and pushes the block it held before, so the
//! binning of one block and the update of the previous one hide the fetch of the
//! next. The blocks are the core's, pushed whole, in their order, by the same
//! update: the cells come out bit for bit as without it. The last block is pushed
//! by the core's [`PushBlock::finish`].
//!
//! The held block lives in the value (2 KiB of slots and coordinates on the
//! caller's stack): nothing is allocated.

use core::cell::RefCell;

use ri_core::grid::INGEST_BLOCK;
use ri_core::PushBlock;

/// Grids of more cells than this take the late push (the `ri` crate's wide
/// paths choose per call): 1 MiB of 16-byte cells, half a core's L2 on the Xeon
/// measured in earlier sessions, all of it on the EPYC of session 8 (the same size
/// that picks the AVX-512 update's sixteen lanes). Below it the cells stay in cache
/// and holding a block back would only cost its copy.
pub(crate) const AHEAD_ABOVE_CELLS: usize = 1 << 16;

/// A block held back: its first `n` points.
struct Held {
    n: usize,
    slot: [u32; INGEST_BLOCK],
    x_m: [f32; INGEST_BLOCK],
    y_m: [f32; INGEST_BLOCK],
    z_m: [f32; INGEST_BLOCK],
}

impl Held {
    /// Pushes the held points (if any) by `push`; holds nothing after.
    #[inline(always)]
    fn push<A>(&mut self, push: &impl PushBlock<A>, cells: &mut [A]) -> (u64, u64) {
        let n = core::mem::take(&mut self.n);
        if n == 0 {
            return (0, 0);
        }
        let held = (
            self.slot.get(..n),
            self.x_m.get(..n),
            self.y_m.get(..n),
            self.z_m.get(..n),
        );
        match held {
            (Some(slot), Some(x), Some(y), Some(z)) => push.push_block(cells, slot, x, y, z),
            _ => (0, 0),
        }
    }

    /// Holds a block of at most [`INGEST_BLOCK`] points, all four slices of one
    /// length; otherwise holds nothing (`n` is 0 after).
    #[inline(always)]
    fn hold(&mut self, slots: &[u32], x_m: &[f32], y_m: &[f32], z_m: &[f32]) {
        let n = slots.len();
        let dst = (
            self.slot.get_mut(..n),
            self.x_m.get_mut(..n),
            self.y_m.get_mut(..n),
            self.z_m.get_mut(..n),
        );
        if let (Some(s), Some(x), Some(y), Some(z)) = dst {
            if x_m.len() == n && y_m.len() == n && z_m.len() == n {
                s.copy_from_slice(slots);
                x.copy_from_slice(x_m);
                y.copy_from_slice(y_m);
                z.copy_from_slice(z_m);
                self.n = n;
            }
        }
    }
}

/// `inner`, one block late (see the module's documentation); the ingest takes it by
/// reference (`&Ahead<P>`).
pub(crate) struct Ahead<P> {
    inner: P,
    held: RefCell<Held>,
}

impl<P> Ahead<P> {
    /// Holding nothing yet.
    #[inline(always)]
    pub(crate) fn new(inner: P) -> Self {
        Self {
            inner,
            held: RefCell::new(Held {
                n: 0,
                slot: [0; INGEST_BLOCK],
                x_m: [0.0; INGEST_BLOCK],
                y_m: [0.0; INGEST_BLOCK],
                z_m: [0.0; INGEST_BLOCK],
            }),
        }
    }
}

/// Asks the cache for the cells of `slots` (those inside `cells`).
#[inline(always)]
fn prefetch<A>(cells: &[A], slots: &[u32]) {
    use core::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
    for &slot in slots {
        if let Some(cell) = cells.get(slot as usize) {
            // SAFETY: SSE, the instruction's only requirement, is part of every
            // x86-64 CPU; a prefetch is a hint that reads nothing the program sees
            // and cannot fault (here the address is a live cell's, besides).
            unsafe { _mm_prefetch::<_MM_HINT_T0>((cell as *const A).cast()) };
        }
    }
}

impl<A, P: PushBlock<A>> PushBlock<A> for &Ahead<P> {
    #[inline(always)]
    fn push_block(
        &self,
        cells: &mut [A],
        slots: &[u32],
        x_m: &[f32],
        y_m: &[f32],
        z_m: &[f32],
    ) -> (u64, u64) {
        // Always succeeds: the ingest calls one method at a time, and nothing else
        // sees `held`.
        let Ok(mut held) = self.held.try_borrow_mut() else {
            return self.inner.push_block(cells, slots, x_m, y_m, z_m);
        };
        prefetch(cells, slots);
        // What is held goes first: the cells see their points in input order.
        let (a, f) = held.push(&self.inner, cells);
        held.hold(slots, x_m, y_m, z_m);
        if held.n == slots.len() {
            return (a, f);
        }
        // Not held (more than a block, or unequal lengths, which the core never
        // passes): at once.
        let (b, g) = self.inner.push_block(cells, slots, x_m, y_m, z_m);
        (a + b, f + g)
    }

    #[inline(always)]
    fn finish(&self, cells: &mut [A]) -> (u64, u64) {
        let (a, f) = match self.held.try_borrow_mut() {
            Ok(mut held) => held.push(&self.inner, cells),
            Err(_) => (0, 0),
        };
        let (b, g) = self.inner.finish(cells);
        (a + b, f + g)
    }
}
