//! The statistics of the χ² test: Pearson's X² with pooling of small cells, its upper-tail
//! p-value and the Šidák correction for several tests.

use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::error::{Error, Range, Result};

/// The Šidák-corrected level 1 − (1 − α)^{1/k}, computed without cancellation.
pub fn sidak_alpha(alpha: f64, k: usize) -> Result<f64> {
    Range {
        min: 0.0,
        max: 1.0,
        min_inclusive: false,
        max_inclusive: false,
    }
    .check("alpha", alpha)?;
    if k == 0 {
        return Err(Error::OutOfRange {
            name: "sidak_tests",
            value: 0.0,
            range: Range::closed(1.0, usize::MAX as f64),
        });
    }
    Ok(-((-alpha).ln_1p() / k as f64).exp_m1())
}

/// P(χ²_dof ≥ x), by the regularised upper incomplete gamma function Q(dof/2, x/2); 1 for
/// x ≤ 0, 0 for x = +∞ or NaN, and for dof = 0 (no freedom) 1 if x ≤ 0 else 0.
pub fn chi2_upper_tail(x: f64, dof: usize) -> f64 {
    if x.is_nan() {
        return 0.0;
    }
    if x <= 0.0 {
        return 1.0;
    }
    if dof == 0 || x == f64::INFINITY {
        return 0.0;
    }
    ChiSquared::new(dof as f64).map_or(0.0, |d| d.sf(x))
}

/// Pearson's statistic after pooling (see the module docs for the rule).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pearson {
    /// X² (+∞ if a sample is in a cell of zero expectation).
    pub statistic: f64,
    /// test_cells − 1.
    pub dof: usize,
    /// Cells after pooling.
    pub test_cells: usize,
    /// Input cells that went into pools.
    pub pooled_cells: usize,
    /// Pools among the test cells.
    pub pools: usize,
    /// Input cells of zero expectation.
    pub empty_cells: usize,
    /// Observations in those.
    pub samples_in_empty_cells: u64,
}

/// Pools cells of expected count below `min_expected` and computes Pearson's X².
///
/// `expected` must be finite and ≥ 0 and as long as `observed`. With fewer than two test
/// cells there is nothing to test: the statistic is NaN (and its p-value 0), unless a sample
/// fell in a cell of zero expectation (+∞).
pub fn pearson_pooled(observed: &[u64], expected: &[f64], min_expected: f64) -> Result<Pearson> {
    if observed.len() != expected.len() {
        return Err(Error::InvalidInput {
            name: "expected",
            reason: format!(
                "{} expected counts for {} observed",
                expected.len(),
                observed.len()
            ),
        });
    }
    if let Some(i) = expected.iter().position(|e| !(e.is_finite() && *e >= 0.0)) {
        return Err(Error::InvalidInput {
            name: "expected",
            reason: format!("cell {i} has expected count {}", expected[i]),
        });
    }
    if !(min_expected.is_finite() && min_expected > 0.0) {
        return Err(Error::OutOfRange {
            name: "min_expected",
            value: min_expected,
            range: Range::open_closed(0.0, f64::MAX),
        });
    }
    let mut empty_cells = 0;
    let mut samples_in_empty_cells = 0;
    let mut tested: Vec<(f64, u64)> = Vec::new();
    let mut small: Vec<usize> = Vec::new();
    for (i, (&o, &e)) in observed.iter().zip(expected).enumerate() {
        if e == 0.0 {
            empty_cells += 1;
            samples_in_empty_cells += o;
        } else if e >= min_expected {
            tested.push((e, o));
        } else {
            small.push(i);
        }
    }
    small.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]).then(a.cmp(&b)));
    let mut pools: Vec<(f64, u64)> = Vec::new();
    let (mut pe, mut po, mut open) = (0.0, 0u64, false);
    for &i in &small {
        pe += expected[i];
        po += observed[i];
        open = true;
        if pe >= min_expected {
            pools.push((pe, po));
            (pe, po, open) = (0.0, 0, false);
        }
    }
    if open {
        if let Some(last) = pools.last_mut() {
            last.0 += pe;
            last.1 += po;
        } else if let Some(smallest) = tested.iter_mut().min_by(|a, b| a.0.total_cmp(&b.0)) {
            smallest.0 += pe;
            smallest.1 += po;
        } else {
            pools.push((pe, po));
        }
    }
    let n_pools = pools.len();
    tested.extend(pools);
    let test_cells = tested.len();
    let base = Pearson {
        statistic: f64::INFINITY,
        dof: test_cells.saturating_sub(1),
        test_cells,
        pooled_cells: small.len(),
        pools: n_pools,
        empty_cells,
        samples_in_empty_cells,
    };
    if samples_in_empty_cells > 0 {
        return Ok(base);
    }
    if test_cells < 2 {
        return Ok(Pearson {
            statistic: f64::NAN,
            ..base
        });
    }
    let statistic = tested
        .iter()
        .map(|&(e, o)| {
            let d = o as f64 - e;
            d * d / e
        })
        .sum();
    Ok(Pearson { statistic, ..base })
}

#[cfg(test)]
mod tests {
    use super::super::rel_diff;
    use super::*;

    #[test]
    fn upper_tail_keeps_small_p_values() {
        // dof 2: Q = exp(−x/2); dof 4: exp(−x/2)(1 + x/2).
        for x in [0.5, 3.0, 40.0, 200.0, 1000.0] {
            let q2 = (-x / 2.0f64).exp();
            assert!(rel_diff(chi2_upper_tail(x, 2), q2) < 1e-10, "x {x}");
            let q4 = q2 * (1.0 + x / 2.0);
            assert!(rel_diff(chi2_upper_tail(x, 4), q4) < 1e-10, "x {x}");
        }
        assert_eq!(chi2_upper_tail(0.0, 10), 1.0);
        assert_eq!(chi2_upper_tail(f64::INFINITY, 10), 0.0);
        assert_eq!(chi2_upper_tail(f64::NAN, 10), 0.0);
        // Near the mean for many dof: Q(1999/2, 1999/2) ≈ 0.5 (median ≈ dof − 2/3).
        let p = chi2_upper_tail(1999.0, 1999);
        assert!((p - 0.4957).abs() < 1e-3, "{p}");
    }

    #[test]
    fn sidak_matches_its_formula() {
        let a = sidak_alpha(0.01, 5).unwrap();
        assert!((a - (1.0 - 0.99f64.powf(0.2))).abs() < 1e-15);
        assert_eq!(sidak_alpha(0.01, 1).unwrap(), 0.01);
        assert!(sidak_alpha(0.0, 1).is_err() && sidak_alpha(0.01, 0).is_err());
    }

    #[test]
    fn pooling_follows_the_stated_rule() {
        // Cells 0 and 3 stand alone; 1 (E 1), 4 (E 2), 2 (E 3) pool in that order: 1 + 2 +
        // 3 = 6 ≥ 5 closes a pool; 5 (E 4) is left over and joins it. Cell 6 is empty.
        let e = [10.0, 1.0, 3.0, 20.0, 2.0, 4.0, 0.0];
        let o = [12, 0, 4, 18, 2, 5, 0];
        let p = pearson_pooled(&o, &e, 5.0).unwrap();
        assert_eq!(
            (p.test_cells, p.pools, p.pooled_cells, p.empty_cells),
            (3, 1, 4, 1)
        );
        let x2 = 4.0 / 10.0 + 4.0 / 20.0 + (11.0f64 - 10.0).powi(2) / 10.0;
        assert!((p.statistic - x2).abs() < 1e-12 && p.dof == 2);
        // A sample in an empty cell fails outright.
        let o2 = [12, 0, 4, 18, 2, 5, 1];
        assert_eq!(
            pearson_pooled(&o2, &e, 5.0).unwrap().statistic,
            f64::INFINITY
        );
        // A leftover pool with no closed pool joins the smallest tested cell.
        let p = pearson_pooled(&[3, 1, 9], &[10.0, 1.0, 8.0], 5.0).unwrap();
        assert_eq!((p.test_cells, p.pools), (2, 0));
        assert!((p.statistic - (49.0 / 10.0 + 1.0 / 9.0)).abs() < 1e-12);
        // Too few samples for two cells is no test, not a pass.
        let p = pearson_pooled(&[1, 1], &[1.0, 1.0], 5.0).unwrap();
        assert!(p.statistic.is_nan() && chi2_upper_tail(p.statistic, p.dof) == 0.0);
    }
}
