//! Symmetric sparse matrices in the Matrix Market exchange format (`coordinate real
//! symmetric`: the lower triangle, 1-based indices; Boisvert, Pozo & Remington, *The Matrix
//! Market Exchange Formats*, NISTIR 5935, 1996), so that an assembled tangent can be
//! factorized by another direct solver (e.g. CHOLMOD, `scripts/cholmod_factor.py`) on the
//! same matrix.

use std::fmt::Write as _;
use std::io::{BufRead, Write};

use ancf_core::system::SparsityPattern;

/// Writes the symmetric matrix with `values` on `pattern` (both triangles stored, as
/// [`SparsityPattern`]) as its lower triangle, entries with 17 significant digits (exact
/// round trip of `f64`).
pub fn write_symmetric(
    out: &mut impl Write,
    pattern: &SparsityPattern,
    values: &[f64],
    comment: &str,
) -> std::io::Result<()> {
    let n = pattern.n;
    let lower = (0..n)
        .map(|i| {
            pattern.col_idx[pattern.row_ptr[i]..pattern.row_ptr[i + 1]]
                .iter()
                .filter(|&&j| j <= i)
                .count()
        })
        .sum::<usize>();
    writeln!(out, "%%MatrixMarket matrix coordinate real symmetric")?;
    for line in comment.lines() {
        writeln!(out, "% {line}")?;
    }
    writeln!(out, "{n} {n} {lower}")?;
    let mut line = String::with_capacity(64);
    // Column-major lower triangle = row-major upper triangle of a symmetric matrix: rows of
    // the CSR pattern give the columns in order.
    for j in 0..n {
        let range = pattern.row_ptr[j]..pattern.row_ptr[j + 1];
        for (&i, &v) in pattern.col_idx[range.clone()].iter().zip(&values[range]) {
            if i >= j {
                line.clear();
                let _ = writeln!(line, "{} {} {:.16e}", i + 1, j + 1, v);
                out.write_all(line.as_bytes())?;
            }
        }
    }
    Ok(())
}

/// Reads a `coordinate real symmetric` (or `general`, if its pattern is structurally
/// symmetric) Matrix Market matrix into a [`SparsityPattern`] with both triangles and the
/// values in pattern order; duplicate entries are summed. Missing diagonal entries are added
/// as explicit zeros (the pattern holds every diagonal).
pub fn read_symmetric(input: impl BufRead) -> Result<(SparsityPattern, Vec<f64>), String> {
    let mut lines = input.lines().enumerate();
    let (_, header) = lines.next().ok_or("empty Matrix Market file")?;
    let header = header.map_err(|e| e.to_string())?.to_ascii_lowercase();
    let words: Vec<&str> = header.split_whitespace().collect();
    if words.len() < 5 || words[0] != "%%matrixmarket" || words[1] != "matrix" || words[2] != "coordinate" {
        return Err(format!(
            "not a Matrix Market coordinate matrix (header `{header}`)"
        ));
    }
    if words[3] != "real" && words[3] != "integer" {
        return Err(format!("field `{}` not supported (real or integer)", words[3]));
    }
    let symmetric = match words[4] {
        "symmetric" => true,
        "general" => false,
        other => return Err(format!("symmetry `{other}` not supported (symmetric or general)")),
    };
    let mut size: Option<(usize, usize)> = None;
    let mut triplets: Vec<(usize, usize, f64)> = Vec::new();
    for (number, line) in lines {
        let line = line.map_err(|e| e.to_string())?;
        let t = line.trim();
        if t.is_empty() || t.starts_with('%') {
            continue;
        }
        let mut it = t.split_whitespace();
        let mut field = |what: &str| -> Result<&str, String> {
            it.next()
                .ok_or_else(|| format!("line {}: missing {what}", number + 1))
        };
        let parse_index = |s: &str| -> Result<usize, String> {
            s.parse::<usize>()
                .map_err(|e| format!("line {}: index `{s}`: {e}", number + 1))
        };
        match size {
            None => {
                let (r, c) = (parse_index(field("rows")?)?, parse_index(field("columns")?)?);
                let nnz = parse_index(field("entries")?)?;
                if r != c {
                    return Err(format!("matrix is {r} × {c}, not square"));
                }
                size = Some((r, nnz));
                triplets.reserve(2 * nnz + r);
            }
            Some((n, _)) => {
                let i = parse_index(field("row")?)?;
                let j = parse_index(field("column")?)?;
                let v: f64 = field("value")?
                    .parse()
                    .map_err(|e| format!("line {}: value: {e}", number + 1))?;
                if i == 0 || j == 0 || i > n || j > n {
                    return Err(format!(
                        "line {}: entry ({i}, {j}) outside the {n} × {n} matrix",
                        number + 1
                    ));
                }
                triplets.push((i - 1, j - 1, v));
                if symmetric && i != j {
                    triplets.push((j - 1, i - 1, v));
                }
            }
        }
    }
    let (n, _) = size.ok_or("Matrix Market file has no size line")?;
    triplets.extend((0..n).map(|i| (i, i, 0.0)));
    triplets.sort_unstable_by_key(|&(i, j, _)| (i, j));
    let mut row_ptr = vec![0usize; n + 1];
    let mut col_idx = Vec::with_capacity(triplets.len());
    let mut values: Vec<f64> = Vec::with_capacity(triplets.len());
    let mut last: Option<(usize, usize)> = None;
    for (i, j, v) in triplets {
        if last == Some((i, j)) {
            if let Some(x) = values.last_mut() {
                *x += v;
            }
        } else {
            col_idx.push(j);
            values.push(v);
            row_ptr[i + 1] += 1;
            last = Some((i, j));
        }
    }
    for i in 0..n {
        row_ptr[i + 1] += row_ptr[i];
    }
    let pattern = SparsityPattern { n, row_ptr, col_idx };
    for i in 0..n {
        for &j in &pattern.col_idx[pattern.row_ptr[i]..pattern.row_ptr[i + 1]] {
            if pattern.find(j, i).is_none() {
                return Err(format!(
                    "pattern not symmetric: ({i}, {j}) present, ({j}, {i}) missing"
                ));
            }
        }
    }
    Ok((pattern, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        // [[4, 1/3, 0], [1/3, 5, -2e-300], [0, -2e-300, 6]]
        let pattern = SparsityPattern {
            n: 3,
            row_ptr: vec![0, 2, 5, 7],
            col_idx: vec![0, 1, 0, 1, 2, 1, 2],
        };
        let values = vec![4.0, 1.0 / 3.0, 1.0 / 3.0, 5.0, -2e-300, -2e-300, 6.0];
        let mut text = Vec::new();
        write_symmetric(&mut text, &pattern, &values, "test\nmatrix").unwrap();
        let s = String::from_utf8(text.clone()).unwrap();
        assert!(s.starts_with("%%MatrixMarket matrix coordinate real symmetric\n% test\n% matrix\n3 3 5\n"));
        let (p, v) = read_symmetric(&text[..]).unwrap();
        assert_eq!(p, pattern);
        assert_eq!(v, values);
    }

    #[test]
    fn bad_input_is_named() {
        let e = read_symmetric(&b"%%MatrixMarket matrix array real general\n"[..]).unwrap_err();
        assert!(e.contains("coordinate"), "{e}");
        let e = read_symmetric(&b"%%MatrixMarket matrix coordinate real symmetric\n2 2 1\n3 1 1.0\n"[..])
            .unwrap_err();
        assert!(e.contains("outside"), "{e}");
    }
}
