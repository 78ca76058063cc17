//! Result tables rendered as GitHub-flavoured Markdown or RFC 4180 CSV, and
//! number formatting for table cells.

use std::fmt::Write as _;

/// A simple table of strings: one header row and any number of data rows.
///
/// Rows may be shorter or longer than the header; missing cells render empty
/// and extra cells get an empty header, so rendering never fails.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Table {
    /// Column headers.
    pub headers: Vec<String>,
    /// Data rows, each a list of cells.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Creates an empty table with the given column headers.
    pub fn new(headers: &[&str]) -> Self {
        Self {
            headers: headers.iter().map(|h| (*h).to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a data row.
    pub fn push(&mut self, row: Vec<String>) {
        self.rows.push(row);
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// `true` when the table has no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Number of columns: the longest of the header and all rows.
    pub fn num_columns(&self) -> usize {
        self.rows
            .iter()
            .map(Vec::len)
            .chain(std::iter::once(self.headers.len()))
            .max()
            .unwrap_or(0)
    }

    /// Renders a GitHub-flavoured Markdown pipe table with padded columns.
    ///
    /// Pipes in cells are escaped as `\|` and line breaks become `<br>`, so
    /// every row stays on one line. Ends with a newline.
    pub fn to_markdown(&self) -> String {
        let ncols = self.num_columns().max(1);
        let cell = |row: &[String], c: usize| -> String {
            row.get(c).map(|s| escape_markdown(s)).unwrap_or_default()
        };
        let header: Vec<String> = (0..ncols).map(|c| cell(&self.headers, c)).collect();
        let body: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| (0..ncols).map(|c| cell(r, c)).collect())
            .collect();
        let mut widths: Vec<usize> = header.iter().map(|h| display_width(h).max(3)).collect();
        for row in &body {
            for (w, s) in widths.iter_mut().zip(row) {
                *w = (*w).max(display_width(s));
            }
        }

        let mut out = String::new();
        let line = |cells: &[String], out: &mut String| {
            out.push('|');
            for (s, w) in cells.iter().zip(&widths) {
                let pad = w - display_width(s);
                let _ = write!(out, " {s}{} |", " ".repeat(pad));
            }
            out.push('\n');
        };
        line(&header, &mut out);
        let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
        line(&rule, &mut out);
        for row in &body {
            line(row, &mut out);
        }
        out
    }

    /// Renders CSV: fields containing a comma, double quote, CR or LF are
    /// quoted with embedded quotes doubled (RFC 4180). Rows are padded to the
    /// column count and end with `\n`.
    pub fn to_csv(&self) -> String {
        let ncols = self.num_columns();
        let mut out = String::new();
        for row in std::iter::once(&self.headers).chain(&self.rows) {
            for c in 0..ncols {
                if c > 0 {
                    out.push(',');
                }
                if let Some(s) = row.get(c) {
                    out.push_str(&escape_csv(s));
                }
            }
            out.push('\n');
        }
        out
    }

    /// Writes [`Table::to_markdown`] to `path`, creating parent directories.
    pub fn write_markdown(&self, path: &std::path::Path) -> std::io::Result<()> {
        write_creating_dirs(path, &self.to_markdown())
    }

    /// Writes [`Table::to_csv`] to `path`, creating parent directories.
    pub fn write_csv(&self, path: &std::path::Path) -> std::io::Result<()> {
        write_creating_dirs(path, &self.to_csv())
    }
}

fn write_creating_dirs(path: &std::path::Path, text: &str) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, text)
}

/// Width used for padding: the number of Unicode scalar values.
fn display_width(s: &str) -> usize {
    s.chars().count()
}

fn escape_markdown(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars().peekable();
    while let Some(ch) = chars.next() {
        match ch {
            '|' => out.push_str("\\|"),
            '\r' => {
                if chars.peek() == Some(&'\n') {
                    chars.next();
                }
                out.push_str("<br>");
            }
            '\n' => out.push_str("<br>"),
            _ => out.push(ch),
        }
    }
    out
}

fn escape_csv(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Formats a float for tables with `sig` significant digits (at least 1).
///
/// Uses scientific notation (`1.23457e-5`) when `|x| < 1e-3` or `|x| ≥ 1e5`,
/// fixed notation otherwise (`0.00123457`, `12.3457`, `99999.9`). Trailing
/// zeros are kept so that columns show the precision. Zero prints as `0`,
/// NaN as `—`, infinities as `inf` / `-inf`.
pub fn fmt_sig(x: f64, sig: usize) -> String {
    let sig = sig.clamp(1, 17);
    if x.is_nan() {
        return "—".to_string();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let ax = x.abs();
    let sci = format!("{:.*e}", sig - 1, x);
    if !(1e-3..1e5).contains(&ax) {
        return sci;
    }
    // Exponent after rounding to `sig` digits (e.g. 9.9999996 → 1.00000e1).
    let exp: i32 = sci
        .rsplit_once('e')
        .and_then(|(_, e)| e.parse().ok())
        .unwrap_or(0);
    let decimals = (sig as i32 - 1 - exp).max(0) as usize;
    format!("{x:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_pads_and_escapes() {
        let mut t = Table::new(&["name", "value"]);
        t.push(vec!["a|b".into(), "1".into()]);
        t.push(vec!["line\nbreak".into(), "22.5".into()]);
        let md = t.to_markdown();
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0], "| name          | value |");
        assert_eq!(lines[1], "| ------------- | ----- |");
        assert_eq!(lines[2], "| a\\|b          | 1     |");
        assert_eq!(lines[3], "| line<br>break | 22.5  |");
        // All lines equally long (ASCII content).
        assert!(lines.iter().all(|l| l.len() == lines[0].len()));
    }

    #[test]
    fn markdown_ragged_rows_and_unicode() {
        let mut t = Table::new(&["x"]);
        t.push(vec!["—".into(), "extra".into()]);
        t.push(vec![]);
        let md = t.to_markdown();
        assert_eq!(
            md,
            "| x   |       |\n| --- | ----- |\n| —   | extra |\n|     |       |\n"
        );
        let empty = Table::new(&[]);
        assert_eq!(empty.to_markdown(), "|     |\n| --- |\n");
    }

    #[test]
    fn csv_quotes_rfc4180() {
        let mut t = Table::new(&["a", "b,c"]);
        t.push(vec!["say \"hi\"".into(), "plain".into()]);
        t.push(vec!["multi\nline".into()]);
        t.push(vec!["cr\r".into(), "".into()]);
        assert_eq!(
            t.to_csv(),
            "a,\"b,c\"\n\"say \"\"hi\"\"\",plain\n\"multi\nline\",\n\"cr\r\",\n"
        );
    }

    #[test]
    fn write_files() {
        let dir = std::env::temp_dir().join(format!("ancf-table-{}", std::process::id()));
        let mut t = Table::new(&["k", "v"]);
        t.push(vec!["1".into(), fmt_sig(0.5, 3)]);
        t.write_csv(&dir.join("sub/t.csv")).unwrap();
        t.write_markdown(&dir.join("sub/t.md")).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("sub/t.csv")).unwrap(),
            "k,v\n1,0.500\n"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn fmt_sig_cases() {
        assert_eq!(fmt_sig(f64::NAN, 6), "—");
        assert_eq!(fmt_sig(f64::INFINITY, 6), "inf");
        assert_eq!(fmt_sig(f64::NEG_INFINITY, 6), "-inf");
        assert_eq!(fmt_sig(0.0, 6), "0");
        assert_eq!(fmt_sig(-0.0, 6), "0");
        assert_eq!(fmt_sig(1.0, 6), "1.00000");
        assert_eq!(fmt_sig(std::f64::consts::PI, 6), "3.14159");
        assert_eq!(fmt_sig(-12.345678, 6), "-12.3457");
        assert_eq!(fmt_sig(0.00123456789, 6), "0.00123457");
        assert_eq!(fmt_sig(0.001, 6), "0.00100000");
        assert_eq!(fmt_sig(0.000999, 6), "9.99000e-4");
        assert_eq!(fmt_sig(1.23456789e-5, 6), "1.23457e-5");
        assert_eq!(fmt_sig(99999.4, 6), "99999.4");
        assert_eq!(fmt_sig(99999.96, 6), "100000");
        assert_eq!(fmt_sig(1e5, 6), "1.00000e5");
        assert_eq!(fmt_sig(-2.5e7, 3), "-2.50e7");
        assert_eq!(fmt_sig(9.9999996, 6), "10.0000");
        assert_eq!(fmt_sig(123.0, 2), "123");
        assert_eq!(fmt_sig(0.5, 0), "0.5");
        assert_eq!(fmt_sig(1.5, 100), format!("{:.16}", 1.5));
    }
}
