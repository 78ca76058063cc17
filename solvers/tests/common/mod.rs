//! Mock `StaticSystem`s for the solver tests.
#![allow(dead_code)]

use ancf_core::system::{AssemblyTimings, SparsityPattern, StaticSystem, SystemError};

/// A symmetric CSR pattern with the given off-diagonal entries (symmetrized) and the full
/// diagonal.
pub fn pattern_from_entries(n: usize, entries: impl IntoIterator<Item = (usize, usize)>) -> SparsityPattern {
    let mut rows: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
    for (i, j) in entries {
        rows[i].push(j);
        rows[j].push(i);
    }
    let mut row_ptr = vec![0];
    let mut col_idx = Vec::new();
    for mut r in rows {
        r.sort_unstable();
        r.dedup();
        col_idx.extend(r);
        row_ptr.push(col_idx.len());
    }
    SparsityPattern { n, row_ptr, col_idx }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `r(u, λ) = K (u − u₀) − λ f` with a constant symmetric `K`.
#[derive(Clone, Debug)]
pub struct LinearSystem {
    pub pattern: SparsityPattern,
    pub values: Vec<f64>,
    pub f: Vec<f64>,
    pub u0: Vec<f64>,
}

impl LinearSystem {
    /// From entries `(i, j, v)`; an off-diagonal entry is added to both `(i, j)` and
    /// `(j, i)`; duplicates are summed.
    pub fn from_triplets(n: usize, triplets: &[(usize, usize, f64)], f: Vec<f64>, u0: Vec<f64>) -> Self {
        let pattern = pattern_from_entries(n, triplets.iter().map(|&(i, j, _)| (i, j)));
        let mut values = vec![0.0; pattern.nnz()];
        for &(i, j, v) in triplets {
            let p = pattern.find(i, j).expect("in pattern");
            values[p] += v;
            if i != j {
                let q = pattern.find(j, i).expect("in pattern");
                values[q] += v;
            }
        }
        Self {
            pattern,
            values,
            f,
            u0,
        }
    }

    /// Dense copy of `K`.
    pub fn dense(&self) -> nalgebra::DMatrix<f64> {
        let n = self.pattern.n;
        let mut m = nalgebra::DMatrix::zeros(n, n);
        for i in 0..n {
            for k in self.pattern.row_ptr[i]..self.pattern.row_ptr[i + 1] {
                m[(i, self.pattern.col_idx[k])] = self.values[k];
            }
        }
        m
    }

    pub fn matvec(&self, x: &[f64]) -> Vec<f64> {
        let p = &self.pattern;
        (0..p.n)
            .map(|i| {
                (p.row_ptr[i]..p.row_ptr[i + 1])
                    .map(|k| self.values[k] * x[p.col_idx[k]])
                    .sum()
            })
            .collect()
    }
}

impl StaticSystem for LinearSystem {
    fn n_unknowns(&self) -> usize {
        self.pattern.n
    }
    fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }
    fn initial_unknowns(&self) -> Vec<f64> {
        self.u0.clone()
    }
    fn residual(&self, u: &[f64], lambda: f64, r: &mut [f64]) -> Result<(), SystemError> {
        let d: Vec<f64> = u.iter().zip(&self.u0).map(|(a, b)| a - b).collect();
        let kd = self.matvec(&d);
        for i in 0..r.len() {
            r[i] = kd[i] - lambda * self.f[i];
        }
        Ok(())
    }
    fn residual_and_tangent(
        &self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        k_values: &mut [f64],
    ) -> Result<AssemblyTimings, SystemError> {
        self.residual(u, lambda, r)?;
        k_values.copy_from_slice(&self.values);
        Ok(AssemblyTimings::default())
    }
    fn energy(&self, u: &[f64]) -> Result<f64, SystemError> {
        let d: Vec<f64> = u.iter().zip(&self.u0).map(|(a, b)| a - b).collect();
        let kd = self.matvec(&d);
        Ok(0.5 * d.iter().zip(&kd).map(|(a, b)| a * b).sum::<f64>())
    }
    fn load_norm(&self) -> f64 {
        norm(&self.f)
    }
}

/// A 1-D chain of nonlinear (hardening) springs `N(e) = kᵢ e + c e³`, `e = uᵢ − uᵢ₋₁`.
/// Grounded: spring 0 ties node 0 to the ground; otherwise the chain floats (singular).
/// With `e_max`, an elongation beyond it makes the residual fail (degenerate state).
#[derive(Clone, Debug)]
pub struct SpringChain {
    pub k: Vec<f64>,
    pub c: f64,
    pub load: Vec<f64>,
    pub grounded: bool,
    pub e_max: Option<f64>,
    pub pattern: SparsityPattern,
    /// Declare the tangent independent of the load factor (true of the chain, whose end
    /// load is dead, but not claimed by default), so that a Newton solve may reuse the
    /// converged state's factorization for the next load step.
    pub claims_dead_loads: bool,
}

impl SpringChain {
    /// `n` nodes, `kᵢ = 1 + 0.5 sin(i)` (or uniform `k`), end load `f_end`.
    pub fn new(n: usize, varied: bool, c: f64, f_end: f64) -> Self {
        let k = (0..n)
            .map(|i| if varied { 1.0 + 0.5 * (i as f64).sin() } else { 1.0 })
            .collect();
        let mut load = vec![0.0; n];
        load[n - 1] = f_end;
        Self {
            k,
            c,
            load,
            grounded: true,
            e_max: None,
            pattern: pattern_from_entries(n, (1..n).map(|i| (i - 1, i))),
            claims_dead_loads: false,
        }
    }

    fn springs(&self) -> impl Iterator<Item = (Option<usize>, usize, f64)> + '_ {
        let first = if self.grounded { 0 } else { 1 };
        (first..self.k.len()).map(|i| (i.checked_sub(1), i, self.k[i]))
    }

    fn elongation(u: &[f64], a: Option<usize>, b: usize) -> f64 {
        u[b] - a.map_or(0.0, |a| u[a])
    }

    fn check(&self, e: f64, i: usize) -> Result<(), SystemError> {
        if let Some(m) = self.e_max {
            if e.abs() > m {
                return Err(SystemError {
                    message: format!("spring {i}: elongation {e} beyond {m} (degenerate)"),
                });
            }
        }
        Ok(())
    }

    /// Elongation of spring `i` at load factor `λ` for the end load (all springs carry
    /// the same force): the root of `kᵢ e + c e³ = λ F`.
    pub fn exact_elongation(&self, i: usize, lambda: f64) -> f64 {
        let f = lambda * self.load[self.load.len() - 1];
        let mut e = 0.0;
        for _ in 0..100 {
            let g = self.k[i] * e + self.c * e * e * e - f;
            e -= g / (self.k[i] + 3.0 * self.c * e * e);
        }
        e
    }
}

impl StaticSystem for SpringChain {
    fn n_unknowns(&self) -> usize {
        self.k.len()
    }
    fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }
    fn initial_unknowns(&self) -> Vec<f64> {
        vec![0.0; self.k.len()]
    }
    fn residual(&self, u: &[f64], lambda: f64, r: &mut [f64]) -> Result<(), SystemError> {
        for (ri, li) in r.iter_mut().zip(&self.load) {
            *ri = -lambda * li;
        }
        for (a, b, k) in self.springs() {
            let e = Self::elongation(u, a, b);
            self.check(e, b)?;
            let force = k * e + self.c * e * e * e;
            r[b] += force;
            if let Some(a) = a {
                r[a] -= force;
            }
        }
        Ok(())
    }
    fn residual_and_tangent(
        &self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        kv: &mut [f64],
    ) -> Result<AssemblyTimings, SystemError> {
        self.residual(u, lambda, r)?;
        kv.iter_mut().for_each(|v| *v = 0.0);
        let p = &self.pattern;
        let pos = |i: usize, j: usize| {
            p.find(i, j).ok_or_else(|| SystemError {
                message: format!("({i}, {j}) not in pattern"),
            })
        };
        for (a, b, k) in self.springs() {
            let e = Self::elongation(u, a, b);
            let kt = k + 3.0 * self.c * e * e;
            kv[pos(b, b)?] += kt;
            if let Some(a) = a {
                kv[pos(a, a)?] += kt;
                kv[pos(a, b)?] -= kt;
                kv[pos(b, a)?] -= kt;
            }
        }
        Ok(AssemblyTimings::default())
    }
    fn energy(&self, u: &[f64]) -> Result<f64, SystemError> {
        Ok(self
            .springs()
            .map(|(a, b, k)| {
                let e = Self::elongation(u, a, b);
                0.5 * k * e * e + 0.25 * self.c * e.powi(4)
            })
            .sum())
    }
    fn load_norm(&self) -> f64 {
        norm(&self.load)
    }
    fn tangent_depends_on_load_factor(&self) -> bool {
        !self.claims_dead_loads
    }
}

/// The shallow von Mises truss: two bars from the supports `(∓a, 0)` to the apex, initially
/// at `(0, h)`; unknowns are the apex coordinates (absolute, like ANCF positions); a
/// downward load `P` at the apex. Green–Lagrange strain, energy `EA l₀ ε² / 2` per bar.
/// Load–deflection curve `P(y) = EA (h² − y²) y / l₀³`, limit load
/// `P_lim = 2 EA h³ / (3√3 l₀³)` at `y = h/√3`.
#[derive(Clone, Debug)]
pub struct VonMisesTruss {
    pub a: f64,
    pub h: f64,
    pub ea: f64,
    pub p: f64,
    pub pattern: SparsityPattern,
}

impl VonMisesTruss {
    pub fn new(a: f64, h: f64, ea: f64, p: f64) -> Self {
        Self {
            a,
            h,
            ea,
            p,
            pattern: pattern_from_entries(2, [(0, 1)]),
        }
    }
    pub fn l0(&self) -> f64 {
        (self.a * self.a + self.h * self.h).sqrt()
    }
    pub fn limit_load(&self) -> f64 {
        2.0 * self.ea * self.h.powi(3) / (3.0 * 3f64.sqrt() * self.l0().powi(3))
    }
    /// The load carried at apex height `y` on the symmetric path.
    pub fn load_at(&self, y: f64) -> f64 {
        self.ea * (self.h * self.h - y * y) * y / self.l0().powi(3)
    }
    fn bars(&self, u: &[f64]) -> [([f64; 2], f64); 2] {
        let l0sq = self.l0() * self.l0();
        let mut out = [([0.0; 2], 0.0); 2];
        for (o, sx) in out.iter_mut().zip([-self.a, self.a]) {
            let d = [u[0] - sx, u[1]];
            let eps = (d[0] * d[0] + d[1] * d[1] - l0sq) / (2.0 * l0sq);
            *o = (d, eps);
        }
        out
    }
}

impl StaticSystem for VonMisesTruss {
    fn n_unknowns(&self) -> usize {
        2
    }
    fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }
    fn initial_unknowns(&self) -> Vec<f64> {
        vec![0.0, self.h]
    }
    fn residual(&self, u: &[f64], lambda: f64, r: &mut [f64]) -> Result<(), SystemError> {
        let s = self.ea / self.l0();
        r[0] = 0.0;
        r[1] = lambda * self.p;
        for (d, eps) in self.bars(u) {
            r[0] += s * eps * d[0];
            r[1] += s * eps * d[1];
        }
        Ok(())
    }
    fn residual_and_tangent(
        &self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        kv: &mut [f64],
    ) -> Result<AssemblyTimings, SystemError> {
        self.residual(u, lambda, r)?;
        let s = self.ea / self.l0();
        let l0sq = self.l0() * self.l0();
        kv.iter_mut().for_each(|v| *v = 0.0);
        for (d, eps) in self.bars(u) {
            for i in 0..2 {
                for j in 0..2 {
                    let v = s * (d[i] * d[j] / l0sq + if i == j { eps } else { 0.0 });
                    kv[2 * i + j] += v; // full 2×2 pattern: row-major positions
                }
            }
        }
        Ok(AssemblyTimings::default())
    }
    fn energy(&self, u: &[f64]) -> Result<f64, SystemError> {
        Ok(self
            .bars(u)
            .iter()
            .map(|(_, e)| 0.5 * self.ea * self.l0() * e * e)
            .sum())
    }
    fn load_norm(&self) -> f64 {
        self.p.abs()
    }
}

/// A 9-point-stencil grid matrix with `dofs` unknowns per node: SPD (weighted graph
/// Laplacian plus a diagonal shift) minus `sigma · I`.
pub fn grid(nx: usize, ny: usize, dofs: usize, sigma: f64) -> LinearSystem {
    let node = |i: usize, j: usize| i * ny + j;
    let n = nx * ny * dofs;
    let mut t = Vec::new();
    let mut w = 0.0_f64;
    for i in 0..nx {
        for j in 0..ny {
            for di in 0..=1usize {
                for dj in [-1i64, 0, 1] {
                    let (ii, jj) = (i + di, j as i64 + dj);
                    if (di == 0 && dj <= 0) || ii >= nx || jj < 0 || jj >= ny as i64 {
                        continue;
                    }
                    let (a, b) = (node(i, j), node(ii, jj as usize));
                    for d in 0..dofs {
                        w += 0.37;
                        let kk = 1.0 + 0.5 * w.sin();
                        let (p, q) = (a * dofs + d, b * dofs + d);
                        t.push((p, p, kk));
                        t.push((q, q, kk));
                        t.push((p, q, -kk));
                    }
                    if dofs > 1 {
                        // couple the first two dofs across the edge
                        t.push((a * dofs, b * dofs + 1, 0.1));
                        t.push((a * dofs, a * dofs, 0.1));
                        t.push((b * dofs + 1, b * dofs + 1, 0.1));
                    }
                }
            }
        }
    }
    for p in 0..n {
        t.push((p, p, 0.05 - sigma));
    }
    let f = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
    LinearSystem::from_triplets(n, &t, f, vec![0.0; n])
}
