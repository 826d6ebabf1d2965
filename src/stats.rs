//! Order statistics and repeated timing: the one median, the one quantile and the one
//! timing loop that `bench`, `board` and `report` quote figures by.
//!
//! Medians are the midpoint of the two middle values for an even count (Hyndman & Fan
//! 1996, the usual sample median); quantiles are by the nearest rank (their definition 1),
//! so a quantile is always one of the values. Times are wall-clock milliseconds from
//! [`Instant`], the clock `criterion` uses too.

use std::time::Instant;

/// The wall-clock budget (seconds) after which [`timed`] stops repeating: a slow setting
/// is timed once or twice rather than holding a whole report up.
pub const TIMING_BUDGET_S: f64 = 0.15;

/// The median of `v` (sorted in place): the middle value, or the midpoint of the two
/// middle values for an even count; NaN for an empty slice. NaNs sort last
/// ([`f64::total_cmp`]).
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The `q` quantile (`q` in 0..1) of `v` (sorted in place) by the nearest rank: the
/// value of rank `⌈q·n⌉` (at least 1); 0 for an empty slice.
pub fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// One run of `f`, timed: its wall-clock milliseconds and its result.
pub fn time_ms<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let t = Instant::now();
    let out = f();
    (t.elapsed().as_secs_f64() * 1e3, out)
}

/// `repeats` runs of `f` (none skipped), each timed in milliseconds.
pub fn times_ms(repeats: usize, mut f: impl FnMut()) -> Vec<f64> {
    (0..repeats).map(|_| time_ms(&mut f).0).collect()
}

/// The median time of up to `repeats` runs of `f` (at least one; no more once
/// [`TIMING_BUDGET_S`] has passed), in milliseconds, and the last run's result.
pub fn timed<T>(repeats: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let start = Instant::now();
    let (first, mut last) = time_ms(&mut f);
    let mut times = vec![first];
    while times.len() < repeats && start.elapsed().as_secs_f64() < TIMING_BUDGET_S {
        let (ms, out) = time_ms(&mut f);
        times.push(ms);
        last = out;
    }
    (median(&mut times), last)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median(&mut [7.0]), 7.0);
        assert!(median(&mut []).is_nan());
    }

    #[test]
    fn quantile_by_nearest_rank() {
        let mut v: Vec<f64> = (1..=100).map(|i| i as f64).collect();
        assert_eq!(quantile(&mut v, 0.95), 95.0);
        assert_eq!(quantile(&mut v, 0.0), 1.0);
        assert_eq!(quantile(&mut v, 1.0), 100.0);
        assert_eq!(quantile(&mut [], 0.95), 0.0);
    }

    #[test]
    fn timed_runs_at_least_once_and_at_most_repeats() {
        let mut runs = 0;
        let (ms, last) = timed(5, || {
            runs += 1;
            runs
        });
        assert!(ms >= 0.0);
        assert_eq!(last, runs);
        assert!((1..=5).contains(&runs), "{runs}");
        let mut once = 0;
        timed(0, || once += 1);
        assert_eq!(once, 1);
        assert_eq!(times_ms(3, || {}).len(), 3);
    }
}
