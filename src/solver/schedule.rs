//! The time schedule shared by the 1D and 3D integrators: the instants a
//! run must step onto, and the step that lands on them.

/// Load kinks inside (0, t_end), output times in (0, t_end], and t_end,
/// sorted and without near-duplicates.
pub fn stop_times(breakpoints: &[f64], outputs: &[f64], t_end: f64) -> Vec<f64> {
    let mut stops: Vec<f64> = breakpoints
        .iter()
        .copied()
        .filter(|&t| t > 0.0 && t < t_end)
        .collect();
    stops.extend(outputs.iter().copied().filter(|&t| t > 0.0 && t <= t_end));
    stops.push(t_end);
    stops.sort_by(f64::total_cmp);
    stops.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * t_end);
    // A time within round-off of t_end merges with it, and the run ends
    // at t_end itself: output.times = [99.99999999999999] ended the run
    // 1.4e-14 s early, with t_reached ≠ t_end.
    if let Some(last) = stops.last_mut() {
        *last = t_end;
    }
    stops
}

/// Whether `t` is one of the requested output times.
pub fn is_output(outputs: &[f64], t: f64, t_end: f64) -> bool {
    outputs.iter().any(|&o| (o - t).abs() <= 1e-12 * t_end)
}

/// The step to take from `t` toward `stop` when the controller proposes
/// `h`: land exactly on the stop, and never leave a sliver for later (a
/// step longer than half the rest is halved). Returns `(step, hits_stop)`.
pub fn step_toward(t: f64, stop: f64, h: f64) -> (f64, bool) {
    let remaining = stop - t;
    if h >= remaining * (1.0 - 1e-9) {
        (remaining, true)
    } else if h > 0.5 * remaining {
        (0.5 * remaining, false)
    } else {
        (h, false)
    }
}

/// The time means ⟨f⟩, ⟨β⟩ from their integrals over [0, t_reached]. Darcy
/// is f ≡ 1 by definition, reported exactly rather than with quadrature
/// round-off, and has no β.
pub fn time_means(
    darcy: bool,
    t_reached: f64,
    integral_f: f64,
    integral_beta: f64,
) -> (f64, Option<f64>) {
    if darcy {
        return (1.0, None);
    }
    if t_reached > 0.0 {
        (integral_f / t_reached, Some(integral_beta / t_reached))
    } else {
        // No interval: no mean (an interrupted or failed first step
        // reported ⟨β⟩ = 0 in sweep.csv).
        (f64::NAN, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stops_and_steps() {
        assert_eq!(
            stop_times(&[10.0, 200.0], &[10.0, 50.0, 100.0, 0.0], 100.0),
            vec![10.0, 50.0, 100.0]
        );
        assert_eq!(step_toward(0.0, 10.0, 20.0), (10.0, true));
        assert_eq!(step_toward(0.0, 10.0, 6.0), (5.0, false));
        assert_eq!(step_toward(0.0, 10.0, 2.0), (2.0, false));
        assert!(is_output(&[10.0], 10.0 + 1e-14, 100.0));
        assert_eq!(stop_times(&[], &[99.99999999999999], 100.0), vec![100.0]);
        assert_eq!(time_means(true, 5.0, 3.0, 2.0), (1.0, None));
        assert_eq!(time_means(false, 4.0, 2.0, 8.0), (0.5, Some(2.0)));
    }
}
