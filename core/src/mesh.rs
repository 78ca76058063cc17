//! Structured quadrilateral meshes of flat plates, with named node sets and points.
//!
//! Node sets are named by the side of the plate they lie on (`west` is `x = 0`, `east`
//! `x = Lx`, `south` `y = 0`, `north` `y = Ly`); points are `center` and the corners
//! `sw`, `se`, `ne`, `nw` (quadratic meshes also `east-mid`, the east edge node nearest
//! `(Lx, Ly/2)`). Elements are listed with their four corner nodes counter-clockwise
//! from the south-west corner, matching the node order of the thin interpolations.

use std::collections::BTreeMap;

/// The index of the node nearest `p` (0 for an empty list).
fn nearest_node(nodes: &[[f64; 2]], p: [f64; 2]) -> usize {
    let dist = |n: &[f64; 2]| (n[0] - p[0]).powi(2) + (n[1] - p[1]).powi(2);
    (0..nodes.len())
        .min_by(|&a, &b| dist(&nodes[a]).total_cmp(&dist(&nodes[b])))
        .unwrap_or(0)
}

/// A flat quadrilateral mesh in the `z = 0` plane.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct QuadMesh {
    /// Node coordinates `(x, y)`.
    pub nodes: Vec<[f64; 2]>,
    /// Corner nodes of each element, counter-clockwise from `(ξ, η) = (−1, −1)`.
    pub quads: Vec<[usize; 4]>,
    /// Named node sets (edges).
    pub node_sets: BTreeMap<String, Vec<usize>>,
    /// Named points (single nodes).
    pub points: BTreeMap<String, usize>,
    /// All nodes of each element when they are more than the corners (8- and 9-node
    /// quadratic elements: corners, then midsides south, east, north, west, then the
    /// centre, as in thesis eq. 16.48); empty for corner-node meshes.
    pub element_nodes: Vec<Vec<usize>>,
}

impl QuadMesh {
    /// Nominal element length and width: the mean lengths of the edges along `ξ` and `η`.
    pub fn element_size(&self, e: usize) -> (f64, f64) {
        let c = self.quads[e].map(|n| self.nodes[n]);
        let d = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        (
            0.5 * (d(c[0], c[1]) + d(c[3], c[2])),
            0.5 * (d(c[0], c[3]) + d(c[1], c[2])),
        )
    }

    /// The signed area of an element (positive for counter-clockwise corners).
    pub fn element_area(&self, e: usize) -> f64 {
        let c = self.quads[e].map(|n| self.nodes[n]);
        let mut a = 0.0;
        for k in 0..4 {
            let (p, q) = (c[k], c[(k + 1) % 4]);
            a += p[0] * q[1] - q[0] * p[1];
        }
        0.5 * a
    }

    /// Whether every element is an axis-aligned rectangle (slopes then agree between
    /// neighbours without transformation).
    pub fn is_rectilinear(&self, tol: f64) -> bool {
        self.quads.iter().all(|q| {
            let c = q.map(|n| self.nodes[n]);
            (c[0][1] - c[1][1]).abs() < tol
                && (c[3][1] - c[2][1]).abs() < tol
                && (c[0][0] - c[3][0]).abs() < tol
                && (c[1][0] - c[2][0]).abs() < tol
        })
    }

    /// A tensor-product mesh on the grid lines `xs × ys`.
    pub fn tensor(xs: &[f64], ys: &[f64]) -> Self {
        let nx = xs.len() - 1;
        let ny = ys.len() - 1;
        let id = |i: usize, j: usize| j * (nx + 1) + i;
        let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1));
        for &y in ys {
            for &x in xs {
                nodes.push([x, y]);
            }
        }
        let mut quads = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                quads.push([id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let mut node_sets = BTreeMap::new();
        node_sets.insert("south".to_string(), (0..=nx).map(|i| id(i, 0)).collect());
        node_sets.insert("north".to_string(), (0..=nx).map(|i| id(i, ny)).collect());
        node_sets.insert("west".to_string(), (0..=ny).map(|j| id(0, j)).collect());
        node_sets.insert("east".to_string(), (0..=ny).map(|j| id(nx, j)).collect());
        node_sets.insert("all".to_string(), (0..nodes.len()).collect());
        let mut points = BTreeMap::new();
        points.insert("sw".to_string(), id(0, 0));
        points.insert("se".to_string(), id(nx, 0));
        points.insert("ne".to_string(), id(nx, ny));
        points.insert("nw".to_string(), id(0, ny));
        // The node nearest the geometric centre.
        let center = nearest_node(&nodes, [0.5 * (xs[0] + xs[nx]), 0.5 * (ys[0] + ys[ny])]);
        points.insert("center".to_string(), center);
        Self {
            nodes,
            quads,
            node_sets,
            points,
            element_nodes: Vec::new(),
        }
    }

    /// The nodes of element `e`: [`QuadMesh::element_nodes`] if present, else its corners.
    pub fn nodes_of(&self, e: usize) -> Vec<usize> {
        match self.element_nodes.get(e) {
            Some(n) => n.clone(),
            None => self.quads[e].to_vec(),
        }
    }

    /// A uniform `nx × ny` mesh of the rectangle `[0, lx] × [0, ly]` with quadratic
    /// elements: corner and midside nodes (8-node serendipity), and with `with_centre` the
    /// centre nodes too (9-node Lagrange). [`QuadMesh::quads`] lists the corners,
    /// [`QuadMesh::element_nodes`] all nodes in the order corners, midsides south, east,
    /// north, west, centre (thesis eq. 16.48).
    pub fn rectangle_quadratic(lx: f64, ly: f64, nx: usize, ny: usize, with_centre: bool) -> Self {
        let (gx, gy) = (2 * nx, 2 * ny);
        let used = |i: usize, j: usize| with_centre || i.is_multiple_of(2) || j.is_multiple_of(2);
        let mut index = vec![usize::MAX; (gx + 1) * (gy + 1)];
        let mut nodes = Vec::new();
        for j in 0..=gy {
            for i in 0..=gx {
                if used(i, j) {
                    index[j * (gx + 1) + i] = nodes.len();
                    nodes.push([lx * i as f64 / gx as f64, ly * j as f64 / gy as f64]);
                }
            }
        }
        let id = |i: usize, j: usize| index[j * (gx + 1) + i];
        let mut quads = Vec::with_capacity(nx * ny);
        let mut element_nodes = Vec::with_capacity(nx * ny);
        for ej in 0..ny {
            for ei in 0..nx {
                let (i, j) = (2 * ei, 2 * ej);
                let corners = [id(i, j), id(i + 2, j), id(i + 2, j + 2), id(i, j + 2)];
                let mut all = corners.to_vec();
                all.extend([id(i + 1, j), id(i + 2, j + 1), id(i + 1, j + 2), id(i, j + 1)]);
                if with_centre {
                    all.push(id(i + 1, j + 1));
                }
                quads.push(corners);
                element_nodes.push(all);
            }
        }
        let line = |f: &dyn Fn(usize, usize) -> bool| -> Vec<usize> {
            let mut v = Vec::new();
            for j in 0..=gy {
                for i in 0..=gx {
                    if used(i, j) && f(i, j) {
                        v.push(id(i, j));
                    }
                }
            }
            v
        };
        let mut node_sets = BTreeMap::new();
        node_sets.insert("south".to_string(), line(&|_, j| j == 0));
        node_sets.insert("north".to_string(), line(&|_, j| j == gy));
        node_sets.insert("west".to_string(), line(&|i, _| i == 0));
        node_sets.insert("east".to_string(), line(&|i, _| i == gx));
        node_sets.insert("all".to_string(), (0..nodes.len()).collect());
        let mut points = BTreeMap::new();
        points.insert("sw".to_string(), id(0, 0));
        points.insert("se".to_string(), id(gx, 0));
        points.insert("ne".to_string(), id(gx, gy));
        points.insert("nw".to_string(), id(0, gy));
        let center = nearest_node(&nodes, [0.5 * lx, 0.5 * ly]);
        points.insert("center".to_string(), center);
        // The east edge node nearest its midpoint `(lx, ly/2)`: the tip midpoint of a strip
        // with one row of quadratic elements (its midside node).
        let east_mid = (0..=gy)
            .filter(|&j| used(gx, j))
            .min_by(|&a, &b| {
                (a as f64 - 0.5 * gy as f64)
                    .abs()
                    .total_cmp(&(b as f64 - 0.5 * gy as f64).abs())
            })
            .map(|j| id(gx, j))
            .unwrap_or(0);
        points.insert("east-mid".to_string(), east_mid);
        Self {
            nodes,
            quads,
            node_sets,
            points,
            element_nodes,
        }
    }

    /// The mesh with the node layout of an interpolation: every element of this corner
    /// mesh gets the nodes of `layout` (reference coordinates `(ξ, η, ·)` in `[-1, 1]²`, in
    /// the declared order of an interpolation's `NODES`), so any declared layout (4, 8, 9,
    /// 12, 16 nodes, …) is meshed without a hard-coded node order.
    ///
    /// Nodes are shared by topology: a corner of the layout is the element's corner vertex,
    /// a node on an element edge is keyed by the edge's two vertices and its parameter along
    /// the edge (so the two elements of an interior edge share it), and an interior node
    /// belongs to its element alone. Corner vertices keep their numbers, then come the new
    /// nodes in element order. Edge nodes are placed on the straight edge, interior nodes by
    /// the bilinear map of the corners. [`QuadMesh::element_nodes`] lists each element's
    /// nodes in the order of `layout` (the contract [`QuadMesh::check_layout`] verifies);
    /// node sets take the new nodes on their edges, and `<side>-mid` points are the side's
    /// nodes nearest its midpoint.
    pub fn with_layout(&self, layout: &[[f64; 3]]) -> Result<Self, String> {
        if !self.element_nodes.is_empty() {
            return Err("with_layout needs a corner mesh (four nodes per element)".into());
        }
        const CORNERS: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
        for c in CORNERS {
            if !layout.iter().any(|p| p[0] == c[0] && p[1] == c[1]) {
                return Err(format!(
                    "the node layout has no corner node at (ξ, η) = ({}, {})",
                    c[0], c[1]
                ));
            }
        }
        if let Some(p) = layout.iter().find(|p| !(p[0].abs() <= 1.0 && p[1].abs() <= 1.0)) {
            return Err(format!(
                "layout node ({}, {}) lies outside the reference square",
                p[0], p[1]
            ));
        }
        let mut mesh = self.clone();
        let mut keys: BTreeMap<(usize, usize, u64, u64), usize> = BTreeMap::new();
        // New nodes on each corner-mesh edge (vertex pair, lower first), for the node sets.
        let mut on_edge: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
        mesh.element_nodes = Vec::with_capacity(self.quads.len());
        for (e, quad) in self.quads.iter().enumerate() {
            let c = quad.map(|n| self.nodes[n]);
            let mut element = Vec::with_capacity(layout.len());
            for p in layout {
                let (xi, eta) = (p[0], p[1]);
                if let Some(k) = CORNERS.iter().position(|c| c[0] == xi && c[1] == eta) {
                    element.push(quad[k]);
                    continue;
                }
                // Edge k runs from corner k to corner k + 1 with parameter t ∈ (−1, 1).
                let edge = match (xi, eta) {
                    (_, -1.0) => Some((0, xi)),
                    (1.0, _) => Some((1, eta)),
                    (_, 1.0) => Some((2, -xi)),
                    (-1.0, _) => Some((3, -eta)),
                    _ => None,
                };
                let (key, position) = match edge {
                    Some((k, t)) => {
                        let (a, b) = (quad[k], quad[(k + 1) % 4]);
                        let (lo, hi, t) = if a < b { (a, b, t + 0.0) } else { (b, a, -t + 0.0) };
                        let s = 0.5 * (1.0 + t);
                        let (pa, pb) = (self.nodes[lo], self.nodes[hi]);
                        let x = [pa[0] + (pb[0] - pa[0]) * s, pa[1] + (pb[1] - pa[1]) * s];
                        ((lo, hi, t.to_bits(), u64::MAX), x)
                    }
                    None => {
                        let n = [
                            0.25 * (1.0 - xi) * (1.0 - eta),
                            0.25 * (1.0 + xi) * (1.0 - eta),
                            0.25 * (1.0 + xi) * (1.0 + eta),
                            0.25 * (1.0 - xi) * (1.0 + eta),
                        ];
                        let x = [0, 1].map(|d| (0..4).map(|k| n[k] * c[k][d]).sum());
                        ((usize::MAX, e, xi.to_bits(), eta.to_bits()), x)
                    }
                };
                let id = *keys.entry(key).or_insert_with(|| {
                    mesh.nodes.push(position);
                    let id = mesh.nodes.len() - 1;
                    if key.0 != usize::MAX {
                        on_edge.entry((key.0, key.1)).or_default().push(id);
                    }
                    id
                });
                element.push(id);
            }
            mesh.element_nodes.push(element);
        }
        // Node sets: a new edge node joins every set that holds both vertices of its edge.
        for set in mesh.node_sets.values_mut() {
            let members: std::collections::BTreeSet<usize> = set.iter().copied().collect();
            for ((a, b), ids) in &on_edge {
                if members.contains(a) && members.contains(b) {
                    set.extend(ids);
                }
            }
        }
        mesh.node_sets
            .insert("all".to_string(), (0..mesh.nodes.len()).collect());
        mesh.add_mid_points();
        Ok(mesh)
    }

    /// The `center` point (the node nearest the bounding box centre) and the `<side>-mid`
    /// points (the node of each side set nearest the side's midpoint).
    fn add_mid_points(&mut self) {
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for p in &self.nodes {
            for d in 0..2 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        let mid = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        self.points
            .insert("center".to_string(), nearest_node(&self.nodes, mid));
        for (side, target) in [
            ("south", [mid[0], lo[1]]),
            ("east", [hi[0], mid[1]]),
            ("north", [mid[0], hi[1]]),
            ("west", [lo[0], mid[1]]),
        ] {
            if let Some(set) = self.node_sets.get(side) {
                let nodes: Vec<[f64; 2]> = set.iter().map(|&n| self.nodes[n]).collect();
                if !nodes.is_empty() {
                    let k = nearest_node(&nodes, target);
                    self.points.insert(format!("{side}-mid"), set[k]);
                }
            }
        }
    }

    /// Check the node-order contract of element `e` against an interpolation's layout:
    /// its `k`-th node must sit where the element's bilinear corner map puts `layout[k]`
    /// (to `tol` times the element size). Builders call it before trusting a mesh.
    pub fn check_layout(&self, e: usize, layout: &[[f64; 3]], tol: f64) -> Result<(), String> {
        let nodes = self.nodes_of(e);
        if nodes.len() != layout.len() {
            return Err(format!(
                "element {e} has {} nodes, the interpolation {}",
                nodes.len(),
                layout.len()
            ));
        }
        let c = self.quads[e].map(|n| self.nodes[n]);
        let (l, w) = self.element_size(e);
        for (k, (&n, p)) in nodes.iter().zip(layout).enumerate() {
            let (xi, eta) = (p[0], p[1]);
            let wts = [
                0.25 * (1.0 - xi) * (1.0 - eta),
                0.25 * (1.0 + xi) * (1.0 - eta),
                0.25 * (1.0 + xi) * (1.0 + eta),
                0.25 * (1.0 - xi) * (1.0 + eta),
            ];
            let x: [f64; 2] = [0, 1].map(|d| (0..4).map(|j| wts[j] * c[j][d]).sum());
            let q = self.nodes[n];
            let dist = ((q[0] - x[0]).powi(2) + (q[1] - x[1]).powi(2)).sqrt();
            if dist.is_nan() || dist > tol * l.max(w) {
                return Err(format!(
                    "element {e}: its node {k} (mesh node {n} at ({:.6e}, {:.6e})) is not at the \
                     declared reference position ({xi}, {eta}), which maps to ({:.6e}, {:.6e})",
                    q[0], q[1], x[0], x[1]
                ));
            }
        }
        Ok(())
    }

    /// A uniform `nx × ny` mesh of the rectangle `[0, lx] × [0, ly]`.
    pub fn rectangle(lx: f64, ly: f64, nx: usize, ny: usize) -> Self {
        let xs: Vec<f64> = (0..=nx).map(|i| lx * i as f64 / nx as f64).collect();
        let ys: Vec<f64> = (0..=ny).map(|j| ly * j as f64 / ny as f64).collect();
        Self::tensor(&xs, &ys)
    }

    /// The four-area layout of thesis Section 10 (Fig. 12): the rectangle is split into four
    /// areas by the point `split = (px, py)`, and each area is meshed uniformly with
    /// `nx/2 × ny/2` elements (`nx`, `ny` even), so that each element has its area's aspect
    /// ratio.
    pub fn four_area(lx: f64, ly: f64, nx: usize, ny: usize, split: [f64; 2]) -> Result<Self, String> {
        if !nx.is_multiple_of(2) || !ny.is_multiple_of(2) || nx == 0 || ny == 0 {
            return Err(format!(
                "the four-area mesh needs even, positive element counts, got {nx} × {ny}"
            ));
        }
        if !(split[0] > 0.0 && split[0] < lx && split[1] > 0.0 && split[1] < ly) {
            return Err(format!(
                "the split point {split:?} must lie strictly inside the plate"
            ));
        }
        let (hx, hy) = (nx / 2, ny / 2);
        let mut xs: Vec<f64> = (0..=hx).map(|i| split[0] * i as f64 / hx as f64).collect();
        xs.extend((1..=hx).map(|i| split[0] + (lx - split[0]) * i as f64 / hx as f64));
        let mut ys: Vec<f64> = (0..=hy).map(|j| split[1] * j as f64 / hy as f64).collect();
        ys.extend((1..=hy).map(|j| split[1] + (ly - split[1]) * j as f64 / hy as f64));
        Ok(Self::tensor(&xs, &ys))
    }

    /// Move interior nodes by `amplitude` times the local mesh size in a deterministic
    /// pseudo-random direction (boundary nodes slide along their edge only).
    pub fn distort(&mut self, amplitude: f64, seed: u64) {
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in &self.nodes {
            xmin = xmin.min(p[0]);
            xmax = xmax.max(p[0]);
            ymin = ymin.min(p[1]);
            ymax = ymax.max(p[1]);
        }
        let n_el = self.quads.len().max(1) as f64;
        let h = ((xmax - xmin) * (ymax - ymin) / n_el).sqrt();
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407)
            | 1;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let tol = 1e-12 * h;
        for p in &mut self.nodes {
            let (dx, dy) = (rnd() * amplitude * h, rnd() * amplitude * h);
            let on_x = (p[0] - xmin).abs() < tol || (p[0] - xmax).abs() < tol;
            let on_y = (p[1] - ymin).abs() < tol || (p[1] - ymax).abs() < tol;
            if !on_x {
                p[0] += dx;
            }
            if !on_y {
                p[1] += dy;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A layout must contain each corner of the reference square itself (a node sharing
    /// one coordinate with a missing corner does not stand in for it), and no node outside
    /// the square.
    #[test]
    fn layout_without_a_corner_is_rejected() {
        let m = QuadMesh::rectangle(1.0, 1.0, 2, 2);
        let square = [
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
        ];
        assert!(m.with_layout(&square).is_ok());
        let missing = [
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
        ];
        let err = m.with_layout(&missing).unwrap_err();
        assert!(err.contains("(ξ, η) = (-1, 1)"), "{err}");
        // Outside the square in one coordinate only is outside.
        for outside in [[0.0, 1.5, 0.0], [-1.5, 0.0, 0.0]] {
            let mut layout = square.to_vec();
            layout.push(outside);
            let err = m.with_layout(&layout).unwrap_err();
            assert!(err.contains("outside the reference square"), "{err}");
        }
    }

    /// `distort` moves each coordinate of an interior node by at most `amplitude · h`, with
    /// `h = √(area / elements)` the mean element size, and (over hundreds of draws) by
    /// nearly that much; boundary nodes stay on their edge.
    #[test]
    fn distortion_is_scaled_by_the_mean_element_size() {
        let (nx, ny, amplitude) = (16, 16, 0.2);
        let reference = QuadMesh::rectangle(1.0, 1.0, nx, ny);
        let mut m = reference.clone();
        m.distort(amplitude, 7);
        let h = (1.0 / (nx * ny) as f64).sqrt();
        let mut largest = 0.0_f64;
        for (p, q) in m.nodes.iter().zip(&reference.nodes) {
            for a in 0..2 {
                let d = (p[a] - q[a]).abs();
                assert!(
                    d <= amplitude * h * (1.0 + 1e-12),
                    "moved by {d} > {}",
                    amplitude * h
                );
                largest = largest.max(d);
                if q[a] == 0.0 || q[a] == 1.0 {
                    assert_eq!(p[a], q[a], "a boundary node left its edge");
                }
            }
        }
        assert!(
            largest >= 0.9 * amplitude * h,
            "largest move {largest} of {}",
            amplitude * h
        );
    }

    #[test]
    fn rectangle_sets() {
        let m = QuadMesh::rectangle(2.0, 1.0, 4, 2);
        assert_eq!(m.nodes.len(), 15);
        assert_eq!(m.quads.len(), 8);
        assert_eq!(m.node_sets["west"].len(), 3);
        assert_eq!(m.nodes[m.points["center"]], [1.0, 0.5]);
        assert!(m
            .quads
            .iter()
            .enumerate()
            .all(|(e, _)| (m.element_area(e) - 0.25).abs() < 1e-15));
        assert!(m.is_rectilinear(1e-12));
    }

    #[test]
    fn quadratic_rectangle_numbering() {
        let m = QuadMesh::rectangle_quadratic(2.0, 1.0, 2, 1, false);
        // 5 × 3 grid without the 2 element centres.
        assert_eq!(m.nodes.len(), 13);
        assert_eq!(m.element_nodes[0].len(), 8);
        let n = &m.element_nodes[1];
        let p = |k: usize| m.nodes[n[k]];
        assert_eq!(
            [p(0), p(1), p(2), p(3)],
            [[1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0]]
        );
        assert_eq!(
            [p(4), p(5), p(6), p(7)],
            [[1.5, 0.0], [2.0, 0.5], [1.5, 1.0], [1.0, 0.5]]
        );
        assert_eq!(m.node_sets["west"].len(), 3);
        assert_eq!(m.nodes[m.points["ne"]], [2.0, 1.0]);
        let m9 = QuadMesh::rectangle_quadratic(2.0, 1.0, 2, 1, true);
        assert_eq!(m9.nodes.len(), 15);
        assert_eq!(m9.nodes[m9.element_nodes[0][8]], [0.5, 0.5]);
        assert_eq!(m9.nodes_of(0), m9.element_nodes[0]);
        assert!((m9.element_area(1) - 1.0).abs() < 1e-15);
        // One row of elements: the east midside node is the tip midpoint.
        let strip = QuadMesh::rectangle_quadratic(2.0, 0.5, 4, 1, false);
        assert_eq!(strip.nodes[strip.points["east-mid"]], [2.0, 0.25]);
    }

    #[test]
    fn four_area_aspect_ratios() {
        // Thesis Section 10: 6 m × 2 m, the split point on the diagonal.
        let t = 0.75;
        let m = QuadMesh::four_area(6.0, 2.0, 2, 2, [3.0 * (1.0 + t), 1.0 + t]).unwrap();
        let (l, w) = m.element_size(2); // north-west area
        assert!((l / w - 21.0).abs() < 1e-12);
        assert!(QuadMesh::four_area(6.0, 2.0, 3, 2, [3.0, 1.0]).is_err());
    }
}
