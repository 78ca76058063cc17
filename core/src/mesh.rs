//! Structured quadrilateral meshes of flat plates, with named node sets and points.
//!
//! Node sets are named by the side of the plate they lie on (`west` is `x = 0`, `east`
//! `x = Lx`, `south` `y = 0`, `north` `y = Ly`); points are `center` and the corners
//! `sw`, `se`, `ne`, `nw`. Elements are listed with their four corner nodes counter-clockwise
//! from the south-west corner, matching the node order of the thin interpolations.

use std::collections::BTreeMap;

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
        let (cx, cy) = (0.5 * (xs[0] + xs[nx]), 0.5 * (ys[0] + ys[ny]));
        let center = (0..nodes.len())
            .min_by(|&a, &b| {
                let da = (nodes[a][0] - cx).powi(2) + (nodes[a][1] - cy).powi(2);
                let db = (nodes[b][0] - cx).powi(2) + (nodes[b][1] - cy).powi(2);
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        points.insert("center".to_string(), center);
        Self {
            nodes,
            quads,
            node_sets,
            points,
        }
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
    fn four_area_aspect_ratios() {
        // Thesis Section 10: 6 m × 2 m, the split point on the diagonal.
        let t = 0.75;
        let m = QuadMesh::four_area(6.0, 2.0, 2, 2, [3.0 * (1.0 + t), 1.0 + t]).unwrap();
        let (l, w) = m.element_size(2); // north-west area
        assert!((l / w - 21.0).abs() < 1e-12);
        assert!(QuadMesh::four_area(6.0, 2.0, 3, 2, [3.0, 1.0]).is_err());
    }
}
