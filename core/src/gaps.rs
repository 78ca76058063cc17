//! Gaps between adjacent element edges (thesis Section 11, Fig. 16, 18, 23).
//!
//! Two elements that share the corner nodes of an edge need not share the curve between
//! them: a thin element interpolates a curved edge from its end positions and slopes with
//! its own nominal length, so curved neighbours of different sizes bend their common edge
//! differently (thesis Fig. 14). [`edge_gaps`] measures, for every edge shared by two
//! elements, the distance between the two interpolated edges at equal edge parameter, and
//! on a reference surface the signed distance of each side from the true curve, across the
//! edge within the surface (thesis Fig. 16b).

use crate::mesh::QuadMesh;
use crate::model::Model;
use crate::surfaces::{tangents, unit_normal, Surface};
use nalgebra::Vector3;
use std::collections::BTreeMap;

/// The gap along one edge shared by two elements.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeGap {
    /// The two elements, in mesh order.
    pub elements: [usize; 2],
    /// The corner nodes of the edge, lower index first; the edge parameter `t ∈ [-1, 1]`
    /// runs from the first to the second.
    pub nodes: [usize; 2],
    /// The edge parameters of the samples (equally spaced, ends included).
    pub samples: Vec<f64>,
    /// `|r_a(t) − r_b(t)|` at every sample.
    pub gap: Vec<f64>,
    /// The largest of [`EdgeGap::gap`].
    pub max_gap: f64,
    /// The edge parameter where it occurs.
    pub max_gap_at: f64,
    /// The signed distance of each element's edge from the true curve of the surface at
    /// every sample, along the in-surface normal of the edge that points from the first
    /// element's side to the second's (empty without a surface).
    pub deviation: [Vec<f64>; 2],
}

/// One element's side of an edge: element, edge index (counter-clockwise from the south
/// edge) and whether the edge runs against the key's node order.
type EdgeSide = (usize, usize, bool);

/// The reference point `(ξ, η)` of edge `k` (counter-clockwise from the south edge) at
/// parameter `t` from its corner `k` to corner `k + 1`.
fn edge_point(k: usize, t: f64) -> [f64; 3] {
    match k {
        0 => [t, -1.0, 0.0],
        1 => [1.0, t, 0.0],
        2 => [-t, 1.0, 0.0],
        _ => [-1.0, -t, 0.0],
    }
}

/// The gaps along every edge shared by two elements, for the coordinates `q` (all
/// coordinates, e.g. [`Model::reference_coordinates`]), `samples` points per edge
/// (at least 2). With a `surface` the mesh's node coordinates are its parameters `(u, v)`
/// ([`crate::surfaces::parameter_mesh`]) and the deviations from the true curve are
/// measured too; without one they are empty.
pub fn edge_gaps<S: Surface + ?Sized>(
    model: &Model,
    mesh: &QuadMesh,
    q: &[f64],
    surface: Option<&S>,
    samples: usize,
) -> Vec<EdgeGap> {
    let samples = samples.max(2);
    let ts: Vec<f64> = (0..samples)
        .map(|i| -1.0 + 2.0 * i as f64 / (samples - 1) as f64)
        .collect();
    // Element edges keyed by their corner pair: (element, edge, reversed).
    let mut by_edge: BTreeMap<(usize, usize), Vec<EdgeSide>> = BTreeMap::new();
    for (e, quad) in mesh.quads.iter().enumerate() {
        for k in 0..4 {
            let (a, b) = (quad[k], quad[(k + 1) % 4]);
            by_edge
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push((e, k, a > b));
        }
    }
    let mut out = Vec::new();
    for ((n0, n1), sides) in by_edge {
        let [(ea, ka, ra), (eb, kb, rb)] = match sides.as_slice() {
            [a, b] => [*a, *b],
            _ => continue,
        };
        let p0 = mesh.nodes[n0];
        let p1 = mesh.nodes[n1];
        let side = |e: usize, k: usize, reversed: bool| {
            let el = model.element(e);
            let qe = model.element_coordinates(e, q);
            ts.iter()
                .map(|&t| el.position(&qe, edge_point(k, if reversed { -t } else { t })))
                .collect::<Vec<Vector3<f64>>>()
        };
        let a = side(ea, ka, ra);
        let b = side(eb, kb, rb);
        let gap: Vec<f64> = a.iter().zip(&b).map(|(x, y)| (x - y).norm()).collect();
        let (imax, max_gap) =
            gap.iter()
                .copied()
                .enumerate()
                .fold((0, 0.0), |m, (i, g)| if g > m.1 { (i, g) } else { m });
        let mut deviation = [Vec::new(), Vec::new()];
        if let Some(s) = surface {
            // The first element's centre decides which side is "from".
            let centre_a = {
                let c = mesh.quads[ea].map(|n| mesh.nodes[n]);
                [
                    0.25 * (c[0][0] + c[1][0] + c[2][0] + c[3][0]),
                    0.25 * (c[0][1] + c[1][1] + c[2][1] + c[3][1]),
                ]
            };
            let d = [0.5 * (p1[0] - p0[0]), 0.5 * (p1[1] - p0[1])];
            for (i, &t) in ts.iter().enumerate() {
                let uv = [0.5 * (p0[0] + p1[0]) + t * d[0], 0.5 * (p0[1] + p1[1]) + t * d[1]];
                let truth = s.point(uv);
                let [su, sv] = tangents(s, uv);
                let st = su * d[0] + sv * d[1];
                let mut across = unit_normal(s, uv).cross(&st).normalize();
                // Orient from element a into element b.
                let to_a = [centre_a[0] - uv[0], centre_a[1] - uv[1]];
                if (su * to_a[0] + sv * to_a[1]).dot(&across) > 0.0 {
                    across = -across;
                }
                deviation[0].push((a[i] - truth).dot(&across));
                deviation[1].push((b[i] - truth).dot(&across));
            }
        }
        out.push(EdgeGap {
            elements: [ea, eb],
            nodes: [n0, n1],
            max_gap_at: ts[imax],
            samples: ts.clone(),
            gap,
            max_gap,
            deviation,
        });
    }
    out
}
