//! Summary statistics of the daylight factor over the used grid points. Every point
//! stands for an equal area (a spacing × spacing cell), so plain counts and means over the
//! points are the area fractions and area means over the sampled plane.

/// Summary statistics of daylight-factor values.
#[derive(Clone, Debug, PartialEq)]
pub struct Stats {
    /// Number of values.
    pub count: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Median (the mean of the two middle values for an even count).
    pub median: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// min / mean; None when the mean is 0.
    pub uniformity: Option<f64>,
    /// (threshold, fraction of values ≥ threshold), in the order the thresholds were given.
    pub fractions: Vec<(f64, f64)>,
}

/// Statistics of `df` (each value standing for an equal area); None when it is empty.
pub fn statistics(df: &[f64], thresholds: &[f64]) -> Option<Stats> {
    if df.is_empty() {
        return None;
    }
    let mut v = df.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    let fractions = thresholds
        .iter()
        .map(|&t| (t, v.iter().filter(|&&x| x >= t).count() as f64 / n as f64))
        .collect();
    Some(Stats {
        count: n,
        mean,
        median,
        min: v[0],
        max: v[n - 1],
        uniformity: (mean > 0.0).then(|| v[0] / mean),
        fractions,
    })
}
