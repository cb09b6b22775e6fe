//! The "ri, run-time dispatch" row: the bench's job (a fresh grid, ingest with the
//! transform, RI read-out) through `ri::ingest_xyz`, the hosted crate's ingest that
//! runs AVX-512 or AVX2 code where the CPU has it (`ri::ingest_isa()` says which),
//! and the check that it leaves every cell and every RI bit for bit as ri-core's
//! `ingest_xyz`. `main.rs` times the paths beside each other (AVX2 too on a CPU with
//! AVX-512, for the machines that have only AVX2).
use ri_core::{Config, Extrinsics, GridView, Pose, Welford};

use crate::workload::GridCase;

/// Which ingest the bench's job goes through.
#[derive(Clone, Copy)]
pub enum IngestPath {
    /// ri-core's `ingest_xyz`: the portable build (SSE2 here; what firmware and wasm run).
    Portable,
    /// `ri::ingest_xyz`: AVX-512 or AVX2 where the CPU has it, the same cells bit
    /// for bit.
    Dispatched,
    /// `ri::ingest_xyz_as(IngestIsa::Avx2, …)`: the AVX2 code even where the CPU
    /// has AVX-512.
    Avx2,
}

/// The bench's job through `path`. Returns the accepted count.
pub fn ingest_readout(
    path: IngestPath,
    cells: &mut [Welford],
    case: &GridCase,
    transform: (Extrinsics, Pose),
    xyz: &[f32],
    ri: &mut [f32],
) -> u64 {
    let config = Config {
        cell_size_m: case.cell_m,
        min_points: case.min_points,
        ..Config::PAPER
    };
    let Ok(mut grid) = GridView::with_storage(cells, case.cols, case.rows, config, case.origin_m)
    else {
        return 0;
    };
    grid.set_extrinsics(transform.0);
    grid.set_pose(transform.1);
    let stats = match path {
        IngestPath::Portable => grid.ingest_xyz(xyz),
        IngestPath::Dispatched => ri::ingest_xyz(&mut grid, xyz),
        IngestPath::Avx2 => ri::ingest_xyz_as(ri::IngestIsa::Avx2, &mut grid, xyz),
    };
    let _ = grid.write_ri(ri);
    stats.map_or(0, |s| s.accepted)
}

/// `Err` unless the dispatched job, and the AVX2 one, leave the cells and RI of
/// ri-core's (`cells`, `ri`, from ri-core's `ingest_xyz` on the same points) bit for
/// bit.
pub fn check(
    case: &GridCase,
    transform: (Extrinsics, Pose),
    xyz: &[f32],
    cells: &[Welford],
    ri: &[f32],
) -> Result<(), String> {
    for path in [IngestPath::Dispatched, IngestPath::Avx2] {
        let mut w_cells = vec![Welford::EMPTY; cells.len()];
        let mut w_ri = vec![0.0_f32; ri.len()];
        ingest_readout(path, &mut w_cells, case, transform, xyz, &mut w_ri);
        let bits = |c: &Welford| {
            let (n, s, m, m2) = c.parts();
            (n, s.to_bits(), m.to_bits(), m2.to_bits())
        };
        let same_cells = w_cells.iter().map(bits).eq(cells.iter().map(bits));
        let same_ri = w_ri
            .iter()
            .map(|v| v.to_bits())
            .eq(ri.iter().map(|v| v.to_bits()));
        if !(same_cells && same_ri) {
            let isa = match path {
                IngestPath::Avx2 => ri::IngestIsa::Avx2,
                _ => ri::ingest_isa(),
            };
            return Err(format!(
                "{}: ri::ingest_xyz ({isa:?}) left other cells than ri-core's ingest_xyz",
                case.name
            ));
        }
    }
    Ok(())
}
