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

    /// Checks every field: cell size and clearance finite and > 0, `min_points` ≥ 2
    /// (a sample standard deviation needs two points).
    pub const fn validate(&self) -> Result<(), ConfigError> {
        if !(self.cell_size_m.is_finite() && self.cell_size_m > 0.0) {
            return Err(ConfigError::CellSize);
        }
        if !(self.clearance_m.is_finite() && self.clearance_m > 0.0) {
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
    /// `cell_size_m` is not finite or not > 0.
    CellSize,
    /// `clearance_m` is not finite or not > 0.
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
            ConfigError::CellSize => "cell_size_m must be finite and > 0 (metres)",
            ConfigError::Clearance => "clearance_m must be finite and > 0 (metres)",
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
