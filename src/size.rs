//! The size of a scene's model, estimated before anything large is built: node and
//! coordinate counts from the element counts and the variant's node layout, the bytes one
//! element keeps (measured by building one, [`crate::alloc::measure_heap`]), the tangent's
//! nonzeros and the factor's fill (calibrated against the symbolic analysis), and the time to build and to
//! assemble from one element's timings.

use std::fmt;

/// The estimate (see the module documentation). Byte counts are approximate: the point is
/// to refuse a model that cannot fit long before it is built.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeEstimate {
    /// Elements `nx · ny`.
    pub elements: usize,
    /// Mesh nodes (corners, shared edge nodes, interior nodes of the layout).
    pub nodes: usize,
    /// Global coordinates (an upper bound of the unknowns).
    pub coordinates: usize,
    /// Heap bytes one built element keeps.
    pub element_bytes: usize,
    /// Whether `element_bytes` was measured (else the bound `16 n_e²` of an element with
    /// `n_e` coordinates).
    pub element_bytes_measured: bool,
    /// The number of distinct elements built when congruent elements share one
    /// ([`ancf_core::congruence`]: translates on a flat mesh of uniform thickness), `None`
    /// when every element is built on its own.
    pub shared_classes: Option<usize>,
    /// Elements (each built one, or its share of its class and its own `q₀`), their
    /// coordinate maps, the mesh, and the model's per-coordinate arrays.
    pub model_bytes: u64,
    /// The sparse tangent: the model's full pattern and values (16 bytes per nonzero) and the
    /// solver's upper triangle (16 bytes per stored entry), and the global vectors. (On the
    /// 288 × 288 plate the estimate's total is 8.1 GB against 10.0 GB measured peak resident
    /// memory of a solve.)
    pub matrix_bytes: u64,
    /// The LDLᵀ factor: `0.225 d² N (log₂ N)²` entries for `N` nodes with `d` coordinates
    /// each, 8 bytes each: the storage of faer's symbolic analysis after the AMD ordering,
    /// fitted on the B1 plate (thin48-c1, 16² to 128² elements: 0.204, 0.220, 0.227, 0.225
    /// times `d² N (log₂ N)²`; `tests/tests/scale_memory.rs` keeps it within a factor of two).
    /// An ordering with nested-dissection fill would grow as `d² N log₂ N` (George 1973).
    pub factor_bytes: u64,
    /// The sum of the three.
    pub total_bytes: u64,
    /// Seconds to build every element (one thread).
    pub build_seconds: f64,
    /// Seconds of element evaluation (forces and tangents) per Newton iteration, one thread.
    pub assembly_seconds: f64,
}

impl SizeEstimate {
    /// The estimate for `nx × ny` elements of a variant with `layout` nodes and
    /// `functionals` nodal vectors per node, given one element's measurements;
    /// `shared_classes` as in [`SizeEstimate::shared_classes`] (the build time then counts
    /// one build per class).
    pub fn new(
        (nx, ny): (usize, usize),
        layout: &[[f64; 3]],
        functionals: usize,
        element_coordinates: usize,
        element_bytes: Option<usize>,
        shared_classes: Option<usize>,
        (build_seconds, assembly_seconds): (f64, f64),
    ) -> Self {
        let elements = nx * ny;
        let nodes = node_count(nx, ny, layout);
        let per_node = 3 * functionals;
        let coordinates = nodes * per_node;
        let (element_bytes, element_bytes_measured) = match element_bytes {
            Some(b) => (b, true),
            None => (16 * element_coordinates * element_coordinates, false),
        };
        let e = elements as u64;
        let n_e = element_coordinates as u64;
        // Per element: its coordinate map (8 n_e), the mesh's quad and node lists and the
        // boxed element (≈ 96); its own element or, shared, its q₀ (8 n_e) and its
        // class's share. Per coordinate: the model's reference and fixed values, loads,
        // unknown maps and nodal vectors (≈ 56); per node its positions (40).
        let built = match shared_classes {
            Some(classes) => e * (16 * n_e + 96) + classes.min(elements) as u64 * element_bytes as u64,
            None => e * (element_bytes as u64 + 8 * n_e + 96),
        };
        let model_bytes = built + 56 * coordinates as u64 + 40 * nodes as u64;
        // A corner node couples to the coordinates of its 2 × 2 patch of elements.
        let row = (node_count(2.min(nx), 2.min(ny), layout) * per_node) as u64;
        let c = coordinates as u64;
        let matrix_bytes = 16 * c * row + 16 * c * row / 2 + 8 * 8 * c;
        let n = nodes as f64;
        let factor_entries = 0.225 * (per_node * per_node) as f64 * n * n.log2().max(1.0).powi(2);
        let factor_bytes = (8.0 * factor_entries) as u64;
        Self {
            elements,
            nodes,
            coordinates,
            element_bytes,
            element_bytes_measured,
            shared_classes,
            model_bytes,
            matrix_bytes,
            factor_bytes,
            total_bytes: model_bytes + matrix_bytes + factor_bytes,
            build_seconds: build_seconds * shared_classes.unwrap_or(elements).min(elements) as f64,
            assembly_seconds: assembly_seconds * elements as f64,
        }
    }
}

impl fmt::Display for SizeEstimate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} elements, {} nodes, ≤ {} unknowns; memory ≈ {} (elements {} {}{}, \
             tangent {}, factor {}); building ≈ {}, element evaluation ≈ {} per Newton iteration \
             (one thread)",
            self.elements,
            self.nodes,
            self.coordinates,
            format_bytes(self.total_bytes),
            format_bytes(self.model_bytes),
            match self.shared_classes {
                Some(1) => format!(
                    "with one element of {} built and shared by all",
                    format_bytes(self.element_bytes as u64)
                ),
                Some(c) => format!(
                    "with ≤ {c} elements of {} built and shared by their translates",
                    format_bytes(self.element_bytes as u64)
                ),
                None => format!("at {} each", format_bytes(self.element_bytes as u64)),
            },
            if self.element_bytes_measured {
                ""
            } else {
                ", bound"
            },
            format_bytes(self.matrix_bytes),
            format_bytes(self.factor_bytes),
            format_seconds(self.build_seconds),
            format_seconds(self.assembly_seconds),
        )
    }
}

/// Nodes of an `nx × ny` mesh of elements with the node layout `layout`: corners, the
/// nodes on the element edges (shared by two elements), interior nodes.
pub fn node_count(nx: usize, ny: usize, layout: &[[f64; 3]]) -> usize {
    let interior = |t: f64| t.abs() < 1.0;
    let on = |f: &dyn Fn(&[f64; 3]) -> bool| layout.iter().filter(|p| f(p)).count();
    let horizontal = on(&|p| p[1] == -1.0 && interior(p[0])).max(on(&|p| p[1] == 1.0 && interior(p[0])));
    let vertical = on(&|p| p[0] == -1.0 && interior(p[1])).max(on(&|p| p[0] == 1.0 && interior(p[1])));
    let inner = on(&|p| interior(p[0]) && interior(p[1]));
    (nx + 1) * (ny + 1) + horizontal * nx * (ny + 1) + vertical * ny * (nx + 1) + inner * nx * ny
}

/// The memory available to a new process (Linux `MemAvailable`), if known.
pub fn available_memory_bytes() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Parses a byte count: a number with an optional suffix `K`, `M`, `G`, `T` (powers of
/// 1024, an optional trailing `B` or `iB`), e.g. `64G`, `512MiB`, `1.5T`, `1000000`.
pub fn parse_bytes(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let t = t.strip_suffix("iB").or_else(|| t.strip_suffix('B')).unwrap_or(t);
    let (number, scale) = match t.chars().last().map(|c| c.to_ascii_uppercase()) {
        Some('K') => (&t[..t.len() - 1], 1u64 << 10),
        Some('M') => (&t[..t.len() - 1], 1 << 20),
        Some('G') => (&t[..t.len() - 1], 1 << 30),
        Some('T') => (&t[..t.len() - 1], 1 << 40),
        _ => (t, 1),
    };
    match number.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok((x * scale as f64).min(u64::MAX as f64) as u64),
        _ => Err(format!(
            "\"{text}\" is not a memory size (a positive number with an optional K, M, G or T, e.g. 64G)"
        )),
    }
}

/// Bytes in words: `5.9 GB` (powers of 1024).
pub fn format_bytes(b: u64) -> String {
    let units = ["B", "KB", "MB", "GB", "TB", "PB"];
    let mut x = b as f64;
    let mut k = 0;
    while x >= 1024.0 && k + 1 < units.len() {
        x /= 1024.0;
        k += 1;
    }
    if k == 0 {
        format!("{b} B")
    } else {
        format!("{x:.1} {}", units[k])
    }
}

fn format_seconds(s: f64) -> String {
    if s < 1.0 {
        format!("{:.0} ms", s * 1e3)
    } else if s < 3600.0 {
        format!("{s:.0} s")
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}
