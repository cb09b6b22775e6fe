//! LAS / LAZ through the `las` crate (LASzip via its `laz` feature).

use super::{Format, ReadError};
use crate::cloud::GeoKeys;
use std::io::Cursor;

/// Points per batch: large enough to amortise the call, small enough for a smooth
/// progress bar.
const BATCH_POINTS: u64 = 65_536;

/// LASzip stores a point in several bytes (surveys: 4–8; `Topography.laz` 7.3); eight
/// points per byte is far beyond any real compression ratio, so a header claiming more
/// is corrupt.
const MAX_LAZ_POINTS_PER_BYTE: u64 = 8;

pub(super) fn read(
    bytes: &[u8],
    format: Format,
    classes: Option<super::ClassSet>,
    out: &mut Vec<[f64; 3]>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Option<GeoKeys>, ReadError> {
    let malformed = |detail: String| ReadError::Malformed { format, detail };
    // `las::Reader` wants an owned `'static` source, hence the copy.
    let mut reader = las::Reader::new(Cursor::new(bytes.to_vec()))
        .map_err(|e| classify(format, bytes.len(), e.to_string()))?;
    let header = reader.header().clone();
    let total = header.number_of_points();
    if !header.point_format().is_compressed {
        // Check the size up front so a cut-off download is reported as such, with
        // numbers, instead of as a generic end-of-file deep in the point loop.
        let record = u64::from(header.point_format().len());
        let start = header_point_offset(bytes).unwrap_or(0);
        let need = start.saturating_add(total.saturating_mul(record));
        if need > bytes.len() as u64 {
            let have = (bytes.len() as u64).saturating_sub(start) / record.max(1);
            return Err(ReadError::Truncated {
                format,
                detail: format!(
                    "header declares {total} points ({need} bytes) but the file has {} bytes \
                     (room for {have} points)",
                    bytes.len()
                ),
            });
        }
    } else if total > MAX_LAZ_POINTS_PER_BYTE.saturating_mul(bytes.len() as u64) {
        // A corrupt count would otherwise have the decompressor turn garbage into
        // billions of points (minutes of work, gigabytes; on wasm an abort).
        return Err(ReadError::Malformed {
            format,
            detail: format!(
                "header declares {total} points, more than a {}-byte LAZ file can hold \
                 (at most {MAX_LAZ_POINTS_PER_BYTE} points per compressed byte)",
                bytes.len()
            ),
        });
    }
    // Never reserve more than the file could describe: the count is the file's claim.
    out.reserve(usize::try_from(total.min(bytes.len() as u64)).unwrap_or(0));
    let mut done = 0u64;
    while done < total {
        let pd = reader.read_points(BATCH_POINTS).map_err(|e| match format {
            Format::Laz => ReadError::Truncated {
                format,
                detail: format!(
                    "compressed data ends or is corrupt after {done} of {total} points ({e})"
                ),
            },
            _ => malformed(format!("after {done} of {total} points: {e}")),
        })?;
        if pd.is_empty() {
            return Err(ReadError::Truncated {
                format,
                detail: format!("only {done} of {total} declared points present"),
            });
        }
        match classes {
            None => out.extend(pd.x().zip(pd.y()).zip(pd.z()).map(|((x, y), z)| [x, y, z])),
            Some(keep) => out.extend(
                pd.x()
                    .zip(pd.y())
                    .zip(pd.z())
                    .zip(pd.classification())
                    .filter(|&(_, c)| keep.contains(c))
                    .map(|(((x, y), z), _)| [x, y, z]),
            ),
        }
        done += pd.len() as u64;
        progress(done, total);
    }
    Ok(geo_keys(&header))
}

/// Offset to point data, bytes 96..100 of the public header block.
fn header_point_offset(bytes: &[u8]) -> Option<u64> {
    let b = bytes.get(96..100)?;
    Some(u64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])))
}

/// Header-level failures: a file shorter than its own header is truncated; anything
/// else is malformed.
fn classify(format: Format, len: usize, msg: String) -> ReadError {
    let header_len = 227;
    if len < header_len || msg.contains("fill whole buffer") || msg.contains("UnexpectedEof") {
        ReadError::Truncated {
            format,
            detail: format!("{len} bytes is too short for its header ({msg})"),
        }
    } else {
        ReadError::Malformed {
            format,
            detail: msg,
        }
    }
}

/// The `LASF_Projection` VLRs hold the CRS in GeoTIFF's own key layout.
fn geo_keys(header: &las::Header) -> Option<GeoKeys> {
    let mut keys = GeoKeys::default();
    let mut found = false;
    for vlr in header.all_vlrs() {
        if vlr.user_id != "LASF_Projection" {
            continue;
        }
        match vlr.record_id {
            34735 => {
                keys.directory = vlr
                    .data
                    .chunks_exact(2)
                    .map(|c| u16::from_le_bytes([c[0], c[1]]))
                    .collect();
                found = keys.directory.len() >= 4;
            }
            34736 => {
                keys.doubles = vlr
                    .data
                    .chunks_exact(8)
                    .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
                    .collect();
            }
            34737 => {
                keys.ascii = String::from_utf8_lossy(&vlr.data)
                    .trim_end_matches('\0')
                    .to_owned();
            }
            _ => {}
        }
    }
    found.then_some(keys)
}
