//! PCD (Point Cloud Library) through `pcd-rs`, which reads ascii, binary and
//! binary_compressed data with a runtime schema.

use super::{Format, ReadError};
use pcd_rs::{DataKind, DynReader, Field};

const FORMAT: Format = Format::Pcd;

pub(super) fn read(
    bytes: &[u8],
    out: &mut Vec<[f64; 3]>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(), ReadError> {
    let reader = DynReader::from_bytes(bytes).map_err(|e| ReadError::Malformed {
        format: FORMAT,
        detail: format!("header: {e}"),
    })?;
    let meta = reader.meta().clone();
    let total = meta.num_points;
    let index = |name: &str| {
        meta.field_defs
            .iter()
            .position(|f| f.name.eq_ignore_ascii_case(name) && f.count == 1)
    };
    let (Some(ix), Some(iy), Some(iz)) = (index("x"), index("y"), index("z")) else {
        let names: Vec<&str> = meta.field_defs.iter().map(|f| f.name.as_str()).collect();
        return Err(ReadError::NoCoordinates {
            format: FORMAT,
            detail: format!("FIELDS {}", names.join(" ")),
        });
    };
    if meta.data == DataKind::Binary {
        // pcd-rs reports a short binary body only as "end of file"; say how short.
        let record: u64 = meta
            .field_defs
            .iter()
            .map(|f| f.kind.byte_size() as u64 * f.count)
            .sum();
        let body = body_len(bytes);
        let need = record.saturating_mul(total);
        if let Some(body) = body {
            if body < need {
                return Err(ReadError::Truncated {
                    format: FORMAT,
                    detail: format!(
                        "header declares {total} points ({need} bytes of binary data) \
                         but only {body} bytes follow"
                    ),
                });
            }
        }
    }
    out.reserve(usize::try_from(total.min(1 << 28)).unwrap_or(0));
    for (i, rec) in reader.enumerate() {
        let rec = rec.map_err(|e| {
            let truncated = match &e {
                pcd_rs::Error::IoError(io) => io.kind() == std::io::ErrorKind::UnexpectedEof,
                // An ascii line with no tokens at all is the end of the text.
                pcd_rs::Error::TextTokenMismatchError { found, .. } => *found == 0,
                _ => false,
            };
            let detail = format!("point {i} of {total}: {e}");
            ReadError::ended_early_or_malformed(FORMAT, truncated, detail)
        })?;
        let get = |j: usize| rec.0.get(j).and_then(scalar);
        match (get(ix), get(iy), get(iz)) {
            (Some(x), Some(y), Some(z)) => out.push([x, y, z]),
            _ => {
                return Err(ReadError::Malformed {
                    format: FORMAT,
                    detail: format!("point {i}: x, y or z is not a single number"),
                })
            }
        }
        if i % 65_536 == 0 {
            progress(i as u64, total);
        }
    }
    if (out.len() as u64) < total {
        return Err(ReadError::Truncated {
            format: FORMAT,
            detail: format!("header declares {total} points, found {}", out.len()),
        });
    }
    progress(total, total);
    Ok(())
}

/// Bytes after the `DATA` line.
fn body_len(bytes: &[u8]) -> Option<u64> {
    let mut pos = 0usize;
    while pos < bytes.len() {
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |e| pos + e + 1);
        let line = String::from_utf8_lossy(&bytes[pos..end]);
        if line.trim_start().starts_with("DATA") {
            return Some((bytes.len() - end) as u64);
        }
        pos = end;
    }
    None
}

fn scalar(f: &Field) -> Option<f64> {
    // Integer fields are legal in PCD (e.g. scaled millimetres); take them as numbers.
    Some(match f {
        Field::F32(v) => f64::from(*v.first()?),
        Field::F64(v) => *v.first()?,
        Field::I8(v) => f64::from(*v.first()?),
        Field::I16(v) => f64::from(*v.first()?),
        Field::I32(v) => f64::from(*v.first()?),
        Field::I64(v) => *v.first()? as f64,
        Field::U8(v) => f64::from(*v.first()?),
        Field::U16(v) => f64::from(*v.first()?),
        Field::U32(v) => f64::from(*v.first()?),
        Field::U64(v) => *v.first()? as f64,
    })
}
