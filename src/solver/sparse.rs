//! Sparse matrices on a pattern built once, and a scaled sparse LU.
//!
//! DESIGN: the pattern (CSC over the free unknowns) is built once from the
//! element connectivity. Each element has a table of positions in the
//! value array, so assembly writes straight into faer's storage without
//! triplets. The LU is faer's, with its symbolic analysis (COLAMD ordering)
//! done once per pattern. Before factorizing, rows and columns are scaled
//! by 1/sqrt|a_ii|: in SI units the u and p blocks differ by ~1e20, and
//! pivoting alone does not make that harmless. Every solve is checked by its
//! residual and refined once. A solve that stays inaccurate is an error,
//! never a silent answer.

use crate::error::{Error, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LdltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Par, Side};

/// Free unknowns below which LDLᵀ factors on one thread (see its use):
/// between the default mesh's 8.5k and the 29k cylinder's 24.6k.
const SEQUENTIAL_LDLT_BELOW: usize = 20_000;

/// Which factorization the Newton solver uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearKind {
    /// sparse LU (COLAMD, partial pivoting) of the consistent tangent
    Lu,
    /// sparse LDLᵀ (AMD, no pivoting) of a symmetric, quasi-definite
    /// approximation of the tangent: a quasi-Newton method
    Ldlt,
    /// PETSc's FGMRES with a Schur field split and AMG, on the consistent
    /// tangent (needs the cargo feature `petsc`; see `solver::petsc`)
    Petsc,
}

/// A square CSC pattern with values.
pub struct SparseMatrix {
    pub n: usize,
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
    pub values: Vec<f64>,
    symbolic: SymbolicSparseColMat<usize>,
}

impl SparseMatrix {
    /// Build the pattern from the sets of coupled unknowns (one per element).
    pub fn from_cliques(n: usize, cliques: &[Vec<usize>]) -> Self {
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for c in cliques {
            for &j in c {
                cols[j].extend_from_slice(c);
            }
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for col in cols.iter_mut() {
            col.sort_unstable();
            col.dedup();
            row_idx.extend_from_slice(col);
            col_ptr.push(row_idx.len());
        }
        let symbolic =
            SymbolicSparseColMat::new_checked(n, n, col_ptr.clone(), None, row_idx.clone());
        let nnz = row_idx.len();
        Self {
            n,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
            symbolic,
        }
    }

    /// Position of `(row, col)` in `values`.
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        let s = &self.row_idx[self.col_ptr[col]..self.col_ptr[col + 1]];
        s.binary_search(&row).ok().map(|k| self.col_ptr[col] + k)
    }

    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// `y = A x`
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        self.mul_values(&self.values, x, y);
    }

    /// `y = A x` with `values` in place of the matrix's own (same pattern).
    pub fn mul_values(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..self.n {
            for k in self.col_ptr[j]..self.col_ptr[j + 1] {
                y[self.row_idx[k]] += values[k] * x[j];
            }
        }
    }

    fn diagonal(&self) -> Vec<f64> {
        (0..self.n)
            .map(|j| self.position(j, j).map_or(0.0, |k| self.values[k]))
            .collect()
    }
}

/// Factorization counters and timings for the log and the benchmark.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct LinearStats {
    pub factorizations: usize,
    pub solves: usize,
    pub factor_seconds: f64,
    pub solve_seconds: f64,
    /// Krylov iterations over all solves (0 for the direct solvers)
    pub krylov_iterations: usize,
    /// LDLᵀ: the fill-reducing ordering kept and its factor's stored
    /// values ("" and 0 for the other solvers)
    pub ordering: &'static str,
    pub factor_nonzeros: usize,
}

/// The scaled LU of one matrix.
pub struct ScaledLu {
    symbolic: Option<SymbolicLu<usize>>,
    lu: Option<Lu<usize, f64>>,
    /// LDLᵀ: the symbolic factor and its values
    cholesky: Option<SymbolicCholesky<usize>>,
    l_values: Vec<f64>,
    /// LDLᵀ: the expected sign of each pivot (+1 for u, −1 for p)
    pub signs: Vec<i8>,
    /// LDLᵀ: the point of each unknown (for nested dissection; empty: AMD)
    pub points: Vec<[f64; 3]>,
    /// the factorization to use (LU if unset)
    pub kind: Option<LinearKind>,
    scale: Vec<f64>,
    /// `D A D` of the matrix factored last: the residual check and the
    /// refinement are against it, not against a newer tangent the caller
    /// may hold (see [`ScaledLu::solve`])
    scaled: Vec<f64>,
    pub stats: LinearStats,
}

impl Default for ScaledLu {
    fn default() -> Self {
        Self {
            symbolic: None,
            lu: None,
            cholesky: None,
            l_values: Vec::new(),
            signs: Vec::new(),
            points: Vec::new(),
            kind: None,
            scale: Vec::new(),
            scaled: Vec::new(),
            stats: LinearStats::default(),
        }
    }
}

impl ScaledLu {
    /// Factor `D A D` with `D = diag(1/sqrt|a_ii|)`.
    pub fn factor(&mut self, a: &SparseMatrix) -> Result<()> {
        let clock = std::time::Instant::now();
        self.scale = a
            .diagonal()
            .iter()
            .map(|&d| {
                if d.abs() > 0.0 && d.is_finite() {
                    1.0 / d.abs().sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        self.scaled.resize(a.values.len(), 0.0);
        for j in 0..a.n {
            for k in a.col_ptr[j]..a.col_ptr[j + 1] {
                self.scaled[k] = a.values[k] * self.scale[a.row_idx[k]] * self.scale[j];
            }
        }
        if self.scaled.iter().any(|v| !v.is_finite()) {
            return Err(Error::LinearSolve(
                "the tangent matrix has non-finite entries".into(),
            ));
        }
        let mat = SparseColMatRef::new(a.symbolic.as_ref(), &self.scaled);
        match self.kind.unwrap_or(LinearKind::Lu) {
            LinearKind::Lu | LinearKind::Petsc => {
                if self.symbolic.is_none() {
                    self.symbolic = Some(
                        SymbolicLu::try_new(a.symbolic.as_ref())
                            .map_err(|e| Error::LinearSolve(format!("symbolic LU: {e:?}")))?,
                    );
                }
                let symbolic = self.symbolic.clone().expect("set above");
                self.lu = Some(Lu::try_new_with_symbolic(symbolic, mat).map_err(|e| Error::LinearSolve(format!("numeric LU: {e:?} (singular tangent: check that the boundary conditions fix rigid motions)")))?);
            }
            LinearKind::Ldlt => {
                if self.cholesky.is_none() {
                    let (sym, ordering) = self.symbolic_ldlt(a)?;
                    self.stats.ordering = ordering;
                    self.stats.factor_nonzeros = sym.len_val();
                    self.l_values = vec![0.0; sym.len_val()];
                    self.cholesky = Some(sym);
                }
                let sym = self.cholesky.as_ref().expect("set above");
                // Measured on 2 cores (README, *Threads*): faer's parallel
                // numeric LDLᵀ took 1.3–1.6 s against 0.8 s sequential for
                // 35 factorizations at 8.5k free unknowns. At 25k (the 29k
                // cylinder's first 2 s, 9 factorizations with nested
                // dissection, six alternated pairs) it took 3.8 s against
                // 4.2 s, once the assembly around it had become cheaper.
                let par = if a.n < SEQUENTIAL_LDLT_BELOW {
                    Par::Seq
                } else {
                    faer::get_global_parallelism()
                };
                let mut buf = MemBuffer::try_new(
                    sym.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
                )
                .map_err(|_| Error::LinearSolve("out of memory for LDLᵀ".into()))?;
                // Quasi-definite: pivots keep the signs of the diagonal
                // (+ for u, − for p); a pivot that loses its sign is
                // regularised and the refinement in `solve` corrects it.
                let reg = LdltRegularization {
                    dynamic_regularization_signs: if self.signs.is_empty() {
                        None
                    } else {
                        Some(&self.signs)
                    },
                    dynamic_regularization_delta: 1e-12,
                    dynamic_regularization_epsilon: 1e-14,
                };
                sym.factorize_numeric_ldlt(
                    &mut self.l_values,
                    mat,
                    Side::Upper,
                    reg,
                    par,
                    MemStack::new(&mut buf),
                    Default::default(),
                )
                .map_err(|e| Error::LinearSolve(format!("numeric LDLᵀ: {e:?}")))?;
            }
        }
        self.stats.factorizations += 1;
        self.stats.factor_seconds += clock.elapsed().as_secs_f64();
        Ok(())
    }

    /// The symbolic LDLᵀ of `a`'s pattern with the smaller factor of AMD
    /// and nested dissection (when the unknowns' points are known). Both
    /// analyses and the ordering cost about one numeric factorization
    /// (0.3 s at 29k unknowns, 2 s at 93k), once, against a run's dozens.
    fn symbolic_ldlt(&self, a: &SparseMatrix) -> Result<(SymbolicCholesky<usize>, &'static str)> {
        let symbolic = |ordering| {
            factorize_symbolic_cholesky(
                a.symbolic.as_ref(),
                Side::Upper,
                ordering,
                Default::default(),
            )
            .map_err(|e| Error::LinearSolve(format!("symbolic LDLᵀ: {e:?}")))
        };
        let amd = symbolic(SymmetricOrdering::Amd)?;
        if self.points.len() != a.n {
            return Ok((amd, "AMD"));
        }
        let forward = super::ordering::nested_dissection(&a.col_ptr, &a.row_idx, &self.points);
        let mut inverse = vec![0; a.n];
        for (k, &j) in forward.iter().enumerate() {
            inverse[j] = k;
        }
        let perm = faer::perm::PermRef::new_checked(&forward, &inverse, a.n);
        let nd = symbolic(SymmetricOrdering::Custom(perm))?;
        Ok(if nd.len_val() < amd.len_val() {
            (nd, "nested dissection")
        } else {
            (amd, "AMD")
        })
    }

    fn raw_solve(&self, b: &[f64]) -> Vec<f64> {
        let n = b.len();
        let mut y: Vec<f64> = b.iter().zip(&self.scale).map(|(v, s)| v * s).collect();
        match self.kind.unwrap_or(LinearKind::Lu) {
            LinearKind::Lu | LinearKind::Petsc => {
                let lu = self.lu.as_ref().expect("factor before solve");
                lu.solve_in_place(faer::MatMut::from_column_major_slice_mut(&mut y, n, 1));
            }
            LinearKind::Ldlt => {
                let sym = self.cholesky.as_ref().expect("factor before solve");
                let par = Par::Seq;
                let mut buf = MemBuffer::new(sym.solve_in_place_scratch::<f64>(1, par));
                LdltRef::new(sym, &self.l_values).solve_in_place_with_conj(
                    Conj::No,
                    faer::MatMut::from_column_major_slice_mut(&mut y, n, 1),
                    par,
                    MemStack::new(&mut buf),
                );
            }
        }
        y.iter().zip(&self.scale).map(|(v, s)| v * s).collect()
    }

    /// Solve `A x = b` with the `A` last factored (of `a`'s pattern), check
    /// the residual, refine once if needed.
    ///
    /// Against the factored values, not `a`'s: modified Newton keeps a
    /// factorization while the caller may already hold a newer tangent (a
    /// step that converged right after it asked for one). Refined against
    /// that newer matrix, the kept factor's residual could stay above the
    /// acceptance threshold, which looked like a broken LDLᵀ and sent the
    /// run to LU for good (issue 10: a wider Δt window for keeping the
    /// factorization did that on the 29k mesh). A stale tangent is
    /// Newton's business: its contraction test refactors.
    pub fn solve(&mut self, a: &SparseMatrix, b: &[f64]) -> Result<Vec<f64>> {
        let clock = std::time::Instant::now();
        let mut x = self.raw_solve(b);
        let mut r = vec![0.0; b.len()];
        let scaled_norm = |v: &[f64], s: &[f64]| {
            v.iter()
                .zip(s)
                .map(|(x, s)| (x * s).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let bn = scaled_norm(b, &self.scale).max(1e-300);
        let mut rel = f64::INFINITY;
        // A x = D⁻¹ (D A D) (D⁻¹ x), with the factored D A D.
        let factored = self.scaled.len() == a.values.len();
        let mut xs = vec![0.0; x.len()];
        for _ in 0..2 {
            if factored {
                for ((v, xi), s) in xs.iter_mut().zip(&x).zip(&self.scale) {
                    *v = xi / s;
                }
                a.mul_values(&self.scaled, &xs, &mut r);
                for (ri, s) in r.iter_mut().zip(&self.scale) {
                    *ri /= s;
                }
            } else {
                a.mul(&x, &mut r);
            }
            for i in 0..b.len() {
                r[i] = b[i] - r[i];
            }
            rel = scaled_norm(&r, &self.scale) / bn;
            if rel < 1e-10 {
                break;
            }
            let dx = self.raw_solve(&r);
            for i in 0..x.len() {
                x[i] += dx[i];
            }
        }
        self.stats.solves += 1;
        self.stats.solve_seconds += clock.elapsed().as_secs_f64();
        if !(rel < 1e-6) {
            return Err(Error::LinearSolve(format!(
                "inaccurate solve: relative residual {rel:.2e} after refinement"
            )));
        }
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn badly_scaled_saddle_point_is_solved_accurately() {
        // [[A, B], [Bᵀ, −C]] with A ~ 1e2 and C ~ 1e-18: the 3D system's scales.
        let n = 6;
        let cliques: Vec<Vec<usize>> = vec![(0..n).collect()];
        let mut m = SparseMatrix::from_cliques(n, &cliques);
        let dense = |i: usize, j: usize| -> f64 {
            match (i < 4, j < 4) {
                (true, true) => {
                    if i == j {
                        200.0 + i as f64
                    } else {
                        -10.0 / (1.0 + (i + j) as f64)
                    }
                }
                (true, false) | (false, true) => 1e-8 * (1.0 + ((i * 7 + j * 3) % 5) as f64),
                (false, false) => {
                    if i == j {
                        -1e-18 * (2.0 + i as f64)
                    } else {
                        -3e-19
                    }
                }
            }
        };
        for j in 0..n {
            for i in 0..n {
                let k = m.position(i, j).unwrap();
                m.values[k] = dense(i, j);
            }
        }
        let x_true: Vec<f64> = (0..n)
            .map(|i| {
                if i < 4 {
                    1e-4 * (i as f64 + 1.0)
                } else {
                    1e4 * (i as f64 - 2.0)
                }
            })
            .collect();
        let mut b = vec![0.0; n];
        m.mul(&x_true, &mut b);
        let mut lu = ScaledLu::default();
        lu.factor(&m).unwrap();
        let x = lu.solve(&m, &b).unwrap();
        for i in 0..n {
            // Each unknown to 1e-8 of its own scale.
            assert!(
                (x[i] - x_true[i]).abs() < 1e-8 * x_true[i].abs(),
                "x[{i}] = {} vs {}",
                x[i],
                x_true[i]
            );
        }
    }

    /// A factorization kept while the caller holds a newer tangent solves
    /// with the matrix it factored: the check is against that one, so the
    /// solve is accurate for it rather than an error (modified Newton's
    /// stale tangent is Newton's concern, see `solve`).
    #[test]
    fn a_kept_factorization_is_checked_against_the_matrix_it_factored() {
        let n = 5;
        let cliques: Vec<Vec<usize>> = vec![(0..n).collect()];
        let matrix = |stiffness: f64| {
            let mut m = SparseMatrix::from_cliques(n, &cliques);
            for j in 0..n {
                for i in 0..n {
                    let k = m.position(i, j).unwrap();
                    let v = if i == j {
                        4.0 + i as f64
                    } else {
                        1.0 / (1.0 + (i + j) as f64)
                    };
                    m.values[k] = stiffness * v;
                }
            }
            m
        };
        let m = matrix(1.0);
        let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        for kind in [LinearKind::Lu, LinearKind::Ldlt] {
            let mut lu = ScaledLu::default();
            lu.kind = Some(kind);
            if kind == LinearKind::Ldlt {
                lu.signs = vec![1; n];
            }
            lu.factor(&m).unwrap();
            // The caller's newer tangent: twice as stiff. Refined against it,
            // two steps of the old factor leave a residual of 1e-1, which
            // failed the 1e-6 check.
            let newer = matrix(2.0);
            let x = lu.solve(&newer, &b).unwrap();
            let mut r = vec![0.0; n];
            m.mul(&x, &mut r);
            for i in 0..n {
                assert!(
                    (r[i] - b[i]).abs() < 1e-12 * b[i],
                    "{kind:?}: row {i}: {} vs {}",
                    r[i],
                    b[i]
                );
            }
        }
    }
}
