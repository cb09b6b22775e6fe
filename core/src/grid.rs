//! The roughness grid: one implementation behind every owner of cell memory.

use core::fmt;

use glam::Affine3A;

use crate::cell::CellState;
use crate::config::{Config, ConfigError};
use crate::frames::{Extrinsics, Pose};
use crate::geometry::GridGeometry;
use crate::ingest::{IngestError, IngestStats};
use crate::stats;
use crate::validity::ValidityRule;
use crate::welford::{Accumulator, Welford};

/// Points whose map-frame elevation is further than this from the map origin (metres)
/// are counted out of grid. Nothing a ground vehicle drives on is 10 km above or below
/// its local map origin, while a corrupt 1e30 elevation would otherwise turn a cell's
/// M2 into infinity.
pub const ELEVATION_LIMIT_M: f32 = 1.0e4;

/// Memory that holds a grid's cells. Implemented for fixed-size arrays (owned grids,
/// [`RiGrid`]) and for `&mut [A]` (a caller's buffer, [`GridView`]); a front end may
/// implement it for its own buffer type (a `Vec`, C memory).
pub trait CellStorage {
    /// The accumulator in each cell.
    type Cell: Accumulator;
    /// All cells, in physical order.
    fn cells(&self) -> &[Self::Cell];
    /// All cells, in physical order, mutably.
    fn cells_mut(&mut self) -> &mut [Self::Cell];
}

impl<A: Accumulator, const COLS: usize, const ROWS: usize> CellStorage for [[A; COLS]; ROWS] {
    type Cell = A;
    fn cells(&self) -> &[A] {
        self.as_flattened()
    }
    fn cells_mut(&mut self) -> &mut [A] {
        self.as_flattened_mut()
    }
}

impl<A: Accumulator> CellStorage for &mut [A] {
    type Cell = A;
    fn cells(&self) -> &[A] {
        self
    }
    fn cells_mut(&mut self) -> &mut [A] {
        self
    }
}

/// A roughness grid over any cell storage. Use the aliases: [`RiGrid`] owns its cells
/// in a fixed-size array (`const fn new`, fits in a `static`), [`GridView`] works in a
/// caller's slice.
///
/// The grid can *roll*: [`Grid::scroll`] and [`Grid::follow`] move it over the map by
/// whole cells, clearing only the cells that come into view. Internally the cells form
/// a ring buffer; every public index is a logical `(col, row)` with (0, 0) at the
/// grid's origin corner, and flat outputs are logical row-major.
#[derive(Clone, Debug)]
pub struct Grid<S: CellStorage> {
    cells: S,
    config: Config,
    /// `config`'s validity rule, resolved to a count where the config is applied.
    pub(crate) validity: ValidityRule,
    geometry: GridGeometry,
    extrinsics: Extrinsics,
    pose: Pose,
    /// `pose ∘ extrinsics`, composed once per pose change instead of per point.
    sensor_to_map: Affine3A,
    /// Physical (col, row) of logical cell (0, 0).
    ring: [u32; 2],
}

/// A grid owning `COLS × ROWS` cells inline.
pub type RiGrid<const COLS: usize, const ROWS: usize, A = Welford> = Grid<[[A; COLS]; ROWS]>;

/// A grid over a caller's cell buffer (C ABI, wasm, runtime-sized maps).
pub type GridView<'a, A = Welford> = Grid<&'a mut [A]>;

/// Why a read-out was refused (nothing was written).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReadoutError {
    /// The output buffer holds fewer elements than the grid has cells.
    BufferTooSmall {
        /// Elements needed (`cols × rows`).
        needed: usize,
        /// Elements given.
        got: usize,
    },
    /// `(col, row)` is outside the grid.
    OutsideGrid,
    /// The cell is empty or has fewer than `min_points` points.
    NotValid,
    /// A probability or confidence outside (0, 1).
    Probability,
}

impl fmt::Display for ReadoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ReadoutError::BufferTooSmall { needed, got } => {
                write!(f, "output buffer holds {got} elements, {needed} needed")
            }
            ReadoutError::OutsideGrid => f.write_str("cell index outside the grid"),
            ReadoutError::NotValid => f.write_str("cell has fewer than min_points points"),
            ReadoutError::Probability => f.write_str("probability must be in (0, 1)"),
        }
    }
}

impl core::error::Error for ReadoutError {}

/// One entry of [`Grid::roughest`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct RoughCell {
    /// Column (map x).
    pub col: u32,
    /// Row (map y).
    pub row: u32,
    /// Roughness index.
    pub ri: f32,
    /// Points in the cell.
    pub n: u32,
}

/// Counts over a whole grid, from [`Grid::summary`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GridSummary {
    /// Cells with no point.
    pub empty: u32,
    /// Cells with fewer than `min_points` points.
    pub too_few: u32,
    /// Valid cells.
    pub valid: u32,
    /// Largest RI over valid cells, `None` if there are none.
    pub max_ri: Option<f32>,
    /// Mean RI over valid cells, `None` if there are none.
    pub mean_ri: Option<f32>,
}

impl<A: Accumulator, const COLS: usize, const ROWS: usize> Grid<[[A; COLS]; ROWS]> {
    /// An empty grid of `COLS × ROWS` cells of `config.cell_size_m`, cell (0, 0) having
    /// its corner at map `origin_m`. Identity extrinsics and pose.
    ///
    /// `const`, so a grid can live in a `static` on a microcontroller.
    pub const fn new(config: Config, origin_m: [f32; 2]) -> Result<Self, ConfigError> {
        if COLS > u32::MAX as usize || ROWS > u32::MAX as usize {
            return Err(ConfigError::Dimensions);
        }
        if let Err(e) = config.validate() {
            return Err(e);
        }
        let geometry =
            match GridGeometry::new(COLS as u32, ROWS as u32, config.cell_size_m, origin_m) {
                Ok(g) => g,
                Err(e) => return Err(e),
            };
        // `const`: a tolerance cannot be resolved to a count here (see ValidityRule).
        let validity = ValidityRule::of_const(&config);
        Ok(Self::assemble(
            [[A::EMPTY; COLS]; ROWS],
            config,
            validity,
            geometry,
        ))
    }
}

impl<S: CellStorage> Grid<S> {
    /// A grid of `cols × rows` cells in `storage`, which must hold exactly that many;
    /// every cell is reset to empty. Identity extrinsics and pose.
    pub fn with_storage(
        mut storage: S,
        cols: u32,
        rows: u32,
        config: Config,
        origin_m: [f32; 2],
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        let geometry = GridGeometry::new(cols, rows, config.cell_size_m, origin_m)?;
        if storage.cells().len() != geometry.cell_count() {
            return Err(ConfigError::CellBuffer);
        }
        storage.cells_mut().fill(S::Cell::EMPTY);
        let validity = ValidityRule::resolve(&config);
        Ok(Self::assemble(storage, config, validity, geometry))
    }

    /// A fresh grid over checked parts: identity transforms, no scroll.
    const fn assemble(
        cells: S,
        config: Config,
        validity: ValidityRule,
        geometry: GridGeometry,
    ) -> Self {
        Self {
            cells,
            config,
            validity,
            geometry,
            extrinsics: Extrinsics::IDENTITY,
            pose: Pose::IDENTITY,
            sensor_to_map: Affine3A::IDENTITY,
            ring: [0, 0],
        }
    }

    /// The method parameters.
    pub const fn config(&self) -> &Config {
        &self.config
    }

    /// Where the grid lies in the map.
    pub const fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Sensor → vehicle transform.
    pub const fn extrinsics(&self) -> &Extrinsics {
        &self.extrinsics
    }

    /// Vehicle → map transform.
    pub const fn pose(&self) -> &Pose {
        &self.pose
    }

    /// Changes clearance and `min_points` (a read-out setting: accumulated points stay).
    /// The cell size cannot change without re-binning; it must equal the current one.
    pub fn set_config(&mut self, config: Config) -> Result<(), ConfigError> {
        config.validate()?;
        if config.cell_size_m != self.config.cell_size_m {
            return Err(ConfigError::CellSize);
        }
        self.validity = ValidityRule::resolve(&config);
        self.config = config;
        Ok(())
    }

    /// Sets the sensor → vehicle transform for the following ingests.
    pub fn set_extrinsics(&mut self, extrinsics: Extrinsics) {
        self.extrinsics = extrinsics;
        self.sensor_to_map = *self.pose.affine() * *extrinsics.affine();
    }

    /// Sets the vehicle → map transform for the following ingests.
    pub fn set_pose(&mut self, pose: Pose) {
        self.pose = pose;
        self.sensor_to_map = *pose.affine() * *self.extrinsics.affine();
    }

    /// Empties every cell (an ego grid does this once per frame).
    pub fn clear(&mut self) {
        self.cells.cells_mut().fill(S::Cell::EMPTY);
    }

    /// Every cell in physical order, for per-cell passes in sibling modules
    /// (the end of a frame in [`crate::tracked`]).
    pub(crate) fn cells_mut(&mut self) -> &mut [S::Cell] {
        self.cells.cells_mut()
    }

    /// `pose ∘ extrinsics` as ingest applies it (for [`crate::noise`]'s ingest).
    pub(crate) const fn sensor_to_map(&self) -> &Affine3A {
        &self.sensor_to_map
    }

    /// Physical storage index of logical cell `(col, row)`; both must be in range.
    #[inline]
    fn physical_index(&self, col: u32, row: u32) -> usize {
        let cols = self.geometry.cols() as usize;
        let rows = self.geometry.rows() as usize;
        let mut c = col as usize + self.ring[0] as usize;
        if c >= cols {
            c -= cols;
        }
        let mut r = row as usize + self.ring[1] as usize;
        if r >= rows {
            r -= rows;
        }
        r * cols + c
    }

    /// The accumulator of logical cell `(col, row)`.
    pub fn accumulator(&self, col: u32, row: u32) -> Option<&S::Cell> {
        self.geometry.index(col, row)?;
        self.cells.cells().get(self.physical_index(col, row))
    }

    /// The accumulator of logical cell `(col, row)`, mutably: how a front end puts back
    /// cells it saved (a Python pickle restores each cell from
    /// [`crate::Welford::from_parts`]).
    pub fn accumulator_mut(&mut self, col: u32, row: u32) -> Option<&mut S::Cell> {
        self.geometry.index(col, row)?;
        let i = self.physical_index(col, row);
        self.cells.cells_mut().get_mut(i)
    }

    /// Adds points given in the sensor frame; the core of every ingest form.
    ///
    /// Each point is transformed by `pose ∘ extrinsics`; non-finite points, points
    /// outside the grid or beyond [`ELEVATION_LIMIT_M`] are counted and skipped.
    ///
    /// Points go through in blocks of [`INGEST_BLOCK`]: the transform and the choice of
    /// cell run over a whole block in straight-line code the compiler vectorises, then
    /// the block's accepted points go to [`Accumulator::push_block`] in input order.
    // On x86-64 every ingest form is inlined, down to the per-point code, into its
    // caller: a hosted front end that calls it from a function compiled for AVX2
    // (the `ri` crate's runtime dispatch) gets the whole hot loop in 256-bit
    // vectors. Elsewhere (a Cortex-M4F, wasm) nothing is forced, so the firmware's
    // code is not duplicated per ingest form.
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    pub fn ingest_points<I>(&mut self, points_sensor_m: I) -> IngestStats
    where
        I: IntoIterator<Item = [f32; 3]>,
    {
        self.ingest_points_with(points_sensor_m, CellsOwn)
    }

    /// [`Grid::ingest_points`] with each block's accepted points handed to
    /// `push_block` instead of the cell's own [`Accumulator::push_block`]
    /// ([`CellsOwn`]): the hook through which a hosted crate runs the cell update in
    /// vector instructions this crate does not use (the `ri` crate's AVX-512 code).
    /// `push_block` must leave the cells and return exactly what
    /// [`Accumulator::push_block`] would; the binning, the blocks and the stats are
    /// this crate's.
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    pub fn ingest_points_with<I>(
        &mut self,
        points_sensor_m: I,
        push_block: impl PushBlock<S::Cell>,
    ) -> IngestStats
    where
        I: IntoIterator<Item = [f32; 3]>,
    {
        let mut points = points_sensor_m.into_iter();
        self.ingest_blocks(|block| block.fill(&mut points), push_block)
    }

    /// The ingest loop over blocks that `fill` provides (it returns how many points
    /// it wrote; fewer than a block means it is the last).
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    fn ingest_blocks(
        &mut self,
        mut fill: impl FnMut(&mut Block) -> usize,
        push_block: impl PushBlock<S::Cell>,
    ) -> IngestStats {
        let mut stats = IngestStats::default();
        let mut input = Block::EMPTY;
        let mut binned = Binned::EMPTY;
        if self.geometry.cell_count() >= CODE_NEAR_EDGE as usize {
            // So many cells (2³² − 3 or more, 64 GiB of them) that the codes would be
            // cell indices: one point at a time, as the division decides.
            loop {
                let n = fill(&mut input);
                let points = input.x.iter().zip(&input.y).zip(&input.z).take(n);
                for ((&x, &y), &z) in points {
                    stats += self.ingest_one([x, y, z]);
                }
                if n < INGEST_BLOCK {
                    return stats;
                }
            }
        }
        let binner = Binner::new(&self.sensor_to_map, &self.geometry, self.ring);
        loop {
            let n = fill(&mut input);
            if n == 0 {
                break;
            }
            let non_finite = binner.bin_block(&input, n, &mut binned);
            let (accepted, full) = push_block.push_block(
                self.cells.cells_mut(),
                binned.slot.get(..n).unwrap_or(&[]),
                binned.x.get(..n).unwrap_or(&[]),
                binned.y.get(..n).unwrap_or(&[]),
                binned.z.get(..n).unwrap_or(&[]),
            );
            // The tail of a short block holds the previous block's points (or
            // zeros): binned, but not pushed, and not counted.
            stats.points_in += n as u64;
            stats.non_finite += non_finite;
            stats.accepted += accepted;
            stats.cell_full += full;
            if n < INGEST_BLOCK {
                break;
            }
        }
        let (accepted, full) = push_block.finish(self.cells.cells_mut());
        stats.accepted += accepted;
        stats.cell_full += full;
        // Everything else had no cell (outside, beyond the elevation limit). From
        // the sums: a block's counts may come with a later block (see
        // `PushBlock::finish`).
        stats.out_of_grid = stats
            .points_in
            .saturating_sub(stats.non_finite)
            .saturating_sub(stats.accepted)
            .saturating_sub(stats.cell_full);
        stats
    }

    /// One point, without blocks: the ingest of grids too large for the block codes.
    fn ingest_one(&mut self, [x, y, z]: [f32; 3]) -> IngestStats {
        let mut stats = IngestStats {
            points_in: 1,
            ..IngestStats::default()
        };
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            stats.non_finite = 1;
            return stats;
        }
        let p = self
            .sensor_to_map
            .transform_point3a(glam::Vec3A::new(x, y, z));
        let cell = if p.z.abs() <= ELEVATION_LIMIT_M {
            self.geometry.cell_of(p.x, p.y)
        } else {
            None
        };
        let pushed = cell.and_then(|(col, row)| {
            let index = self.physical_index(col, row);
            let cell = self.cells.cells_mut().get_mut(index)?;
            Some(cell.push_point(p))
        });
        match pushed {
            Some(true) => stats.accepted = 1,
            Some(false) => stats.cell_full = 1,
            None => stats.out_of_grid = 1,
        }
        stats
    }

    /// Adds interleaved `[x0, y0, z0, x1, …]` sensor-frame points (metres).
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    pub fn ingest_xyz(&mut self, xyz_m: &[f32]) -> Result<IngestStats, IngestError> {
        self.ingest_xyz_with(xyz_m, CellsOwn)
    }

    /// [`Grid::ingest_xyz`] with the cell update `push_block` (see
    /// [`Grid::ingest_points_with`]).
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    pub fn ingest_xyz_with(
        &mut self,
        xyz_m: &[f32],
        push_block: impl PushBlock<S::Cell>,
    ) -> Result<IngestStats, IngestError> {
        if xyz_m.len() % 3 != 0 {
            return Err(IngestError::NotMultipleOf3 { len: xyz_m.len() });
        }
        let mut chunks = xyz_m.chunks(3 * INGEST_BLOCK);
        let fill = |block: &mut Block| chunks.next().map_or(0, |c| block.fill_xyz(c));
        Ok(self.ingest_blocks(fill, push_block))
    }

    /// Adds planar sensor-frame points (metres), e.g. the SR4000's x, y, z images.
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    pub fn ingest_planar(
        &mut self,
        x_m: &[f32],
        y_m: &[f32],
        z_m: &[f32],
    ) -> Result<IngestStats, IngestError> {
        self.ingest_planar_with(x_m, y_m, z_m, CellsOwn)
    }

    /// [`Grid::ingest_planar`] with the cell update `push_block` (see
    /// [`Grid::ingest_points_with`]).
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    pub fn ingest_planar_with(
        &mut self,
        x_m: &[f32],
        y_m: &[f32],
        z_m: &[f32],
        push_block: impl PushBlock<S::Cell>,
    ) -> Result<IngestStats, IngestError> {
        if x_m.len() != y_m.len() || y_m.len() != z_m.len() {
            return Err(IngestError::LengthMismatch {
                x: x_m.len(),
                y: y_m.len(),
                z: z_m.len(),
            });
        }
        let mut chunks = x_m
            .chunks(INGEST_BLOCK)
            .zip(y_m.chunks(INGEST_BLOCK))
            .zip(z_m.chunks(INGEST_BLOCK));
        let fill = |block: &mut Block| {
            chunks
                .next()
                .map_or(0, |((x, y), z)| block.fill_planar(x, y, z))
        };
        Ok(self.ingest_blocks(fill, push_block))
    }

    /// Adds `n` points whose x, y, z are native-endian `f32`s found every
    /// `stride_bytes` bytes in three byte buffers — the form the C ABI exposes so that
    /// planar (stride 4), interleaved xyz (stride 12) and PCL `PointXYZ` (stride 16)
    /// buffers all pass without copying. The three buffers may be the same memory.
    /// Each must hold at least `(n − 1) × stride_bytes + 4` bytes.
    pub fn ingest_strided(
        &mut self,
        x: &[u8],
        y: &[u8],
        z: &[u8],
        n: usize,
        stride_bytes: usize,
    ) -> Result<IngestStats, IngestError> {
        Ok(self.ingest_points(strided_points(x, y, z, n, stride_bytes)?))
    }

    /// The state of logical cell `(col, row)`; `None` outside the grid.
    pub fn cell(&self, col: u32, row: u32) -> Option<CellState> {
        self.accumulator(col, row).map(|a| self.state_of(a))
    }

    /// Every cell's state in logical row-major order.
    pub fn states(&self) -> impl Iterator<Item = CellState> + '_ {
        let cols = self.geometry.cols();
        let rows = self.geometry.rows();
        (0..rows).flat_map(move |row| {
            (0..cols).map(move |col| self.cell(col, row).unwrap_or(CellState::Empty))
        })
    }

    /// Writes one value per cell, logical row-major, into `out[..cols × rows]`.
    fn write_with<T>(
        &self,
        out: &mut [T],
        value: impl Fn(CellState) -> T,
    ) -> Result<usize, ReadoutError> {
        let needed = self.geometry.cell_count();
        let Some(out) = out.get_mut(..needed) else {
            return Err(ReadoutError::BufferTooSmall {
                needed,
                got: out.len(),
            });
        };
        for (slot, state) in out.iter_mut().zip(self.states()) {
            *slot = value(state);
        }
        Ok(needed)
    }

    /// RI per cell (NaN where not valid). Returns the number of values written.
    pub fn write_ri(&self, out: &mut [f32]) -> Result<usize, ReadoutError> {
        self.write_with(out, |s| s.ri().unwrap_or(f32::NAN))
    }

    /// Point count per cell.
    pub fn write_counts(&self, out: &mut [u32]) -> Result<usize, ReadoutError> {
        self.write_with(out, |s| s.count())
    }

    /// Mean elevation per cell (metres; NaN where not valid).
    pub fn write_mean_m(&self, out: &mut [f32]) -> Result<usize, ReadoutError> {
        self.write_with(out, |s| match s {
            CellState::Valid { mean_m, .. } => mean_m,
            _ => f32::NAN,
        })
    }

    /// Elevation standard deviation per cell (metres; NaN where not valid).
    pub fn write_std_m(&self, out: &mut [f32]) -> Result<usize, ReadoutError> {
        self.write_with(out, |s| match s {
            CellState::Valid { std_m, .. } => std_m,
            _ => f32::NAN,
        })
    }

    /// [`crate::CellKind`] code per cell (0 empty, 1 too few, 2 valid).
    pub fn write_states(&self, out: &mut [u8]) -> Result<usize, ReadoutError> {
        self.write_with(out, |s| s.kind() as u8)
    }

    fn valid_cell(&self, col: u32, row: u32) -> Result<(f32, u32), ReadoutError> {
        match self.cell(col, row) {
            None => Err(ReadoutError::OutsideGrid),
            Some(CellState::Valid { std_m, n, .. }) => Ok((std_m, n)),
            Some(_) => Err(ReadoutError::NotValid),
        }
    }

    /// Probabilistic maximum step height (metres): the width of the central
    /// `probability` band of the cell's elevations, `2 · z((1 + p) / 2) · σ`
    /// (3.92 σ for p = 0.95). See [`crate::stats`].
    pub fn step_height_m(&self, col: u32, row: u32, probability: f32) -> Result<f32, ReadoutError> {
        let (std_m, _) = self.valid_cell(col, row)?;
        let factor =
            stats::central_band_factor(f64::from(probability)).ok_or(ReadoutError::Probability)?;
        Ok((factor * f64::from(std_m)) as f32)
    }

    /// Upper confidence bound on the cell's RI at `confidence` (e.g. 0.95), from the χ²
    /// distribution of the sample variance of n points. See [`crate::stats`].
    pub fn ri_upper_bound(&self, col: u32, row: u32, confidence: f32) -> Result<f32, ReadoutError> {
        let (std_m, n) = self.valid_cell(col, row)?;
        let factor =
            stats::std_upper_factor(n, f64::from(confidence)).ok_or(ReadoutError::Probability)?;
        Ok((factor * f64::from(std_m) / f64::from(self.config.clearance_m)) as f32)
    }

    /// The roughest valid cells into `out`, roughest first (ties: lower row-major
    /// index first); as many as `out` holds or the grid has valid cells. Returns the
    /// number written. For a speed planner: "what is the worst ground ahead".
    pub fn roughest_into(&self, out: &mut [RoughCell]) -> usize {
        let mut len = 0;
        let cells = (0..self.geometry.rows())
            .flat_map(|row| (0..self.geometry.cols()).map(move |col| (col, row)));
        for (col, row) in cells {
            let Some(CellState::Valid { ri, n, .. }) = self.cell(col, row) else {
                continue;
            };
            let Some(filled) = out.get_mut(..len) else {
                break;
            };
            let at = filled.iter().position(|c| c.ri < ri).unwrap_or(len);
            if at >= out.len() {
                continue;
            }
            // Shift the tail down one place (dropping the last if full), then insert.
            // Written with `get` (not `rotate_right`) so no bounds panic is linked in.
            len = (len + 1).min(out.len());
            for i in (at + 1..len).rev() {
                if let Some(prev) = out.get(i - 1).copied() {
                    if let Some(slot) = out.get_mut(i) {
                        *slot = prev;
                    }
                }
            }
            if let Some(slot) = out.get_mut(at) {
                *slot = RoughCell { col, row, ri, n };
            }
        }
        len
    }

    /// The `K` roughest valid cells, roughest first (see [`Grid::roughest_into`]).
    pub fn roughest<const K: usize>(&self) -> heapless::Vec<RoughCell, K> {
        let mut buf = [RoughCell::default(); K];
        let len = self.roughest_into(&mut buf);
        let mut top = heapless::Vec::new();
        // Cannot fail: `len` ≤ K.
        let _ = top.extend_from_slice(buf.get(..len).unwrap_or(&[]));
        top
    }

    /// Counts of empty / too-few / valid cells and the RI range.
    pub fn summary(&self) -> GridSummary {
        let mut s = GridSummary::default();
        let mut sum_ri = 0.0_f64;
        for state in self.states() {
            match state {
                CellState::Empty => s.empty += 1,
                CellState::TooFew { .. } => s.too_few += 1,
                CellState::Valid { ri, .. } => {
                    s.valid += 1;
                    sum_ri += f64::from(ri);
                    s.max_ri = Some(s.max_ri.map_or(ri, |m: f32| m.max(ri)));
                }
            }
        }
        if s.valid > 0 {
            s.mean_ri = Some((sum_ri / f64::from(s.valid)) as f32);
        }
        s
    }

    /// Folds every cell of `other` into this grid, cell by cell (tiles, or grids
    /// filled on several threads). Both must have the same geometry. Returns the
    /// number of cells that could not merge because their count would overflow.
    pub fn merge_from<T: CellStorage<Cell = S::Cell>>(
        &mut self,
        other: &Grid<T>,
    ) -> Result<u32, ConfigError> {
        if other.geometry != self.geometry {
            return Err(ConfigError::Dimensions);
        }
        let mut overflowed = 0;
        for row in 0..self.geometry.rows() {
            for col in 0..self.geometry.cols() {
                let (Some(src), dst) = (
                    other.accumulator(col, row).copied(),
                    self.physical_index(col, row),
                ) else {
                    continue;
                };
                if let Some(cell) = self.cells.cells_mut().get_mut(dst) {
                    if !cell.merge(&src) {
                        overflowed += 1;
                    }
                }
            }
        }
        Ok(overflowed)
    }

    /// Moves the grid over the map by whole cells: logical cell (c, r) afterwards
    /// covers the ground that (c + d_cols, r + d_rows) covered before. Cells that stay
    /// in view keep their points; those coming into view start empty. Returns `false`,
    /// changing nothing, if the new origin would not be finite.
    pub fn scroll(&mut self, d_cols: i32, d_rows: i32) -> bool {
        let Some(geometry) = self.geometry.shifted(i64::from(d_cols), i64::from(d_rows)) else {
            return false;
        };
        let cols = self.geometry.cols();
        let rows = self.geometry.rows();
        let (c0, r0) = (self.ring[0], self.ring[1]);
        self.clear_ring_band(d_cols, cols, c0, true);
        self.clear_ring_band(d_rows, rows, r0, false);
        self.ring = [ring_add(c0, d_cols, cols), ring_add(r0, d_rows, rows)];
        self.geometry = geometry;
        true
    }

    /// Clears the physical columns (or rows) that a scroll by `d` brings into view:
    /// those that held logical indices `[0, d)` for `d > 0`, `[len + d, len)` for
    /// `d < 0`.
    fn clear_ring_band(&mut self, d: i32, len: u32, ring_start: u32, columns: bool) {
        let count = d.unsigned_abs().min(len);
        let first_logical = if d >= 0 { 0 } else { len - count };
        let cols = self.geometry.cols() as usize;
        let rows = self.geometry.rows() as usize;
        let cells = self.cells.cells_mut();
        for k in 0..count {
            let physical = ring_add(ring_start, (first_logical + k) as i32, len) as usize;
            if columns {
                for r in 0..rows {
                    if let Some(c) = cells.get_mut(r * cols + physical) {
                        *c = S::Cell::EMPTY;
                    }
                }
            } else if let Some(band) = cells.get_mut(physical * cols..(physical + 1) * cols) {
                band.fill(S::Cell::EMPTY);
            }
        }
    }

    /// Scrolls so that map point `(x_m, y_m)` (typically the vehicle) lies in the
    /// grid's central cell; a rolling world-fixed map calls this every frame. Returns
    /// the `(d_cols, d_rows)` scrolled.
    pub fn follow(&mut self, x_m: f32, y_m: f32) -> (i32, i32) {
        let g = &self.geometry;
        let s = g.cell_size_m();
        let want_x = x_m - g.cols() as f32 * s * 0.5;
        let want_y = y_m - g.rows() as f32 * s * 0.5;
        let dc = libm::roundf((want_x - g.origin_m()[0]) / s);
        let dr = libm::roundf((want_y - g.origin_m()[1]) / s);
        if !(dc.is_finite() && dr.is_finite()) {
            return (0, 0);
        }
        // `as` saturates; a jump beyond i32 cells clears everything anyway.
        let (dc, dr) = (dc as i32, dr as i32);
        if (dc, dr) != (0, 0) && self.scroll(dc, dr) {
            (dc, dr)
        } else {
            (0, 0)
        }
    }
}

/// The points of three strided byte buffers (`n` f32 values each, `stride_bytes`
/// apart, native byte order), after checking that the stride holds an f32 and that
/// every buffer holds all `n`: the layout check and reader of every strided ingest.
pub(crate) fn strided_points<'a>(
    x: &'a [u8],
    y: &'a [u8],
    z: &'a [u8],
    n: usize,
    stride_bytes: usize,
) -> Result<impl Iterator<Item = [f32; 3]> + 'a, IngestError> {
    if stride_bytes < 4 {
        return Err(IngestError::StrideTooSmall { stride_bytes });
    }
    if n > 0 {
        let needed_bytes = (n - 1)
            .checked_mul(stride_bytes)
            .and_then(|v| v.checked_add(4))
            .unwrap_or(usize::MAX);
        let got_bytes = x.len().min(y.len()).min(z.len());
        if got_bytes < needed_bytes {
            return Err(IngestError::BufferTooShort {
                needed_bytes,
                got_bytes,
            });
        }
    }
    let read = move |buf: &[u8], i: usize| -> f32 {
        // In bounds by the check above; a miss would read as NaN and be counted.
        buf.get(i * stride_bytes..)
            .and_then(|b| b.first_chunk::<4>())
            .map_or(f32::NAN, |b| f32::from_ne_bytes(*b))
    };
    Ok((0..n).map(move |i| [read(x, i), read(y, i), read(z, i)]))
}

/// `(start + d) mod len` for a ring of `len` ≥ 1 slots.
fn ring_add(start: u32, d: i32, len: u32) -> u32 {
    let len = i64::from(len);
    (i64::from(start) + i64::from(d)).rem_euclid(len) as u32
}

/// A block's cell update, as the grid's ingest hands it the accepted points of a
/// block (see [`Grid::ingest_points_with`]). [`CellsOwn`] is the cell's own.
pub trait PushBlock<A> {
    /// [`Accumulator::push_block`]'s contract: point `i` goes to `cells[slots[i]]`
    /// (a slot outside `cells` is no cell), in order; returns `(accepted,
    /// cell_full)`.
    fn push_block(
        &self,
        cells: &mut [A],
        slots: &[u32],
        x_m: &[f32],
        y_m: &[f32],
        z_m: &[f32],
    ) -> (u64, u64);

    /// Called once, after the last block: an update that holds points back (the
    /// `ri` crate's, which pushes each block one block late, so that the cells of the
    /// next are fetched meanwhile) pushes them here, in order, and returns their
    /// `(accepted, cell_full)`. A block's counts may so arrive with a later call; the
    /// ingest uses only their sums. The default holds nothing back.
    #[inline(always)]
    fn finish(&self, cells: &mut [A]) -> (u64, u64) {
        let _ = cells;
        (0, 0)
    }
}

/// The cell's own block update, [`Accumulator::push_block`]: what every ingest form
/// without `_with` uses.
#[derive(Clone, Copy, Debug, Default)]
pub struct CellsOwn;

impl<A: Accumulator> PushBlock<A> for CellsOwn {
    // A trait method called statically, so it inlines into the ingest (and, on
    // x86-64, with it into a caller compiled for wider vectors).
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    fn push_block(
        &self,
        cells: &mut [A],
        slots: &[u32],
        x_m: &[f32],
        y_m: &[f32],
        z_m: &[f32],
    ) -> (u64, u64) {
        A::push_block(cells, slots, x_m, y_m, z_m)
    }
}

/// Points per block of the ingest pipeline. 128 points are 1.5 KiB of input and
/// 2 KiB of accepted points on the stack: enough to amortise the per-block work,
/// small enough for a microcontroller's stack.
pub const INGEST_BLOCK: usize = 128;

/// One block of sensor-frame points, structure of arrays.
struct Block {
    x: [f32; INGEST_BLOCK],
    y: [f32; INGEST_BLOCK],
    z: [f32; INGEST_BLOCK],
}

impl Block {
    const EMPTY: Self = Self {
        x: [0.0; INGEST_BLOCK],
        y: [0.0; INGEST_BLOCK],
        z: [0.0; INGEST_BLOCK],
    };

    /// Copies up to a block of interleaved xyz; returns the points copied.
    #[inline]
    fn fill_xyz(&mut self, xyz: &[f32]) -> usize {
        // A full block by constant indices: the compiler turns the stride-3 loads
        // into vector loads and shuffles (and proves every index in bounds).
        if let Some(full) = xyz.first_chunk::<{ 3 * INGEST_BLOCK }>() {
            for i in 0..INGEST_BLOCK {
                self.x[i] = full[3 * i];
                self.y[i] = full[3 * i + 1];
                self.z[i] = full[3 * i + 2];
            }
            return INGEST_BLOCK;
        }
        let mut n = 0;
        let slots = self
            .x
            .iter_mut()
            .zip(self.y.iter_mut())
            .zip(self.z.iter_mut());
        for (((x, y), z), p) in slots.zip(xyz.chunks_exact(3)) {
            if let [px, py, pz] = *p {
                (*x, *y, *z) = (px, py, pz);
            }
            n += 1;
        }
        n
    }

    /// Copies up to a block of planar x, y, z (equal lengths); returns the count.
    #[inline]
    fn fill_planar(&mut self, x: &[f32], y: &[f32], z: &[f32]) -> usize {
        let n = x.len().min(y.len()).min(z.len()).min(INGEST_BLOCK);
        for (dst, src) in [(&mut self.x, x), (&mut self.y, y), (&mut self.z, z)] {
            if let (Some(d), Some(s)) = (dst.get_mut(..n), src.get(..n)) {
                d.copy_from_slice(s);
            }
        }
        n
    }

    /// Non-finite points among the first `n`.
    fn non_finite(&self, n: usize) -> u64 {
        let points = self.x.iter().zip(&self.y).zip(&self.z).take(n);
        points
            .filter(|((x, y), z)| !(x.is_finite() && y.is_finite() && z.is_finite()))
            .count() as u64
    }

    /// Takes up to a block of points; returns how many.
    #[inline]
    fn fill<I: Iterator<Item = [f32; 3]>>(&mut self, points: &mut I) -> usize {
        let mut n = 0;
        let slots = self
            .x
            .iter_mut()
            .zip(self.y.iter_mut())
            .zip(self.z.iter_mut());
        for (((x, y), z), [px, py, pz]) in slots.zip(points) {
            *x = px;
            *y = py;
            *z = pz;
            n += 1;
        }
        n
    }
}

/// One binned block: physical cell index (or a code: no cell) and map-frame
/// coordinates.
struct Binned {
    slot: [u32; INGEST_BLOCK],
    x: [f32; INGEST_BLOCK],
    y: [f32; INGEST_BLOCK],
    z: [f32; INGEST_BLOCK],
}

impl Binned {
    const EMPTY: Self = Self {
        slot: [0; INGEST_BLOCK],
        x: [0.0; INGEST_BLOCK],
        y: [0.0; INGEST_BLOCK],
        z: [0.0; INGEST_BLOCK],
    };
}

/// Per-point outcome of a block's vectorised pass; physical cell indices lie below
/// these codes (the fast path is off for grids with that many cells). A code is not
/// a cell of the storage, so [`Accumulator::push_block`] skips it. The vectorised
/// pass writes all ones (`u32::MAX`) for a point with no cell (outside, beyond the
/// elevation limit, non-finite); the division's fix-up writes [`CODE_OUT`].
const CODE_OUT: u32 = u32::MAX - 1;
/// Too close to a cell edge (or the grid's far edge) for the reciprocal to decide:
/// the division decides, exactly as [`GridGeometry::cell_of`] always has.
const CODE_NEAR_EDGE: u32 = u32::MAX - 2;

/// Relative distance from a whole number (in cells) below which the reciprocal's
/// product may fall on the other side of an edge than the division: `q·s⁻¹` and
/// `q / s` differ by less than 4 units of 2⁻²⁴ relative (three roundings), so 8 is
/// a margin of 2.
const EDGE_REL: f32 = 1.0 / (1u32 << 21) as f32;

/// Largest column or row count of the fast path: the floor in [`Binner::axis`]
/// needs cell coordinates below 2²³ (a margin of 2 over the grid's far edge).
const FAST_MAX_CELLS_PER_AXIS: u32 = 1 << 22;

/// Everything the per-point work needs, unpacked once per ingest call.
struct Binner<'g> {
    /// Affine columns: x axis, y axis, z axis, translation.
    m: [f32; 12],
    geometry: &'g GridGeometry,
    origin_m: [f32; 2],
    cells_per_m: f32,
    /// At or above this cell coordinate a point is outside by the division too.
    out_above: [f32; 2],
    cols: u32,
    rows: u32,
    ring: [u32; 2],
    /// Whether the reciprocal may decide (see [`Binner::new`]); otherwise every
    /// point is decided by the division.
    fast: bool,
}

impl<'g> Binner<'g> {
    fn new(transform: &Affine3A, geometry: &'g GridGeometry, ring: [u32; 2]) -> Self {
        let cells_per_m = 1.0 / geometry.cell_size_m();
        let (cols, rows) = (geometry.cols(), geometry.rows());
        // The error bound behind EDGE_REL needs a normal reciprocal (a cell size
        // above ~8.5e37 m would make it subnormal), exact cell coordinates, and
        // indices that cannot collide with the codes.
        let fast = cells_per_m.is_normal()
            && cols <= FAST_MAX_CELLS_PER_AXIS
            && rows <= FAST_MAX_CELLS_PER_AXIS
            && geometry.cell_count() < CODE_NEAR_EDGE as usize;
        let margin = 1.0 + 1.0 / (1u32 << 20) as f32;
        Self {
            m: transform.to_cols_array(),
            geometry,
            origin_m: geometry.origin_m(),
            cells_per_m,
            out_above: [cols as f32 * margin, rows as f32 * margin],
            cols,
            rows,
            ring,
            fast,
        }
    }

    /// Sensor → map, in glam's order of operations (`((c0·x + c1·y) + c2·z) + t`,
    /// no fused multiply-add), so every front end sees the same bits as
    /// `Affine3A::transform_point3a`.
    #[inline(always)]
    fn transform(&self, x: f32, y: f32, z: f32) -> [f32; 3] {
        let m = &self.m;
        [
            m[0] * x + m[3] * y + m[6] * z + m[9],
            m[1] * x + m[4] * y + m[7] * z + m[10],
            m[2] * x + m[5] * y + m[8] * z + m[11],
        ]
    }

    /// Physical index of logical cell `(col, row)`, both in range (`i32` lanes: SSE2
    /// compares and adds them natively, not `u32`s).
    #[inline(always)]
    fn physical(&self, col: i32, row: i32) -> u32 {
        // Wrapping: only used when `fast`, where nothing wraps; elsewhere the value
        // is discarded, and wrapping keeps that free of overflow checks.
        let (cols, rows) = (self.cols as i32, self.rows as i32);
        let c = col.wrapping_add(self.ring[0] as i32);
        let c = if c >= cols { c.wrapping_sub(cols) } else { c };
        let r = row.wrapping_add(self.ring[1] as i32);
        let r = if r >= rows { r.wrapping_sub(rows) } else { r };
        r.wrapping_mul(cols).wrapping_add(c) as u32
    }

    /// Classifies a cell coordinate `q` (map coordinate minus origin, times cells
    /// per metre) along one axis: `(outside, near_edge, k)`. `outside`: the division
    /// puts it outside too. Otherwise, unless `near_edge`, the division's cell is
    /// exactly `k = floor(q)` (which may still be past the last cell).
    ///
    /// Floor and conversion use the 2²³ trick (adding 2²³ leaves the nearest integer
    /// in the low mantissa bits), so the loop stays in vector registers: a saturating
    /// `as i32` would not vectorise. Valid for 0 ≤ q < 2²³; other `q` are outside.
    /// Near an edge means within `tol` of the nearest integer: `q − nearest` is exact
    /// (Sterbenz), and for `tol` < ½ that is the same as `floor(q)` or `floor(q) + 1`
    /// being within `tol` (for `tol` ≥ ½ both say near).
    #[inline(always)]
    fn axis(&self, q: f32, out_above: f32) -> (bool, bool, i32) {
        const TWO_23: f32 = 8_388_608.0;
        // NaN fails both comparisons, so it is outside.
        let outside = !(q >= 0.0 && q < out_above);
        let r = q + TWO_23;
        let nearest = r - TWO_23;
        let above = nearest > q;
        let k = (r.to_bits() as i32)
            .wrapping_sub(TWO_23.to_bits() as i32)
            .wrapping_sub(i32::from(above));
        let near = (q - nearest).abs() <= q * EDGE_REL;
        (outside, near, k)
    }

    /// Bins the first `n` points of a block: [`Binner::passes`] over the whole block
    /// (a constant trip count, which the compiler vectorises best) when it is full,
    /// over `n` rounded up to 8 otherwise, so that a call with a few points costs a
    /// few points' work. Lanes past `n` hold stale points and are ignored. Returns the
    /// number of non-finite points among the first `n`.
    #[cfg_attr(target_arch = "x86_64", inline(always))]
    fn bin_block(&self, input: &Block, n: usize, out: &mut Binned) -> u64 {
        let lanes = if n >= INGEST_BLOCK {
            INGEST_BLOCK
        } else {
            n.next_multiple_of(8).min(INGEST_BLOCK)
        };
        let maybe_non_finite = if lanes == INGEST_BLOCK {
            self.passes(input, out, INGEST_BLOCK)
        } else {
            self.passes(input, out, lanes)
        };
        // Rare (a block with a non-finite or out-of-limit elevation): count exactly.
        if maybe_non_finite {
            input.non_finite(n)
        } else {
            0
        }
    }

    /// The binning of `lanes` points: transform, limits, cell (reciprocal, with the
    /// division near edges). Writes, per point, the physical cell index or a code at
    /// or above [`CODE_NEAR_EDGE`] (no cell), and the map-frame coordinates. Returns
    /// whether any lane may hold a non-finite point.
    ///
    /// Non-finite points need no test of their own here: a NaN or infinite
    /// coordinate makes every coordinate of the transformed point non-finite (each
    /// row has a term `m·∞` or `m·NaN`, which is never finite, and adding finite
    /// terms keeps it so), so such a point is outside (its `q` fails the range test)
    /// and beyond the elevation limit. A block where no point is beyond the limit
    /// therefore holds no non-finite point; otherwise the caller counts them.
    #[inline(always)]
    fn passes(&self, input: &Block, out: &mut Binned, lanes: usize) -> bool {
        let mut beyond = 0_u32;
        let mut near_any = 0_u32;
        let ix = input.x.get(..lanes).unwrap_or(&[]);
        let iy = input.y.get(..lanes).unwrap_or(&[]);
        let iz = input.z.get(..lanes).unwrap_or(&[]);
        let Binned { slot, x, y, z } = out;
        let slot = slot.get_mut(..lanes).unwrap_or(&mut []);
        let x = x.get_mut(..lanes).unwrap_or(&mut []);
        let y = y.get_mut(..lanes).unwrap_or(&mut []);
        let z = z.get_mut(..lanes).unwrap_or(&mut []);
        // One vectorised pass, no branches on the data: transform, elevation limit,
        // cell.
        let points = ix.iter().zip(iy).zip(iz);
        let outs = slot.iter_mut().zip(x.iter_mut());
        let outs = outs.zip(y.iter_mut()).zip(z.iter_mut());
        let (cols, rows) = (self.cols as i32, self.rows as i32);
        let slow = !self.fast;
        for (((&x, &y), &z), (((c, mx), my), mz)) in points.zip(outs) {
            let [px, py, pz] = self.transform(x, y, z);
            // A finite but huge input can overflow in the transform; its x, y are
            // then outside the grid, and a huge z is beyond the elevation limit.
            // NaN fails the test (so it is beyond).
            let elevation_ok = pz.abs() <= ELEVATION_LIMIT_M;
            let elevation_bad = !elevation_ok;
            beyond |= u32::from(elevation_bad);
            let qx = (px - self.origin_m[0]) * self.cells_per_m;
            let qy = (py - self.origin_m[1]) * self.cells_per_m;
            let (out_x, near_x, kx) = self.axis(qx, self.out_above[0]);
            let (out_y, near_y, ky) = self.axis(qy, self.out_above[1]);
            // Outside by the division too: no cell, and no need to ask it.
            let out = out_x | out_y | elevation_bad;
            // Not outside, so kx, ky ≥ 0; past the last cell unless near its edge.
            let past = !((kx < cols) & (ky < rows));
            let near = (near_x | near_y | slow) & !out;
            near_any |= u32::from(near);
            // Written as selects (no cell when out or past; the near-edge code).
            let v = if out | past {
                u32::MAX
            } else {
                self.physical(kx, ky)
            };
            *c = if near { CODE_NEAR_EDGE } else { v };
            (*mx, *my, *mz) = (px, py, pz);
        }
        if near_any != 0 {
            // Near an edge the division decides, exactly as `GridGeometry::cell_of`.
            for ((c, &px), &py) in slot.iter_mut().zip(x.iter()).zip(y.iter()) {
                if *c == CODE_NEAR_EDGE {
                    *c = match self.geometry.cell_of(px, py) {
                        Some((col, row)) => self.physical_any(col, row),
                        None => CODE_OUT,
                    };
                }
            }
        }
        beyond != 0
    }

    /// [`Binner::physical`] for any grid size (in `usize`, then back: a physical
    /// index is below the cell count, which fits `u32`).
    fn physical_any(&self, col: u32, row: u32) -> u32 {
        let (cols, rows) = (self.cols as usize, self.rows as usize);
        let mut c = col as usize + self.ring[0] as usize;
        if c >= cols {
            c -= cols;
        }
        let mut r = row as usize + self.ring[1] as usize;
        if r >= rows {
            r -= rows;
        }
        (r * cols + c) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_blocks_count_non_finite_points_as_one_point_at_a_time_does() {
        // The block pass has no finite test of its own (a non-finite input makes the
        // transformed point non-finite, so it is beyond the elevation limit and the
        // block is counted exactly): full blocks with NaN, infinities, huge values
        // that overflow in the transform, and huge finite elevations, under a
        // rotation and without one, against `ingest_one`, which tests each point.
        extern crate std;
        use std::vec::Vec;
        let bad = [
            [f32::NAN, 0.1, 0.0],
            [0.1, f32::NAN, 0.0],
            [0.1, 0.1, f32::NAN],
            [f32::INFINITY, 0.1, 0.0],
            [0.1, f32::NEG_INFINITY, 0.0],
            [0.1, 0.1, f32::INFINITY],
            [f32::MAX, f32::MAX, f32::MAX],
            [-f32::MAX, 0.0, f32::MAX],
            [0.1, 0.1, 1e30],
            [0.5, 0.0, -2e4],
        ];
        let mut s = 11_u32;
        let mut next = move || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1 << 24) as f32
        };
        let mut xyz = Vec::new();
        for i in 0..1000 {
            let p = if i % 37 == 5 {
                bad[(i / 37) % bad.len()]
            } else {
                [2.0 * next() - 0.2, 1.6 * next() - 0.8, 0.05 * next()]
            };
            xyz.extend_from_slice(&p);
        }
        let rotated = Pose::from_translation_rpy([0.1, -0.2, 0.3], 0.3, 0.2, 0.1).unwrap();
        for pose in [Pose::IDENTITY, rotated] {
            let mut a: RiGrid<8, 6> = RiGrid::new(Config::PAPER, [0.0, -0.6]).unwrap();
            let mut b: RiGrid<8, 6> = RiGrid::new(Config::PAPER, [0.0, -0.6]).unwrap();
            a.set_pose(pose);
            b.set_pose(pose);
            let mut one = IngestStats::default();
            for p in xyz.chunks_exact(3) {
                one += a.ingest_one([p[0], p[1], p[2]]);
            }
            let blocks = b.ingest_xyz(&xyz).unwrap();
            assert_eq!(blocks, one);
            assert!(one.non_finite >= 12 && one.accepted > 300, "{one:?}");
            for (sa, sb) in a.states().zip(b.states()) {
                assert_eq!(sa.count(), sb.count());
            }
        }
    }

    #[test]
    fn the_huge_grid_path_equals_the_block_path() {
        // `ingest_one` serves only grids of 2³² − 3 cells or more (64 GiB), which no
        // test can allocate; on a small grid it must agree with the blocks exactly
        // (single points: no runs, no merges).
        let pose = Pose::from_translation_rpy([0.1, -0.2, 0.3], 0.01, 0.02, 0.3).unwrap();
        let mut a: RiGrid<8, 6> = RiGrid::new(Config::PAPER, [0.0, -0.6]).unwrap();
        let mut b: RiGrid<8, 6> = RiGrid::new(Config::PAPER, [0.0, -0.6]).unwrap();
        for g in [&mut a, &mut b] {
            g.set_pose(pose);
            assert!(g.scroll(3, -2));
        }
        let mut s = 7_u32;
        let mut next = move || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1 << 24) as f32
        };
        let (mut sa, mut sb) = (IngestStats::default(), IngestStats::default());
        // Under Miri each single-point block costs milliseconds.
        let n = if cfg!(miri) { 500 } else { 5_000 };
        for i in 0..n {
            let p = match i % 50 {
                0 => [f32::NAN, 0.0, 0.0],
                1 => [0.5, 0.0, 1e30],
                _ => [2.0 * next() - 0.2, 1.6 * next() - 0.8, 0.05 * next()],
            };
            sa += a.ingest_one(p);
            sb += b.ingest_points([p]);
        }
        assert_eq!(sa, sb);
        assert!(sa.accepted as usize > n / 5, "{sa:?}");
        assert!(
            sa.non_finite as usize == n / 50 && sa.out_of_grid as usize > n / 50,
            "{sa:?}"
        );
        assert!(a.states().eq(b.states()));
    }
}
