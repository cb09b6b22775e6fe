//! Point-cloud readers: format detection and one entry point for every format.

mod las;
mod pcd;
mod ply;
mod source;
mod xyz;

pub use source::{PointSource, ReadSeek, SourceInfo};

use crate::cloud::{PointCloud, UpAxis};
use std::fmt;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// A point-cloud file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// ASPRS LAS (uncompressed).
    Las,
    /// LASzip-compressed LAS.
    Laz,
    /// PCL's PCD, ascii, binary or binary_compressed.
    Pcd,
    /// Stanford PLY, ascii or binary (either endianness).
    Ply,
    /// Plain text, one point per line: x y z [more columns], separated by tabs,
    /// semicolons, commas or runs of spaces (decided once per file, from its first
    /// line); with tabs or semicolons a `,` in a number is the decimal mark. An
    /// optional header line names the columns; LF, CR LF or CR end lines; a UTF-8
    /// byte-order mark is skipped.
    Xyz,
}

impl Format {
    /// The format a file extension names (case-insensitive, with or without the dot).
    pub fn from_extension(ext: &str) -> Option<Format> {
        match ext.trim_start_matches('.').to_ascii_lowercase().as_str() {
            "las" => Some(Format::Las),
            "laz" => Some(Format::Laz),
            "pcd" => Some(Format::Pcd),
            "ply" => Some(Format::Ply),
            "xyz" | "txt" | "csv" | "pts" | "asc" => Some(Format::Xyz),
            _ => None,
        }
    }

    /// The format the first bytes announce, for the formats that have a signature.
    pub fn sniff(bytes: &[u8]) -> Option<Format> {
        if bytes.starts_with(b"LASF") {
            // Byte 104 is the point data format; LASzip sets bit 7 (or bit 6).
            return Some(match bytes.get(104) {
                Some(b) if b & 0xC0 != 0 => Format::Laz,
                _ => Format::Las,
            });
        }
        if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
            return Some(Format::Ply);
        }
        let head = &bytes[..bytes.len().min(512)];
        let text = String::from_utf8_lossy(head);
        let first = text.lines().map(str::trim).find(|l| !l.is_empty());
        match first {
            Some(l) if l.starts_with("# .PCD") || l.starts_with("VERSION") => Some(Format::Pcd),
            Some(l) if l.starts_with("FIELDS") => Some(Format::Pcd),
            _ => None,
        }
    }

    /// Picks the format from the content's signature, else from the file name's
    /// extension, else treats printable text as XYZ.
    pub fn detect(file_name: Option<&str>, bytes: &[u8]) -> Result<Format, ReadError> {
        if let Some(f) = Format::sniff(bytes) {
            return Ok(f);
        }
        let by_ext = file_name
            .and_then(|n| n.rsplit_once('.'))
            .and_then(|(_, ext)| Format::from_extension(ext));
        if let Some(f) = by_ext {
            return Ok(f);
        }
        // Windows tools start UTF-8 text with a byte-order mark.
        let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        let head = &text[..text.len().min(4096)];
        let printable = head
            .iter()
            .all(|&b| b.is_ascii_graphic() || b.is_ascii_whitespace());
        if !head.is_empty() && printable {
            return Ok(Format::Xyz);
        }
        Err(ReadError::UnknownFormat)
    }

    /// A short human name.
    pub fn name(self) -> &'static str {
        match self {
            Format::Las => "LAS",
            Format::Laz => "LAZ",
            Format::Pcd => "PCD",
            Format::Ply => "PLY",
            Format::Xyz => "XYZ",
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How to interpret the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadOptions {
    /// The input axis that points up; it becomes the map's z (elevation).
    pub up_axis: UpAxis,
    /// LAS/LAZ only: keep just these classification codes (ASPRS: 2 = ground, 3–5 =
    /// vegetation, 6 = building, 9 = water). Airborne surveys classify trees and roofs
    /// too, and their spread would swamp the ground's roughness. `None` keeps all.
    pub las_classes: Option<ClassSet>,
}

/// A set of LAS classification codes (0–255).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClassSet([u64; 4]);

impl ClassSet {
    /// The set of the given codes.
    pub fn from_codes(codes: &[u8]) -> Self {
        let mut bits = [0u64; 4];
        for &c in codes {
            bits[usize::from(c >> 6)] |= 1 << (c & 63);
        }
        ClassSet(bits)
    }

    /// Whether `code` is in the set.
    pub fn contains(&self, code: u8) -> bool {
        self.0[usize::from(code >> 6)] & (1 << (code & 63)) != 0
    }
}

/// Why a file could not be read. The CLI prefixes the file name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReadError {
    /// No signature, no known extension, and not text.
    #[error("unknown point-cloud format (expected LAS, LAZ, PCD, PLY or XYZ text)")]
    UnknownFormat,
    /// The file holds fewer bytes than its header promises.
    #[error("{format} file is truncated: {detail}")]
    Truncated {
        /// The format being read.
        format: Format,
        /// What was expected and what was found.
        detail: String,
    },
    /// The file's content does not follow its format.
    #[error("malformed {format} file: {detail}")]
    Malformed {
        /// The format being read.
        format: Format,
        /// What is wrong, with a line or point number where known.
        detail: String,
    },
    /// The file is valid but has no x, y and z.
    #[error("{format} file has no x, y, z coordinates: {detail}")]
    NoCoordinates {
        /// The format being read.
        format: Format,
        /// The fields that were found instead.
        detail: String,
    },
    /// The file holds no finite point at all (or none that passed the class filter).
    #[error("{format} file contains no finite points{}", no_points_detail(*non_finite, *filtered))]
    NoPoints {
        /// The format being read.
        format: Format,
        /// How many points were NaN or infinite.
        non_finite: u64,
        /// How many points the classification filter dropped.
        filtered: u64,
    },
}

fn no_points_detail(non_finite: u64, filtered: u64) -> String {
    match (non_finite, filtered) {
        (0, 0) => String::new(),
        (n, 0) => format!(" ({n} non-finite skipped)"),
        (0, f) => format!(" that pass the classification filter ({f} points of other classes)"),
        (n, f) => format!(
            " that pass the classification filter ({f} points of other classes, {n} non-finite)"
        ),
    }
}

impl ReadError {
    /// `Truncated` when the input ended before it should, else `Malformed`: the one
    /// decision every parser makes when a record cannot be read.
    pub(crate) fn ended_early_or_malformed(
        format: Format,
        ended_early: bool,
        detail: String,
    ) -> Self {
        if ended_early {
            ReadError::Truncated { format, detail }
        } else {
            ReadError::Malformed { format, detail }
        }
    }
}

/// Opens a streaming reader over `input` (`len_bytes` long: size checks compare the
/// header's claims with it). Every format streams: LAS/LAZ a batch at a time, PCD and
/// PLY a record (or line) at a time, XYZ a line at a time, each through bounded
/// buffers, so memory does not grow with the file (PCD binary_compressed, one LZF block
/// by design, is the exception: see `pcd.rs`).
pub fn open_source(
    input: Box<dyn ReadSeek>,
    len_bytes: u64,
    format: Format,
    options: &ReadOptions,
) -> Result<Box<dyn PointSource>, ReadError> {
    if options.las_classes.is_some() && !matches!(format, Format::Las | Format::Laz) {
        return Err(ReadError::Malformed {
            format,
            detail: "a classification filter (--class) applies to LAS/LAZ only".to_owned(),
        });
    }
    let up = options.up_axis;
    let classes = options.las_classes;
    let opened = guard(
        format,
        move || -> Result<Box<dyn PointSource>, ReadError> {
            Ok(match format {
                Format::Las | Format::Laz => Box::new(Guarded(source::Remapped {
                    inner: las::open(input, len_bytes, format, classes)?,
                    up,
                })),
                Format::Pcd => Box::new(Guarded(source::Remapped {
                    inner: pcd::open(input, len_bytes)?,
                    up,
                })),
                Format::Ply => Box::new(Guarded(source::Remapped {
                    inner: ply::open(input, len_bytes)?,
                    up,
                })),
                Format::Xyz => Box::new(Guarded(source::Remapped {
                    inner: xyz::open(input, len_bytes),
                    up,
                })),
            })
        },
    )?;
    Ok(opened)
}

/// The points per chunk a caller should ask `source` for.
pub fn preferred_chunk_points(format: Format) -> usize {
    match format {
        Format::Laz => las::LAZ_BATCH_POINTS,
        _ => 1 << 16,
    }
}

/// Runs third-party parser code so that a panic becomes an error: a malformed file must
/// never crash the CLI (where panics unwind; on wasm they abort regardless, which is
/// why the readers bound every size before a parser sees it).
fn guard<T>(format: Format, f: impl FnOnce() -> Result<T, ReadError>) -> Result<T, ReadError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "parser panicked".to_owned());
            Err(ReadError::Malformed {
                format,
                detail: format!("parser failed: {msg}"),
            })
        }
    }
}

/// A source whose every call runs under [`guard`].
struct Guarded<S>(S);

impl<S: PointSource> PointSource for Guarded<S> {
    fn format(&self) -> Format {
        self.0.format()
    }
    fn info(&self) -> &SourceInfo {
        self.0.info()
    }
    fn read_chunk(&mut self, out: &mut Vec<[f64; 3]>, max: usize) -> Result<bool, ReadError> {
        let format = self.0.format();
        guard(format, || self.0.read_chunk(out, max))
    }
    fn progress(&self) -> (u64, u64) {
        self.0.progress()
    }
    fn filtered(&self) -> u64 {
        self.0.filtered()
    }
}

/// Reads a point cloud from bytes in memory.
pub fn read_cloud(
    bytes: &[u8],
    format: Format,
    options: &ReadOptions,
) -> Result<PointCloud, ReadError> {
    read_cloud_with_progress(bytes, format, options, &mut |_, _| {})
}

/// Reads a whole point cloud into memory (the page and small tools; `ri map` streams
/// instead), calling `progress(done, total)` now and then (units are the reader's own:
/// points or bytes; only the ratio means anything).
pub fn read_cloud_with_progress(
    bytes: &[u8],
    format: Format,
    options: &ReadOptions,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<PointCloud, ReadError> {
    let len = bytes.len() as u64;
    let mut source = open_source(
        Box::new(std::io::Cursor::new(bytes.to_vec())),
        len,
        format,
        options,
    )?;
    let chunk = preferred_chunk_points(format);
    let mut points: Vec<[f64; 3]> = Vec::new();
    while source.read_chunk(&mut points, chunk)? {
        let (done, total) = source.progress();
        progress(done, total);
    }
    let geo_keys = source.info().geo_keys.clone();
    let cloud = PointCloud::from_world_points(&points, UpAxis::Z, geo_keys);
    if cloud.is_empty() {
        return Err(ReadError::NoPoints {
            format,
            non_finite: cloud.non_finite,
            filtered: source.filtered(),
        });
    }
    Ok(cloud)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_by_signature_then_extension() {
        assert_eq!(Format::detect(Some("a.xyz"), b"LASF\0\0"), Ok(Format::Las));
        assert_eq!(Format::detect(None, b"ply\nformat"), Ok(Format::Ply));
        assert_eq!(
            Format::detect(None, b"# .PCD v0.7\nVERSION 0.7\n"),
            Ok(Format::Pcd)
        );
        assert_eq!(Format::detect(Some("x.PLY"), b"garbage"), Ok(Format::Ply));
        assert_eq!(Format::detect(None, b"1 2 3\n"), Ok(Format::Xyz));
        assert_eq!(
            Format::detect(None, &[0u8, 159, 146, 150]),
            Err(ReadError::UnknownFormat)
        );
    }
}
