//! Streaming point sources: a reader yields bounded chunks of points, so a map's memory
//! grows with its grid, never with the file.

use super::{Format, ReadError};
use crate::cloud::{GeoKeys, UpAxis};
use std::io::{self, BufRead, BufReader, Read, Seek};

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

/// The input behind a reader's buffer, counting the bytes pulled from it (progress).
pub(super) struct Counted {
    inner: Box<dyn ReadSeek>,
    read_bytes: u64,
}

impl Read for Counted {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read_bytes += n as u64;
        Ok(n)
    }
}

/// Bytes of input a text or binary reader buffers at a time.
const BUFFER_BYTES: usize = 64 * 1024;

/// A buffered reader over `input` whose consumed bytes can be counted.
pub(super) fn buffered(input: Box<dyn ReadSeek>) -> BufReader<Counted> {
    BufReader::with_capacity(
        BUFFER_BYTES,
        Counted {
            inner: input,
            read_bytes: 0,
        },
    )
}

/// Bytes of the input consumed so far (pulled from it and not still in the buffer).
pub(super) fn consumed_bytes(reader: &BufReader<Counted>) -> u64 {
    reader
        .get_ref()
        .read_bytes
        .saturating_sub(reader.buffer().len() as u64)
}

/// Why a line could not be read.
#[derive(Debug)]
pub(super) enum LineError {
    /// The input failed.
    Io(io::Error),
    /// The line ran past [`LineReader::max_line_bytes`] without an end: a binary file,
    /// or text with no line breaks the reader knows.
    TooLong,
}

/// Reads text a line at a time into one reused buffer of bounded size, so a file with
/// no line breaks cannot make it grow without limit.
pub(super) struct LineReader {
    line: Vec<u8>,
    line_no: u64,
    /// Whether a lone CR ends a line (old Mac exports); CR LF is one line end either way.
    cr_ends_line: bool,
    /// The last line ended in CR: a LF right after it belongs to the same line end.
    skip_lf: bool,
    terminated: bool,
    max_line_bytes: usize,
}

impl LineReader {
    /// A reader of lines up to `max_line_bytes` long. In header mode (`cr_ends_line`
    /// false) only LF ends a line and a CR before it is dropped: binary data follows a
    /// header and must start exactly after its LF.
    pub(super) fn new(cr_ends_line: bool, max_line_bytes: usize) -> Self {
        LineReader {
            line: Vec::new(),
            line_no: 0,
            cr_ends_line,
            skip_lf: false,
            terminated: false,
            max_line_bytes,
        }
    }

    /// Reads the next line from `reader` (without its line end); `Ok(false)` at the end
    /// of the input.
    pub(super) fn next_line(&mut self, reader: &mut impl BufRead) -> Result<bool, LineError> {
        self.line.clear();
        self.terminated = false;
        let mut any = false;
        loop {
            let avail = match reader.fill_buf() {
                Ok(b) => b,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(LineError::Io(e)),
            };
            if avail.is_empty() {
                if any {
                    self.line_no += 1;
                }
                return Ok(any);
            }
            let mut start = 0;
            if self.skip_lf {
                self.skip_lf = false;
                if avail.first() == Some(&b'\n') {
                    start = 1;
                }
            }
            let rest = avail.get(start..).unwrap_or(&[]);
            let cr = self.cr_ends_line;
            let end = rest.iter().position(|&b| b == b'\n' || (cr && b == b'\r'));
            let rest_len = rest.len();
            let take = end.unwrap_or(rest_len);
            if self.line.len() + take > self.max_line_bytes {
                return Err(LineError::TooLong);
            }
            self.line.extend_from_slice(rest.get(..take).unwrap_or(&[]));
            any |= take > 0 || end.is_some();
            match end {
                Some(i) => {
                    self.skip_lf = rest.get(i) == Some(&b'\r');
                    reader.consume(start + i + 1);
                    if !cr && self.line.last() == Some(&b'\r') {
                        self.line.pop();
                    }
                    self.line_no += 1;
                    self.terminated = true;
                    return Ok(true);
                }
                None => reader.consume(start + rest_len),
            }
        }
    }

    /// The line last read, without its line end.
    pub(super) fn line(&self) -> &[u8] {
        &self.line
    }

    /// The 1-based number of the line last read.
    pub(super) fn line_no(&self) -> u64 {
        self.line_no
    }

    /// Whether the line last read ended with a line break (not with the input).
    pub(super) fn terminated(&self) -> bool {
        self.terminated
    }

    /// The longest line this reader accepts.
    pub(super) fn max_line_bytes(&self) -> usize {
        self.max_line_bytes
    }
}

/// Reads a text header a line at a time until `is_last(line)` holds, returning the
/// header's lines joined by LF (for a header parser) and whether `is_last` was met
/// (else the input ended first). `max_bytes` bounds the whole header.
pub(super) fn read_header(
    reader: &mut impl BufRead,
    max_bytes: usize,
    is_last: impl Fn(&[u8]) -> bool,
) -> Result<(Vec<u8>, bool), LineError> {
    let mut lines = LineReader::new(false, max_bytes);
    let mut header = Vec::new();
    while lines.next_line(reader)? {
        if header.len() + lines.line().len() + 1 > max_bytes {
            return Err(LineError::TooLong);
        }
        header.extend_from_slice(lines.line());
        header.push(b'\n');
        if is_last(lines.line()) {
            return Ok((header, true));
        }
    }
    Ok((header, false))
}
