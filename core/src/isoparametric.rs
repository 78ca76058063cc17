//! Element maps of an imported (unstructured) shell mesh: the isoparametric interpolation
//! of the element's nodes with nodal directors.
//!
//! A 4-, 8- or 9-node quadrilateral of a mesh (Gmsh node order: corners counter-clockwise
//! from `(ξ, η) = (−1, −1)`, then the midsides south, east, north, west, then the centre)
//! maps the reference cell by the degenerated-shell map
//! `X(ξ, η, ζ) = Σ_I N_I(ξ, η) (x_I + ζ h/2 d_I)` with the Lagrange (4, 9 nodes) or
//! serendipity (8 nodes) shape functions `N_I` and unit nodal directors `d_I`, so that an
//! element built on it takes `r = x_I` and `r_z = h/2 d_I` at its nodes, shared exactly by
//! neighbours. The directors are the unit normals of the interpolated midsurface at each
//! node, averaged over the elements that share the node and normalized again
//! ([`averaged_directors`]).

use crate::geometry::Geometry;
use crate::scalar::Scalar;
use nalgebra::Vector3;

/// The reference coordinates `(ξ, η)` of the nodes of a quadrilateral with `n` = 4, 8 or 9
/// nodes, in Gmsh's order.
pub fn node_parameters(n: usize) -> Option<&'static [[f64; 2]]> {
    const P: [[f64; 2]; 9] = [
        [-1.0, -1.0],
        [1.0, -1.0],
        [1.0, 1.0],
        [-1.0, 1.0],
        [0.0, -1.0],
        [1.0, 0.0],
        [0.0, 1.0],
        [-1.0, 0.0],
        [0.0, 0.0],
    ];
    match n {
        4 => Some(&P[..4]),
        8 => Some(&P[..8]),
        9 => Some(&P[..9]),
        _ => None,
    }
}

/// The shape functions of the 4-node (bilinear), 8-node (serendipity) or 9-node
/// (biquadratic) quadrilateral at `(ξ, η)`, in [`node_parameters`] order; `out` has one
/// entry per node.
fn shape_functions<D: Scalar>(n: usize, xi: D, eta: D, out: &mut [D]) {
    let one = D::one();
    // 1D Lagrange functions at −1, 0, 1.
    let l = |t: D| [t * (t - one) * 0.5, one - t * t, t * (t + one) * 0.5];
    match n {
        4 => {
            for (k, p) in [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
                .iter()
                .enumerate()
            {
                out[k] = (one + xi * p[0]) * (one + eta * p[1]) * 0.25;
            }
        }
        8 => {
            let c = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
            for (k, p) in c.iter().enumerate() {
                out[k] = (one + xi * p[0]) * (one + eta * p[1]) * (xi * p[0] + eta * p[1] - one) * 0.25;
            }
            out[4] = (one - xi * xi) * (one - eta) * 0.5;
            out[5] = (one + xi) * (one - eta * eta) * 0.5;
            out[6] = (one - xi * xi) * (one + eta) * 0.5;
            out[7] = (one - xi) * (one - eta * eta) * 0.5;
        }
        _ => {
            let (a, b) = (l(xi), l(eta));
            // Index of −1, 0, 1 per node.
            const IJ: [[usize; 2]; 9] = [
                [0, 0],
                [2, 0],
                [2, 2],
                [0, 2],
                [1, 0],
                [2, 1],
                [1, 2],
                [0, 1],
                [1, 1],
            ];
            for (k, [i, j]) in IJ.iter().enumerate() {
                out[k] = a[*i] * b[*j];
            }
        }
    }
}

/// One element of an imported shell mesh (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct IsoparametricShell {
    /// Node positions, in [`node_parameters`] order (4, 8 or 9 of them).
    pub nodes: Vec<Vector3<f64>>,
    /// Unit directors at the nodes.
    pub directors: Vec<Vector3<f64>>,
    /// Half thickness `h/2`.
    pub half_thickness: f64,
}

impl Geometry for IsoparametricShell {
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let n = self.nodes.len();
        let mut w = [D::zero(); 9];
        shape_functions(n, xi[0], xi[1], &mut w[..n]);
        let mut x = Vector3::new(D::zero(), D::zero(), D::zero());
        for ((p, d), wk) in self.nodes.iter().zip(&self.directors).zip(&w[..n]) {
            x += (p.map(D::from) + d.map(D::from) * (xi[2] * self.half_thickness)) * *wk;
        }
        x
    }
    fn thickness(&self) -> Option<f64> {
        Some(2.0 * self.half_thickness)
    }
}

/// The unnormalized normal `∂x/∂ξ × ∂x/∂η` of the interpolated midsurface of an element
/// (`nodes` in [`node_parameters`] order) at `(ξ, η)`.
pub fn midsurface_normal(nodes: &[Vector3<f64>], xi: f64, eta: f64) -> Vector3<f64> {
    use num_dual::Dual64;
    let n = nodes.len();
    let mut dxi = [Dual64::from(0.0); 9];
    let mut deta = [Dual64::from(0.0); 9];
    shape_functions(n, Dual64::new(xi, 1.0), Dual64::from(eta), &mut dxi[..n]);
    shape_functions(n, Dual64::from(xi), Dual64::new(eta, 1.0), &mut deta[..n]);
    let (mut a, mut b) = (Vector3::zeros(), Vector3::zeros());
    for k in 0..n {
        a += nodes[k] * dxi[k].eps;
        b += nodes[k] * deta[k].eps;
    }
    a.cross(&b)
}

/// The directors of a mesh: at every node the unit normal of each element's interpolated
/// midsurface there, summed over the elements sharing the node and normalized
/// (`elements[e]`: global node indices in [`node_parameters`] order). Errors name an element
/// whose midsurface is degenerate at a node (normal shorter than `1e-12` of its squared
/// size) and a node where neighbours are oriented oppositely (their normals at the node
/// make more than 90°: reorient the mesh); `name(e)` names element `e` in them.
pub fn averaged_directors(
    positions: &[Vector3<f64>],
    elements: &[Vec<usize>],
    name: &dyn Fn(usize) -> String,
) -> Result<Vec<Vector3<f64>>, String> {
    let mut sum = vec![Vector3::zeros(); positions.len()];
    let mut first: Vec<Option<(usize, Vector3<f64>)>> = vec![None; positions.len()];
    for (e, nodes) in elements.iter().enumerate() {
        let params =
            node_parameters(nodes.len()).ok_or_else(|| format!("{} has {} nodes", name(e), nodes.len()))?;
        let x: Vec<Vector3<f64>> = nodes.iter().map(|&n| positions[n]).collect();
        let size = (x[2] - x[0]).norm().max((x[3] - x[1]).norm());
        for (k, p) in params.iter().enumerate() {
            let m = midsurface_normal(&x, p[0], p[1]);
            let len = m.norm();
            if len.is_nan() || len <= 1e-12 * size * size {
                return Err(format!(
                    "{} is degenerate at its node {k} (normal {len:e} against a size {size:e}): its nodes \
                     coincide, lie on a line or fold the element over",
                    name(e)
                ));
            }
            let unit = m / len;
            let node = nodes[k];
            match first[node] {
                None => first[node] = Some((e, unit)),
                Some((other, u)) if u.dot(&unit) < 0.0 => {
                    return Err(format!(
                        "{} and {} are oriented oppositely at node {node} (their normals make {:.0}°): \
                         orient the mesh consistently (e.g. Gmsh's ReorientMesh)",
                        name(other),
                        name(e),
                        u.dot(&unit).clamp(-1.0, 1.0).acos().to_degrees()
                    ))
                }
                _ => {}
            }
            sum[node] += unit;
        }
    }
    Ok(sum
        .into_iter()
        .map(|s| {
            let len = s.norm();
            if len > 0.0 {
                s / len
            } else {
                s
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_interpolate_the_nodes_and_sum_to_one() {
        for n in [4, 8, 9] {
            let p = node_parameters(n).unwrap();
            for (j, q) in p.iter().enumerate() {
                let mut w = [0.0; 9];
                shape_functions(n, q[0], q[1], &mut w[..n]);
                for (k, wk) in w[..n].iter().enumerate() {
                    assert!((wk - if j == k { 1.0 } else { 0.0 }).abs() < 1e-15, "n = {n}");
                }
            }
            let mut w = [0.0; 9];
            shape_functions(n, 0.3, -0.7, &mut w[..n]);
            assert!((w[..n].iter().sum::<f64>() - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn directors_of_a_saddle_are_its_normals_and_a_folded_element_is_refused() {
        // z = x y is bilinear: every element reproduces it, so the nodal normals are exact.
        let surface = |x: f64, y: f64| Vector3::new(x, y, 0.5 * x * y);
        let normal = |x: f64, y: f64| Vector3::new(-0.5 * y, -0.5 * x, 1.0).normalize();
        let mut positions = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                positions.push(surface(i as f64 * 0.5, j as f64 * 0.5));
            }
        }
        let elements = vec![
            vec![0, 1, 4, 3],
            vec![1, 2, 5, 4],
            vec![3, 4, 7, 6],
            vec![4, 5, 8, 7],
        ];
        let d = averaged_directors(&positions, &elements, &|e| format!("element {e}")).unwrap();
        for (k, p) in positions.iter().enumerate() {
            assert!((d[k] - normal(p.x, p.y)).norm() < 1e-14, "node {k}");
        }
        let flipped = vec![vec![0, 1, 4, 3], vec![1, 4, 5, 2]];
        assert!(
            averaged_directors(&positions, &flipped, &|e| format!("element {e}"))
                .unwrap_err()
                .contains("oriented oppositely")
        );
        let degenerate = vec![vec![0, 1, 2, 1]];
        assert!(
            averaged_directors(&positions, &degenerate, &|e| format!("element {e}"))
                .unwrap_err()
                .contains("degenerate")
        );
    }
}
