//! PCD (Point Cloud Library). The header is parsed by `pcd-rs`; ascii data is then
//! streamed here a line at a time and binary data a record at a time (x, y, z decoded
//! at their byte offsets, so padding fields and fields of any type are skipped exactly);
//! binary_compressed goes through `pcd-rs`, bounded by the bytes actually in the file.
//!
//! Nothing is sized from the header's `POINTS`: a count is only a promise, checked as
//! the points arrive (or, for binary data, against the bytes present up front).

use super::source::{
    buffered, consumed_bytes, read_header, Counted, LineError, LineReader, PointSource, ReadSeek,
    SourceInfo,
};
use super::{Format, ReadError};
use pcd_rs::{DataKind, DynReader, Field, PcdMeta, ValueKind};
use std::io::{BufReader, Chain, Cursor, Read, Take};

const FORMAT: Format = Format::Pcd;

/// A PCD header is a dozen short lines; FIELDS of a few hundred names still fits.
const MAX_HEADER_BYTES: usize = 1 << 20;

/// The longest ascii data line accepted.
const MAX_LINE_BYTES: usize = 1 << 20;

/// The largest point record accepted: PCL's biggest stock types (with 308-float
/// histograms) are about 1.3 kB; a megabyte means a corrupt SIZE or COUNT.
const MAX_RECORD_BYTES: u64 = 1 << 20;

/// LZF's best case: a 3-byte back reference stands for 264 bytes, so a block can
/// decompress to at most 88 times its size. A header claiming more is corrupt.
const LZF_MAX_EXPANSION: u64 = 88;

/// Where one coordinate sits in a point.
#[derive(Debug, Clone, Copy)]
struct Coord {
    /// Byte offset in a binary record.
    offset_bytes: usize,
    /// Token index on an ascii line.
    token: u64,
    kind: ValueKind,
    /// Index among the non-padding fields (`pcd-rs` drops `_` fields from a record).
    field: usize,
}

type CompressedReader = DynReader<Chain<Cursor<Vec<u8>>, Take<BufReader<Counted>>>>;

enum Body {
    Ascii {
        reader: BufReader<Counted>,
        lines: LineReader,
        /// Values per line (the sum of the fields' COUNTs).
        tokens: u64,
        /// Lines before the data, so errors name the file's own line numbers.
        header_lines: u64,
    },
    Binary {
        reader: BufReader<Counted>,
        record: Vec<u8>,
    },
    Compressed(Box<CompressedReader>),
}

/// A PCD file read a point at a time.
pub(super) struct PcdSource {
    body: Body,
    coords: [Coord; 3],
    total: u64,
    done: u64,
    info: SourceInfo,
}

fn malformed(detail: String) -> ReadError {
    ReadError::Malformed {
        format: FORMAT,
        detail,
    }
}

/// Whether a header line is the `DATA` line (the last), as `pcd-rs` reads it.
fn is_data_line(line: &[u8]) -> bool {
    let text = String::from_utf8_lossy(line);
    let before_comment = text.split('#').next().unwrap_or("");
    before_comment
        .split_ascii_whitespace()
        .next()
        .is_some_and(|t| t.eq_ignore_ascii_case("DATA"))
}

/// Opens a PCD stream of `len_bytes` bytes: parses the header and checks the data's
/// size claims against the bytes present.
pub(super) fn open(input: Box<dyn ReadSeek>, len_bytes: u64) -> Result<PcdSource, ReadError> {
    let mut reader = buffered(input);
    let (header, _) =
        read_header(&mut reader, MAX_HEADER_BYTES, is_data_line).map_err(|e| match e {
            LineError::Io(e) => malformed(format!("header: {e}")),
            LineError::TooLong => malformed(format!(
                "header: no DATA line in the first {MAX_HEADER_BYTES} bytes"
            )),
        })?;
    // pcd-rs reports a header without DATA (the input ended first) itself.
    let meta = PcdMeta::from_reader(&header[..]).map_err(|e| malformed(format!("header: {e}")))?;
    let total = meta.num_points;

    // Field layout, in checked arithmetic: SIZE and COUNT come from the file.
    let overflow = || malformed("header: SIZE × COUNT of the fields overflows".to_owned());
    let mut coords: [Option<Coord>; 3] = [None; 3];
    let (mut offset_bytes, mut token, mut field) = (0u64, 0u64, 0usize);
    for def in meta.field_defs.iter() {
        let size = (def.kind.byte_size() as u64)
            .checked_mul(def.count)
            .ok_or_else(overflow)?;
        if !def.is_padding() {
            for (slot, axis) in coords.iter_mut().zip(["x", "y", "z"]) {
                if slot.is_none() && def.count == 1 && def.name.eq_ignore_ascii_case(axis) {
                    *slot = Some(Coord {
                        offset_bytes: usize::try_from(offset_bytes).map_err(|_| overflow())?,
                        token,
                        kind: def.kind,
                        field,
                    });
                }
            }
            field += 1;
        }
        offset_bytes = offset_bytes.checked_add(size).ok_or_else(overflow)?;
        token = token.checked_add(def.count).ok_or_else(overflow)?;
    }
    let record_bytes = offset_bytes;
    let [Some(cx), Some(cy), Some(cz)] = coords else {
        let names: Vec<&str> = meta.field_defs.iter().map(|f| f.name.as_str()).collect();
        return Err(ReadError::NoCoordinates {
            format: FORMAT,
            detail: format!("FIELDS {}", names.join(" ")),
        });
    };
    if record_bytes > MAX_RECORD_BYTES {
        return Err(malformed(format!(
            "header: a point record of {record_bytes} bytes (SIZE × COUNT) is not plausible"
        )));
    }
    let body_bytes = len_bytes.saturating_sub(consumed_bytes(&reader));
    let need = record_bytes.saturating_mul(total);
    let body = match meta.data {
        DataKind::Ascii => Body::Ascii {
            reader,
            lines: LineReader::new(true, MAX_LINE_BYTES),
            tokens: token,
            header_lines: header.iter().filter(|&&b| b == b'\n').count() as u64,
        },
        DataKind::Binary => {
            // Checked up front so a cut-off file is reported with numbers, not as an
            // end of file deep in the point loop.
            if body_bytes < need {
                return Err(ReadError::Truncated {
                    format: FORMAT,
                    detail: format!(
                        "header declares {total} points ({need} bytes of binary data) \
                         but only {body_bytes} bytes follow"
                    ),
                });
            }
            Body::Binary {
                reader,
                // At most MAX_RECORD_BYTES (checked above).
                record: vec![0u8; usize::try_from(record_bytes).map_err(|_| overflow())?],
            }
        }
        DataKind::BinaryCompressed => {
            open_compressed(reader, header, body_bytes, need, total, record_bytes)?
        }
    };
    Ok(PcdSource {
        body,
        coords: [cx, cy, cz],
        total,
        done: 0,
        info: SourceInfo {
            declared_points: Some(total),
            ..SourceInfo::default()
        },
    })
}

/// binary_compressed is one LZF block of the whole cloud, column by column (all x, then
/// all y, …), so no point can be decoded before all of it is: `pcd-rs` reads the block,
/// decompresses it and transposes it to records. That is the one place a reader holds
/// data in proportion to the file — by the format's design — so the block's sizes are
/// first bounded by the bytes actually in the file: the compressed size by what
/// follows the header, the decompressed size by the points × record it must equal and
/// by LZF's largest expansion of the compressed bytes. Peak memory is then the
/// compressed block plus twice the decompressed one, all backed by real file bytes.
fn open_compressed(
    mut reader: BufReader<Counted>,
    header: Vec<u8>,
    body_bytes: u64,
    need: u64,
    total: u64,
    record_bytes: u64,
) -> Result<Body, ReadError> {
    let mut sizes = [0u8; 8];
    reader
        .read_exact(&mut sizes)
        .map_err(|e| ReadError::Truncated {
            format: FORMAT,
            detail: format!("binary_compressed data has no block sizes ({e})"),
        })?;
    let word = |i: usize| {
        sizes
            .get(i..i + 4)
            .and_then(|b| b.try_into().ok())
            .map_or(0, |b| u64::from(u32::from_le_bytes(b)))
    };
    let (compressed, uncompressed) = (word(0), word(4));
    let follow = body_bytes.saturating_sub(8);
    if compressed > follow {
        return Err(ReadError::Truncated {
            format: FORMAT,
            detail: format!(
                "compressed block of {compressed} bytes but only {follow} bytes follow"
            ),
        });
    }
    if uncompressed != need {
        return Err(malformed(format!(
            "compressed block decompresses to {uncompressed} bytes, but {total} points of \
             {record_bytes} bytes need {need}"
        )));
    }
    if uncompressed > compressed.saturating_mul(LZF_MAX_EXPANSION) {
        return Err(malformed(format!(
            "a {compressed}-byte LZF block cannot decompress to {uncompressed} bytes"
        )));
    }
    let mut prefix = header;
    prefix.extend_from_slice(&sizes);
    let stream = Cursor::new(prefix).chain(reader.take(compressed));
    let dyn_reader = DynReader::from_reader(stream).map_err(|e| {
        let detail = format!("binary_compressed data: {e}");
        ReadError::ended_early_or_malformed(FORMAT, is_eof(&e), detail)
    })?;
    Ok(Body::Compressed(Box::new(dyn_reader)))
}

fn is_eof(e: &pcd_rs::Error) -> bool {
    matches!(e, pcd_rs::Error::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof)
}

/// A little-endian value of `kind` at the start of `bytes`.
fn decode(kind: ValueKind, bytes: &[u8]) -> Option<f64> {
    fn arr<const N: usize>(b: &[u8]) -> Option<[u8; N]> {
        b.get(..N)?.try_into().ok()
    }
    Some(match kind {
        ValueKind::U8 => f64::from(*bytes.first()?),
        ValueKind::I8 => f64::from(i8::from_le_bytes(arr(bytes)?)),
        ValueKind::U16 => f64::from(u16::from_le_bytes(arr(bytes)?)),
        ValueKind::I16 => f64::from(i16::from_le_bytes(arr(bytes)?)),
        ValueKind::U32 => f64::from(u32::from_le_bytes(arr(bytes)?)),
        ValueKind::I32 => f64::from(i32::from_le_bytes(arr(bytes)?)),
        ValueKind::U64 => u64::from_le_bytes(arr(bytes)?) as f64,
        ValueKind::I64 => i64::from_le_bytes(arr(bytes)?) as f64,
        ValueKind::F32 => f64::from(f32::from_le_bytes(arr(bytes)?)),
        ValueKind::F64 => f64::from_le_bytes(arr(bytes)?),
    })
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

impl PcdSource {
    fn short(&self) -> ReadError {
        ReadError::Truncated {
            format: FORMAT,
            detail: format!("header declares {} points, found {}", self.total, self.done),
        }
    }

    /// The next point, or `None` if the data ended before the declared count.
    fn next_point(&mut self) -> Result<Option<[f64; 3]>, ReadError> {
        let (coords, done, total) = (self.coords, self.done, self.total);
        match &mut self.body {
            Body::Ascii {
                reader,
                lines,
                tokens,
                header_lines,
            } => loop {
                let more = lines.next_line(reader).map_err(|e| {
                    let n = *header_lines + lines.line_no() + 1;
                    malformed(match e {
                        LineError::Io(e) => format!("line {n}: {e}"),
                        LineError::TooLong => {
                            format!("line {n} is longer than {} bytes", lines.max_line_bytes())
                        }
                    })
                })?;
                if !more {
                    return Ok(None);
                }
                let line_no = *header_lines + lines.line_no();
                let line = String::from_utf8_lossy(lines.line());
                let mut toks = [""; 3];
                let mut found = 0u64;
                for (i, t) in line.split_ascii_whitespace().enumerate() {
                    for (tok, c) in toks.iter_mut().zip(&coords) {
                        if c.token == i as u64 {
                            *tok = t;
                        }
                    }
                    found += 1;
                }
                if found == 0 {
                    // A blank line (PCL skips them too).
                    continue;
                }
                if found != *tokens {
                    let detail = format!(
                        "line {line_no} (point {done} of {total}): expected {tokens} values, \
                         found {found}"
                    );
                    let cut = !lines.terminated() && found < *tokens;
                    return Err(ReadError::ended_early_or_malformed(FORMAT, cut, detail));
                }
                let mut p = [0.0; 3];
                for (a, tok) in toks.iter().enumerate() {
                    p[a] = tok.parse().map_err(|_| {
                        let axis = ["x", "y", "z"].get(a).copied().unwrap_or("?");
                        malformed(format!("line {line_no}: {axis} is not a number: {tok:?}"))
                    })?;
                }
                return Ok(Some(p));
            },
            Body::Binary { reader, record } => {
                if let Err(e) = reader.read_exact(record) {
                    return if e.kind() == std::io::ErrorKind::UnexpectedEof {
                        Ok(None)
                    } else {
                        Err(malformed(format!("point {done} of {total}: {e}")))
                    };
                }
                let mut p = [0.0; 3];
                for (v, c) in p.iter_mut().zip(&coords) {
                    *v = record
                        .get(c.offset_bytes..)
                        .and_then(|b| decode(c.kind, b))
                        .ok_or_else(|| malformed(format!("point {done}: record too short")))?;
                }
                Ok(Some(p))
            }
            Body::Compressed(reader) => {
                let Some(rec) = reader.next() else {
                    return Ok(None);
                };
                let rec = rec.map_err(|e| {
                    let detail = format!("point {done} of {total}: {e}");
                    ReadError::ended_early_or_malformed(FORMAT, is_eof(&e), detail)
                })?;
                let get = |c: &Coord| rec.0.get(c.field).and_then(scalar);
                match (get(&coords[0]), get(&coords[1]), get(&coords[2])) {
                    (Some(x), Some(y), Some(z)) => Ok(Some([x, y, z])),
                    _ => Err(malformed(format!(
                        "point {done}: x, y or z is not a single number"
                    ))),
                }
            }
        }
    }
}

impl PointSource for PcdSource {
    fn format(&self) -> Format {
        FORMAT
    }

    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn read_chunk(&mut self, out: &mut Vec<[f64; 3]>, max: usize) -> Result<bool, ReadError> {
        let want = (self.total - self.done).min(max.max(1) as u64);
        for _ in 0..want {
            match self.next_point()? {
                Some(p) => out.push(p),
                None => return Err(self.short()),
            }
            self.done += 1;
        }
        Ok(want > 0)
    }

    fn progress(&self) -> (u64, u64) {
        (self.done, self.total)
    }
}
