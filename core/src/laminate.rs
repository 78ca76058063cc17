//! Orthotropic linear elastic materials and layered (laminated) sections.
//!
//! A layer is an orthotropic material (axes 1, 2 in the layer, 3 along the normal) of a
//! given thickness whose axis 1 makes the *fibre angle* `θ` with the local axis `e₁` of the
//! reference surface, about the normal `e₃` (the convention of Chrono's
//! `ChElementShellANCF_3423/3443` `AddLayer(thickness, theta, material)`).
//!
//! The compliance in the material axes, Voigt order `[11, 22, 33, 12, 13, 23]` with
//! engineering shear strains `γ_ij = 2 E_ij` (Jones, *Mechanics of Composite Materials*,
//! 2nd ed., eq. 2.52):
//!
//! ```text
//!     ⎡ 1/E₁     −ν₂₁/E₂  −ν₃₁/E₃                      ⎤
//! S = ⎢ −ν₁₂/E₁  1/E₂     −ν₃₂/E₃                      ⎥    ν_ji / E_j = ν_ij / E_i
//!     ⎢ −ν₁₃/E₁  −ν₂₃/E₂  1/E₃                         ⎥
//!     ⎣                            1/G₁₂  1/G₁₃  1/G₂₃ ⎦
//! ```
//!
//! and the stiffness `C = S⁻¹` gives the energy density `ψ = ½ εᵀ C ε`. The material is
//! admissible when `S` is positive definite (Jones, Section 2.4: `E_i, G_ij > 0`,
//! `|ν_ij| < √(E_i/E_j)` and `det S > 0`); isotropy is the special case
//! `E_i = E`, `ν_ij = ν`, `G_ij = E/(2(1+ν))`.
//!
//! In the local frame of the surface, a layer at angle `θ` has `C_local = Tᵀ C T` with `T`
//! the (engineering-strain) transformation of the local strain to the material axes
//! ([`rotate_about_normal`]).

use serde::{Deserialize, Serialize};

/// Voigt index pairs of `[11, 22, 33, 12, 13, 23]`.
const VOIGT: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// An orthotropic linear elastic material in its axes (1, 2 in the layer, 3 the normal).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Orthotropic {
    /// Young's moduli `[E₁, E₂, E₃]`.
    pub young: [f64; 3],
    /// Poisson's ratios `[ν₁₂, ν₁₃, ν₂₃]` (`ν_ij`: contraction along `j` under stress along `i`).
    pub poisson: [f64; 3],
    /// Shear moduli `[G₁₂, G₁₃, G₂₃]`.
    pub shear: [f64; 3],
}

impl Orthotropic {
    /// A validated orthotropic material ([`Orthotropic::validate`]).
    pub fn new(young: [f64; 3], poisson: [f64; 3], shear: [f64; 3]) -> Result<Self, String> {
        let m = Self {
            young,
            poisson,
            shear,
        };
        m.validate()?;
        Ok(m)
    }

    /// The isotropic material `E, ν` as an orthotropic one (`G = E/(2(1+ν))`).
    pub fn isotropic(young: f64, poisson: f64) -> Self {
        let g = young / (2.0 * (1.0 + poisson));
        Self {
            young: [young; 3],
            poisson: [poisson; 3],
            shear: [g; 3],
        }
    }

    /// Check that every constant is finite, the moduli are positive and the compliance is
    /// positive definite; the error names the offending constant or condition.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in ["E1", "E2", "E3"].iter().zip(self.young) {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("orthotropic {name} must be positive and finite, got {v}"));
            }
        }
        for (name, v) in ["G12", "G13", "G23"].iter().zip(self.shear) {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("orthotropic {name} must be positive and finite, got {v}"));
            }
        }
        for (name, v) in ["nu12", "nu13", "nu23"].iter().zip(self.poisson) {
            if !v.is_finite() {
                return Err(format!("orthotropic {name} must be finite, got {v}"));
            }
        }
        // Leading minors of the normal block of S (scaled by the moduli): 1 − ν₁₂ ν₂₁ > 0
        // and det > 0 (Jones, eq. 2.71–2.73).
        let [e1, e2, e3] = self.young;
        let [n12, n13, n23] = self.poisson;
        let (n21, n31, n32) = (n12 * e2 / e1, n13 * e3 / e1, n23 * e3 / e2);
        let m2 = 1.0 - n12 * n21;
        if m2 <= 0.0 {
            return Err(format!(
                "orthotropic compliance is not positive definite: 1 - nu12 nu21 = {m2:.3e} <= 0 \
                 (need |nu12| < sqrt(E1/E2) = {:.4})",
                (e1 / e2).sqrt()
            ));
        }
        let det = 1.0 - n12 * n21 - n23 * n32 - n13 * n31 - 2.0 * n21 * n32 * n13;
        if det <= 0.0 {
            return Err(format!(
                "orthotropic compliance is not positive definite: \
                 1 - nu12 nu21 - nu23 nu32 - nu13 nu31 - 2 nu21 nu32 nu13 = {det:.3e} <= 0"
            ));
        }
        Ok(())
    }

    /// The compliance `S` (module docs), Voigt order `[11, 22, 33, 12, 13, 23]`,
    /// engineering shear strains.
    pub fn compliance(&self) -> [[f64; 6]; 6] {
        let [e1, e2, e3] = self.young;
        let [n12, n13, n23] = self.poisson;
        let mut s = [[0.0; 6]; 6];
        s[0][0] = 1.0 / e1;
        s[1][1] = 1.0 / e2;
        s[2][2] = 1.0 / e3;
        s[0][1] = -n12 / e1;
        s[1][0] = s[0][1];
        s[0][2] = -n13 / e1;
        s[2][0] = s[0][2];
        s[1][2] = -n23 / e2;
        s[2][1] = s[1][2];
        for k in 0..3 {
            s[3 + k][3 + k] = 1.0 / self.shear[k];
        }
        s
    }

    /// The three-dimensional stiffness `C = S⁻¹` (Voigt order of [`Orthotropic::compliance`]).
    pub fn stiffness(&self) -> [[f64; 6]; 6] {
        let s = self.compliance();
        let [a, b, c, d, e, f] = [s[0][0], s[1][1], s[2][2], s[0][1], s[0][2], s[1][2]];
        // the inverse of the symmetric normal block by cofactors
        let det = a * (b * c - f * f) - d * (d * c - f * e) + e * (d * f - b * e);
        let inv = [
            [b * c - f * f, e * f - d * c, d * f - b * e],
            [e * f - d * c, a * c - e * e, d * e - a * f],
            [d * f - b * e, d * e - a * f, a * b - d * d],
        ];
        let mut k = [[0.0; 6]; 6];
        for i in 0..3 {
            for j in 0..3 {
                k[i][j] = inv[i][j] / det;
            }
            k[3 + i][3 + i] = self.shear[i];
        }
        k
    }

    /// The *decoupled* stiffness of a layer (thesis eq. 17.49 applied to the layer): plane
    /// stress for `[11, 22, 12]` (the reduced stiffness `Q = (S restricted to 11, 22, 12)⁻¹`,
    /// Jones eq. 2.61), `κ G₁₃`, `κ G₂₃` for the transverse shears and `E₃` for `E₃₃`,
    /// without coupling between the groups.
    pub fn decoupled_stiffness(&self, kappa: f64) -> [[f64; 6]; 6] {
        let [e1, e2, e3] = self.young;
        let n12 = self.poisson[0];
        let n21 = n12 * e2 / e1;
        let den = 1.0 - n12 * n21;
        let mut k = [[0.0; 6]; 6];
        k[0][0] = e1 / den;
        k[1][1] = e2 / den;
        k[0][1] = n12 * e2 / den;
        k[1][0] = k[0][1];
        k[3][3] = self.shear[0];
        k[2][2] = e3;
        k[4][4] = kappa * self.shear[1];
        k[5][5] = kappa * self.shear[2];
        k
    }
}

/// `C_local = Tᵀ C T` for material axes rotated by `angle` (radians) about the normal from
/// the local axes: `T` maps a local engineering strain to the material axes,
/// `E_m = Qᵀ E_local Q` with `Q = [a₁ a₂ e₃]`, `a₁ = (cos θ, sin θ, 0)`.
pub fn rotate_about_normal(c: &[[f64; 6]; 6], angle: f64) -> [[f64; 6]; 6] {
    let (s, co) = angle.sin_cos();
    let q = [[co, -s, 0.0], [s, co, 0.0], [0.0, 0.0, 1.0]];
    // column `l` of T: the material-axes engineering strain of the local unit strain `l`
    let mut t = [[0.0; 6]; 6];
    for (l, &(p, r)) in VOIGT.iter().enumerate() {
        // the tensor of the engineering unit strain: E_pr = E_rp = ½ off the diagonal
        let v = if p == r { 1.0 } else { 0.5 };
        for (m, &(i, j)) in VOIGT.iter().enumerate() {
            // (Qᵀ E Q)_ij = Σ Q_ai E_ab Q_bj
            let mut e = q[p][i] * q[r][j] * v;
            if p != r {
                e += q[r][i] * q[p][j] * v;
            }
            t[m][l] = if i == j { e } else { 2.0 * e };
        }
    }
    let mut out = [[0.0; 6]; 6];
    for a in 0..6 {
        for b in 0..6 {
            let mut acc = 0.0;
            for m in 0..6 {
                for n in 0..6 {
                    acc += t[m][a] * c[m][n] * t[n][b];
                }
            }
            out[a][b] = acc;
        }
    }
    out
}

/// One layer of a section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layer {
    /// Thickness of the layer.
    pub thickness: f64,
    /// Fibre angle `θ` (radians) of the material axis 1 from the local axis `e₁` about the normal.
    pub angle: f64,
    /// The material.
    pub material: Orthotropic,
}

/// A layered section: layers listed from the bottom (`ζ = −1`) to the top (`ζ = +1`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Section {
    /// The layers, bottom to top.
    pub layers: Vec<Layer>,
}

impl Section {
    /// A validated section: at least one layer, positive finite thicknesses and angles,
    /// admissible materials; the error names the layer.
    pub fn new(layers: Vec<Layer>) -> Result<Self, String> {
        if layers.is_empty() {
            return Err("a layered section needs at least one layer".into());
        }
        for (k, l) in layers.iter().enumerate() {
            if !(l.thickness.is_finite() && l.thickness > 0.0) {
                return Err(format!(
                    "layer {k}: thickness must be positive and finite, got {}",
                    l.thickness
                ));
            }
            if !l.angle.is_finite() {
                return Err(format!("layer {k}: fibre angle must be finite, got {}", l.angle));
            }
            l.material.validate().map_err(|e| format!("layer {k}: {e}"))?;
        }
        Ok(Self { layers })
    }

    /// The total thickness `Σ t_k`.
    pub fn thickness(&self) -> f64 {
        self.layers.iter().map(|l| l.thickness).sum()
    }

    /// The layer interfaces in the thickness coordinate `ζ ∈ [−1, 1]`: `n + 1` values from
    /// `−1` to `1`, `ζ_k = −1 + 2 Σ_{j<k} t_j / h`.
    pub fn interfaces(&self) -> Vec<f64> {
        let h = self.thickness();
        let mut z = vec![-1.0];
        let mut acc = 0.0;
        for (k, l) in self.layers.iter().enumerate() {
            acc += l.thickness;
            z.push(if k + 1 == self.layers.len() {
                1.0
            } else {
                -1.0 + 2.0 * acc / h
            });
        }
        z
    }

    /// The local stiffness of each layer, `Tᵀ C T` of its material (`stiffness` picks the
    /// 3-D or the decoupled matrix).
    pub fn local_stiffness(&self, stiffness: impl Fn(&Orthotropic) -> [[f64; 6]; 6]) -> Vec<[[f64; 6]; 6]> {
        self.layers
            .iter()
            .map(|l| rotate_about_normal(&stiffness(&l.material), l.angle))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat_mul(a: &[[f64; 6]; 6], b: &[[f64; 6]; 6]) -> [[f64; 6]; 6] {
        let mut c = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..6 {
                c[i][j] = (0..6).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    }

    #[test]
    fn stiffness_inverts_the_compliance() {
        let m = Orthotropic::new([177e3, 10.8e3, 9e3], [0.27, 0.3, 0.45], [7.6e3, 7.1e3, 3e3]).unwrap();
        let p = mat_mul(&m.stiffness(), &m.compliance());
        for (i, row) in p.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((v - e).abs() < 1e-13, "({i}, {j}) = {v}");
            }
        }
    }

    #[test]
    fn isotropic_stiffness_is_lame() {
        let (e, nu) = (2.1e11, 0.3);
        let c = Orthotropic::isotropic(e, nu).stiffness();
        let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        let mu = e / (2.0 * (1.0 + nu));
        assert!((c[0][0] - (lambda + 2.0 * mu)).abs() < 1e-12 * e);
        assert!((c[0][1] - lambda).abs() < 1e-12 * e);
        assert!((c[4][4] - mu).abs() < 1e-12 * e);
    }

    #[test]
    fn rotation_by_a_right_angle_swaps_the_axes() {
        let m = Orthotropic::new([177e3, 10.8e3, 9e3], [0.27, 0.3, 0.45], [7.6e3, 7.1e3, 3e3]).unwrap();
        let c = rotate_about_normal(&m.stiffness(), std::f64::consts::FRAC_PI_2);
        let k = m.stiffness();
        assert!((c[0][0] - k[1][1]).abs() < 1e-10 * k[0][0]);
        assert!((c[1][1] - k[0][0]).abs() < 1e-10 * k[0][0]);
        assert!((c[4][4] - k[5][5]).abs() < 1e-10 * k[0][0]);
        // an isotropic material is invariant
        let iso = Orthotropic::isotropic(1.0, 0.25).stiffness();
        let r = rotate_about_normal(&iso, 0.7);
        for i in 0..6 {
            for j in 0..6 {
                assert!((r[i][j] - iso[i][j]).abs() < 1e-14, "({i}, {j})");
            }
        }
    }

    #[test]
    fn inadmissible_materials_are_refused() {
        let e = Orthotropic::new([1.0, 100.0, 1.0], [0.2, 0.3, 0.3], [1.0; 3]).unwrap_err();
        assert!(e.contains("nu12"), "{e}");
        let e = Orthotropic::new([1.0, 1.0, 1.0], [0.3; 3], [1.0, -1.0, 1.0]).unwrap_err();
        assert!(e.contains("G13"), "{e}");
        let e = Orthotropic::new([1.0, 1.0, 1.0], [0.6; 3], [1.0; 3]).unwrap_err();
        assert!(e.contains("positive definite"), "{e}");
        let e = Section::new(vec![]).unwrap_err();
        assert!(e.contains("at least one"), "{e}");
    }
}
