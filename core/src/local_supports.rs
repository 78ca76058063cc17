//! Supports in a local frame: symmetry planes, rigid diaphragms and skew rollers.
//!
//! A support fixes the components of a nodal vector `q_v` along some unit directions `d`,
//! `d · q_v = c` (a global support fixes `d = e_x, e_y` or `e_z`). All constraints on one
//! vector are reduced by Gram–Schmidt to an orthonormal set `b₁ … b_k` with values
//! `b_i · q_v = β_i` ([`reduce_constraints`]); dependent constraints must agree (else the
//! supports conflict). When the `b_i` are not the global axes, the vector's unknowns are
//! its components in the orthonormal frame `R` whose rows are `b₁ … b_k` completed by the
//! free directions: the change of unknowns `q_v = Rᵀ t_v`, with `t_v[0..k] = β` fixed and
//! the rest free. It is linear and exact, so the exact tangent becomes `R K Rᵀ` per node
//! block and forces `R f` ([`crate::model::Model`] applies it), and nothing else changes.
//!
//! A **symmetry plane** with unit normal `n` through a node ([`symmetry_directions`]) asks
//! `r(S X) = S r(X)` of the deformation, `S = I − 2 n nᵀ` the reflection. Differentiating
//! it `k` times along directions that `S` reverses (those crossing the plane) gives, at a
//! point of the plane, `q_v = (−1)^k S q_v`: a nodal vector with an even number of crossing
//! derivatives (`r`, the slopes along the plane, a director in the plane) keeps its normal
//! component, one with an odd number (the slope across the plane, `r_xy` with one crossing
//! direction) its two in-plane components; in both cases at their reference values.

use crate::interpolation::Functional;
use nalgebra::Vector3;

/// A right-handed or left-handed orthonormal frame: its three axes, as rows `R`, so that
/// the local components of a vector `g` are `R g`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalFrame {
    axes: [Vector3<f64>; 3],
}

/// How far a frame's axes may be from orthonormal (`‖R Rᵀ − I‖_max`).
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-10;

impl LocalFrame {
    /// The frame with the given axes (rows); they must be unit vectors orthogonal to each
    /// other within [`ORTHONORMAL_TOLERANCE`].
    pub fn new(axes: [[f64; 3]; 3]) -> Result<Self, String> {
        let axes = axes.map(Vector3::from);
        if axes.iter().any(|a| a.iter().any(|x| !x.is_finite())) {
            return Err(format!("the frame axes {axes:?} are not finite"));
        }
        for i in 0..3 {
            for j in 0..3 {
                let expected = if i == j { 1.0 } else { 0.0 };
                let d = axes[i].dot(&axes[j]);
                if (d - expected).abs() > ORTHONORMAL_TOLERANCE {
                    return Err(format!(
                        "the frame axes must be orthonormal: axis {} · axis {} = {d:e} (should be {expected})",
                        i + 1,
                        j + 1
                    ));
                }
            }
        }
        Ok(Self { axes })
    }

    /// A frame whose third axis is the unit vector along `normal` (the first two span the
    /// plane normal to it: the first is `normal × e` for the global axis `e` least aligned
    /// with `normal`, normalized).
    pub fn from_normal(normal: [f64; 3]) -> Result<Self, String> {
        let n = unit_direction(&Vector3::from(normal))
            .ok_or_else(|| format!("the normal {normal:?} is zero or not finite"))?;
        let (e1, e2) = plane_basis(&n);
        Ok(Self { axes: [e1, e2, n] })
    }

    /// The axes (rows of `R`).
    pub fn axes(&self) -> &[Vector3<f64>; 3] {
        &self.axes
    }

    /// Local components `R g`.
    pub fn to_local(&self, g: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(self.axes[0].dot(g), self.axes[1].dot(g), self.axes[2].dot(g))
    }

    /// Global components `Rᵀ t`.
    pub fn to_global(&self, t: &Vector3<f64>) -> Vector3<f64> {
        self.axes[0] * t[0] + self.axes[1] * t[1] + self.axes[2] * t[2]
    }
}

/// Two unit vectors spanning the plane normal to the unit vector `n`, with `(e1, e2, n)`
/// right-handed.
fn plane_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let k = (0..3)
        .min_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))
        .unwrap_or(0);
    let mut e = Vector3::zeros();
    e[k] = 1.0;
    let e1 = e.cross(n).normalize();
    (e1, n.cross(&e1))
}

/// One constraint `direction · q_v = value` on a nodal vector (`direction` a unit vector).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionConstraint {
    /// The unit direction `d`.
    pub direction: Vector3<f64>,
    /// The prescribed value `c` of `d · q_v`.
    pub value: f64,
}

/// The constraints of one nodal vector reduced to an orthonormal set (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub enum ReducedConstraints {
    /// Every direction is a global axis: the fixed global components and their values.
    Global([Option<f64>; 3]),
    /// A frame whose first `fixed.len()` local components are fixed at `fixed`.
    Frame {
        /// The frame: the fixed directions first, then the free ones.
        frame: LocalFrame,
        /// The values of the fixed local components.
        fixed: Vec<f64>,
    },
}

/// Dependent directions: the part of a unit direction outside the span of the previous
/// ones below this is taken as zero.
const DEPENDENCE: f64 = 1e-9;

/// Reduce the constraints of one nodal vector (see the module docs). `scale` is the size of
/// the vector's values (its reference norm, say) against which conflicting values of
/// dependent constraints are judged.
pub fn reduce_constraints(
    constraints: &[DirectionConstraint],
    scale: f64,
) -> Result<ReducedConstraints, String> {
    let mut basis: Vec<(Vector3<f64>, f64)> = Vec::new();
    for c in constraints {
        let mut d = c.direction;
        let mut value = c.value;
        for (b, beta) in &basis {
            let p = d.dot(b);
            d -= b * p;
            value -= p * beta;
        }
        let len = d.norm();
        if len <= DEPENDENCE {
            // Implied by the previous ones: the values must agree.
            let tol = 1e-9 * (scale.abs() + c.value.abs()).max(f64::MIN_POSITIVE);
            if value.abs() > tol {
                return Err(format!(
                    "conflicting supports: the component along {:?} is fixed at {} by one support and at {} \
                     by the others",
                    c.direction.as_slice(),
                    c.value,
                    c.value - value
                ));
            }
            continue;
        }
        basis.push((d / len, value / len));
    }
    let axis = |b: &Vector3<f64>| -> Option<(usize, f64)> {
        let k = (0..3).find(|&a| b[a] == 1.0 || b[a] == -1.0)?;
        ((0..3).all(|a| a == k || b[a] == 0.0)).then_some((k, b[k]))
    };
    if basis.iter().all(|(b, _)| axis(b).is_some()) {
        let mut fixed = [None; 3];
        for (b, beta) in &basis {
            let (k, sign) = axis(b).unwrap_or((0, 1.0));
            fixed[k] = Some(sign * beta);
        }
        return Ok(ReducedConstraints::Global(fixed));
    }
    let axes: [Vector3<f64>; 3] = match basis.len() {
        1 => {
            let (e1, e2) = plane_basis(&basis[0].0);
            [basis[0].0, e1, e2]
        }
        2 => [basis[0].0, basis[1].0, basis[0].0.cross(&basis[1].0).normalize()],
        _ => [basis[0].0, basis[1].0, basis[2].0],
    };
    Ok(ReducedConstraints::Frame {
        frame: LocalFrame { axes },
        fixed: basis.iter().map(|(_, beta)| *beta).collect(),
    })
}

/// How a nodal vector of a symmetric deformation behaves at a symmetry plane.
fn classify(g: &Vector3<f64>, n: &Vector3<f64>) -> Option<bool> {
    let len = g.norm();
    if len == 0.0 {
        return None;
    }
    if g.cross(n).norm() <= 1e-8 * len {
        Some(true)
    } else if g.dot(n).abs() <= 1e-8 * len {
        Some(false)
    } else {
        None
    }
}

/// The unit vector along `v`, scaled by its largest component first so that a finite vector
/// of any magnitude (`[1e300, 0, 1]`, or subnormal components) has a direction; `None` for a
/// zero or non-finite vector.
pub fn unit_direction(v: &Vector3<f64>) -> Option<Vector3<f64>> {
    let scale = v.amax();
    if !(v.iter().all(|x| x.is_finite()) && scale > 0.0) {
        return None;
    }
    let u = v / scale;
    Some(u / u.norm())
}

/// The constraints a symmetry plane of unit normal `normal` through a node puts on its
/// nodal vector `functional` (see the module docs), given the reference values of the
/// node's nodal vectors (`vectors`: functional and reference value; they must include
/// `functional`). A vector normal to the plane at the reference (odd) keeps its two in-plane
/// components, one in the plane (even) its normal component; a vector that is zero at the
/// reference (e.g. `r_xy` of a flat plate) is classified by its derivative orders and the
/// node's first slopes (`r_x`, `r_y`, `r_z`) across or along the plane. Errors name the
/// vector that is neither.
pub fn symmetry_directions(
    functional: Functional,
    vectors: &[(Functional, Vector3<f64>)],
    normal: &Vector3<f64>,
) -> Result<Vec<DirectionConstraint>, String> {
    let n = unit_direction(normal).ok_or_else(|| {
        format!(
            "the symmetry plane's normal {:?} is zero or not finite",
            normal.as_slice()
        )
    })?;
    let reference = |f: Functional| vectors.iter().find(|(g, _)| *g == f).map(|(_, v)| *v);
    let g = reference(functional).ok_or_else(|| format!("the node has no {}", functional.name()))?;
    let odd = if functional == Functional::new(0, 0, 0) {
        false
    } else {
        match classify(&g, &n) {
            Some(odd) => odd,
            None if g.norm() > 0.0 => {
                return Err(format!(
                    "{} = {:?} at the reference is neither in the symmetry plane (normal {:?}) nor normal \
                     to it, so the plane is not a symmetry plane of the mesh there",
                    functional.name(),
                    g.as_slice(),
                    n.as_slice()
                ))
            }
            None => {
                // Zero at the reference: by parity of the derivatives across the plane.
                let orders = [functional.dx, functional.dy, functional.dz];
                let mut parity = false;
                for (axis, &order) in orders.iter().enumerate() {
                    if order == 0 {
                        continue;
                    }
                    let mut o = [0u8; 3];
                    o[axis] = 1;
                    let slope = Functional::new(o[0], o[1], o[2]);
                    let across = reference(slope).and_then(|s| classify(&s, &n)).ok_or_else(|| {
                        format!(
                            "{} is zero at the reference and the node has no {} along or across the \
                             symmetry plane (normal {:?}) to tell whether it is symmetric",
                            functional.name(),
                            slope.name(),
                            n.as_slice()
                        )
                    })?;
                    parity ^= across && order % 2 == 1;
                }
                parity
            }
        }
    };
    Ok(if odd {
        let (e1, e2) = plane_basis(&n);
        [e1, e2]
            .iter()
            .map(|d| DirectionConstraint {
                direction: *d,
                value: d.dot(&g),
            })
            .collect()
    } else {
        vec![DirectionConstraint {
            direction: n,
            value: n.dot(&g),
        }]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A finite normal of any magnitude has a direction; zero and non-finite ones have none.
    #[test]
    fn unit_direction_of_huge_tiny_zero_and_infinite_vectors() {
        let u = unit_direction(&Vector3::new(1e300, 0.0, 1e300)).unwrap();
        assert!((u - Vector3::new(1.0, 0.0, 1.0) / 2f64.sqrt()).norm() < 1e-15);
        let u = unit_direction(&Vector3::new(0.0, 5e-320, 0.0)).unwrap();
        assert_eq!(u, Vector3::new(0.0, 1.0, 0.0));
        assert!(unit_direction(&Vector3::zeros()).is_none());
        assert!(unit_direction(&Vector3::new(f64::INFINITY, 0.0, 0.0)).is_none());
        assert!(unit_direction(&Vector3::new(f64::NAN, 1.0, 0.0)).is_none());
    }

    #[test]
    fn global_axes_stay_global_and_skew_directions_make_a_frame() {
        let c = |d: [f64; 3], v: f64| DirectionConstraint {
            direction: Vector3::from(d),
            value: v,
        };
        let r = reduce_constraints(&[c([0.0, 1.0, 0.0], 2.0), c([0.0, 0.0, -1.0], 3.0)], 1.0).unwrap();
        assert_eq!(r, ReducedConstraints::Global([None, Some(2.0), Some(-3.0)]));
        let s = std::f64::consts::FRAC_1_SQRT_2;
        // y and z fixed, and a skew direction in the yz plane: implied, consistent.
        let r = reduce_constraints(
            &[
                c([0.0, 1.0, 0.0], 2.0),
                c([0.0, 0.0, 1.0], 3.0),
                c([0.0, s, s], 5.0 * s),
            ],
            1.0,
        )
        .unwrap();
        assert_eq!(r, ReducedConstraints::Global([None, Some(2.0), Some(3.0)]));
        let e = reduce_constraints(&[c([0.0, 1.0, 0.0], 2.0), c([0.0, 1.0, 0.0], 2.5)], 1.0).unwrap_err();
        assert!(e.contains("conflicting"), "{e}");
        match reduce_constraints(&[c([s, s, 0.0], 1.0)], 1.0).unwrap() {
            ReducedConstraints::Frame { frame, fixed } => {
                assert_eq!(fixed, vec![1.0]);
                let g = frame.to_global(&Vector3::new(1.0, 0.3, -0.2));
                assert!((g.dot(&Vector3::new(s, s, 0.0)) - 1.0).abs() < 1e-15);
                let back = frame.to_local(&g);
                assert!((back - Vector3::new(1.0, 0.3, -0.2)).norm() < 1e-15);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn symmetry_fixes_normal_components_of_even_and_in_plane_components_of_odd_vectors() {
        // Plane x = 0 through a node of a flat plate: r_x crosses, r_y lies in it, r_xy = 0.
        let f = |dx, dy, dz| Functional::new(dx, dy, dz);
        let vectors = [
            (f(0, 0, 0), Vector3::new(0.0, 2.0, 0.0)),
            (f(1, 0, 0), Vector3::new(0.5, 0.0, 0.0)),
            (f(0, 1, 0), Vector3::new(0.0, 0.5, 0.0)),
            (f(1, 1, 0), Vector3::zeros()),
            (f(0, 0, 1), Vector3::new(0.0, 0.0, 1.0)),
        ];
        let n = Vector3::new(-3.0, 0.0, 0.0);
        let dirs = |g| symmetry_directions(g, &vectors, &n).unwrap();
        for (g, odd) in [
            (f(0, 0, 0), false),
            (f(1, 0, 0), true),
            (f(0, 1, 0), false),
            (f(1, 1, 0), true),
            (f(0, 0, 1), false),
        ] {
            let d = dirs(g);
            assert_eq!(d.len(), if odd { 2 } else { 1 }, "{}", g.name());
            for c in &d {
                let along_normal = c.direction.cross(&n).norm() < 1e-15;
                assert_eq!(along_normal, !odd, "{}", g.name());
            }
        }
        let skew = Vector3::new(1.0, 1.0, 0.0);
        assert!(symmetry_directions(f(1, 0, 0), &vectors, &skew).is_err());
    }
}
