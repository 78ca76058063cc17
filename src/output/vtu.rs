//! VTK XML unstructured grids (`.vtu`) for ParaView, and `.pvd` collections.
//!
//! The writer is hand-written (the format is small and fully specified in
//! the VTK file-format documentation): one `Piece` with `VTK_QUAD` cells,
//! `Float64` point/cell data and `Int64` connectivity/offsets. Arrays are
//! written as ASCII with round-trip precision (`{:e}`, the shortest string
//! that parses back to the same `f64`). An array that contains NaN or ±∞,
//! which VTK's ASCII parser cannot read, is written as inline base64
//! `binary` instead, so such values reach ParaView unchanged.

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

/// VTK cell type id of a 4-node quadrilateral.
pub const VTK_QUAD: u8 = 9;

/// An unstructured grid of quadrilaterals with named point and cell data.
///
/// Data arrays are matched by position to points (`point_*`) or cells
/// (`cell_scalars`); [`write_vtu`] checks all lengths and indices.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VtuGrid {
    /// Point coordinates.
    pub points: Vec<[f64; 3]>,
    /// `VTK_QUAD` cells (type 9) as point indices, counter-clockwise.
    pub quads: Vec<[usize; 4]>,
    /// Named 3-component point data, e.g. `"displacement"`.
    pub point_vectors: Vec<(String, Vec<[f64; 3]>)>,
    /// Named scalar point data, e.g. `"w"`.
    pub point_scalars: Vec<(String, Vec<f64>)>,
    /// Named scalar cell data, e.g. `"element"`.
    pub cell_scalars: Vec<(String, Vec<f64>)>,
    /// Named point data of any number of components `(name, components, values)`, values
    /// point-major (`points × components`): symmetric tensors as six components in
    /// ParaView's order `XX, YY, ZZ, XY, YZ, XZ`, section forces, … Filled after the patches.
    pub point_arrays: Vec<(String, usize, Vec<f64>)>,
    /// Named cell data of any number of components (as [`VtuGrid::point_arrays`]).
    pub cell_arrays: Vec<(String, usize, Vec<f64>)>,
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

impl VtuGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty grid with the named data arrays declared (all empty), so
    /// that [`VtuGrid::append_patch`] fills them in this order.
    pub fn with_fields(point_vectors: &[&str], point_scalars: &[&str], cell_scalars: &[&str]) -> Self {
        fn named<T>(names: &[&str]) -> Vec<(String, Vec<T>)> {
            names.iter().map(|n| ((*n).to_string(), Vec::new())).collect()
        }
        Self {
            points: Vec::new(),
            quads: Vec::new(),
            point_vectors: named(point_vectors),
            point_scalars: named(point_scalars),
            cell_scalars: named(cell_scalars),
            point_arrays: Vec::new(),
            cell_arrays: Vec::new(),
        }
    }

    /// Number of points.
    pub fn num_points(&self) -> usize {
        self.points.len()
    }

    /// Number of cells.
    pub fn num_cells(&self) -> usize {
        self.quads.len()
    }

    /// Checks that every data array matches the point or cell count, that
    /// cell indices are in range and that array names are non-empty and
    /// unique within point data and within cell data.
    ///
    /// The error (kind [`io::ErrorKind::InvalidInput`]) names the array.
    pub fn validate(&self) -> io::Result<()> {
        self.validate_lengths()?;
        let np = self.points.len();
        if let Some((c, q)) = self
            .quads
            .iter()
            .enumerate()
            .find(|(_, q)| q.iter().any(|&i| i >= np))
        {
            return Err(invalid(format!(
                "quads: cell {c} has point indices {q:?}, grid has {np} points"
            )));
        }
        let point_names = self
            .point_vectors
            .iter()
            .map(|(n, _)| n)
            .chain(self.point_scalars.iter().map(|(n, _)| n))
            .chain(self.point_arrays.iter().map(|(n, _, _)| n));
        check_names("point data", point_names)?;
        let cell_names = self
            .cell_scalars
            .iter()
            .map(|(n, _)| n)
            .chain(self.cell_arrays.iter().map(|(n, _, _)| n));
        check_names("cell data", cell_names)?;
        Ok(())
    }

    /// Checks only the array lengths against the point and cell counts
    /// (cost independent of the grid size).
    fn validate_lengths(&self) -> io::Result<()> {
        let np = self.points.len();
        let nc = self.quads.len();
        for (name, v) in &self.point_vectors {
            if v.len() != np {
                return Err(invalid(format!(
                    "point vector array \"{name}\" has {} entries, grid has {np} points",
                    v.len()
                )));
            }
        }
        for (name, v) in &self.point_scalars {
            if v.len() != np {
                return Err(invalid(format!(
                    "point scalar array \"{name}\" has {} entries, grid has {np} points",
                    v.len()
                )));
            }
        }
        for (what, arrays, count) in [("point", &self.point_arrays, np), ("cell", &self.cell_arrays, nc)] {
            for (name, ncomp, v) in arrays {
                if *ncomp == 0 || v.len() != ncomp * count {
                    return Err(invalid(format!(
                        "{what} array \"{name}\" has {} values of {ncomp} components, grid has {count} {what}s",
                        v.len()
                    )));
                }
            }
        }
        for (name, v) in &self.cell_scalars {
            if v.len() != nc {
                return Err(invalid(format!(
                    "cell scalar array \"{name}\" has {} entries, grid has {nc} cells",
                    v.len()
                )));
            }
        }
        Ok(())
    }

    /// Appends one resampled element patch.
    ///
    /// The element is evaluated on an `(m+1)×(m+1)` grid of reference points
    /// `(ξ_i, η_j) = (-1 + 2i/m, -1 + 2j/m)`, `i` fastest, so `points`,
    /// each `vectors[k]` and each `scalars[k]` hold `(m+1)²` values in that
    /// order. The patch adds `(m+1)²` points and `m²` quads (`i` fastest,
    /// counter-clockwise in `(ξ, η)`).
    ///
    /// `vectors[k]` / `scalars[k]` extend `point_vectors[k]` /
    /// `point_scalars[k]`. `cell_values` gives either one value per
    /// `cell_scalars` array, constant over the patch (e.g. the element
    /// number), or `m²` values per array, array after array, cells `i`
    /// fastest. Arrays not declared yet are created as `vector{k}`,
    /// `scalar{k}`, `cell{k}` and zero-filled for earlier points/cells; use
    /// [`VtuGrid::with_fields`] to name them.
    ///
    /// On inconsistent input nothing is appended and a warning is printed to
    /// stderr; use [`VtuGrid::try_append_patch`] to get the error instead.
    pub fn append_patch(
        &mut self,
        m: usize,
        points: &[[f64; 3]],
        vectors: &[&[[f64; 3]]],
        scalars: &[&[f64]],
        cell_values: &[f64],
    ) {
        if let Err(e) = self.try_append_patch(m, points, vectors, scalars, cell_values) {
            eprintln!("warning: VtuGrid::append_patch skipped a patch: {e}");
        }
    }

    /// [`VtuGrid::append_patch`] that reports inconsistent input as an
    /// [`io::ErrorKind::InvalidInput`] error (leaving the grid unchanged).
    pub fn try_append_patch(
        &mut self,
        m: usize,
        points: &[[f64; 3]],
        vectors: &[&[[f64; 3]]],
        scalars: &[&[f64]],
        cell_values: &[f64],
    ) -> io::Result<()> {
        if m == 0 {
            return Err(invalid("append_patch: m must be at least 1".into()));
        }
        self.validate_lengths()?;
        let n = m
            .checked_add(1)
            .and_then(|k| k.checked_mul(k))
            .ok_or_else(|| invalid(format!("append_patch: m = {m} is too large")))?;
        let cells = m * m;
        if points.len() != n {
            return Err(invalid(format!(
                "append_patch: points has {} entries, expected (m+1)² = {n}",
                points.len()
            )));
        }
        for (k, v) in vectors.iter().enumerate() {
            if v.len() != n {
                return Err(invalid(format!(
                    "append_patch: vectors[{k}] ({}) has {} entries, expected {n}",
                    array_name(&self.point_vectors, k, "vector"),
                    v.len()
                )));
            }
        }
        for (k, v) in scalars.iter().enumerate() {
            if v.len() != n {
                return Err(invalid(format!(
                    "append_patch: scalars[{k}] ({}) has {} entries, expected {n}",
                    array_name(&self.point_scalars, k, "scalar"),
                    v.len()
                )));
            }
        }
        let ncs = self.cell_scalars.len();
        let per_cell = if cell_values.len() == ncs {
            false
        } else if ncs > 0 && cell_values.len() == ncs * cells {
            true
        } else if ncs == 0 && !cell_values.is_empty() {
            // Undeclared arrays: constant per patch, one new array per value.
            false
        } else {
            return Err(invalid(format!(
                "append_patch: cell_values has {} entries, expected {ncs} (one per cell array) \
                 or {} (m² per cell array)",
                cell_values.len(),
                ncs * cells
            )));
        };

        let np0 = self.points.len();
        let nc0 = self.quads.len();
        self.points.extend_from_slice(points);
        let stride = m + 1;
        for j in 0..m {
            for i in 0..m {
                let p = np0 + j * stride + i;
                self.quads.push([p, p + 1, p + 1 + stride, p + stride]);
            }
        }
        for (k, v) in vectors.iter().enumerate() {
            if k == self.point_vectors.len() {
                self.point_vectors
                    .push((format!("vector{k}"), vec![[0.0; 3]; np0]));
            }
            self.point_vectors[k].1.extend_from_slice(v);
        }
        for (k, v) in scalars.iter().enumerate() {
            if k == self.point_scalars.len() {
                self.point_scalars.push((format!("scalar{k}"), vec![0.0; np0]));
            }
            self.point_scalars[k].1.extend_from_slice(v);
        }
        if per_cell {
            for (k, chunk) in cell_values.chunks(cells).enumerate() {
                self.cell_scalars[k].1.extend_from_slice(chunk);
            }
        } else {
            for (k, &v) in cell_values.iter().enumerate() {
                if k == self.cell_scalars.len() {
                    self.cell_scalars.push((format!("cell{k}"), vec![0.0; nc0]));
                }
                self.cell_scalars[k].1.extend(std::iter::repeat_n(v, cells));
            }
        }
        // Arrays that this call did not provide are padded so the grid stays
        // consistent (zeros for the new points/cells).
        let np = self.points.len();
        let nc = self.quads.len();
        for (_, v) in &mut self.point_vectors {
            v.resize(np, [0.0; 3]);
        }
        for (_, v) in &mut self.point_scalars {
            v.resize(np, 0.0);
        }
        for (_, v) in &mut self.cell_scalars {
            v.resize(nc, 0.0);
        }
        Ok(())
    }
}

fn array_name<T>(arrays: &[(String, T)], k: usize, prefix: &str) -> String {
    arrays
        .get(k)
        .map(|(n, _)| format!("\"{n}\""))
        .unwrap_or_else(|| format!("new array {prefix}{k}"))
}

fn check_names<'a>(what: &str, names: impl Iterator<Item = &'a String>) -> io::Result<()> {
    let mut seen = std::collections::HashSet::new();
    for name in names {
        if name.is_empty() {
            return Err(invalid(format!("{what}: array with an empty name")));
        }
        if !seen.insert(name.as_str()) {
            return Err(invalid(format!("{what}: duplicate array name \"{name}\"")));
        }
    }
    Ok(())
}

/// Writes `grid` as a VTK XML UnstructuredGrid file (`.vtu`), creating the
/// parent directory if needed.
///
/// Returns an [`io::ErrorKind::InvalidInput`] error naming the array when
/// the grid is inconsistent (see [`VtuGrid::validate`]); nothing is written
/// then.
pub fn write_vtu(path: &Path, grid: &VtuGrid) -> io::Result<()> {
    grid.validate()?;
    crate::output::write_atomically(path, |w| {
        let mut sink = IoSink {
            w,
            err: None,
            last_newline: false,
        };
        render(grid, &mut sink);
        match sink.err {
            Some(e) => Err(e),
            None => Ok(()),
        }
    })
}

/// Renders `grid` as the text of a `.vtu` file (see [`write_vtu`]).
pub fn vtu_string(grid: &VtuGrid) -> io::Result<String> {
    grid.validate()?;
    let mut s = String::with_capacity(64 * (grid.points.len() + grid.quads.len()) + 1024);
    render(grid, &mut s);
    Ok(s)
}

/// Where the text goes: a `String`, or a buffered file ([`IoSink`], streamed).
trait Sink: std::fmt::Write {
    fn push_str(&mut self, s: &str);
    fn push(&mut self, c: char);
    fn last_is_newline(&self) -> bool;
}

impl Sink for String {
    fn push_str(&mut self, s: &str) {
        String::push_str(self, s);
    }
    fn push(&mut self, c: char) {
        String::push(self, c);
    }
    fn last_is_newline(&self) -> bool {
        self.ends_with('\n')
    }
}

/// Streams text to an `io::Write`, keeping the first error.
struct IoSink<'w> {
    w: &'w mut dyn Write,
    err: Option<io::Error>,
    last_newline: bool,
}

impl std::fmt::Write for IoSink<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        Sink::push_str(self, s);
        Ok(())
    }
}

impl Sink for IoSink<'_> {
    fn push_str(&mut self, s: &str) {
        if s.is_empty() || self.err.is_some() {
            return;
        }
        if let Err(e) = self.w.write_all(s.as_bytes()) {
            self.err = Some(e);
        }
        self.last_newline = s.ends_with('\n');
    }
    fn push(&mut self, c: char) {
        let mut b = [0u8; 4];
        Sink::push_str(self, c.encode_utf8(&mut b));
    }
    fn last_is_newline(&self) -> bool {
        self.last_newline
    }
}

fn render<S: Sink>(grid: &VtuGrid, s: &mut S) {
    let np = grid.points.len();
    let nc = grid.quads.len();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n",
    );
    s.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(s, "    <Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">");

    // PointData
    s.push_str("      <PointData");
    if let Some((n, _)) = grid.point_scalars.first() {
        let _ = write!(s, " Scalars=\"{}\"", xml_attr(n));
    }
    if let Some((n, _)) = grid.point_vectors.first() {
        let _ = write!(s, " Vectors=\"{}\"", xml_attr(n));
    }
    s.push_str(">\n");
    for (name, v) in &grid.point_vectors {
        float_array(s, Some(name), 3, v.iter().flatten().copied(), v.len() * 3);
    }
    for (name, v) in &grid.point_scalars {
        float_array(s, Some(name), 1, v.iter().copied(), v.len());
    }
    for (name, ncomp, v) in &grid.point_arrays {
        float_array(s, Some(name), *ncomp, v.iter().copied(), v.len());
    }
    s.push_str("      </PointData>\n");

    // CellData
    s.push_str("      <CellData");
    if let Some((n, _)) = grid.cell_scalars.first() {
        let _ = write!(s, " Scalars=\"{}\"", xml_attr(n));
    }
    s.push_str(">\n");
    for (name, v) in &grid.cell_scalars {
        float_array(s, Some(name), 1, v.iter().copied(), v.len());
    }
    for (name, ncomp, v) in &grid.cell_arrays {
        float_array(s, Some(name), *ncomp, v.iter().copied(), v.len());
    }
    s.push_str("      </CellData>\n");

    // Points
    s.push_str("      <Points>\n");
    float_array(s, None, 3, grid.points.iter().flatten().copied(), np * 3);
    s.push_str("      </Points>\n");

    // Cells
    s.push_str("      <Cells>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for q in &grid.quads {
        let _ = writeln!(s, "          {} {} {} {}", q[0], q[1], q[2], q[3]);
    }
    s.push_str("        </DataArray>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    int_lines(s, (1..=nc).map(|c| 4 * c));
    s.push_str("        </DataArray>\n");
    s.push_str("        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    int_lines(s, std::iter::repeat_n(usize::from(VTK_QUAD), nc));
    s.push_str("        </DataArray>\n");
    s.push_str("      </Cells>\n");

    s.push_str("    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
}

/// Writes a ParaView collection (`.pvd`) listing `(time, file)` pairs, e.g.
/// the `.vtu` files of a time series. File names are written as given
/// (normally relative to the `.pvd` file's directory).
pub fn write_pvd(path: &Path, steps: &[(f64, &str)]) -> io::Result<()> {
    if let Some((t, f)) = steps.iter().find(|(t, _)| !t.is_finite()) {
        return Err(invalid(format!("pvd: time {t} of \"{f}\" is not finite")));
    }
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    s.push_str("  <Collection>\n");
    for (t, f) in steps {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{}\"/>",
            xml_attr(f)
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    write_creating_dirs(path, s.as_bytes())
}

fn write_creating_dirs(path: &Path, bytes: &[u8]) -> io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let mut f = io::BufWriter::new(std::fs::File::create(path)?);
    f.write_all(bytes)?;
    f.flush()
}

/// Appends a `Float64` `DataArray`: ASCII when all values are finite, inline
/// base64 binary (UInt64 byte-count header) otherwise.
fn float_array<S: Sink, I>(s: &mut S, name: Option<&str>, ncomp: usize, values: I, len: usize)
where
    I: Iterator<Item = f64> + Clone,
{
    s.push_str("        <DataArray type=\"Float64\"");
    if let Some(n) = name {
        let _ = write!(s, " Name=\"{}\"", xml_attr(n));
    }
    if ncomp != 1 {
        let _ = write!(s, " NumberOfComponents=\"{ncomp}\"");
    }
    if values.clone().all(f64::is_finite) {
        s.push_str(" format=\"ascii\">\n");
        let mut count = 0;
        for v in values {
            if count % ncomp == 0 {
                s.push_str("          ");
            } else {
                s.push(' ');
            }
            let _ = write!(s, "{v:e}");
            count += 1;
            if count % ncomp == 0 {
                s.push('\n');
            }
        }
        if count % ncomp != 0 {
            s.push('\n');
        }
    } else {
        s.push_str(" format=\"binary\">\n          ");
        let mut bytes = Vec::with_capacity(8 + 8 * len);
        bytes.extend_from_slice(&((8 * len) as u64).to_le_bytes());
        for v in values {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        base64_into(s, &bytes);
        s.push('\n');
    }
    s.push_str("        </DataArray>\n");
}

fn int_lines<S: Sink>(s: &mut S, values: impl Iterator<Item = usize>) {
    for (k, v) in values.enumerate() {
        if k % 16 == 0 {
            if k > 0 {
                s.push('\n');
            }
            s.push_str("          ");
        } else {
            s.push(' ');
        }
        let _ = write!(s, "{v}");
    }
    if !s.last_is_newline() {
        s.push('\n');
    }
}

/// Standard base64 (RFC 4648) with padding.
fn base64_into<S: Sink>(s: &mut S, bytes: &[u8]) {
    const TABLE: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        let sextet = |k: u32| char::from(TABLE[((n >> (18 - 6 * k)) & 63) as usize]);
        s.push(sextet(0));
        s.push(sextet(1));
        s.push(if chunk.len() > 1 { sextet(2) } else { '=' });
        s.push(if chunk.len() > 2 { sextet(3) } else { '=' });
    }
}

/// Escapes a string for use inside a double-quoted XML attribute.
fn xml_attr(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points of a flat patch on [0,1]², deformed w = x·y.
    fn patch(m: usize) -> (Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<f64>) {
        let mut pts = Vec::new();
        let mut disp = Vec::new();
        let mut w = Vec::new();
        for j in 0..=m {
            for i in 0..=m {
                let (x, y) = (i as f64 / m as f64, j as f64 / m as f64);
                pts.push([x, y, 0.0]);
                disp.push([0.0, 0.0, x * y]);
                w.push(x * y);
            }
        }
        (pts, disp, w)
    }

    /// Text content of the `DataArray` whose opening tag contains `key`.
    fn array_text<'a>(xml: &'a str, key: &str) -> &'a str {
        let at = xml.find(key).expect(key);
        // `key` is either inside the DataArray tag or an enclosing element.
        let tag = if key.starts_with('<') {
            at + xml[at..].find("<DataArray").unwrap()
        } else {
            xml[..at].rfind("<DataArray").unwrap()
        };
        let open_end = tag + xml[tag..].find('>').unwrap() + 1;
        let close = open_end + xml[open_end..].find("</DataArray>").unwrap();
        &xml[open_end..close]
    }

    fn numbers(text: &str) -> Vec<f64> {
        text.split_whitespace().map(|t| t.parse().unwrap()).collect()
    }

    #[test]
    fn two_by_two_patch_is_consistent_vtu() {
        let (pts, disp, w) = patch(2);
        let mut g = VtuGrid::with_fields(&["displacement"], &["w"], &["element"]);
        g.try_append_patch(2, &pts, &[&disp], &[&w], &[7.0]).unwrap();
        assert_eq!(g.num_points(), 9);
        assert_eq!(g.num_cells(), 4);
        assert_eq!(g.quads[0], [0, 1, 4, 3]);
        assert_eq!(g.quads[3], [4, 5, 8, 7]);

        let dir = std::env::temp_dir().join(format!("ancf-vtu-{}", std::process::id()));
        let path = dir.join("patch.vtu");
        write_vtu(&path, &g).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();

        // Well-formedness: tags are properly nested.
        let mut stack: Vec<String> = Vec::new();
        for tag in xml.split('<').skip(1) {
            let tag = &tag[..tag.find('>').unwrap()];
            if tag.starts_with('?') || tag.ends_with('/') {
                continue;
            }
            if let Some(close) = tag.strip_prefix('/') {
                assert_eq!(stack.pop().as_deref(), Some(close));
            } else {
                stack.push(tag.split_whitespace().next().unwrap().to_string());
            }
        }
        assert!(stack.is_empty());
        assert!(
            xml.contains("<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\"")
        );
        assert!(xml.contains("<Piece NumberOfPoints=\"9\" NumberOfCells=\"4\">"));

        let conn = numbers(array_text(&xml, "Name=\"connectivity\""));
        assert_eq!(conn.len(), 4 * g.num_cells());
        let offsets = numbers(array_text(&xml, "Name=\"offsets\""));
        assert_eq!(offsets.len(), g.num_cells());
        assert_eq!(*offsets.last().unwrap(), (4 * g.num_cells()) as f64);
        let types = numbers(array_text(&xml, "Name=\"types\""));
        assert!(types.iter().all(|&t| t == 9.0) && types.len() == 4);

        let coords = numbers(array_text(&xml, "<Points>"));
        let flat: Vec<f64> = pts.iter().flatten().copied().collect();
        assert_eq!(coords, flat, "points round-trip exactly");
        let wv = numbers(array_text(&xml, "Name=\"w\""));
        assert_eq!(wv, w);
        let ev = numbers(array_text(&xml, "Name=\"element\""));
        assert_eq!(ev, vec![7.0; 4]);
        assert_eq!(numbers(array_text(&xml, "Name=\"displacement\"")).len(), 27);
    }

    #[test]
    fn full_precision() {
        let mut g = VtuGrid::new();
        let x = 0.1 + 0.2;
        g.points = vec![[x, -1.0 / 3.0, 1e-300]];
        g.point_scalars = vec![("s".into(), vec![std::f64::consts::PI])];
        let xml = vtu_string(&g).unwrap();
        let c = numbers(array_text(&xml, "<Points>"));
        assert_eq!(c, vec![x, -1.0 / 3.0, 1e-300]);
        assert_eq!(
            numbers(array_text(&xml, "Name=\"s\"")),
            vec![std::f64::consts::PI]
        );
    }

    #[test]
    fn length_mismatches_are_errors() {
        let (pts, disp, w) = patch(2);
        let mut g = VtuGrid::with_fields(&["displacement"], &["w"], &["element"]);
        g.try_append_patch(2, &pts, &[&disp], &[&w], &[1.0]).unwrap();

        let mut bad = g.clone();
        bad.point_scalars[0].1.pop();
        let e = write_vtu(Path::new("/nonexistent/never.vtu"), &bad).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains("\"w\""), "{e}");

        let mut bad = g.clone();
        bad.point_vectors[0].1.push([0.0; 3]);
        let e = vtu_string(&bad).unwrap_err();
        assert!(e.to_string().contains("\"displacement\""), "{e}");

        let mut bad = g.clone();
        bad.cell_scalars[0].1.clear();
        let e = vtu_string(&bad).unwrap_err();
        assert!(e.to_string().contains("\"element\""), "{e}");

        let mut bad = g.clone();
        bad.quads.push([0, 1, 2, 99]);
        bad.cell_scalars[0].1.push(0.0);
        let e = vtu_string(&bad).unwrap_err();
        assert!(e.to_string().contains("quads"), "{e}");

        let mut bad = g.clone();
        bad.point_scalars.push(("displacement".into(), vec![0.0; 9]));
        let e = vtu_string(&bad).unwrap_err();
        assert!(e.to_string().contains("duplicate"), "{e}");

        // append_patch input errors leave the grid unchanged.
        let before = g.clone();
        let e = g
            .try_append_patch(2, &pts[..8], &[&disp], &[&w], &[1.0])
            .unwrap_err();
        assert!(e.to_string().contains("points"), "{e}");
        let e = g
            .try_append_patch(2, &pts, &[&disp[..3]], &[&w], &[1.0])
            .unwrap_err();
        assert!(e.to_string().contains("\"displacement\""), "{e}");
        let e = g
            .try_append_patch(2, &pts, &[&disp], &[&w[..1]], &[1.0])
            .unwrap_err();
        assert!(e.to_string().contains("\"w\""), "{e}");
        let e = g
            .try_append_patch(2, &pts, &[&disp], &[&w], &[1.0, 2.0])
            .unwrap_err();
        assert!(e.to_string().contains("cell_values"), "{e}");
        assert!(g.try_append_patch(0, &pts[..1], &[], &[], &[1.0]).is_err());
        g.append_patch(3, &pts, &[&disp], &[&w], &[1.0]); // warns, no panic
        assert_eq!(g, before);
    }

    #[test]
    fn patches_accumulate_and_auto_name() {
        let (pts, disp, w) = patch(1);
        let mut g = VtuGrid::new();
        g.append_patch(1, &pts, &[], &[], &[]);
        g.append_patch(1, &pts, &[&disp], &[&w], &[2.0]);
        assert_eq!(g.num_points(), 8);
        assert_eq!(g.quads, vec![[0, 1, 3, 2], [4, 5, 7, 6]]);
        assert_eq!(g.point_vectors[0].0, "vector0");
        assert_eq!(g.point_scalars[0].1, vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!(g.cell_scalars, vec![("cell0".to_string(), vec![0.0, 2.0])]);
        g.validate().unwrap();

        // Per-cell values: m² per array.
        let (pts, _, _) = patch(2);
        let mut g = VtuGrid::with_fields(&[], &[], &["a", "b"]);
        g.try_append_patch(2, &pts, &[], &[], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0])
            .unwrap();
        assert_eq!(g.cell_scalars[0].1, vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(g.cell_scalars[1].1, vec![5.0, 6.0, 7.0, 8.0]);
    }

    #[test]
    fn non_finite_values_use_base64() {
        let mut g = VtuGrid::new();
        g.points = vec![[0.0; 3]; 2];
        g.point_scalars = vec![("bad <&>".into(), vec![f64::NAN, 1.5])];
        let xml = vtu_string(&g).unwrap();
        assert!(xml.contains("Name=\"bad &lt;&amp;&gt;\""));
        let text = array_text(&xml, "Name=\"bad").trim();
        // 8-byte header (16) + 2 doubles: 24 bytes → 32 base64 chars.
        assert_eq!(text.len(), 32);
        let mut expect = String::new();
        let mut bytes = 16u64.to_le_bytes().to_vec();
        bytes.extend_from_slice(&f64::NAN.to_le_bytes());
        bytes.extend_from_slice(&1.5f64.to_le_bytes());
        base64_into(&mut expect, &bytes);
        assert_eq!(text, expect);
        let mut b = String::new();
        base64_into(&mut b, b"Ma");
        assert_eq!(b, "TWE=");
    }

    #[test]
    fn empty_grid_and_pvd() {
        let xml = vtu_string(&VtuGrid::new()).unwrap();
        assert!(xml.contains("NumberOfPoints=\"0\" NumberOfCells=\"0\""));
        let dir = std::env::temp_dir().join(format!("ancf-pvd-{}", std::process::id()));
        write_pvd(&dir.join("s.pvd"), &[(0.0, "s_0.vtu"), (0.5, "s_1.vtu")]).unwrap();
        let pvd = std::fs::read_to_string(dir.join("s.pvd")).unwrap();
        assert!(pvd.contains("timestep=\"5e-1\"") && pvd.contains("file=\"s_1.vtu\""));
        assert!(write_pvd(&dir.join("t.pvd"), &[(f64::NAN, "x")]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
