//! A success rate's 95 % confidence interval (the Wilson score interval), so a benchmark
//! table says how far N runs pin the rate down: 9 of 20 runs is 26 to 66 %, which 12 of
//! 20 (39 to 78 %) does not tell apart from it.

/// The normal quantile of a two-sided 95 % interval.
const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval [low, high] of `successes` out of `runs`, at 95 %; `None`
/// for no runs.
pub fn wilson_interval(successes: usize, runs: usize) -> Option<(f64, f64)> {
    if runs == 0 || successes > runs {
        return None;
    }
    let n = runs as f64;
    let p = successes as f64 / n;
    let z2 = Z95 * Z95;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z95 / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// P(K = k) for K ~ Binomial(n, p), the coefficient built up as a product.
    fn binomial_pmf(n: usize, k: usize, p: f64) -> f64 {
        let mut c = 1.0;
        for i in 0..k {
            c *= (n - i) as f64 / (i + 1) as f64;
        }
        c * p.powi(k as i32) * (1.0 - p).powi((n - k) as i32)
    }

    /// With no successes the upper end has the closed form z² / (n + z²), and with all
    /// runs successful the lower end mirrors it.
    #[test]
    fn the_ends_match_their_closed_forms() {
        for n in [5, 20, 50] {
            let upper = Z95 * Z95 / (n as f64 + Z95 * Z95);
            let (lo, hi) = wilson_interval(0, n).unwrap();
            assert_eq!(lo, 0.0);
            assert!((hi - upper).abs() < 1e-12, "n {n}: {hi} against {upper}");
            let (lo, hi) = wilson_interval(n, n).unwrap();
            assert!((lo - (1.0 - upper)).abs() < 1e-12 && hi == 1.0);
        }
        assert_eq!(wilson_interval(0, 0), None);
        assert_eq!(wilson_interval(3, 2), None);
    }

    /// The interval holds the true rate in about 95 % of N-run benchmarks: the coverage,
    /// summed exactly over the binomial distribution, stays within 91 to 99 % for the
    /// rates and run counts the benchmark uses (Wilson's dips a little below nominal at
    /// some rates; with z = 1 instead of 1.96 it would be 38 to 91 %).
    #[test]
    fn covers_the_true_rate_about_95_percent_of_the_time() {
        for n in [10, 20, 40, 50] {
            for p in [0.3, 0.5, 0.7, 0.9, 0.95] {
                let coverage: f64 = (0..=n)
                    .filter(|&k| {
                        let (lo, hi) = wilson_interval(k, n).unwrap();
                        lo <= p && p <= hi
                    })
                    .map(|k| binomial_pmf(n, k, p))
                    .sum();
                assert!(
                    (0.91..=0.99).contains(&coverage),
                    "n {n}, p {p}: coverage {coverage:.3}"
                );
            }
        }
    }

    /// The interval brackets the observed rate and narrows as runs are added.
    #[test]
    fn brackets_the_rate_and_narrows_with_more_runs() {
        let (lo20, hi20) = wilson_interval(9, 20).unwrap();
        let (lo40, hi40) = wilson_interval(18, 40).unwrap();
        assert!(lo20 < 0.45 && 0.45 < hi20);
        assert!(lo40 > lo20 && hi40 < hi20);
    }
}
