//! The smallest useful firmware: one ego grid in a `static`, a pose per frame, ingest
//! of an interleaved xyz buffer, RI read-out. `make bench` builds it at
//! `opt-level = "s"` and reports its `.text` + `.rodata` (the firmware footprint of
//! ri-core). Its panic handler is the no-panic check's, so it also proves that this
//! path cannot panic at that optimisation level.
#![no_std]
#![no_main]

use core::panic::PanicInfo;
use core::ptr::{addr_of, addr_of_mut, read_volatile, write_volatile};

use ri_core::{Config, Pose, RiGrid};

extern "C" {
    /// Deliberately undefined: a reachable panic fails the link.
    fn ri_core_panic_path_reached() -> !;
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    // SAFETY: never defined, so never called: the link fails first.
    unsafe { ri_core_panic_path_reached() }
}

/// One SR4000-sized batch of points (a DMA buffer, say), and a pose.
static mut POINTS: [f32; 3 * 64] = [0.0; 3 * 64];
static mut POSE: [f32; 16] = [0.0; 16];
static mut RI: [f32; 25 * 20] = [0.0; 25 * 20];
static mut GRID: RiGrid<25, 20> = match RiGrid::new(Config::PAPER, [0.0, -2.0]) {
    Ok(g) => g,
    Err(_) => panic!("invalid static grid"),
};

#[no_mangle]
pub extern "C" fn _start() -> ! {
    // SAFETY: single-threaded program; one exclusive borrow of each static at a time,
    // and volatile reads so that the inputs are unknown to the optimiser.
    let grid = unsafe { &mut *addr_of_mut!(GRID) };
    loop {
        let pose: [f32; 16] = unsafe { read_volatile(addr_of!(POSE)) };
        if let Ok(p) = Pose::from_row_major(&pose) {
            grid.set_pose(p);
        }
        grid.clear();
        let points: &[f32; 192] = unsafe { &*addr_of!(POINTS) };
        let n = unsafe { read_volatile(addr_of!(POINTS).cast::<u32>()) } as usize % 65;
        let _ = grid.ingest_xyz(&points[..3 * n]);
        let out: &mut [f32; 500] = unsafe { &mut *addr_of_mut!(RI) };
        let _ = grid.write_ri(out);
        unsafe { write_volatile(addr_of_mut!(RI).cast::<f32>(), out[0]) };
    }
}
