//! Strain and stress recovery: Green–Lagrange strain, second Piola–Kirchhoff and Cauchy
//! stress, strain-energy density, von Mises stress and section forces of an element at its
//! in-plane integration points and through-thickness stations.
//!
//! Nothing here changes an energy: a density that supports recovery reports, from the same
//! arguments its energy is evaluated on ([`Density::local_state`], the strain measure of that
//! energy, with its assumed and enhanced strains), the local Green–Lagrange strain `E` and
//! the stress conjugate to it, `S = ∂ψ/∂E`, obtained by forward-mode AD of the same density
//! function ([`energy_gradient`]). Tensors are reported in the local orthonormal frame
//! `(e₁, e₂, e₃)` of the reference (see [`crate::frame`]; `e₁` along `R_x`, `e₃` the normal;
//! for a flat element in the `xy`-plane the global axes), in the order
//! `[T₁₁, T₂₂, T₃₃, T₁₂, T₁₃, T₂₃]` (tensor components, not engineering shears).
//!
//! * **Cauchy stress** `σ = F S Fᵀ / det F` with the deformation gradient of the element's
//!   position field, `F = [r_x r_y r_z] [R_x R_y R_z]⁻¹` at the station, for elements with a
//!   through-thickness field; for thin Kirchhoff plates the midsurface gradient with the unit
//!   normal as director, `F = [r_x r_y n] [R_x R_y N]⁻¹` (inextensible normal).
//! * **von Mises** `σ_vM = √(½((σ₁₁−σ₂₂)² + (σ₂₂−σ₃₃)² + (σ₃₃−σ₁₁)²) + 3(σ₁₂² + σ₁₃² + σ₂₃²))`
//!   of the Cauchy stress.
//! * **Section forces** per unit reference length by through-thickness integration of `S`
//!   (three Gauss points per layer): `N_αβ = ∫ S_αβ dz`, `M_αβ = ∫ z S_αβ dz`,
//!   `Q_α = ∫ S_α3 dz`, `z` the reference distance from the midsurface along `e₃`.
//!
//! **Stations** through the thickness: the bottom (`ζ = −1`), middle (`ζ = 0`) and top
//! (`ζ = 1`) surfaces, and the middle of each layer of a layered section. At an interface
//! a surface station belongs to the layer below it (the top surface to the last layer).
//!
//! **Resampling**: values at the in-plane Gauss points (a tensor grid) are extended over the
//! element by the Lagrange polynomial through them ([`extrapolate`]; for an `n × n` rule
//! this is the local L2 projection onto the polynomials of degree `n − 1` per direction).
//!
//! Recovery is only computed when requested; [`recovered_points`] counts every material
//! point evaluated in the process, so a test can check that a run without a request never
//! enters this path.

use crate::arguments::arguments;
use crate::density::{Density, Measure};
use crate::interpolation::{shape_derivatives, Interpolation};
use crate::point::{as_vectors, gather};
use crate::quadrature::gauss_legendre;
use nalgebra::{Matrix3, Vector3};
use num_dual::Dual64;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A symmetric tensor `[T₁₁, T₂₂, T₃₃, T₁₂, T₁₃, T₂₃]` (tensor components).
pub type Voigt = [f64; 6];

static RECOVERED: AtomicUsize = AtomicUsize::new(0);

/// The number of material points recovered in this process so far (every call of the
/// recovery path adds its points).
pub fn recovered_points() -> usize {
    RECOVERED.load(Ordering::Relaxed)
}

/// A surface of a shell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Surface {
    /// `ζ = −1`.
    Bottom,
    /// `ζ = 0`, the midsurface.
    Middle,
    /// `ζ = 1`.
    Top,
}

impl Surface {
    /// All three, bottom to top.
    pub const ALL: [Surface; 3] = [Surface::Bottom, Surface::Middle, Surface::Top];

    /// The thickness coordinate `ζ` of the surface.
    pub fn zeta(self) -> f64 {
        match self {
            Surface::Bottom => -1.0,
            Surface::Middle => 0.0,
            Surface::Top => 1.0,
        }
    }

    /// `"bottom"`, `"middle"` or `"top"`.
    pub fn name(self) -> &'static str {
        match self {
            Surface::Bottom => "bottom",
            Surface::Middle => "middle",
            Surface::Top => "top",
        }
    }

    /// The surface of a name (`"top"`, `"middle"`, `"bottom"`).
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|x| x.name() == s)
            .ok_or_else(|| format!("unknown surface \"{s}\"; the surfaces are top, middle, bottom"))
    }
}

/// A through-thickness station of a recovery point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Station {
    /// A surface of the shell.
    Surface(Surface),
    /// The middle of layer `k` (from the bottom) of a layered section.
    Layer(usize),
}

impl Station {
    /// A short label: `top`, `middle`, `bottom`, `layer0`, `layer1`, …
    pub fn label(&self) -> String {
        match self {
            Station::Surface(s) => s.name().to_string(),
            Station::Layer(k) => format!("layer{k}"),
        }
    }
}

/// What a density reports at a point ([`Density::local_state`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalState {
    /// Green–Lagrange strain in the local frame of the reference.
    pub strain: Voigt,
    /// Second Piola–Kirchhoff stress `S = ∂ψ/∂E` in the same frame.
    pub stress: Voigt,
    /// Strain energy per unit reference volume `ψ`.
    pub energy_density: f64,
    /// The layer of the point (0 for one layer).
    pub layer: usize,
}

/// Which recovery results to compute.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecoveryRequest {
    /// The surfaces at which material points are recovered.
    pub surfaces: Vec<Surface>,
    /// Also the middle of each layer.
    pub layers: bool,
    /// Section forces `N, M, Q` by through-thickness integration.
    pub section_forces: bool,
}

impl RecoveryRequest {
    /// Whether anything is requested.
    pub fn is_empty(&self) -> bool {
        self.surfaces.is_empty() && !self.layers && !self.section_forces
    }
}

/// One recovered material point.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialPoint {
    /// Reference coordinates `(ξ, η, ζ)` in the element.
    pub xi: [f64; 3],
    /// The station through the thickness.
    pub station: Station,
    /// The layer containing the point.
    pub layer: usize,
    /// Position in the reference configuration.
    pub reference_position: [f64; 3],
    /// The local frame `[e₁ e₂ e₃]` (columns) the tensors are expressed in.
    pub frame: Matrix3<f64>,
    /// The deformation gradient `F` (global components).
    pub deformation_gradient: Matrix3<f64>,
    /// Green–Lagrange strain `E`.
    pub green_lagrange: Voigt,
    /// Second Piola–Kirchhoff stress `S`.
    pub pk2: Voigt,
    /// Strain energy per unit reference volume.
    pub energy_density: f64,
}

fn to_matrix(t: &Voigt) -> Matrix3<f64> {
    Matrix3::new(t[0], t[3], t[4], t[3], t[1], t[5], t[4], t[5], t[2])
}

fn from_matrix(m: &Matrix3<f64>) -> Voigt {
    [
        m[(0, 0)],
        m[(1, 1)],
        m[(2, 2)],
        0.5 * (m[(0, 1)] + m[(1, 0)]),
        0.5 * (m[(0, 2)] + m[(2, 0)]),
        0.5 * (m[(1, 2)] + m[(2, 1)]),
    ]
}

/// The von Mises equivalent of a stress tensor.
pub fn von_mises(s: &Voigt) -> f64 {
    let d = (s[0] - s[1]).powi(2) + (s[1] - s[2]).powi(2) + (s[2] - s[0]).powi(2);
    (0.5 * d + 3.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5])).sqrt()
}

impl MaterialPoint {
    /// The Cauchy stress `σ = F S Fᵀ / det F` in the local frame of the reference
    /// (`σ_local = Rᵀ σ R`, `S_global = R S Rᵀ`).
    pub fn cauchy(&self) -> Voigt {
        let r = &self.frame;
        let f = &self.deformation_gradient;
        let s = r * to_matrix(&self.pk2) * r.transpose();
        let sigma = f * s * f.transpose() / f.determinant();
        from_matrix(&(r.transpose() * sigma * r))
    }

    /// The von Mises stress of the Cauchy stress.
    pub fn von_mises(&self) -> f64 {
        von_mises(&self.cauchy())
    }
}

/// Section forces per unit reference length at an in-plane point (local frame of the
/// midsurface).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionForces {
    /// `[N₁₁, N₂₂, N₁₂] = ∫ S_αβ dz`.
    pub membrane: [f64; 3],
    /// `[M₁₁, M₂₂, M₁₂] = ∫ z S_αβ dz`.
    pub moment: [f64; 3],
    /// `[Q₁, Q₂] = ∫ S_α3 dz` (zero for Kirchhoff plates, whose energy has no transverse
    /// shear strain: their shear force follows from equilibrium, `Q = ∂M/∂x`).
    pub shear: [f64; 2],
}

impl SectionForces {
    /// The eight components `[N₁₁, N₂₂, N₁₂, M₁₁, M₂₂, M₁₂, Q₁, Q₂]`.
    pub fn components(&self) -> [f64; 8] {
        let (n, m, q) = (self.membrane, self.moment, self.shear);
        [n[0], n[1], n[2], m[0], m[1], m[2], q[0], q[1]]
    }
}

/// The recovery of one element.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ElementRecovery {
    /// The in-plane points `(ξ, η)` (the Gauss points of the element's in-plane rule).
    pub inplane: Vec<[f64; 2]>,
    /// The stations through the thickness, the same at every in-plane point.
    pub stations: Vec<Station>,
    /// Material points, in-plane point major: point `p`, station `s` at `p · stations + s`.
    pub points: Vec<MaterialPoint>,
    /// Section forces at each in-plane point (empty unless requested).
    pub sections: Vec<SectionForces>,
}

impl ElementRecovery {
    /// The material point at in-plane point `p` and station `s`.
    pub fn point(&self, p: usize, s: usize) -> &MaterialPoint {
        &self.points[p * self.stations.len() + s]
    }
}

/// What an energy model needs to recover its element's results.
pub struct RecoveryContext<'a> {
    /// What to compute.
    pub request: &'a RecoveryRequest,
    /// The half extents the shape functions use at a point (the nominal ones, or those of
    /// the element-specific strips).
    pub half_at: &'a dyn Fn([f64; 3]) -> [f64; 3],
    /// Reference coordinates `q₀`.
    pub q0: &'a [f64],
}

/// `ψ(x)` and `∂ψ/∂x` by forward-mode AD (one dual evaluation per argument) of a density
/// written over any scalar.
pub fn energy_gradient<const N: usize>(f: impl Fn(&[Dual64; N]) -> Dual64, x: [f64; N]) -> (f64, [f64; N]) {
    let mut g = [0.0; N];
    let mut value = 0.0;
    for (k, gk) in g.iter_mut().enumerate() {
        let args: [Dual64; N] = std::array::from_fn(|i| {
            if i == k {
                Dual64::new(x[i], 1.0)
            } else {
                Dual64::from_re(x[i])
            }
        });
        let v = f(&args);
        value = v.re;
        *gk = v.eps;
    }
    if N == 0 {
        value = f(&[Dual64::from_re(0.0); N]).re;
    }
    (value, g)
}

/// The stress conjugate to the tensor components `[E₁₁, E₂₂, E₃₃, E₁₂, E₁₃, E₂₃]` from the
/// derivatives of `ψ` over them: `S_ij = ∂ψ/∂E_ij` on the diagonal, `½ ∂ψ/∂E_ij` off it
/// (each off-diagonal component stands for two entries of the symmetric tensor).
pub fn stress_of_tensor_gradient(d: [f64; 6]) -> Voigt {
    [d[0], d[1], d[2], 0.5 * d[3], 0.5 * d[4], 0.5 * d[5]]
}

/// A density's reference data and arguments `L I + Gᵀα` at the point `xi` of an element
/// of interpolation `I` with coordinates `q` (reference `q0`, half extents `half`): what
/// the energy evaluates there, for the recovery of its strains.
pub fn arguments_at<I: Interpolation, Den: Density<N>, const N: usize>(
    density: &Den,
    xi: [f64; 3],
    half: [f64; 3],
    q0: &[f64],
    q: &[f64],
    alpha: &[f64],
) -> Result<(Den::Point, [f64; N]), String> {
    let q0v = as_vectors(q0);
    let qv = as_vectors(q);
    let kinematics = density.kinematics();
    let mut g0 = Vec::with_capacity(kinematics.len());
    let mut g = Vec::with_capacity(kinematics.len());
    // the shape functions of each distinct site, evaluated once (tying points carry several
    // kinematic vectors)
    let mut sites: Vec<([f64; 3], crate::interpolation::ShapeDerivatives<f64>)> = Vec::new();
    for kv in &kinematics {
        let site = kv.site.resolve(xi);
        let k = match sites.iter().position(|(x, _)| *x == site) {
            Some(k) => k,
            None => {
                sites.push((site, shape_derivatives::<I, f64>(site, half)));
                sites.len() - 1
            }
        };
        let b = sites[k].1.derivative(kv.derivative);
        g0.push(gather(b, &q0v));
        g.push(gather(b, &qv));
    }
    let prepared = density.prepare(xi, &g0)?;
    if prepared.invariants.len() != N {
        return Err(format!(
            "{}: {} invariants, expected {N}",
            density.name(),
            prepared.invariants.len()
        ));
    }
    let mut inv = [0.0; N];
    prepared.invariants.eval(&g, &mut inv);
    let args = arguments(density, &prepared.point, inv, alpha);
    Ok((prepared.point, args))
}

/// A change of a density's arguments at a point before its state is read (an assumed
/// strain of another term of the element replacing the compatible one): called with the
/// point `(ξ, η, ζ)` the arguments were evaluated at.
pub type Adjust<'a, P, const N: usize> = &'a dyn Fn([f64; 3], &P, &mut [f64; N]) -> Result<(), String>;

/// The distinct in-plane points `(ξ, η)` of a rule, in order of appearance.
pub fn inplane_points(points: &[[f64; 3]]) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    for p in points {
        let x = [p[0], p[1]];
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

fn has_thickness_field<I: Interpolation>() -> bool {
    I::MONOMIALS.iter().any(|m| m[2] > 0)
}

/// Reference position, frame, `F` and the normal derivative `∂R/∂ζ · e₃` at a point.
struct Geometry {
    position: Vector3<f64>,
    frame: Matrix3<f64>,
    f: Matrix3<f64>,
}

fn geometry<I: Interpolation>(
    xi: [f64; 3],
    half: [f64; 3],
    q0: &[Vector3<f64>],
    q: &[Vector3<f64>],
    frame_zeta: f64,
) -> Result<Geometry, String> {
    let thick = has_thickness_field::<I>();
    let at = if thick { xi } else { [xi[0], xi[1], 0.0] };
    let sd = shape_derivatives::<I, f64>(at, half);
    let (rx0, ry0, rx, ry) = (
        gather(&sd.n_x, q0),
        gather(&sd.n_y, q0),
        gather(&sd.n_x, q),
        gather(&sd.n_y, q),
    );
    let (d0, d) = if thick {
        (gather(&sd.n_z, q0), gather(&sd.n_z, q))
    } else {
        (rx0.cross(&ry0).normalize(), rx.cross(&ry).normalize())
    };
    let j0 = Matrix3::from_columns(&[rx0, ry0, d0]);
    let j = Matrix3::from_columns(&[rx, ry, d]);
    let j0_inv = j0
        .try_inverse()
        .ok_or_else(|| format!("singular reference gradient at {xi:?}"))?;
    // The frame the density measures its strains in: that of the point for volume
    // densities, of the midsurface below it for area densities.
    let frame_sd;
    let (fx, fy) = if frame_zeta == at[2] {
        (rx0, ry0)
    } else {
        frame_sd = shape_derivatives::<I, f64>([xi[0], xi[1], frame_zeta], half);
        (gather(&frame_sd.n_x, q0), gather(&frame_sd.n_y, q0))
    };
    let frame = crate::frame::SurfaceFrame::new(&fx, &fy)?;
    Ok(Geometry {
        position: gather(&sd.n, q0),
        frame: Matrix3::from_columns(&[frame.e1, frame.e2, frame.e3]),
        f: j * j0_inv,
    })
}

/// Recover the results of `density` (integrated over an element of interpolation `I`) at
/// the in-plane points `inplane` and the stations of the request: arguments at each point
/// ([`arguments_at`], with the enhanced parameters `alpha` and the optional `adjust`), the
/// density's [`Density::local_state`] and the element's deformation gradient. `None` if the
/// density does not support recovery.
pub fn recover_density<I: Interpolation, Den: Density<N>, const N: usize>(
    density: &Den,
    inplane: &[[f64; 2]],
    ctx: &RecoveryContext<'_>,
    q: &[f64],
    alpha: &[f64],
    adjust: Option<Adjust<'_, Den::Point, N>>,
) -> Option<Result<ElementRecovery, String>> {
    let volume = density.measure() == Measure::Volume;
    let q0v = as_vectors(ctx.q0);
    let qv = as_vectors(q);
    let state_at = |xi: [f64; 3]| -> Option<Result<(LocalState, [f64; 3]), String>> {
        let eval = if volume { xi } else { [xi[0], xi[1], 0.0] };
        let half = (ctx.half_at)(eval);
        let (point, mut args) = match arguments_at::<I, Den, N>(density, eval, half, ctx.q0, q, alpha) {
            Ok(x) => x,
            Err(e) => return Some(Err(e)),
        };
        if let Some(adjust) = adjust {
            if let Err(e) = adjust(eval, &point, &mut args) {
                return Some(Err(e));
            }
        }
        let state = density.local_state(&args, &point, xi[2])?;
        Some(Ok((state, half)))
    };
    let interfaces = density.layer_interfaces();
    let mut stations: Vec<(Station, f64)> = ctx
        .request
        .surfaces
        .iter()
        .map(|s| (Station::Surface(*s), s.zeta()))
        .collect();
    if ctx.request.layers {
        for (k, w) in interfaces.windows(2).enumerate() {
            stations.push((Station::Layer(k), 0.5 * (w[0] + w[1])));
        }
    }
    let mut out = ElementRecovery {
        inplane: inplane.to_vec(),
        stations: stations.iter().map(|s| s.0).collect(),
        points: Vec::with_capacity(inplane.len() * stations.len()),
        sections: Vec::new(),
    };
    let through = gauss_legendre(3);
    for &[x, y] in inplane {
        for &(station, zeta) in &stations {
            let xi = [x, y, zeta];
            let (state, half) = match state_at(xi)? {
                Ok(s) => s,
                Err(e) => return Some(Err(e)),
            };
            let geo = match geometry::<I>(xi, half, &q0v, &qv, if volume { zeta } else { 0.0 }) {
                Ok(g) => g,
                Err(e) => return Some(Err(e)),
            };
            out.points.push(MaterialPoint {
                xi,
                station,
                layer: state.layer,
                reference_position: geo.position.into(),
                frame: geo.frame,
                deformation_gradient: geo.f,
                green_lagrange: state.strain,
                pk2: state.stress,
                energy_density: state.energy_density,
            });
        }
        if ctx.request.section_forces {
            let mid_half = (ctx.half_at)([x, y, 0.0]);
            let mid = match geometry::<I>([x, y, 0.0], mid_half, &q0v, &qv, 0.0) {
                Ok(g) => g,
                Err(e) => return Some(Err(e)),
            };
            let e3 = mid.frame.column(2).into_owned();
            let thick = has_thickness_field::<I>();
            let mut sf = SectionForces {
                membrane: [0.0; 3],
                moment: [0.0; 3],
                shear: [0.0; 2],
            };
            for w in interfaces.windows(2) {
                let (c, h) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
                for (t, wt) in through.points.iter().zip(&through.weights) {
                    let zeta = c + h * t;
                    let xi = [x, y, zeta];
                    let (state, half) = match state_at(xi)? {
                        Ok(s) => s,
                        Err(e) => return Some(Err(e)),
                    };
                    // z and dz/dζ along the normal of the midsurface
                    let (z, dz) = if thick {
                        let sd = shape_derivatives::<I, f64>(xi, half);
                        let r = gather(&sd.n, &q0v);
                        let rz = gather(&sd.n_z, &q0v);
                        ((r - mid.position).dot(&e3), rz.dot(&e3) * half[2])
                    } else {
                        (zeta * half[2], half[2])
                    };
                    let s = state.stress;
                    let wdz = wt * h * dz;
                    for (a, k) in [(0, 0), (1, 1), (2, 3)] {
                        sf.membrane[a] += wdz * s[k];
                        sf.moment[a] += wdz * z * s[k];
                    }
                    sf.shear[0] += wdz * s[4];
                    sf.shear[1] += wdz * s[5];
                }
            }
            out.sections.push(sf);
        }
    }
    RECOVERED.fetch_add(out.points.len().max(out.sections.len()), Ordering::Relaxed);
    Some(Ok(out))
}

/// The value at `at = (ξ, η)` of the Lagrange polynomial through values given at a tensor
/// grid of in-plane points (the Gauss points of a recovery); the mean of the values if the
/// points are not a tensor grid.
pub fn extrapolate(inplane: &[[f64; 2]], values: &[f64], at: [f64; 2]) -> f64 {
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for p in inplane {
        if !xs.contains(&p[0]) {
            xs.push(p[0]);
        }
        if !ys.contains(&p[1]) {
            ys.push(p[1]);
        }
    }
    if xs.len() * ys.len() != inplane.len() || values.len() != inplane.len() || inplane.is_empty() {
        return values.iter().sum::<f64>() / values.len().max(1) as f64;
    }
    let basis = |nodes: &[f64], k: usize, t: f64| -> f64 {
        nodes
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != k)
            .fold(1.0, |acc, (_, &xj)| acc * (t - xj) / (nodes[k] - xj))
    };
    inplane.iter().zip(values).fold(0.0, |acc, (p, v)| {
        let i = xs.iter().position(|&x| x == p[0]).unwrap_or(0);
        let j = ys.iter().position(|&y| y == p[1]).unwrap_or(0);
        acc + v * basis(&xs, i, at[0]) * basis(&ys, j, at[1])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrapolation_reproduces_the_polynomials_of_the_grid() {
        let g = gauss_legendre(3);
        let mut pts = Vec::new();
        for &y in &g.points {
            for &x in &g.points {
                pts.push([x, y]);
            }
        }
        let f = |x: f64, y: f64| 1.0 + 2.0 * x - y + 0.5 * x * x * y * y - 0.3 * x * y * y;
        let v: Vec<f64> = pts.iter().map(|p| f(p[0], p[1])).collect();
        for at in [[-1.0, -1.0], [1.0, 0.3], [0.2, 1.0]] {
            assert!((extrapolate(&pts, &v, at) - f(at[0], at[1])).abs() < 1e-12);
        }
    }

    #[test]
    fn von_mises_of_uniaxial_and_pure_shear() {
        assert!((von_mises(&[3.0, 0.0, 0.0, 0.0, 0.0, 0.0]) - 3.0).abs() < 1e-15);
        assert!((von_mises(&[0.0, 0.0, 0.0, 2.0, 0.0, 0.0]) - 2.0 * 3f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn energy_gradient_is_exact_for_a_quadratic() {
        let (v, g) = energy_gradient(|x: &[Dual64; 2]| x[0] * x[0] * 3.0 + x[0] * x[1], [2.0, 5.0]);
        assert_eq!(v, 22.0);
        assert_eq!(g, [17.0, 2.0]);
    }
}
