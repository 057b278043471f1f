//! Tridiagonal matrices: the 1D column's Jacobian and its Newton matrix.

/// `A[i][i-1] = lower[i]`, `A[i][i] = diag[i]`, `A[i][i+1] = upper[i]`
/// (`lower[0]` and `upper[n-1]` are unused).
#[derive(Clone, Debug, Default)]
pub struct Tridiagonal {
    pub lower: Vec<f64>,
    pub diag: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Tridiagonal {
    pub fn zeros(n: usize) -> Self {
        Self {
            lower: vec![0.0; n],
            diag: vec![0.0; n],
            upper: vec![0.0; n],
        }
    }

    pub fn fill_zero(&mut self) {
        for v in [&mut self.lower, &mut self.diag, &mut self.upper] {
            v.iter_mut().for_each(|x| *x = 0.0);
        }
    }

    /// Add `v` at `(row, col)`, `|row − col| ≤ 1`.
    pub fn add(&mut self, row: usize, col: usize, v: f64) {
        if col == row {
            self.diag[row] += v;
        } else if col + 1 == row {
            self.lower[row] += v;
        } else if col == row + 1 {
            self.upper[row] += v;
        } else {
            panic!("({row}, {col}) is outside the tridiagonal band");
        }
    }

    /// `y = A x`
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        let n = self.diag.len();
        for i in 0..n {
            let mut s = self.diag[i] * x[i];
            if i > 0 {
                s += self.lower[i] * x[i - 1];
            }
            if i + 1 < n {
                s += self.upper[i] * x[i + 1];
            }
            y[i] = s;
        }
    }
}

/// LU factors of `I − c A` for a tridiagonal `A` (Thomas algorithm, no
/// pivoting: the Newton matrix of a diffusion problem is an M-matrix for
/// the step sizes we take; a vanishing pivot is reported, not divided by).
#[derive(Clone, Debug, Default)]
pub struct ShiftedLu {
    /// the multipliers `l_i` and the pivots `d_i`, upper part kept as is
    l: Vec<f64>,
    d: Vec<f64>,
    u: Vec<f64>,
}

impl ShiftedLu {
    pub fn factor(&mut self, a: &Tridiagonal, c: f64) -> Result<(), usize> {
        let n = a.diag.len();
        self.l.resize(n, 0.0);
        self.d.resize(n, 0.0);
        self.u.resize(n, 0.0);
        for i in 0..n {
            let diag = 1.0 - c * a.diag[i];
            self.u[i] = -c * a.upper[i];
            if i == 0 {
                self.d[0] = diag;
            } else {
                let low = -c * a.lower[i];
                self.l[i] = low / self.d[i - 1];
                self.d[i] = diag - self.l[i] * self.u[i - 1];
            }
            if !(self.d[i].abs() > 1e-300) || !self.d[i].is_finite() {
                return Err(i);
            }
        }
        Ok(())
    }

    /// Overwrite `b` with the solution of `(I − c A) x = b`.
    pub fn solve(&self, b: &mut [f64]) {
        let n = b.len();
        for i in 1..n {
            b[i] -= self.l[i] * b[i - 1];
        }
        b[n - 1] /= self.d[n - 1];
        for i in (0..n - 1).rev() {
            b[i] = (b[i] - self.u[i] * b[i + 1]) / self.d[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_shifted_system() {
        let n = 7;
        let mut a = Tridiagonal::zeros(n);
        for i in 0..n {
            a.add(i, i, -2.0 - 0.1 * i as f64);
            if i > 0 {
                a.add(i, i - 1, 1.0 + 0.05 * i as f64);
            }
            if i + 1 < n {
                a.add(i, i + 1, 0.7);
            }
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64).sin() + 0.5).collect();
        let c = 0.37;
        let mut ax = vec![0.0; n];
        a.mul(&x, &mut ax);
        let mut b: Vec<f64> = x.iter().zip(&ax).map(|(xi, ai)| xi - c * ai).collect();
        let mut lu = ShiftedLu::default();
        lu.factor(&a, c).unwrap();
        lu.solve(&mut b);
        for i in 0..n {
            // A well-conditioned 7×7 solve: round-off only.
            assert!((b[i] - x[i]).abs() < 1e-13);
        }
    }
}
