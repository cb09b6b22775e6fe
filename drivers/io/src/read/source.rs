//! Streaming point sources: a reader yields bounded chunks of points, so a map's memory
//! grows with its grid, never with the file.

use super::{Format, ReadError};
use crate::cloud::{GeoKeys, UpAxis};
use std::io::{Read, Seek};

/// A byte source a reader can stream from: a `File` behind a `BufReader`, or a
/// `Cursor` over bytes already in memory (the wasm page).
pub trait ReadSeek: Read + Seek + Send + Sync {}
impl<T: Read + Seek + Send + Sync> ReadSeek for T {}

/// What a reader knows before the points arrive.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SourceInfo {
    /// The points the header declares, for formats that have such a count.
    pub declared_points: Option<u64>,
    /// The header's bounding box (min, max) in the input's own coordinates after the
    /// up-axis remap, where the format has one (LAS/LAZ). Headers can be stale: it is
    /// used to refuse a hopeless grid early, never to drop points.
    pub header_extent_m: Option<[[f64; 3]; 2]>,
    /// GeoTIFF CRS keys, when the input carried them (LAS/LAZ).
    pub geo_keys: Option<GeoKeys>,
}

/// A reader that yields points a chunk at a time.
pub trait PointSource {
    /// The format being read.
    fn format(&self) -> Format;

    /// What the header said.
    fn info(&self) -> &SourceInfo;

    /// Appends up to `max` further points to `out` — world coordinates in `f64`, in the
    /// map frame (after the up-axis remap), non-finite values passed through for the
    /// caller to count. Returns `Ok(false)` once the input is exhausted (and nothing
    /// was appended).
    fn read_chunk(&mut self, out: &mut Vec<[f64; 3]>, max: usize) -> Result<bool, ReadError>;

    /// Progress as `(done, total)` in the reader's own units (points or bytes).
    fn progress(&self) -> (u64, u64);

    /// Points the reader dropped on purpose (the LAS classification filter).
    fn filtered(&self) -> u64 {
        0
    }
}

/// Applies the up-axis remap to another source's points.
pub(super) struct Remapped<S> {
    pub(super) inner: S,
    pub(super) up: UpAxis,
}

impl<S: PointSource> PointSource for Remapped<S> {
    fn format(&self) -> Format {
        self.inner.format()
    }
    fn info(&self) -> &SourceInfo {
        self.inner.info()
    }
    fn read_chunk(&mut self, out: &mut Vec<[f64; 3]>, max: usize) -> Result<bool, ReadError> {
        let start = out.len();
        let more = self.inner.read_chunk(out, max)?;
        if self.up != UpAxis::Z {
            for p in &mut out[start..] {
                *p = self.up.remap(*p);
            }
        }
        Ok(more)
    }
    fn progress(&self) -> (u64, u64) {
        self.inner.progress()
    }
    fn filtered(&self) -> u64 {
        self.inner.filtered()
    }
}

/// A whole-file reader's points served in chunks. For the formats whose parser cannot
/// stream yet; memory then grows with the file.
pub(super) struct Buffered {
    pub(super) format: Format,
    pub(super) info: SourceInfo,
    pub(super) points: Vec<[f64; 3]>,
    pub(super) next: usize,
}

impl PointSource for Buffered {
    fn format(&self) -> Format {
        self.format
    }
    fn info(&self) -> &SourceInfo {
        &self.info
    }
    fn read_chunk(&mut self, out: &mut Vec<[f64; 3]>, max: usize) -> Result<bool, ReadError> {
        let end = self.next.saturating_add(max).min(self.points.len());
        let Some(chunk) = self.points.get(self.next..end) else {
            return Ok(false);
        };
        if chunk.is_empty() {
            return Ok(false);
        }
        out.extend_from_slice(chunk);
        self.next = end;
        Ok(true)
    }
    fn progress(&self) -> (u64, u64) {
        (self.next as u64, self.points.len() as u64)
    }
}
