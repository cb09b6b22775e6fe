//! One simulated SR4000 frame per terrain, with the fast ray caster and with the
//! brute-force reference march it replaced, in one run.
//!
//! `cargo bench -p ri-sim --bench frame`. Both sides render the same frame (slot 1 of
//! the drive, seed 21) from a clone of the same simulator, whose caches are warm from
//! slot 0 as they are during a drive; the clone is not timed. The frames are identical
//! (`tests/raycast.rs`). At the end this prints the mean time of each side over every
//! iteration Criterion ran, and their ratio.

use std::cell::RefCell;
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::Criterion;
use ri_sim::{Frame, SimConfig, Sr4000Sim, TerrainKind};

/// Total time and iterations measured for one side of one terrain.
#[derive(Default, Clone, Copy)]
struct Tally {
    total: Duration,
    iters: u64,
}

impl Tally {
    fn mean_ms(&self) -> f64 {
        self.total.as_secs_f64() * 1e3 / self.iters.max(1) as f64
    }
}

fn warm_sim(kind: TerrainKind, reference: bool) -> Option<Sr4000Sim> {
    let mut sim = match Sr4000Sim::new(SimConfig::new(kind, 21)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{kind}: {e}");
            return None;
        }
    };
    sim.set_reference_caster(reference);
    let mut frame = Frame::new();
    sim.next_frame(&mut frame).ok()?;
    Some(sim)
}

fn bench_side(c: &mut Criterion, kind: TerrainKind, reference: bool, tally: &RefCell<Tally>) {
    let Some(base) = warm_sim(kind, reference) else {
        return;
    };
    let side = if reference {
        "reference_march"
    } else {
        "fast_caster"
    };
    let mut group = c.benchmark_group(format!("frame_176x144_{kind}"));
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(2));
    group.bench_function(side, |b| {
        let mut frame = Frame::new();
        b.iter_custom(|iters| {
            let mut elapsed = Duration::ZERO;
            for _ in 0..iters {
                let mut sim = base.clone();
                let start = Instant::now();
                let ok = sim.next_frame(&mut frame).is_ok();
                elapsed += start.elapsed();
                black_box((ok, &frame));
            }
            let mut t = tally.borrow_mut();
            t.total += elapsed;
            t.iters += iters;
            elapsed
        });
    });
    group.finish();
}

fn main() {
    let kinds = [
        TerrainKind::Pavement,
        TerrainKind::Gravel,
        TerrainKind::Grass,
        TerrainKind::Roots,
    ];
    let tallies: Vec<[RefCell<Tally>; 2]> = kinds.iter().map(|_| Default::default()).collect();
    let mut c = Criterion::default().configure_from_args();
    for (kind, t) in kinds.iter().zip(&tallies) {
        bench_side(&mut c, *kind, false, &t[0]);
        bench_side(&mut c, *kind, true, &t[1]);
    }
    c.final_summary();
    println!("\nsummary (ms per 176 x 144 frame, mean over every timed iteration)");
    for (kind, t) in kinds.iter().zip(&tallies) {
        let (fast, slow) = (*t[0].borrow(), *t[1].borrow());
        if fast.iters == 0 || slow.iters == 0 {
            println!("  {kind:9} not measured");
            continue;
        }
        println!(
            "  {kind:9} fast caster {:7.2} ms, reference march {:7.2} ms, speed-up {:5.1}x",
            fast.mean_ms(),
            slow.mean_ms(),
            slow.mean_ms() / fast.mean_ms()
        );
    }
}
