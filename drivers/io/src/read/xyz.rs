//! XYZ / CSV text, streamed a line at a time. A hand parser: the format is just numbers
//! per line, and the variations that matter (separator, decimal mark, an optional header
//! naming the columns, comment lines, line ends, a byte-order mark) are easier to get
//! exactly right here than through a CSV crate.
//!
//! The separator is decided once per file, from its first line (header or data): a tab,
//! else `;`, else `,`, else runs of spaces. Fields are positional, so an empty field is
//! an empty field (an error where x, y or z belongs), never a reason to shift columns.

use super::source::{
    buffered, consumed_bytes, Counted, LineError, LineReader, PointSource, ReadSeek, SourceInfo,
};
use super::{Format, ReadError};
use std::io::BufReader;

const FORMAT: Format = Format::Xyz;

/// The longest line accepted: far beyond any point record, and it bounds the line
/// buffer when a binary file is read as text.
const MAX_LINE_BYTES: usize = 1 << 20;

/// UTF-8 byte-order mark, written by Windows tools at the start of a text file.
const BOM: &[u8] = b"\xEF\xBB\xBF";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Separator {
    Tab,
    Semicolon,
    Comma,
    /// Runs of spaces (and tabs) between fields: the classic `x y z` layout.
    Spaces,
}

impl Separator {
    /// The separator a file's first line uses.
    fn of(line: &str) -> Self {
        if line.contains('\t') {
            Separator::Tab
        } else if line.contains(';') {
            Separator::Semicolon
        } else if line.contains(',') {
            Separator::Comma
        } else {
            Separator::Spaces
        }
    }

    /// Where `,` is free to be the decimal mark: locales that write `0,5` export with
    /// `;` (or tab) between fields.
    fn decimal_comma(self) -> bool {
        matches!(self, Separator::Tab | Separator::Semicolon)
    }

    fn describe(self) -> &'static str {
        match self {
            Separator::Tab => "tabs",
            Separator::Semicolon => "semicolons",
            Separator::Comma => "commas",
            Separator::Spaces => "spaces",
        }
    }
}

/// The fields of a line, trimmed; empty fields are kept (except between spaces).
enum Fields<'a> {
    Split(std::str::Split<'a, char>),
    Spaces(std::str::SplitAsciiWhitespace<'a>),
}

impl<'a> Iterator for Fields<'a> {
    type Item = &'a str;
    fn next(&mut self) -> Option<&'a str> {
        match self {
            Fields::Split(s) => s.next().map(str::trim),
            Fields::Spaces(s) => s.next(),
        }
    }
}

fn fields(line: &str, sep: Separator) -> Fields<'_> {
    match sep {
        Separator::Tab => Fields::Split(line.split('\t')),
        Separator::Semicolon => Fields::Split(line.split(';')),
        Separator::Comma => Fields::Split(line.split(',')),
        Separator::Spaces => Fields::Spaces(line.split_ascii_whitespace()),
    }
}

/// A field as a number; with `decimal_comma`, `0,5` is 0.5.
fn number(tok: &str, decimal_comma: bool, scratch: &mut String) -> Option<f64> {
    if decimal_comma && tok.contains(',') {
        scratch.clear();
        scratch.extend(tok.chars().map(|c| if c == ',' { '.' } else { c }));
        scratch.parse().ok()
    } else {
        tok.parse().ok()
    }
}

fn is_comment(line: &str) -> bool {
    line.starts_with('#') || line.starts_with("//") || line.starts_with('%')
}

/// Column indices of x, y, z named in a header line (`x,y,z`, `X Y Z`, `"x"`,
/// `x_m`, `//X`), if all three are there.
fn header_columns(line: &str, sep: Separator) -> Option<[usize; 3]> {
    let names: Vec<String> = fields(line, sep)
        .map(|f| {
            let f = f.trim_matches(|c| c == '"' || c == '\'' || c == '/');
            f.to_ascii_lowercase()
        })
        .collect();
    let find = |axis: &str| {
        names.iter().position(|n| {
            n == axis
                || n.strip_prefix(axis)
                    .is_some_and(|r| r.starts_with(['_', '[', '(']))
        })
    };
    Some([find("x")?, find("y")?, find("z")?])
}

/// How every data line of a file is read, fixed by its first line.
#[derive(Debug, Clone, Copy)]
struct Layout {
    sep: Separator,
    columns: [usize; 3],
}

/// An XYZ/CSV file read a line at a time.
pub(super) struct XyzSource {
    reader: BufReader<Counted>,
    lines: LineReader,
    len_bytes: u64,
    info: SourceInfo,
    layout: Option<Layout>,
    finished: bool,
    /// Reused for decimal-comma fields.
    scratch: String,
}

/// Opens an XYZ/CSV stream of `len_bytes` bytes (for progress).
pub(super) fn open(input: Box<dyn ReadSeek>, len_bytes: u64) -> XyzSource {
    XyzSource {
        reader: buffered(input),
        lines: LineReader::new(true, MAX_LINE_BYTES),
        len_bytes,
        info: SourceInfo::default(),
        layout: None,
        finished: false,
        scratch: String::new(),
    }
}

fn line_error(e: LineError, line_no: u64) -> ReadError {
    ReadError::Malformed {
        format: FORMAT,
        detail: match e {
            LineError::Io(e) => format!("line {line_no}: {e}"),
            LineError::TooLong => {
                format!("line {line_no} is longer than {MAX_LINE_BYTES} bytes (not text?)")
            }
        },
    }
}

/// One data line as a point.
fn parse_point(
    line: &str,
    layout: Layout,
    line_no: u64,
    unterminated: bool,
    scratch: &mut String,
) -> Result<[f64; 3], ReadError> {
    let Layout { sep, columns } = layout;
    let need = columns.iter().max().map_or(3, |m| m + 1);
    let mut toks = [""; 3];
    let mut found = 0usize;
    for (i, f) in fields(line, sep).enumerate().take(need) {
        for (tok, &c) in toks.iter_mut().zip(&columns) {
            if c == i {
                *tok = f;
            }
        }
        found = i + 1;
    }
    if found < need {
        let detail = format!(
            "line {line_no}: expected at least {need} fields separated by {}, found {found}",
            sep.describe()
        );
        // A short last line with no line end is a cut-off file.
        return Err(ReadError::ended_early_or_malformed(
            FORMAT,
            unterminated,
            detail,
        ));
    }
    let mut p = [0.0f64; 3];
    for (a, (tok, &c)) in toks.iter().zip(&columns).enumerate() {
        let axis = ["x", "y", "z"].get(a).copied().unwrap_or("?");
        let col = c + 1;
        if tok.is_empty() {
            return Err(ReadError::Malformed {
                format: FORMAT,
                detail: format!("line {line_no}: column {col} ({axis}) is empty"),
            });
        }
        p[a] = number(tok, sep.decimal_comma(), scratch).ok_or_else(|| ReadError::Malformed {
            format: FORMAT,
            detail: format!("line {line_no}: column {col} ({axis}) is not a number: {tok:?}"),
        })?;
    }
    Ok(p)
}

impl PointSource for XyzSource {
    fn format(&self) -> Format {
        FORMAT
    }

    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn read_chunk(&mut self, out: &mut Vec<[f64; 3]>, max: usize) -> Result<bool, ReadError> {
        if self.finished {
            return Ok(false);
        }
        let max = max.max(1);
        let mut added = 0usize;
        while added < max {
            let more = self
                .lines
                .next_line(&mut self.reader)
                .map_err(|e| line_error(e, self.lines.line_no() + 1))?;
            if !more {
                self.finished = true;
                break;
            }
            let line_no = self.lines.line_no();
            let mut bytes = self.lines.line();
            if line_no == 1 {
                bytes = bytes.strip_prefix(BOM).unwrap_or(bytes);
            }
            let text = std::str::from_utf8(bytes).map_err(|e| ReadError::Malformed {
                format: FORMAT,
                detail: format!(
                    "line {line_no}: not UTF-8 text (byte {} of the line)",
                    e.valid_up_to() + 1
                ),
            })?;
            let line = text.trim();
            if line.is_empty() || is_comment(line) {
                continue;
            }
            let layout = match self.layout {
                Some(l) => l,
                None => {
                    let sep = Separator::of(line);
                    let first = fields(line, sep).next().unwrap_or("");
                    let header = !first.is_empty()
                        && number(first, sep.decimal_comma(), &mut self.scratch).is_none();
                    let columns = if header {
                        // A header line: take the named columns, or keep 0, 1, 2.
                        header_columns(line, sep).unwrap_or([0, 1, 2])
                    } else {
                        [0, 1, 2]
                    };
                    self.layout = Some(Layout { sep, columns });
                    if header {
                        continue;
                    }
                    Layout { sep, columns }
                }
            };
            let unterminated = !self.lines.terminated();
            out.push(parse_point(
                line,
                layout,
                line_no,
                unterminated,
                &mut self.scratch,
            )?);
            added += 1;
        }
        Ok(added > 0)
    }

    fn progress(&self) -> (u64, u64) {
        (consumed_bytes(&self.reader), self.len_bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_names_pick_columns() {
        let h = |l: &str| header_columns(l, Separator::of(l));
        assert_eq!(h("id,X,Y,Z,intensity"), Some([1, 2, 3]));
        assert_eq!(h("\"x_m\";\"y_m\";\"z_m\""), Some([0, 1, 2]));
        assert_eq!(h("//X Y Z"), Some([0, 1, 2]));
        assert_eq!(h("a b c"), None);
    }

    #[test]
    fn separator_is_decided_by_precedence() {
        assert_eq!(Separator::of("0,5\t1,5\t2"), Separator::Tab);
        assert_eq!(Separator::of("0,5;1,5;2"), Separator::Semicolon);
        assert_eq!(Separator::of("1, 2, 3"), Separator::Comma);
        assert_eq!(Separator::of("1  2 3"), Separator::Spaces);
    }
}
