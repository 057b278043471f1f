//! Variable-step BDF2 (started by backward Euler) for a system
//! `M(x) ẋ + f(x) = 0` whose time derivative is written
//! `ẋ ≈ (x − c_n x_n − c_nm1 x_{n−1}) / Δt_eff`: the coefficients, the
//! predictor, the local error estimate's constant, and the step-size
//! controller. The 3D problem's step loop (`physics::stepping`) uses them;
//! they know nothing of it.

/// The step's coefficients: `ẋ ≈ (x − c_n x_n − c_nm1 x_{n−1}) / dt_eff`.
#[derive(Clone, Copy, Debug)]
pub struct History {
    pub c_n: f64,
    pub c_nm1: f64,
    pub dt_eff: f64,
}

impl History {
    /// Backward Euler with step `h`.
    pub fn backward_euler(h: f64) -> Self {
        History {
            c_n: 1.0,
            c_nm1: 0.0,
            dt_eff: h,
        }
    }

    /// Variable-step BDF2 with this step `h` and the previous `h_prev`:
    /// `ẋ ≈ α0 x + α1 x_n + α2 x_{n−1}`, ω = h/h_prev,
    /// `α0 = (1+2ω)/(h(1+ω))`, `α1 = −(1+ω)/h`, `α2 = ω²/(h(1+ω))`.
    pub fn bdf2(h: f64, h_prev: f64) -> Self {
        let w = h / h_prev;
        let a0 = (1.0 + 2.0 * w) / (h * (1.0 + w));
        let a1 = -(1.0 + w) / h;
        let a2 = w * w / (h * (1.0 + w));
        History {
            c_n: -a1 / a0,
            c_nm1: -a2 / a0,
            dt_eff: 1.0 / a0,
        }
    }
}

/// The predictor at `t_new`, a step `h` after the last of `states`
/// (`(t, x)`, oldest first): quadratic extrapolation through three, linear
/// through two, the last state itself with one.
pub fn predictor(states: &[(f64, Vec<f64>)], t_new: f64, h: f64) -> Vec<f64> {
    let k = states.len();
    let (t_n, x_n) = (&states[k - 1].0, &states[k - 1].1);
    if k >= 3 {
        let (t0, x0) = (&states[k - 3].0, &states[k - 3].1);
        let (t1, x1) = (states[k - 2].0, &states[k - 2].1);
        let (l0, l1, l2) = lagrange3(*t0, t1, *t_n, t_new);
        (0..x_n.len())
            .map(|i| l0 * x0[i] + l1 * x1[i] + l2 * x_n[i])
            .collect()
    } else if k == 2 {
        let x_nm1 = &states[0].1;
        let h_prev = t_n - states[0].0;
        (0..x_n.len())
            .map(|i| x_n[i] + h / h_prev * (x_n[i] - x_nm1[i]))
            .collect()
    } else {
        x_n.clone()
    }
}

/// The factor that turns corrector − predictor into the local error
/// estimate: `h/(h + h_prev)` against the linear predictor (two states),
/// 2/9 against the quadratic one at constant steps (Milne's device).
pub fn error_constant(states: usize, h: f64, h_prev: f64) -> f64 {
    if states == 2 {
        h / (h + h_prev)
    } else {
        2.0 / 9.0
    }
}

/// The next step over this one after an accepted step with weighted
/// error `err` (≤ 1): at most doubled, at least a fifth (BDF2's step ratio
/// must stay below 2.4).
pub fn growth(err: f64) -> f64 {
    if err > 0.0 {
        (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 2.0)
    } else {
        2.0
    }
}

/// The retry over a rejected step with weighted error `err` (> 1).
pub fn shrink(err: f64) -> f64 {
    (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 0.9)
}

/// The retry over a rejected step `h` with weighted error `err` (> 1),
/// when the step before it, `(h0, err0)`, was rejected too: the error's
/// order in h is then observed, `ln(err0/err)/ln(h0/h)`, not assumed 3.
/// After a kink of the load the estimate fell about linearly with h, and
/// the cubic model's shrinks of 0.6–0.7 took seven rejections in a row.
pub fn shrink_after(err: f64, h: f64, previous: Option<(f64, f64)>) -> f64 {
    let Some((h0, err0)) = previous.filter(|&(h0, e0)| h < h0 && err > 1.0 && e0 > err) else {
        return shrink(err);
    };
    let order = ((err0 / err).ln() / (h0 / h).ln()).clamp(0.5, 3.0);
    (0.9 * err.powf(-1.0 / order)).clamp(0.1, 0.9)
}

/// Lagrange weights at `t` for nodes t0, t1, t2.
fn lagrange3(t0: f64, t1: f64, t2: f64, t: f64) -> (f64, f64, f64) {
    let l0 = (t - t1) * (t - t2) / ((t0 - t1) * (t0 - t2));
    let l1 = (t - t0) * (t - t2) / ((t1 - t0) * (t1 - t2));
    let l2 = (t - t0) * (t - t1) / ((t2 - t0) * (t2 - t1));
    (l0, l1, l2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bdf2_is_exact_for_quadratics_and_the_predictor_too() {
        // x(t) = 1 + 2t + 3t² on uneven steps.
        let x = |t: f64| 1.0 + 2.0 * t + 3.0 * t * t;
        let dx = |t: f64| 2.0 + 6.0 * t;
        let (t0, t1, t2) = (0.0, 0.3, 0.8);
        let h = History::bdf2(t2 - t1, t1 - t0);
        let rate = (x(t2) - h.c_n * x(t1) - h.c_nm1 * x(t0)) / h.dt_eff;
        assert!((rate - dx(t2)).abs() < 1e-12, "{rate} vs {}", dx(t2));
        let states = vec![(t0, vec![x(t0)]), (t1, vec![x(t1)]), (t2, vec![x(t2)])];
        let p = predictor(&states, 1.5, 0.7);
        assert!((p[0] - x(1.5)).abs() < 1e-12);
    }

    #[test]
    fn a_second_rejection_shrinks_by_the_observed_order() {
        // The estimate halved when h halved: order 1, so an estimate of 5
        // asks for h/5.6 (0.9/5), not the cubic model's 0.53.
        let f = shrink_after(5.0, 0.5, Some((1.0, 10.0)));
        assert!((f - 0.18).abs() < 1e-12, "{f}");
        assert!((shrink(5.0) - 0.9 * 5f64.powf(-1.0 / 3.0)).abs() < 1e-15);
        // A cubic estimate (h/2 → e/8) keeps the cubic model.
        let f = shrink_after(1.25, 0.5, Some((1.0, 10.0)));
        assert!((f - shrink(1.25)).abs() < 1e-12, "{f}");
        // No earlier rejection, or one that does not show a fall: the model.
        assert_eq!(shrink_after(5.0, 0.5, None), shrink(5.0));
        assert_eq!(shrink_after(5.0, 0.5, Some((1.0, 4.0))), shrink(5.0));
    }
}
