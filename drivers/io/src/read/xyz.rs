//! XYZ / CSV text. A hand parser: the format is just numbers per line, and the
//! variations that matter (separator, an optional header naming the columns,
//! comment lines) are easier to get exactly right here than through a CSV crate.

use super::{Format, ReadError};

const FORMAT: Format = Format::Xyz;

fn fields(line: &str) -> impl Iterator<Item = &str> {
    line.split(|c: char| c == ',' || c == ';' || c.is_whitespace())
        .filter(|s| !s.is_empty())
}

fn is_comment(line: &str) -> bool {
    line.starts_with('#') || line.starts_with("//") || line.starts_with('%')
}

/// Column indices of x, y, z named in a header line (`x,y,z`, `X Y Z`, `"x"`,
/// `x_m`, `//X`), if all three are there.
fn header_columns(line: &str) -> Option<[usize; 3]> {
    let names: Vec<String> = fields(line)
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

pub(super) fn read(
    bytes: &[u8],
    out: &mut Vec<[f64; 3]>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(), ReadError> {
    let text = std::str::from_utf8(bytes).map_err(|e| ReadError::Malformed {
        format: FORMAT,
        detail: format!("not UTF-8 text (byte {})", e.valid_up_to()),
    })?;
    let total = bytes.len() as u64;
    let mut columns = [0usize, 1, 2];
    let mut seen_data_or_header = false;
    let mut offset = 0u64;
    let mut lines = text.split_inclusive('\n').enumerate().peekable();
    while let Some((i, raw)) = lines.next() {
        offset += raw.len() as u64;
        let line_no = i + 1;
        let line = raw.trim();
        if line.is_empty() || is_comment(line) {
            continue;
        }
        let first_line = !seen_data_or_header;
        seen_data_or_header = true;
        let toks: Vec<&str> = fields(line).collect();
        if first_line && toks.first().is_some_and(|t| t.parse::<f64>().is_err()) {
            // A header line: take the named columns, or keep 0, 1, 2.
            if let Some(c) = header_columns(line) {
                columns = c;
            }
            continue;
        }
        let need = columns.iter().max().map_or(3, |m| m + 1);
        if toks.len() < need {
            let last = lines.peek().is_none() && !raw.ends_with('\n');
            let detail = format!(
                "line {line_no}: expected at least {need} numbers, found {}",
                toks.len()
            );
            return Err(ReadError::ended_early_or_malformed(FORMAT, last, detail));
        }
        let mut p = [0.0f64; 3];
        for (a, &c) in columns.iter().enumerate() {
            let tok = toks[c];
            p[a] = tok.parse().map_err(|_| ReadError::Malformed {
                format: FORMAT,
                detail: format!("line {line_no}: column {} is not a number: {tok:?}", c + 1),
            })?;
        }
        out.push(p);
        if out.len() % 65_536 == 0 {
            progress(offset, total);
        }
    }
    progress(total, total);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_names_pick_columns() {
        assert_eq!(header_columns("id,X,Y,Z,intensity"), Some([1, 2, 3]));
        assert_eq!(header_columns("\"x_m\";\"y_m\";\"z_m\""), Some([0, 1, 2]));
        assert_eq!(header_columns("//X Y Z"), Some([0, 1, 2]));
        assert_eq!(header_columns("a b c"), None);
    }
}
