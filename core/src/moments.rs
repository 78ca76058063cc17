//! Concentrated moments as generalized forces on the slope vectors of a node.
//!
//! An ANCF node has no rotation coordinates: a moment `M` does its work through the slope
//! vectors `a_k` of the node (`r_x`, `r_y`, `r_z`, whichever the node carries). Under an
//! infinitesimal rotation `δθ` of the node's material fibres `δa_k = δθ × a_k`, so
//! generalized forces `f_k` on the slopes do the work of `M` when
//! `Σ_k f_k · (δθ × a_k) = δθ · Σ_k a_k × f_k = M · δθ` for every `δθ`, i.e.
//! `A f = M` with `A = [S(a_1) … S(a_n)]`, `S(a) b = a × b`. Of the many solutions the
//! minimum-norm one `f = Aᵀ (A Aᵀ)⁻¹ M` spreads the moment over the slopes evenly: on an
//! orthonormal thin-plate node (`r_x = e₁`, `r_y = e₂`) a bending moment `M₂ e₂` becomes
//! `f_x = −M₂ e₃`, the couple of a force pair across the fibre `r_x`, and a drilling
//! moment about `e₃` is shared by both slopes. A node with a single slope (the director
//! `r_z` of a shell) cannot take the component of `M` along it (a drilling moment), which
//! is refused.
//!
//! [`moment_on_slopes`] evaluates these forces once, at the reference slopes: exact to
//! first order in the rotation. [`NodalMoment`] evaluates them at the *current* slopes, a
//! [`crate::load::ConfigurationLoad`] exact at large rotation:
//!
//! * **dead** (`follower = false`): `M` is fixed in space. In a plane motion (the fibres
//!   turning in the plane normal to `M`, e.g. `r_x` of a strip bent about `r_y ∥ M`) the
//!   forces are the gradient of the potential `W = |M| θ`, `θ` the angle the fibre has turned
//!   about `M` (`∂θ/∂a = (n × a)/|a|²` for `a ⊥ n`: independent of the branch of `θ`, so no
//!   unwrapping is needed and a strip may roll up past `θ = π`); in three dimensions a moment
//!   of fixed axis has no potential (the work form `M·δφ` of the spatial spin is not closed)
//!   and its load stiffness is non-symmetric.
//! * **follower** (`follower = true`): `M = R M₀` turns with the node's slope frame `R`: for
//!   a node with two or more slopes, `R = E E₀ᵀ` with `E = [e₁ e₂ e₃]` the Gram–Schmidt
//!   triad of the first two slopes (`e₁ ∥ a₁`, `e₃ ∥ a₁ × a₂`); for a single director `d`, the
//!   smallest rotation taking `d₀/|d₀|` to `d/|d|` (Rodrigues). Non-conservative in general
//!   (non-symmetric load stiffness); about a fixed bending axis it equals the dead moment.
//!
//! A node whose only slope is a director (`r_z` of a shell) takes no moment about that
//! director (drilling): refused at the reference, and at large rotation the part of a dead
//! moment along the *current* director does no work.
//!
//! Forces and their exact Jacobians come from one function, [`slope_forces`], written over
//! dual numbers (forward-mode AD, [`crate::load::forward_jacobian`]).

use crate::load::{forward_jacobian, ConfigurationLoad};
use crate::scalar::Scalar;
use nalgebra::Vector3;

/// The minimum-norm generalized forces on the slope vectors `slopes` of a node that do the
/// work of the moment `moment` under infinitesimal rotations (see the module docs), in the
/// order of `slopes`.
///
/// # Errors
/// No slopes, a zero slope, or a component of the moment that the slopes cannot take (the
/// drilling moment about a single director).
pub fn moment_on_slopes(moment: Vector3<f64>, slopes: &[Vector3<f64>]) -> Result<Vec<Vector3<f64>>, String> {
    if !moment.iter().all(|m| m.is_finite()) {
        return Err(format!("the moment {:?} is not finite", moment.as_slice()));
    }
    if slopes.is_empty() {
        return Err("the node has no slope vectors for a moment to act on (positions only)".into());
    }
    if slopes.iter().any(|a| a.norm() == 0.0 || !a.norm().is_finite()) {
        return Err("a slope vector of the node is zero".into());
    }
    if slopes.len() == 1 {
        // Rank two: no work along the director itself.
        let n = slopes[0] / slopes[0].norm();
        let drilling = moment.dot(&n);
        if drilling.abs() > 1e-12 * moment.norm() {
            return Err(format!(
                "the moment has a component {drilling:e} about the node's only slope vector (a drilling \
                 moment), which the element's kinematics cannot take"
            ));
        }
    }
    let a: Vec<[f64; 3]> = slopes.iter().map(|a| (*a).into()).collect();
    let mut f = vec![[0.0; 3]; a.len()];
    slope_forces(&moment.into(), &a, &mut f)?;
    Ok(f.into_iter().map(Vector3::from).collect())
}

fn cross<D: Scalar>(a: &[D; 3], b: &[D; 3]) -> [D; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot<D: Scalar>(a: &[D; 3], b: &[D; 3]) -> D {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The minimum-norm generalized forces `f_k = v × a_k` on the slopes `a_k` doing the work of
/// `moment` under infinitesimal rotations of the slopes as they are (module docs:
/// `v = (Σ_k |a_k|² I − a_k a_kᵀ)⁻¹ M`; for a single slope `v = (M − â (â·M)) / |a|²`, the
/// component along the director dropped, which the caller has checked to vanish at the
/// reference), written over any scalar so that [`NodalMoment`] gets its exact Jacobian by AD.
///
/// # Errors
/// Parallel slopes (`Σ |a_k|² I − a_k a_kᵀ` singular) or a vanishing slope.
pub fn slope_forces<D: Scalar>(
    moment: &[D; 3],
    slopes: &[[D; 3]],
    forces: &mut [[D; 3]],
) -> Result<(), String> {
    let v = if slopes.len() == 1 {
        let a = &slopes[0];
        let aa = dot(a, a);
        if aa.re() <= 0.0 || !aa.re().is_finite() {
            return Err("the slope vector of the node vanished".into());
        }
        let s = dot(a, moment) / aa;
        [
            (moment[0] - a[0] * s) / aa,
            (moment[1] - a[1] * s) / aa,
            (moment[2] - a[2] * s) / aa,
        ]
    } else {
        // A Aᵀ = Σ (|a|² I − a aᵀ), symmetric; solved by its adjugate.
        let mut m = [[D::from(0.0); 3]; 3];
        for a in slopes {
            let aa = dot(a, a);
            for (i, row) in m.iter_mut().enumerate() {
                for (j, mij) in row.iter_mut().enumerate() {
                    *mij += if i == j { aa } else { D::from(0.0) } - a[i] * a[j];
                }
            }
        }
        let c0 = cross(&m[1], &m[2]);
        let c1 = cross(&m[2], &m[0]);
        let c2 = cross(&m[0], &m[1]);
        let det = dot(&m[0], &c0);
        let scale = m[0][0].re() + m[1][1].re() + m[2][2].re();
        if det.re().abs() <= 1e-12 * scale.powi(3) || !det.re().is_finite() {
            return Err("the slope vectors of the node became parallel: they cannot take a moment".into());
        }
        // (A Aᵀ)⁻¹ = [c0 c1 c2] / det (columns; symmetric, so also rows).
        [
            (c0[0] * moment[0] + c1[0] * moment[1] + c2[0] * moment[2]) / det,
            (c0[1] * moment[0] + c1[1] * moment[1] + c2[1] * moment[2]) / det,
            (c0[2] * moment[0] + c1[2] * moment[1] + c2[2] * moment[2]) / det,
        ]
    };
    for (f, a) in forces.iter_mut().zip(slopes) {
        *f = cross(&v, a);
    }
    Ok(())
}

/// The rotation `R` of a node's slope frame from the reference slopes to `slopes`, applied
/// to `m0` (module docs: Gram–Schmidt triads of the first two slopes, or the smallest
/// rotation of a single director).
fn rotate_with_slopes<D: Scalar>(
    m0: &[f64; 3],
    reference: &[[f64; 3]],
    slopes: &[[D; 3]],
) -> Result<[D; 3], String> {
    let lift = |v: &[f64; 3]| v.map(D::from);
    let unit = |v: [D; 3]| -> Result<[D; 3], String> {
        let n = dot(&v, &v).sqrt();
        if n.re() <= 0.0 || !n.re().is_finite() {
            return Err("the node's slope frame degenerated (a zero or parallel slope)".into());
        }
        Ok(v.map(|x| x / n))
    };
    if slopes.len() == 1 {
        // Rodrigues: R v = c v + w × v + w (w·v) / (1 + c), c = u₀·u, w = u₀ × u.
        let u0 = unit(lift(&reference[0]))?;
        let u = unit(slopes[0])?;
        let c = dot(&u0, &u);
        if c.re() <= -1.0 + 1e-12 {
            return Err("the node's director turned by π: the follower moment's frame is undefined".into());
        }
        let w = cross(&u0, &u);
        let v = lift(m0);
        let wv = cross(&w, &v);
        let k = dot(&w, &v) / (c + 1.0);
        return Ok(std::array::from_fn(|i| c * v[i] + wv[i] + w[i] * k));
    }
    let triad = |a1: [D; 3], a2: [D; 3]| -> Result<[[D; 3]; 3], String> {
        let e1 = unit(a1)?;
        let e3 = unit(cross(&a1, &a2))?;
        let e2 = cross(&e3, &e1);
        Ok([e1, e2, e3])
    };
    let e0 = triad(lift(&reference[0]), lift(&reference[1]))?;
    let e = triad(slopes[0], slopes[1])?;
    // R m₀ = Σ_k e_k (e0_k · m₀).
    let mut m = [D::from(0.0); 3];
    for (ek, e0k) in e.iter().zip(&e0) {
        let s = dot(e0k, &lift(m0));
        for i in 0..3 {
            m[i] += ek[i] * s;
        }
    }
    Ok(m)
}

/// A concentrated moment at large rotation (module docs): dead (`follower = false`, fixed
/// in space) or follower (turning with the node's slope frame), acting on the node's slope
/// vectors through [`slope_forces`] at the current slopes.
#[derive(Clone, Debug)]
pub struct NodalMoment {
    moment: [f64; 3],
    follower: bool,
    reference: Vec<[f64; 3]>,
}

impl NodalMoment {
    /// A moment `moment` (its value at the reference for a follower moment) on a node with
    /// the reference slopes `reference_slopes` (the coordinates the load acts on, in order).
    ///
    /// # Errors
    /// Whatever [`moment_on_slopes`] refuses at the reference (no slopes, parallel slopes,
    /// a drilling moment about a single director).
    pub fn new(
        moment: Vector3<f64>,
        follower: bool,
        reference_slopes: &[Vector3<f64>],
    ) -> Result<Self, String> {
        moment_on_slopes(moment, reference_slopes)?;
        if follower && reference_slopes.len() > 1 {
            let n = reference_slopes[0].cross(&reference_slopes[1]);
            if n.norm() <= 1e-12 * reference_slopes[0].norm() * reference_slopes[1].norm() {
                return Err("the first two slopes of the node are parallel: no follower frame".into());
            }
        }
        Ok(Self {
            moment: moment.into(),
            follower,
            reference: reference_slopes.iter().map(|a| (*a).into()).collect(),
        })
    }

    /// The generalized forces at the slopes `x` (three coordinates per slope), over any scalar.
    pub fn forces<D: Scalar>(&self, x: &[D], f: &mut [D]) -> Result<(), String> {
        let n = self.reference.len();
        let slopes: Vec<[D; 3]> = (0..n).map(|k| [x[3 * k], x[3 * k + 1], x[3 * k + 2]]).collect();
        let moment = if self.follower {
            rotate_with_slopes(&self.moment, &self.reference, &slopes)?
        } else {
            self.moment.map(D::from)
        };
        let mut forces = vec![[D::from(0.0); 3]; n];
        slope_forces(&moment, &slopes, &mut forces)?;
        for (k, fk) in forces.iter().enumerate() {
            f[3 * k..3 * k + 3].copy_from_slice(fk);
        }
        Ok(())
    }
}

impl ConfigurationLoad for NodalMoment {
    fn describe(&self) -> String {
        format!(
            "{} moment {:?}",
            if self.follower { "follower" } else { "dead" },
            self.moment
        )
    }
    fn n_coordinates(&self) -> usize {
        3 * self.reference.len()
    }
    fn force(&self, x: &[f64], f: &mut [f64]) -> Result<(), String> {
        self.forces(x, f)
    }
    fn force_and_jacobian(&self, x: &[f64], f: &mut [f64], j: &mut [f64]) -> Result<(), String> {
        forward_jacobian(x, f, j, |x, f| self.forces(x, f))
    }
    fn is_conservative(&self) -> bool {
        false
    }
}

/// A moment per unit length along an element edge at large rotation, dead or follower:
/// at each point of the edge's quadrature the fibres the element's nodes carry slopes of
/// (`r_x`, `r_y` of thin elements, the director `r_z` of shells, all three for fully
/// parameterized ones) are interpolated by the element's own shape functions,
/// `a_k(s) = Σ_I ∂N_I/∂x_k q_I`, and the moment's work `∫ m · δφ(s) ds` is carried by
/// [`slope_forces`] at those fibres: `Q_I = Σ_points w ds Σ_k ∂N_I/∂x_k f_k(s)`. The
/// generalized forces therefore reach every coordinate the edge's fibres depend on — for
/// the C1 thin elements the cross slopes `r_xy` (twist terms) and, for the 36-dof ones, the
/// positions and slopes that span `r_x` along the edge — so a uniform edge moment bends
/// the edge uniformly instead of through corner kinks. A follower moment turns with the
/// fibres' frame at each point ([`NodalMoment`]'s rule).
#[derive(Clone, Debug)]
pub struct EdgeMoment {
    moment: [f64; 3],
    follower: bool,
    n_shape: usize,
    points: Vec<EdgeFibres>,
}

/// One quadrature point of an [`EdgeMoment`].
#[derive(Clone, Debug)]
struct EdgeFibres {
    /// Weight times reference length element.
    weight: f64,
    /// Per fibre, the coefficients `∂N_I/∂x_k` over the element's shape functions.
    coefficients: Vec<Vec<f64>>,
    /// The reference fibres.
    reference: Vec<[f64; 3]>,
}

impl EdgeMoment {
    /// `moment_per_length` (at the reference for a follower moment) along `edge` of
    /// `element`, whose coordinates the load acts on (all of them, in element order).
    ///
    /// # Errors
    /// An element without shape gradients or edge quadrature, or a moment its fibres cannot
    /// take at the reference ([`moment_on_slopes`]: a drilling moment about a director).
    pub fn new(
        element: &dyn crate::element::Element,
        edge: crate::element::Edge,
        moment_per_length: Vector3<f64>,
        follower: bool,
    ) -> Result<Self, String> {
        let mut axes: Vec<usize> = element
            .dofs()
            .iter()
            .filter_map(|d| {
                let f = d.functional;
                match (f.dx, f.dy, f.dz) {
                    (1, 0, 0) => Some(0),
                    (0, 1, 0) => Some(1),
                    (0, 0, 1) => Some(2),
                    _ => None,
                }
            })
            .collect();
        axes.sort_unstable();
        axes.dedup();
        if axes.is_empty() {
            return Err(format!(
                "{} has no slope vectors for a moment to act on",
                element.name()
            ));
        }
        let q0 = element.reference_coordinates();
        let rule = element.edge_rule(edge);
        if rule.is_empty() {
            return Err(format!("{} takes no edge loads", element.name()));
        }
        let mut points = Vec::with_capacity(rule.len());
        for (xi, weight) in rule {
            let grads = element
                .shape_gradients(xi)
                .ok_or_else(|| format!("{} gives no shape gradients", element.name()))?;
            let coefficients: Vec<Vec<f64>> = axes.iter().map(|&k| grads[k].clone()).collect();
            let reference: Vec<[f64; 3]> = coefficients
                .iter()
                .map(|c| {
                    let mut a = [0.0; 3];
                    for (i, ci) in c.iter().enumerate() {
                        for (j, aj) in a.iter_mut().enumerate() {
                            *aj += ci * q0[3 * i + j];
                        }
                    }
                    a
                })
                .collect();
            let fibres: Vec<Vector3<f64>> = reference.iter().map(|a| Vector3::from(*a)).collect();
            NodalMoment::new(moment_per_length, follower, &fibres)?;
            points.push(EdgeFibres {
                weight,
                coefficients,
                reference,
            });
        }
        Ok(Self {
            moment: moment_per_length.into(),
            follower,
            n_shape: element.dofs().len(),
            points,
        })
    }

    /// The generalized forces on the element coordinates `x`, over any scalar.
    pub fn forces<D: Scalar>(&self, x: &[D], f: &mut [D]) -> Result<(), String> {
        f.iter_mut().for_each(|v| *v = D::from(0.0));
        for p in &self.points {
            let fibres: Vec<[D; 3]> = p
                .coefficients
                .iter()
                .map(|c| {
                    let mut a = [D::from(0.0); 3];
                    for (i, ci) in c.iter().enumerate() {
                        if *ci != 0.0 {
                            for (j, aj) in a.iter_mut().enumerate() {
                                *aj += x[3 * i + j] * *ci;
                            }
                        }
                    }
                    a
                })
                .collect();
            let moment = if self.follower {
                rotate_with_slopes(&self.moment, &p.reference, &fibres)?
            } else {
                self.moment.map(D::from)
            };
            let mut forces = vec![[D::from(0.0); 3]; fibres.len()];
            slope_forces(&moment, &fibres, &mut forces)?;
            for (c, fk) in p.coefficients.iter().zip(&forces) {
                for (i, ci) in c.iter().enumerate() {
                    if *ci != 0.0 {
                        for j in 0..3 {
                            f[3 * i + j] += fk[j] * (*ci * p.weight);
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

impl ConfigurationLoad for EdgeMoment {
    fn describe(&self) -> String {
        format!(
            "{} edge moment {:?} per length",
            if self.follower { "follower" } else { "dead" },
            self.moment
        )
    }
    fn n_coordinates(&self) -> usize {
        3 * self.n_shape
    }
    fn force(&self, x: &[f64], f: &mut [f64]) -> Result<(), String> {
        self.forces(x, f)
    }
    fn force_and_jacobian(&self, x: &[f64], f: &mut [f64], j: &mut [f64]) -> Result<(), String> {
        forward_jacobian(x, f, j, |x, f| self.forces(x, f))
    }
    fn is_conservative(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forces_do_the_work_of_the_moment_for_any_rotation() {
        let slopes = [
            Vector3::new(1.0, 0.1, 0.0),
            Vector3::new(-0.2, 0.9, 0.1),
            Vector3::new(0.0, 0.0, 1.0),
        ];
        let m = Vector3::new(0.3, -1.2, 0.7);
        for n in 2..=3 {
            let f = moment_on_slopes(m, &slopes[..n]).unwrap();
            for dtheta in [Vector3::x(), Vector3::y(), Vector3::z()] {
                let work: f64 = slopes[..n]
                    .iter()
                    .zip(&f)
                    .map(|(a, fk)| fk.dot(&dtheta.cross(a)))
                    .sum();
                assert!(
                    (work - m.dot(&dtheta)).abs() < 1e-14,
                    "{n}: {work} vs {}",
                    m.dot(&dtheta)
                );
            }
        }
    }

    /// A rotation by `angle` about the unit axis `k` (Rodrigues).
    fn rotation(k: Vector3<f64>, angle: f64) -> nalgebra::Rotation3<f64> {
        nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(k), angle)
    }

    fn forces_of(load: &NodalMoment, slopes: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        let x: Vec<f64> = slopes.iter().flat_map(|a| a.iter().copied()).collect();
        let mut f = vec![0.0; x.len()];
        load.force(&x, &mut f).unwrap();
        f.chunks(3).map(|c| Vector3::new(c[0], c[1], c[2])).collect()
    }

    /// A deformed node: slopes stretched, sheared and turned well past π/2.
    fn deformed() -> Vec<Vector3<f64>> {
        let r = rotation(Vector3::new(0.3, 1.0, -0.2), 2.4);
        vec![
            r * Vector3::new(1.05, 0.02, -0.01),
            r * Vector3::new(-0.03, 0.97, 0.04),
            r * Vector3::new(0.01, 0.02, 1.1),
        ]
    }

    #[test]
    fn large_rotation_forces_do_the_work_of_the_current_moment() {
        let reference = [Vector3::x(), Vector3::y(), Vector3::z()];
        let m0 = Vector3::new(0.4, -1.3, 0.6);
        let a = deformed();
        for n in 2..=3 {
            for follower in [false, true] {
                let load = NodalMoment::new(m0, follower, &reference[..n]).unwrap();
                let f = forces_of(&load, &a[..n]);
                // The moment the forces represent: M₀ (dead) or R M₀ (follower), R the
                // rotation of the Gram–Schmidt triad of the first two slopes.
                let e = |a1: Vector3<f64>, a2: Vector3<f64>| {
                    let e1 = a1.normalize();
                    let e3 = a1.cross(&a2).normalize();
                    nalgebra::Matrix3::from_columns(&[e1, e3.cross(&e1), e3])
                };
                let m = if follower { e(a[0], a[1]) * m0 } else { m0 };
                for dphi in [Vector3::x(), Vector3::y(), Vector3::z()] {
                    let work: f64 = a[..n]
                        .iter()
                        .zip(&f)
                        .map(|(ak, fk)| fk.dot(&dphi.cross(ak)))
                        .sum();
                    assert!(
                        (work - m.dot(&dphi)).abs() < 1e-13,
                        "{n} {follower}: {work} vs {}",
                        m.dot(&dphi)
                    );
                }
            }
        }
    }

    #[test]
    fn a_follower_moment_on_a_director_turns_with_it() {
        let d0 = Vector3::new(0.0, 0.0, 0.1);
        let m0 = Vector3::new(0.0, 2.0, 0.0);
        let r = rotation(Vector3::new(1.0, 0.4, 0.0), 1.1);
        let d = r * d0 * 1.02;
        let load = NodalMoment::new(m0, true, &[d0]).unwrap();
        let f = forces_of(&load, &[d]);
        let m = r * m0;
        for dphi in [Vector3::x(), Vector3::y(), Vector3::z()] {
            let work = f[0].dot(&dphi.cross(&d));
            // Only the part normal to the director does work on it.
            let dn = d.normalize();
            let expect = m.dot(&dphi) - m.dot(&dn) * dn.dot(&dphi);
            assert!((work - expect).abs() < 1e-13, "{work} vs {expect}");
        }
        assert!(m.dot(&d).abs() < 1e-14);
    }

    #[test]
    fn a_plane_dead_moment_is_the_gradient_of_m_theta_past_a_half_turn() {
        // A strip node bent about y: r_x turns in the x-z plane, r_y = e_y. W = M θ with
        // θ the angle r_x turned about n = e_y (sign: about +y, e_x → (cos θ, 0, −sin θ)).
        let m = 3.7;
        let load = NodalMoment::new(Vector3::new(0.0, m, 0.0), false, &[Vector3::x(), Vector3::y()]).unwrap();
        let theta_of = |a: &Vector3<f64>| (-a.z).atan2(a.x);
        for angle in [0.3, 1.9, 3.3, 5.9] {
            let a = rotation(Vector3::y(), angle) * Vector3::new(1.02, 0.0, 0.0);
            let f = forces_of(&load, &[a, Vector3::new(0.0, 0.99, 0.0)]);
            let h = 1e-6;
            for c in [0, 2] {
                let (mut ap, mut am) = (a, a);
                ap[c] += h;
                am[c] -= h;
                // θ's branch cancels in the difference (both sides on the same branch).
                let mut dtheta = theta_of(&ap) - theta_of(&am);
                dtheta -= (dtheta / std::f64::consts::TAU).round() * std::f64::consts::TAU;
                let grad = m * dtheta / (2.0 * h);
                assert!(
                    (f[0][c] - grad).abs() < 1e-7 * m,
                    "θ = {angle}: {} vs {grad}",
                    f[0][c]
                );
            }
            assert!(f[1].norm() < 1e-14 && f[0].y.abs() < 1e-14);
        }
    }

    #[test]
    fn the_load_stiffness_is_the_derivative_of_the_forces() {
        let reference = [Vector3::x(), Vector3::y(), Vector3::z()];
        let a = deformed();
        let x: Vec<f64> = a.iter().flat_map(|v| v.iter().copied()).collect();
        for follower in [false, true] {
            let load = NodalMoment::new(Vector3::new(0.4, -1.3, 0.6), follower, &reference).unwrap();
            let n = x.len();
            let (mut f, mut j) = (vec![0.0; n], vec![0.0; n * n]);
            load.force_and_jacobian(&x, &mut f, &mut j).unwrap();
            let h = 1e-6;
            let mut asym = 0.0f64;
            for b in 0..n {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[b] += h;
                xm[b] -= h;
                let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
                load.force(&xp, &mut fp).unwrap();
                load.force(&xm, &mut fm).unwrap();
                for a in 0..n {
                    let fd = (fp[a] - fm[a]) / (2.0 * h);
                    assert!(
                        (j[a * n + b] - fd).abs() < 1e-7,
                        "{follower} ({a}, {b}): {} vs {fd}",
                        j[a * n + b]
                    );
                    asym = asym.max((j[a * n + b] - j[b * n + a]).abs());
                }
            }
            // Neither a dead nor a follower moment in 3D has a potential.
            assert!(asym > 1e-3, "{follower}: load stiffness symmetric ({asym:e})");
        }
    }

    #[test]
    fn a_director_takes_no_drilling_moment() {
        let d = [Vector3::new(0.0, 0.0, 1.0)];
        let f = moment_on_slopes(Vector3::new(0.0, 2.0, 0.0), &d).unwrap();
        assert!((f[0] - Vector3::new(2.0, 0.0, 0.0)).norm() < 1e-15);
        assert!(moment_on_slopes(Vector3::new(0.0, 0.0, 1.0), &d)
            .unwrap_err()
            .contains("drilling"));
    }
}
