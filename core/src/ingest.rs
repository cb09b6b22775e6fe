//! Per-call ingest bookkeeping and input-shape errors.

use core::fmt;
use core::ops::AddAssign;

/// What happened to the points of one ingest call. Always
/// `points_in = non_finite + out_of_grid + cell_full + accepted`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C)]
pub struct IngestStats {
    /// Points offered.
    pub points_in: u64,
    /// Points with a NaN or infinite coordinate (rejected).
    pub non_finite: u64,
    /// Points outside the grid's cells, or beyond the elevation limit
    /// ([`crate::ELEVATION_LIMIT_M`]), including finite inputs whose transform
    /// overflows (rejected).
    pub out_of_grid: u64,
    /// Points that fell in a cell whose count was already `u32::MAX` (rejected).
    pub cell_full: u64,
    /// Points added to a cell.
    pub accepted: u64,
}

impl IngestStats {
    /// Points rejected for any reason.
    pub const fn rejected(&self) -> u64 {
        self.non_finite + self.out_of_grid + self.cell_full
    }
}

impl AddAssign for IngestStats {
    fn add_assign(&mut self, rhs: Self) {
        self.points_in += rhs.points_in;
        self.non_finite += rhs.non_finite;
        self.out_of_grid += rhs.out_of_grid;
        self.cell_full += rhs.cell_full;
        self.accepted += rhs.accepted;
    }
}

/// Why an ingest call was refused as a whole (nothing was ingested).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IngestError {
    /// An interleaved xyz buffer's length is not a multiple of 3.
    NotMultipleOf3 {
        /// The buffer's length in floats.
        len: usize,
    },
    /// Planar x, y, z slices differ in length.
    LengthMismatch {
        /// Length of x.
        x: usize,
        /// Length of y.
        y: usize,
        /// Length of z.
        z: usize,
    },
    /// A strided buffer's stride is below 4 bytes (one `f32`).
    StrideTooSmall {
        /// The stride given, bytes.
        stride_bytes: usize,
    },
    /// A strided buffer is shorter than `(n − 1) × stride + 4` bytes.
    BufferTooShort {
        /// Bytes needed for `n` points.
        needed_bytes: usize,
        /// Bytes given (the shortest of x, y, z).
        got_bytes: usize,
    },
}

impl fmt::Display for IngestError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            IngestError::NotMultipleOf3 { len } => write!(
                f,
                "interleaved xyz buffer length {len} is not a multiple of 3"
            ),
            IngestError::LengthMismatch { x, y, z } => {
                write!(f, "planar x, y, z lengths differ ({x}, {y}, {z})")
            }
            IngestError::StrideTooSmall { stride_bytes } => {
                write!(f, "stride of {stride_bytes} bytes is below 4 (one f32)")
            }
            IngestError::BufferTooShort {
                needed_bytes,
                got_bytes,
            } => write!(
                f,
                "point buffer holds {got_bytes} bytes, {needed_bytes} needed"
            ),
        }
    }
}

impl core::error::Error for IngestError {}
