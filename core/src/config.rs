//! Method parameters and their validation.

use core::fmt;

/// The parameters of the roughness method.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Config {
    /// Edge length of a square grid cell (metres). Smaller cells show more detail but
    /// hold fewer points far from the sensor.
    pub cell_size_m: f32,
    /// The vehicle's ground clearance h (metres): RI = σ / h.
    pub clearance_m: f32,
    /// Fewest points for a cell to be valid. 30 is the paper's rule: from about 30
    /// samples on, the t-distribution is close enough to the normal one.
    pub min_points: u32,
}

impl Config {
    /// The paper's reference setting: 0.2 m cells, 0.09 m clearance, 30 points.
    pub const PAPER: Config = Config {
        cell_size_m: 0.2,
        clearance_m: 0.09,
        min_points: 30,
    };

    /// Default minimum number of points per valid cell.
    pub const DEFAULT_MIN_POINTS: u32 = 30;

    /// Smallest accepted cell edge (metres): 1 mm, below any range sensor's resolution.
    pub const MIN_CELL_SIZE_M: f32 = 0.001;
    /// Largest accepted cell edge (metres): 10 km, far beyond any roughness map.
    pub const MAX_CELL_SIZE_M: f32 = 10_000.0;
    /// Smallest accepted ground clearance (metres): 1 mm.
    pub const MIN_CLEARANCE_M: f32 = 0.001;
    /// Largest accepted ground clearance (metres): 1 km.
    pub const MAX_CLEARANCE_M: f32 = 1_000.0;

    /// Checks every field: cell size in [[`Self::MIN_CELL_SIZE_M`],
    /// [`Self::MAX_CELL_SIZE_M`]] (1 mm to 10 km), clearance in
    /// [[`Self::MIN_CLEARANCE_M`], [`Self::MAX_CLEARANCE_M`]] (1 mm to 1 km), `min_points`
    /// ≥ 2 (a sample standard deviation needs two points).
    ///
    /// The ranges are bounds of sanity, not of physics: they hold every real vehicle and
    /// map, and they keep RI = σ / h finite. With a clearance of 1e-38 m two points 10 m
    /// apart gave an RI of +inf, which every front end passed on as a "valid" cell.
    pub const fn validate(&self) -> Result<(), ConfigError> {
        // Written as "inside the range" so NaN fails every comparison and is refused.
        if !(self.cell_size_m >= Self::MIN_CELL_SIZE_M && self.cell_size_m <= Self::MAX_CELL_SIZE_M)
        {
            return Err(ConfigError::CellSize);
        }
        if !(self.clearance_m >= Self::MIN_CLEARANCE_M && self.clearance_m <= Self::MAX_CLEARANCE_M)
        {
            return Err(ConfigError::Clearance);
        }
        if self.min_points < 2 {
            return Err(ConfigError::MinPoints);
        }
        Ok(())
    }
}

impl Default for Config {
    fn default() -> Self {
        Self::PAPER
    }
}

/// Why a [`Config`] or a grid's shape was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigError {
    /// `cell_size_m` is outside [0.001, 10000] m (or NaN).
    CellSize,
    /// `clearance_m` is outside [0.001, 1000] m (or NaN).
    Clearance,
    /// `min_points` is below 2.
    MinPoints,
    /// `cols` or `rows` is 0, or `cols × rows` does not fit `u32`.
    Dimensions,
    /// The grid origin is not finite, or the grid's far edge overflows `f32`.
    Origin,
    /// The caller's cell buffer does not hold exactly `cols × rows` cells.
    CellBuffer,
}

impl ConfigError {
    /// A message a person can act on, naming the field and its allowed range.
    pub const fn message(&self) -> &'static str {
        match self {
            ConfigError::CellSize => "cell_size_m must be a number of metres in [0.001, 10000]",
            ConfigError::Clearance => "clearance_m must be a number of metres in [0.001, 1000]",
            ConfigError::MinPoints => "min_points must be >= 2",
            ConfigError::Dimensions => "cols and rows must be >= 1 and cols * rows must fit u32",
            ConfigError::Origin => "origin_m must be finite and the grid extent must fit f32",
            ConfigError::CellBuffer => "the cell buffer must hold exactly cols * rows cells",
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl core::error::Error for ConfigError {}
