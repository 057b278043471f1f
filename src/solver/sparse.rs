//! Sparse matrices on a pattern built once, and a scaled sparse LU.
//!
//! DESIGN: the pattern (CSC over the free unknowns) is built once from the
//! element connectivity. Each element has a table of positions in the
//! value array, so assembly writes straight into faer's storage without
//! triplets. The LU is faer's, with its symbolic analysis (COLAMD ordering)
//! done once per pattern. Before factorizing, rows and columns are scaled
//! by 1/sqrt|a_ii|: in SI units the u and p blocks differ by ~1e20, and
//! pivoting alone does not make that harmless. Every solve is checked by its
//! residual and refined. A solve that stays inaccurate is an error, never a
//! silent answer.
//!
//! DESIGN (issue 10): on big meshes LDLᵀ factors in single precision and
//! refines in double (mixed-precision iterative refinement, as MUMPS and
//! PARDISO offer it): the factorization, most of a 300k-unknown run, takes
//! about half the time and memory, and the refinement against the double
//! matrix brings each solve to the same residual check as before. A solve
//! that does not get there refactors in double.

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
use rayon::prelude::*;

/// Free unknowns below which LDLᵀ factors on one thread (see its use):
/// between the default mesh's 8.5k and the 29k cylinder's 24.6k.
const SEQUENTIAL_LDLT_BELOW: usize = 20_000;

/// Free unknowns from which LDLᵀ factors in single precision (see
/// [`Precision`]) and its triangular solves use every thread. On the 93k
/// cylinder (83k free, the first 0.5 s) that took the factorizations from
/// 33.9 s to 20.7 s, the run from 61.5 s to 48.0 s and 1.42 to 1.07 GiB;
/// the solves, refined once more (to 1e-10 then, see [`REFINEMENT`]),
/// took the same 11.4 s. On the 29k one
/// (24.6k free, the whole run, two alternated pairs) the factorizations
/// saved 2–4 s and the solves lost as much: at that size the refinement's
/// second solve costs what the cheaper factor saves, and faer's parallel
/// triangular solves lost too (5.7 s against 5.3 s for 177 solves).
const BIG_LDLT_FROM: usize = 50_000;

/// Refinement of a solve, with a double and with a single-precision factor:
/// the relative residual that ends it, and the rounds it may take before
/// the solve is declared inaccurate (above 1e-6, every round checked).
///
/// A double factor's first solve is usually below 1e-10 already. A single
/// one leaves 1e-7–1e-5 (the 29k cylinder's first 2 s: 69% below 1e-6),
/// which each round multiplies by about as much; it stops at 1e-6, where
/// modified Newton's kept tangent leaves 1e-3–1e-2 of each correction
/// undone anyway. Refined to 1e-10 instead, the 93k cylinder's first
/// 0.5 s took the same 107 Newton iterations and 9 factorizations, and
/// its solves 13.0 s against 7.6 s; the two runs agree at the output time
/// to 1e-8 (outflow), 2e-9 (u_top).
const REFINEMENT: [(f64, usize); 2] = [(1e-10, 2), (1e-6, 3)];

/// The precision LDLᵀ's factor is held in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    #[default]
    Double,
    /// f32 factor, refined against the f64 matrix
    Single,
}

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

/// A square CSC pattern with values. The pattern is faer's, held once
/// (its row indices and the values are the largest arrays of a run after
/// the factor: 0.7 GB each at 10⁶ unknowns).
pub struct SparseMatrix {
    pub n: usize,
    pub values: Vec<f64>,
    symbolic: SymbolicSparseColMat<usize>,
}

/// Columns whose rows `from_cliques` gathers in one piece of work.
const PATTERN_BLOCK: usize = 16_384;

impl SparseMatrix {
    /// Build the pattern from the sets of coupled unknowns (one per
    /// element): column `j` holds the unknowns of every clique that holds
    /// `j`. Two passes over the columns in parallel blocks, counting and
    /// then writing each column's sorted rows in place, with a marker per
    /// thread for the duplicates: no list per column, whose sum before
    /// deduplication (34² entries per element) took 2.1 GB at 10⁶
    /// unknowns and left the heap fragmented for the rest of the run.
    pub fn from_cliques(n: usize, cliques: &[Vec<usize>]) -> Self {
        // the cliques holding each unknown, as a CSR of the transpose
        let mut first = vec![0usize; n + 1];
        for c in cliques {
            for &j in c {
                first[j + 1] += 1;
            }
        }
        for j in 0..n {
            first[j + 1] += first[j];
        }
        let mut member = vec![0usize; first[n]];
        let mut cursor = first.clone();
        for (k, c) in cliques.iter().enumerate() {
            for &j in c {
                member[cursor[j]] = k;
                cursor[j] += 1;
            }
        }
        drop(cursor);
        // `visit(j, mark, f)` calls `f` once for each row of column `j`
        let visit = |j: usize, mark: &mut [usize], f: &mut dyn FnMut(usize)| {
            for &k in &member[first[j]..first[j + 1]] {
                for &i in &cliques[k] {
                    if mark[i] != j {
                        mark[i] = j;
                        f(i);
                    }
                }
            }
        };
        let blocks: Vec<std::ops::Range<usize>> = (0..n)
            .step_by(PATTERN_BLOCK)
            .map(|a| a..(a + PATTERN_BLOCK).min(n))
            .collect();
        // (one marker per thread: a column is visited once, so a mark left
        // by another block's column never matches)
        let marker = || vec![usize::MAX; n];
        let counts: Vec<Vec<usize>> = blocks
            .par_iter()
            .map_init(marker, |mark, cols| {
                cols.clone()
                    .map(|j| {
                        let mut count = 0;
                        visit(j, mark, &mut |_| count += 1);
                        count
                    })
                    .collect()
            })
            .collect();
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        for c in counts.iter().flatten() {
            col_ptr.push(col_ptr.last().copied().unwrap_or(0) + c);
        }
        drop(counts);
        let nnz = col_ptr[n];
        let mut row_idx = vec![0usize; nnz];
        let mut pieces = Vec::with_capacity(blocks.len());
        let mut rest = &mut row_idx[..];
        for cols in &blocks {
            let (piece, tail) = rest.split_at_mut(col_ptr[cols.end] - col_ptr[cols.start]);
            pieces.push(piece);
            rest = tail;
        }
        blocks
            .par_iter()
            .zip(pieces)
            .for_each_init(marker, |mark, (cols, piece)| {
                let base = col_ptr[cols.start];
                for j in cols.clone() {
                    let rows = &mut piece[col_ptr[j] - base..col_ptr[j + 1] - base];
                    let mut at = 0;
                    visit(j, mark, &mut |i| {
                        rows[at] = i;
                        at += 1;
                    });
                    rows.sort_unstable();
                }
            });
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        Self {
            n,
            values: vec![0.0; nnz],
            symbolic,
        }
    }

    /// The start of each column's entries in `values` (n + 1 of them).
    pub fn col_ptr(&self) -> &[usize] {
        self.symbolic.col_ptr()
    }

    /// The row of each entry, sorted within each column.
    pub fn row_idx(&self) -> &[usize] {
        self.symbolic.row_idx()
    }

    /// Position of `(row, col)` in `values`.
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        let s = &self.row_idx()[self.col_ptr()[col]..self.col_ptr()[col + 1]];
        s.binary_search(&row).ok().map(|k| self.col_ptr()[col] + k)
    }

    pub fn nnz(&self) -> usize {
        self.row_idx().len()
    }

    /// `y = A x`
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        self.mul_values(&self.values, x, y);
    }

    /// `y = A x` with `values` in place of the matrix's own (same pattern).
    pub fn mul_values(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..self.n {
            for k in self.col_ptr()[j]..self.col_ptr()[j + 1] {
                y[self.row_idx()[k]] += values[k] * x[j];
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
    /// LDLᵀ: the precision of its factor at the end of the run
    pub precision: Option<Precision>,
}

/// The scaled LU of one matrix.
pub struct ScaledLu {
    symbolic: Option<SymbolicLu<usize>>,
    lu: Option<Lu<usize, f64>>,
    /// LDLᵀ: the symbolic factor and its values
    cholesky: Option<SymbolicCholesky<usize>>,
    l_values: Vec<f64>,
    /// LDLᵀ in single precision: the factor's values (`l_values` is empty)
    l_values32: Vec<f32>,
    /// LDLᵀ: the expected sign of each pivot (+1 for u, −1 for p)
    pub signs: Vec<i8>,
    /// LDLᵀ: the point of each unknown (for nested dissection; empty: AMD)
    pub points: Vec<[f64; 3]>,
    /// the factorization to use (LU if unset)
    pub kind: Option<LinearKind>,
    /// LDLᵀ: the free unknowns from which it factors in single precision
    pub single_from: usize,
    /// a factor was refused for want of memory (`factor_fits`)
    pub out_of_memory: bool,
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
            l_values32: Vec::new(),
            signs: Vec::new(),
            points: Vec::new(),
            kind: None,
            single_from: BIG_LDLT_FROM,
            out_of_memory: false,
            scale: Vec::new(),
            scaled: Vec::new(),
            stats: LinearStats::default(),
        }
    }
}

/// The bytes an LDLᵀ factor of `values` entries needs beside what a run
/// holds already: the factor in its precision, the scaled copy of the
/// matrix's `nonzeros` (f64, and f32 for a single-precision factor) it is
/// computed from, and faer's `scratch`
/// (the permuted matrix and the separators' dense update blocks). An
/// error naming the sizes and the ways out when more than `available`.
pub fn factor_fits(
    values: usize,
    precision: Precision,
    nonzeros: usize,
    scratch: usize,
    available: Option<u64>,
) -> Result<()> {
    let Some(available) = available else {
        return Ok(());
    };
    // (`nonzeros` 0: the copies exist already, as when a single-precision
    // factor is redone in double)
    let bytes = match precision {
        Precision::Single => 4.0,
        Precision::Double => 8.0,
    };
    // single precision factors an f32 copy of the scaled matrix besides
    let copies = match precision {
        Precision::Single => 12.0,
        Precision::Double => 8.0,
    };
    let needed = values as f64 * bytes + nonzeros as f64 * copies + scratch as f64;
    if needed <= available as f64 {
        return Ok(());
    }
    let gb = |b: f64| b / 1e9;
    Err(Error::LinearSolve(format!(
        "the LDLᵀ factor of this mesh needs {:.1} GB ({} values in {} precision \
         and a scaled copy of the matrix), and {:.1} GB are available to this process: \
         use solver.linear = \"petsc\" (an iterative solver that needs no factor; a \
         `--features petsc` build), a coarser mesh, or a machine with more memory",
        gb(needed),
        if values >= 1_000_000_000 {
            format!("{:.2} billion", values as f64 / 1e9)
        } else {
            format!("{:.1} million", values as f64 / 1e6)
        },
        match precision {
            Precision::Single => "single",
            Precision::Double => "double",
        },
        gb(available as f64)
    )))
}

/// The memory this process can still take (bytes): `MemAvailable` of
/// /proc/meminfo (what the kernel can give without swapping), or less
/// where the process's control group has a limit (a container, a batch
/// job's allocation): that limit less the group's working set (its usage
/// without the inactive file cache, which the kernel reclaims first, as
/// container runtimes count it). `None` where neither can be read.
fn available_memory() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
            let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kib * 1024)
        });
    let group = std::fs::read_to_string("/proc/self/cgroup")
        .ok()
        .and_then(|text| cgroup_room(&text, |path| std::fs::read_to_string(path).ok()));
    match (meminfo, group) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// The room left under the memory limits of the control groups that
/// `/proc/self/cgroup` (`cgroup`) names, reading their files with `read`:
/// cgroup v2 (`0::/path`: memory.max and memory.current of the process's
/// group and of each group above it, as a batch job's task sits in a
/// child of the job's group) or v1 (`N:memory:/path`: memory.limit_in_bytes
/// and memory.stat's hierarchical_memory_limit, which counts the groups
/// above), each less its inactive file cache. (v1 pairs an ancestor's
/// limit with this group's own usage: siblings' memory is not seen, so
/// there the room is an upper bound.) Where the named group's
/// files are not there (a container without its own cgroup namespace
/// mounts its group at the root), the root's. The least room of them,
/// `None` without a limit.
fn cgroup_room(cgroup: &str, read: impl Fn(&str) -> Option<String>) -> Option<u64> {
    let number = |path: &str| read(path)?.trim().parse::<u64>().ok();
    let stat = |dir: &str, key: &str| -> Option<u64> {
        read(&format!("{dir}/memory.stat"))?
            .lines()
            .find_map(|l| l.strip_prefix(key)?.trim().parse().ok())
    };
    // v1 writes "no limit" as a page-rounded 2⁶³ − 1, v2 as "max".
    let limited = |l: u64| l < 1 << 60;
    let mut room: Option<u64> = None;
    let mut take = |limit: u64, usage: u64, inactive: u64| {
        let r = limit.saturating_sub(usage.saturating_sub(inactive));
        room = Some(room.map_or(r, |x| x.min(r)));
    };
    for line in cgroup.lines() {
        let mut fields = line.splitn(3, ':');
        let (Some(_), Some(controllers), Some(path)) =
            (fields.next(), fields.next(), fields.next())
        else {
            continue;
        };
        let path = path.trim_end_matches('/');
        if controllers.is_empty() {
            let root = "/sys/fs/cgroup";
            let own = format!("{root}{path}");
            // (cgroup.procs: a group whose parent gives it no memory
            // controller has no memory files, but its parents' limits bind)
            let mut level = if read(&format!("{own}/cgroup.procs")).is_some() {
                path
            } else {
                ""
            };
            loop {
                let dir = format!("{root}{level}");
                if let Some(limit) = number(&format!("{dir}/memory.max")).filter(|&l| limited(l)) {
                    let usage = number(&format!("{dir}/memory.current")).unwrap_or(0);
                    take(limit, usage, stat(&dir, "inactive_file ").unwrap_or(0));
                }
                match level.rfind('/') {
                    Some(i) => level = &level[..i],
                    None => break,
                }
            }
        } else if controllers.split(',').any(|c| c == "memory") {
            let root = "/sys/fs/cgroup/memory";
            let own = format!("{root}{path}");
            let dir = if read(&format!("{own}/memory.limit_in_bytes")).is_some() {
                own
            } else {
                root.to_string()
            };
            let limit = [
                number(&format!("{dir}/memory.limit_in_bytes")),
                stat(&dir, "hierarchical_memory_limit "),
            ]
            .into_iter()
            .flatten()
            .filter(|&l| limited(l))
            .min();
            if let Some(limit) = limit {
                let usage = number(&format!("{dir}/memory.usage_in_bytes")).unwrap_or(0);
                take(
                    limit,
                    usage,
                    stat(&dir, "total_inactive_file ").unwrap_or(0),
                );
            }
        }
    }
    room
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
            for k in a.col_ptr()[j]..a.col_ptr()[j + 1] {
                self.scaled[k] = a.values[k] * self.scale[a.row_idx()[k]] * self.scale[j];
            }
        }
        if self.scaled.iter().any(|v| !v.is_finite()) {
            return Err(Error::LinearSolve(
                "the tangent matrix has non-finite entries".into(),
            ));
        }
        match self.kind.unwrap_or(LinearKind::Lu) {
            LinearKind::Lu | LinearKind::Petsc => {
                let mat = SparseColMatRef::new(a.symbolic.as_ref(), &self.scaled[..]);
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
                self.plan_ldlt(a)?;
                // The factored matrix is the upper triangle mirrored (faer
                // reads only it): the residual check is against that, and
                // its product then needs no scatter (`symmetric_product`).
                mirror_upper(a, &mut self.scaled);
                self.factor_ldlt(a)?;
            }
        }
        self.stats.factorizations += 1;
        self.stats.factor_seconds += clock.elapsed().as_secs_f64();
        Ok(())
    }

    /// LDLᵀ's ordering and symbolic factor, once (the pattern is fixed),
    /// and the check that its numeric factor fits in the memory this
    /// machine has available: a factor that does not is refused with its
    /// size, before a run spends any time, rather than ending the process
    /// in the kernel's out-of-memory kill (the 10⁶-unknown cylinder's
    /// factor alone is 11.3 GB in single precision). A no-op for LU.
    pub fn plan(&mut self, a: &SparseMatrix) -> Result<()> {
        if self.kind != Some(LinearKind::Ldlt) || self.cholesky.is_some() {
            return Ok(());
        }
        let clock = std::time::Instant::now();
        let planned = self.plan_ldlt(a);
        self.stats.factor_seconds += clock.elapsed().as_secs_f64();
        planned?;
        let precision = self.stats.precision.unwrap_or_default();
        let fits = factor_fits(
            self.stats.factor_nonzeros,
            precision,
            a.nnz(),
            self.ldlt_scratch_bytes(precision),
            available_memory(),
        );
        self.out_of_memory = fits.is_err();
        fits
    }

    /// faer's workspace for a numeric LDLᵀ of the planned factor.
    fn ldlt_scratch_bytes(&self, precision: Precision) -> usize {
        let sym = self.cholesky.as_ref().expect("planned");
        let par = faer::get_global_parallelism();
        match precision {
            Precision::Single => sym.factorize_numeric_ldlt_scratch::<f32>(par, Default::default()),
            Precision::Double => sym.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
        }
        .size_bytes()
    }

    fn plan_ldlt(&mut self, a: &SparseMatrix) -> Result<()> {
        if self.cholesky.is_none() {
            let (sym, ordering) = self.symbolic_ldlt(a)?;
            self.stats.ordering = ordering;
            self.stats.factor_nonzeros = sym.len_val();
            self.stats.precision = Some(if a.n >= self.single_from {
                Precision::Single
            } else {
                Precision::Double
            });
            self.cholesky = Some(sym);
        }
        Ok(())
    }

    /// The numeric LDLᵀ of `self.scaled` in the factor's precision.
    fn factor_ldlt(&mut self, a: &SparseMatrix) -> Result<()> {
        let sym = self.cholesky.as_ref().expect("symbolic factor first");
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
        let pattern = a.symbolic.as_ref();
        let signs = (!self.signs.is_empty()).then_some(&self.signs[..]);
        match self.stats.precision.unwrap_or_default() {
            Precision::Double => {
                self.l_values32 = Vec::new();
                self.l_values.resize(sym.len_val(), 0.0);
                let mat = SparseColMatRef::new(pattern, &self.scaled[..]);
                numeric_ldlt(sym, mat, &mut self.l_values, signs, par)
            }
            Precision::Single => {
                self.l_values32.resize(sym.len_val(), 0.0);
                let values: Vec<f32> = self.scaled.iter().map(|&v| v as f32).collect();
                let mat = SparseColMatRef::new(pattern, &values[..]);
                numeric_ldlt(sym, mat, &mut self.l_values32, signs, par)
            }
        }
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
        let forward = super::ordering::nested_dissection(a.col_ptr(), a.row_idx(), &self.points);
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
                // Parallel only within a supernode's dense blocks: it pays
                // once the separators are large (see BIG_LDLT_FROM).
                let par = if n < BIG_LDLT_FROM {
                    Par::Seq
                } else {
                    faer::get_global_parallelism()
                };
                if self.l_values32.is_empty() {
                    solve_ldlt(sym, &self.l_values, &mut y, par);
                } else {
                    let mut y32: Vec<f32> = y.iter().map(|&v| v as f32).collect();
                    solve_ldlt(sym, &self.l_values32, &mut y32, par);
                    for (v, w) in y.iter_mut().zip(&y32) {
                        *v = f64::from(*w);
                    }
                }
            }
        }
        y.iter().zip(&self.scale).map(|(v, s)| v * s).collect()
    }

    /// Solve `A x = b` with the `A` last factored (of `a`'s pattern), check
    /// the residual, refine while needed ([`REFINEMENT`]).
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
        let symmetric = self.kind == Some(LinearKind::Ldlt);
        let single = !self.l_values32.is_empty();
        let mut xs = vec![0.0; x.len()];
        let (bar, rounds) = REFINEMENT[usize::from(single)];
        for round in 0..=rounds {
            if factored {
                for ((v, xi), s) in xs.iter_mut().zip(&x).zip(&self.scale) {
                    *v = xi / s;
                }
                if symmetric {
                    symmetric_product(a, &self.scaled, &xs, &mut r);
                } else {
                    a.mul_values(&self.scaled, &xs, &mut r);
                }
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
            if rel < bar || round == rounds {
                break;
            }
            let dx = self.raw_solve(&r);
            for i in 0..x.len() {
                x[i] += dx[i];
            }
        }
        if single && !(rel < 1e-6) {
            // The single-precision factor is too coarse for this matrix
            // (its refinement does not converge): factor it in double for
            // the rest of the run, and solve again.
            self.stats.solve_seconds += clock.elapsed().as_secs_f64();
            let clock = std::time::Instant::now();
            self.stats.precision = Some(Precision::Double);
            // Twice the factor's values, in place of the f32 ones it frees.
            let freed = 4 * self.l_values32.len() as u64;
            let fits = factor_fits(
                self.stats.factor_nonzeros,
                Precision::Double,
                0,
                self.ldlt_scratch_bytes(Precision::Double),
                available_memory().map(|m| m + freed),
            );
            if let Err(e) = fits {
                self.out_of_memory = true;
                let why = match e {
                    Error::LinearSolve(m) => m,
                    other => other.to_string(),
                };
                return Err(Error::LinearSolve(format!(
                    "the single-precision factor is too coarse for this matrix (relative \
                     residual {rel:.2e} after refinement), and in double precision {why}"
                )));
            }
            self.factor_ldlt(a)?;
            self.stats.factorizations += 1;
            self.stats.factor_seconds += clock.elapsed().as_secs_f64();
            return self.solve(a, b);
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

/// Make the strict lower triangle of `values` (on `a`'s pattern, which is
/// structurally symmetric) equal to the upper one: the matrix faer's LDLᵀ
/// factors from the upper triangle, held in full.
fn mirror_upper(a: &SparseMatrix, values: &mut [f64]) {
    // Going through the columns r in order, the upper entries (j, r), j < r,
    // meet each column j's lower entries (r, j) in increasing r: a cursor
    // per column finds each one's mirror without a search.
    let mut cursor: Vec<usize> = (0..a.n)
        .map(|j| {
            let col = &a.row_idx()[a.col_ptr()[j]..a.col_ptr()[j + 1]];
            a.col_ptr()[j] + col.partition_point(|&i| i <= j)
        })
        .collect();
    for r in 0..a.n {
        for k in a.col_ptr()[r]..a.col_ptr()[r + 1] {
            let j = a.row_idx()[k];
            if j >= r {
                break;
            }
            let m = cursor[j];
            assert_eq!(
                a.row_idx()[m],
                r,
                "LDLᵀ needs a structurally symmetric pattern"
            );
            values[m] = values[k];
            cursor[j] += 1;
        }
    }
}

/// `y = M x` for a symmetric `M` with `values` on `a`'s pattern: column j
/// is row j, so each entry of y is a dot product (in parallel, no scatter).
fn symmetric_product(a: &SparseMatrix, values: &[f64], x: &[f64], y: &mut [f64]) {
    y.par_iter_mut()
        .enumerate()
        .with_min_len(4096)
        .for_each(|(j, yj)| {
            let span = a.col_ptr()[j]..a.col_ptr()[j + 1];
            *yj = a.row_idx()[span.clone()]
                .iter()
                .zip(&values[span])
                .map(|(&i, v)| v * x[i])
                .sum();
        });
}

/// The numeric LDLᵀ of `mat` (its upper triangle) into `l_values`, in `T`'s
/// precision.
fn numeric_ldlt<T: faer::traits::ComplexField<Real = T> + faer::traits::RealField>(
    sym: &SymbolicCholesky<usize>,
    mat: SparseColMatRef<'_, usize, T>,
    l_values: &mut [T],
    signs: Option<&[i8]>,
    par: Par,
) -> Result<()> {
    let mut buf =
        MemBuffer::try_new(sym.factorize_numeric_ldlt_scratch::<T>(par, Default::default()))
            .map_err(|_| Error::LinearSolve("out of memory for LDLᵀ".into()))?;
    // Quasi-definite: pivots keep the signs of the diagonal (+ for u, − for
    // p); a pivot that loses its sign is regularised and the refinement in
    // `solve` corrects it.
    let reg = LdltRegularization {
        dynamic_regularization_signs: signs,
        dynamic_regularization_delta: T::from_f64_impl(1e-12),
        dynamic_regularization_epsilon: T::from_f64_impl(1e-14),
    };
    sym.factorize_numeric_ldlt(
        l_values,
        mat,
        Side::Upper,
        reg,
        par,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map(|_| ())
    .map_err(|e| Error::LinearSolve(format!("numeric LDLᵀ: {e:?}")))
}

/// Solve with an LDLᵀ factor in place, in `T`'s precision.
fn solve_ldlt<T: faer::traits::ComplexField>(
    sym: &SymbolicCholesky<usize>,
    l_values: &[T],
    y: &mut [T],
    par: Par,
) {
    let n = y.len();
    let mut buf = MemBuffer::new(sym.solve_in_place_scratch::<T>(1, par));
    LdltRef::new(sym, l_values).solve_in_place_with_conj(
        Conj::No,
        faer::MatMut::from_column_major_slice_mut(y, n, 1),
        par,
        MemStack::new(&mut buf),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_from_cliques_is_the_union_of_their_couplings() {
        // Cliques overlapping at random, some repeating an unknown, over
        // more columns than one block holds (the blocks' seams), against
        // the pattern written out as a set.
        let n = PATTERN_BLOCK + 300;
        let mut seed = 7u64;
        let mut next = |m: usize| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as usize % m
        };
        let cliques: Vec<Vec<usize>> = (0..n / 3)
            .map(|_| {
                let base = next(n);
                (0..1 + next(6)).map(|_| (base + next(40)) % n).collect()
            })
            .collect();
        let m = SparseMatrix::from_cliques(n, &cliques);
        let mut expected = std::collections::BTreeSet::new();
        for c in &cliques {
            for &i in c {
                for &j in c {
                    expected.insert((j, i));
                }
            }
        }
        let got: Vec<(usize, usize)> = (0..n)
            .flat_map(|j| {
                m.row_idx()[m.col_ptr()[j]..m.col_ptr()[j + 1]]
                    .iter()
                    .map(move |&i| (j, i))
            })
            .collect();
        assert_eq!(got, expected.into_iter().collect::<Vec<_>>());
        assert_eq!(m.values.len(), m.nnz());
    }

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

    /// A symmetric matrix on a full 1-clique pattern from `entry(i, j)`
    /// (read for i ≤ j, mirrored: LDLᵀ reads the upper triangle).
    fn symmetric(n: usize, entry: impl Fn(usize, usize) -> f64) -> SparseMatrix {
        let mut m = SparseMatrix::from_cliques(n, &[(0..n).collect::<Vec<_>>()]);
        for j in 0..n {
            for i in 0..n {
                let k = m.position(i, j).unwrap();
                m.values[k] = entry(i.min(j), i.max(j));
            }
        }
        m
    }

    /// LDLᵀ of `m` with pivot signs `signs`, forced to single precision.
    fn single_ldlt(m: &SparseMatrix, signs: Vec<i8>) -> ScaledLu {
        let mut lu = ScaledLu {
            kind: Some(LinearKind::Ldlt),
            signs,
            single_from: 0,
            out_of_memory: false,
            ..Default::default()
        };
        lu.factor(m).unwrap();
        lu
    }

    fn hilbert(n: usize) -> SparseMatrix {
        symmetric(n, |i, j| 1.0 / (1.0 + (i + j) as f64))
    }

    fn relative_residual(m: &SparseMatrix, x: &[f64], b: &[f64]) -> f64 {
        let mut r = vec![0.0; b.len()];
        m.mul(x, &mut r);
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let d: Vec<f64> = r.iter().zip(b).map(|(r, b)| r - b).collect();
        norm(&d) / norm(b)
    }

    /// Mixed precision: a single-precision LDLᵀ of a quasi-definite matrix,
    /// refined against the double one, solves it as accurately as the
    /// double factor; one whose condition (a Hilbert matrix, ~1e10) is
    /// beyond single precision falls back to a double factor and still
    /// solves it, instead of reporting an inaccurate solve.
    #[test]
    fn a_factor_that_does_not_fit_is_refused_with_its_size() {
        // The 10⁶-unknown cylinder's factor (2.82 billion f32 values, 89.1M
        // nonzeros, f64 and f32 copies), with 1 GB of scratch: 13.4 GB,
        // which 8 GB refuse.
        let err = factor_fits(
            2_821_262_416,
            Precision::Single,
            89_102_114,
            1_000_000_000,
            Some(8_000_000_000),
        )
        .unwrap_err()
        .to_string();
        for part in [
            "13.4 GB",
            "2.82 billion values in single precision",
            "8.0 GB are available",
            "solver.linear = \"petsc\"",
        ] {
            assert!(err.contains(part), "{part:?} not in {err}");
        }
        assert!(factor_fits(
            2_821_262_416,
            Precision::Single,
            89_102_114,
            1_000_000_000,
            Some(14_000_000_000)
        )
        .is_ok());
        assert!(factor_fits(usize::MAX / 16, Precision::Double, 0, 0, None).is_ok());
    }

    #[test]
    fn the_control_groups_limit_bounds_the_memory_available() {
        let files = |entries: &'static [(&'static str, &'static str)]| {
            move |path: &str| {
                entries
                    .iter()
                    .find(|(p, _)| *p == path)
                    .map(|(_, t)| t.to_string())
            }
        };
        // v2: 4 GiB limit, 3 GiB used of which 1 GiB is inactive cache.
        let v2 = files(&[
            ("/sys/fs/cgroup/job/cgroup.procs", "4242\n"),
            ("/sys/fs/cgroup/job/memory.max", "4294967296\n"),
            ("/sys/fs/cgroup/job/memory.current", "3221225472\n"),
            (
                "/sys/fs/cgroup/job/memory.stat",
                "anon 1\ninactive_file 1073741824\nactive_file 5\n",
            ),
        ]);
        assert_eq!(cgroup_room("0::/job\n", v2), Some(2 << 30));
        // v2 without a limit, and v1 with one (this machine's layout).
        let unlimited = files(&[("/sys/fs/cgroup/job/memory.max", "max\n")]);
        assert_eq!(cgroup_room("0::/job\n", unlimited), None);
        let v1 = files(&[
            (
                "/sys/fs/cgroup/memory/a/b/memory.limit_in_bytes",
                "2147483648\n",
            ),
            (
                "/sys/fs/cgroup/memory/a/b/memory.usage_in_bytes",
                "1073741824\n",
            ),
            (
                "/sys/fs/cgroup/memory/a/b/memory.stat",
                "cache 9\ntotal_inactive_file 536870912\n",
            ),
        ]);
        let cgroup = "9:name=systemd:/\n4:memory:/a/b\n1:cpu:/\n0::/\n";
        assert_eq!(cgroup_room(cgroup, v1), Some(1536 << 20));
        // A v2 job's limit one level up binds its task's group (which has
        // no memory files of its own when the job's group does not
        // delegate the controller); a v1
        // hierarchical limit binds below the group's own; a group whose
        // path is not mounted (no cgroup namespace) reads the root's; a
        // malformed line is skipped.
        let parent = files(&[
            ("/sys/fs/cgroup/job/task/cgroup.procs", "4242\n"),
            ("/sys/fs/cgroup/job/memory.max", "3221225472\n"),
            ("/sys/fs/cgroup/job/memory.current", "2147483648\n"),
        ]);
        assert_eq!(
            cgroup_room("garbage\n0::/job/task\n", parent),
            Some(1 << 30)
        );
        let hierarchical = files(&[
            (
                "/sys/fs/cgroup/memory/a/memory.limit_in_bytes",
                "9223372036854771712\n",
            ),
            ("/sys/fs/cgroup/memory/a/memory.usage_in_bytes", "0\n"),
            (
                "/sys/fs/cgroup/memory/a/memory.stat",
                "hierarchical_memory_limit 1073741824\n",
            ),
        ]);
        assert_eq!(cgroup_room("4:memory:/a\n", hierarchical), Some(1 << 30));
        let unmounted = files(&[
            (
                "/sys/fs/cgroup/memory/memory.limit_in_bytes",
                "1073741824\n",
            ),
            ("/sys/fs/cgroup/memory/memory.usage_in_bytes", "536870912\n"),
        ]);
        assert_eq!(
            cgroup_room("4:memory:/docker/abc\n", unmounted),
            Some(512 << 20)
        );
        let v1_unlimited = files(&[(
            "/sys/fs/cgroup/memory/a/memory.limit_in_bytes",
            "9223372036854771712\n",
        )]);
        assert_eq!(cgroup_room("4:memory:/a\n0::/\n", v1_unlimited), None);
    }

    #[test]
    fn single_precision_ldlt_is_refined_or_falls_back_to_double() {
        // [[K, B], [Bᵀ, −C]], K and C diagonally dominant: quasi-definite.
        let n = 12;
        let m = symmetric(n, |i, j| match (i < 8, j < 8) {
            (true, true) if i == j => 10.0 + i as f64,
            (true, true) => 1.0 / (1.0 + (i + j) as f64),
            (false, false) if i == j => -(3.0 + i as f64) * 1e-6,
            (false, false) => -1e-7,
            _ => 1e-3 * (1.0 + ((i * 7 + j * 3) % 5) as f64),
        });
        let b: Vec<f64> = (0..n).map(|i| (1.0 + i as f64).sin()).collect();
        let mut lu = single_ldlt(&m, (0..n).map(|i| if i < 8 { 1 } else { -1 }).collect());
        let x = lu.solve(&m, &b).unwrap();
        assert_eq!(lu.stats.precision, Some(Precision::Single));
        // Below the single factor's bar (1e-6) in the solver's norm: the
        // residual weighted by the scaling D (the p rows are 1e6 smaller
        // here). Measured 2e-7, from the first solve.
        let weighted = |x: &[f64]| {
            let mut r = vec![0.0; n];
            m.mul(x, &mut r);
            let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
            norm(
                &mut r
                    .iter()
                    .zip(&b)
                    .zip(&lu.scale)
                    .map(|((r, b), s)| (r - b) * s),
            ) / norm(&mut b.iter().zip(&lu.scale).map(|(b, s)| b * s))
        };
        let rel = weighted(&x);
        assert!(rel < 1e-6, "single, refined: {rel:e}");

        // Hilbert 5×5 (condition 4.8e5) and b = e₀: x = H⁻¹e₀ is the
        // inverse's first column (25, −300, 1050, −1400, 630), so the f32
        // factor's first residual is well above the bar (measured 1.5e-5),
        // and refinement, contracting by ~ε₃₂·cond per round, brings it
        // below (measured 2.9e-8): the case needs a round and gets there.
        let n = 5;
        let h = hilbert(n);
        let b: Vec<f64> = (0..n).map(|i| if i == 0 { 1.0 } else { 0.0 }).collect();
        let mut lu = single_ldlt(&h, vec![1; n]);
        let first = relative_residual(&h, &lu.raw_solve(&b), &b);
        let x = lu.solve(&h, &b).unwrap();
        let rel = relative_residual(&h, &x, &b);
        println!("Hilbert 5×5, single: first solve {first:e}, refined {rel:e}");
        assert_eq!(lu.stats.precision, Some(Precision::Single));
        assert!(first > 1e-6, "the case should need refinement: {first:e}");
        assert!(rel < 1e-6, "refined: {rel:e}");

        // Hilbert 10×10: condition ~1.6e13, far beyond f32's 1e7.
        let n = 10;
        let h = hilbert(n);
        let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let mut lu = single_ldlt(&h, vec![1; n]);
        let x = lu.solve(&h, &b).unwrap();
        assert_eq!(lu.stats.precision, Some(Precision::Double));
        // Accepted below 1e-6 (the solve's bar after refinement).
        let rel = relative_residual(&h, &x, &b);
        assert!(rel < 1e-6, "after the fallback: {rel:e}");
    }
}
