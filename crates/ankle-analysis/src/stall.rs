//! Stall detection: periods where the commanded motion could not be produced.
//!
//! The paper (Fig. 8–9, section 3.3) calls a *stall* ("halted motion",
//! "motion stagnation") the phase near a trajectory peak where the agonist's
//! maximum force falls below the load: the ankle stops while the desired
//! angle goes on, and it only moves again once the desired angle has come
//! back and the other side takes over. The detector turns that into a rule
//! over the measured samples:
//!
//! 1. **Halted window.** A window of the last [`StallCriteria::window_s`]
//!    seconds of samples is *halted* when the measured angle's range
//!    (max − min) inside it is at most
//!    [`StallCriteria::halt_speed_deg_per_s`] × the window's span: the ankle
//!    moved slower than that speed, in either direction, all window long.
//! 2. **Halted run.** The union of halted windows, where two windows closer
//!    than [`StallCriteria::merge_gap_s`] are joined, gives halted runs
//!    `[start, end]` (start = first sample of the first window, end = last
//!    sample of the last window).
//! 3. **Stall.** A halted run is a stall when it lasts at least
//!    [`StallCriteria::min_duration_s`] and the commanded angle moved away
//!    from the ankle during it: max |θd − θ| over the run's samples ≥
//!    [`StallCriteria::min_error_deg`]. The second condition keeps out a
//!    well-tracked passage through a trajectory peak (slow but on target) and
//!    a rest at a constant, reached set point.
//!
//! The rule is evaluated online, in sample order, with a buffer of one window
//! of samples, so it gives the same result for the offline emulator and the
//! daemon.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

/// Thresholds of the stall rule (module docs). Reported beside the result so
/// a stall figure is never read without its definition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct StallCriteria {
    /// Length of the sliding window the speed is judged over, s.
    pub window_s: f64,
    /// The ankle counts as halted in a window when it moved slower than this, °/s.
    pub halt_speed_deg_per_s: f64,
    /// Halted windows closer than this are one halted run, s.
    pub merge_gap_s: f64,
    /// A halted run shorter than this is no stall, s.
    pub min_duration_s: f64,
    /// A halted run is a stall only if |θd − θ| reached this inside it, degrees.
    pub min_error_deg: f64,
}

impl Default for StallCriteria {
    fn default() -> Self {
        Self {
            window_s: 0.1,
            halt_speed_deg_per_s: 2.0,
            merge_gap_s: 0.1,
            min_duration_s: 0.2,
            min_error_deg: 1.5,
        }
    }
}

/// The halted run being grown.
#[derive(Debug, Clone, Copy)]
struct OpenRun {
    start_s: f64,
    end_s: f64,
    /// max |e| over the samples up to and including `end_s` (and the ones
    /// pushed since, which a later extension would include).
    max_abs_error_deg: f64,
    /// max |e| over the samples pushed after `end_s`.
    max_abs_error_after_end_deg: f64,
}

/// Sliding-window maximum of one quantity: a deque of (sample index,
/// value) with values decreasing from front to back, so the front is the
/// maximum of the window; amortised O(1) per sample.
#[derive(Debug, Clone, Default)]
struct WindowMax {
    q: VecDeque<(u64, f64)>,
}

impl WindowMax {
    fn push(&mut self, index: u64, value: f64) {
        while self.q.back().is_some_and(|&(_, v)| v <= value) {
            self.q.pop_back();
        }
        self.q.push_back((index, value));
    }

    /// Forget the samples before `first_index`.
    fn trim(&mut self, first_index: u64) {
        while self.q.front().is_some_and(|&(i, _)| i < first_index) {
            self.q.pop_front();
        }
    }

    fn max(&self) -> Option<f64> {
        self.q.front().map(|&(_, v)| v)
    }
}

/// Streaming stall detector (see the module docs for the rule).
#[derive(Debug, Clone)]
pub struct StallDetector {
    criteria: StallCriteria,
    /// The window's samples: (index, time relative to the first sample, s),
    /// front = oldest kept.
    window: VecDeque<(u64, f64)>,
    next_index: u64,
    angle_max: WindowMax,
    /// Maximum of −θ, i.e. minus the minimum angle.
    angle_neg_max: WindowMax,
    abs_error_max: WindowMax,
    open: Option<OpenRun>,
    stalls: Vec<[f64; 2]>,
}

impl StallDetector {
    /// A detector with the given thresholds.
    pub fn new(criteria: StallCriteria) -> Self {
        Self {
            criteria,
            window: VecDeque::new(),
            next_index: 0,
            angle_max: WindowMax::default(),
            angle_neg_max: WindowMax::default(),
            abs_error_max: WindowMax::default(),
            open: None,
            stalls: Vec::new(),
        }
    }

    /// The thresholds in use.
    pub fn criteria(&self) -> &StallCriteria {
        &self.criteria
    }

    /// Add the next sample: `t_s` relative to the first sample (non-decreasing),
    /// measured angle and angle error in degrees.
    pub fn push(&mut self, t_s: f64, actual_deg: f64, error_deg: f64) {
        let abs_error_deg = error_deg.abs();
        let index = self.next_index;
        self.next_index += 1;
        self.window.push_back((index, t_s));
        self.angle_max.push(index, actual_deg);
        self.angle_neg_max.push(index, -actual_deg);
        self.abs_error_max.push(index, abs_error_deg);
        self.trim_window(t_s);
        self.note_sample_in_open_run(abs_error_deg);
        match self.halted_window() {
            Some((start_s, end_s)) => self.extend_or_open(start_s, end_s),
            None => self.close_if_unreachable(),
        }
    }

    /// Close the open run and return the stall intervals `[start_s, end_s]`.
    pub fn finish(mut self) -> Vec<[f64; 2]> {
        self.close_open_run();
        self.stalls
    }

    /// Keep as front the newest sample at least one window before `now_s`.
    fn trim_window(&mut self, now_s: f64) {
        while self.window.len() >= 2 && now_s - self.window[1].1 >= self.criteria.window_s {
            self.window.pop_front();
        }
        if let Some(&(first, _)) = self.window.front() {
            self.angle_max.trim(first);
            self.angle_neg_max.trim(first);
            self.abs_error_max.trim(first);
        }
    }

    fn note_sample_in_open_run(&mut self, abs_error_deg: f64) {
        if let Some(run) = self.open.as_mut() {
            run.max_abs_error_after_end_deg = run.max_abs_error_after_end_deg.max(abs_error_deg);
        }
    }

    /// `Some((front_time, back_time))` if the current window spans a full
    /// window length and the ankle moved slower than the halt speed in it.
    fn halted_window(&self) -> Option<(f64, f64)> {
        let &(_, front_s) = self.window.front()?;
        let &(_, back_s) = self.window.back()?;
        let span_s = back_s - front_s;
        if span_s < self.criteria.window_s {
            return None;
        }
        let hi = self.angle_max.max()?;
        let lo = -self.angle_neg_max.max()?;
        let halted = hi - lo <= self.criteria.halt_speed_deg_per_s * span_s;
        halted.then_some((front_s, back_s))
    }

    fn window_max_abs_error(&self) -> f64 {
        self.abs_error_max.max().unwrap_or(0.0)
    }

    fn extend_or_open(&mut self, start_s: f64, end_s: f64) {
        let window_max = self.window_max_abs_error();
        if let Some(run) = self.open.as_mut()
            && start_s <= run.end_s + self.criteria.merge_gap_s
        {
            run.end_s = end_s;
            run.max_abs_error_deg = run
                .max_abs_error_deg
                .max(run.max_abs_error_after_end_deg)
                .max(window_max);
            run.max_abs_error_after_end_deg = 0.0;
            return;
        }
        self.close_open_run();
        self.open = Some(OpenRun {
            start_s,
            end_s,
            max_abs_error_deg: window_max,
            max_abs_error_after_end_deg: 0.0,
        });
    }

    /// Close the open run once no later window can reach back to it.
    fn close_if_unreachable(&mut self) {
        let Some(run) = self.open else { return };
        let Some(&(_, front_s)) = self.window.front() else {
            return;
        };
        if front_s > run.end_s + self.criteria.merge_gap_s {
            self.close_open_run();
        }
    }

    fn close_open_run(&mut self) {
        if let Some(run) = self.open.take() {
            let long_enough = run.end_s - run.start_s >= self.criteria.min_duration_s;
            let left_behind = run.max_abs_error_deg >= self.criteria.min_error_deg;
            if long_enough && left_behind {
                self.stalls.push([run.start_s, run.end_s]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feed a 1 kHz trajectory and return the stalls.
    fn run(
        duration_s: f64,
        desired: impl Fn(f64) -> f64,
        actual: impl Fn(f64) -> f64,
    ) -> Vec<[f64; 2]> {
        let mut d = StallDetector::new(StallCriteria::default());
        let n = (duration_s * 1000.0) as usize;
        for i in 0..=n {
            let t = i as f64 * 1e-3;
            d.push(t, actual(t), desired(t) - actual(t));
        }
        d.finish()
    }

    #[test]
    fn perfect_tracking_through_peaks_is_no_stall() {
        let f = |t: f64| 20.0 * t.sin();
        assert!(run(12.0, f, f).is_empty());
    }

    #[test]
    fn ankle_held_at_17_deg_near_the_peak_is_one_stall() {
        // The ankle follows 20 sin t up to 1.1 s, stays at 20 sin 1.1 until the
        // desired angle comes back below it and 0.2 s more, then follows again.
        let hold = 20.0 * 1.1_f64.sin();
        let release = std::f64::consts::PI - 1.1 + 0.2;
        let actual = move |t: f64| {
            if t < 1.1 {
                20.0 * t.sin()
            } else if t < release {
                hold
            } else {
                (20.0 * t.sin()).min(hold)
            }
        };
        let stalls = run(3.0, |t| 20.0 * t.sin(), actual);
        assert_eq!(stalls.len(), 1, "{stalls:?}");
        let [start, end] = stalls[0];
        assert!((start - 1.1).abs() < 0.1, "start {start}");
        assert!((end - release).abs() < 0.15, "end {end}");
    }

    #[test]
    fn reached_constant_set_point_is_no_stall() {
        assert!(run(3.0, |_| 5.0, |_| 5.0).is_empty());
    }

    #[test]
    fn standing_off_target_is_a_stall() {
        let stalls = run(1.0, |_| 5.0, |_| 0.0);
        assert_eq!(stalls.len(), 1);
        assert!(stalls[0][0].abs() < 1e-9 && (stalls[0][1] - 1.0).abs() < 1e-9);
    }

    #[test]
    fn short_hold_is_no_stall() {
        // 0.15 s hold, shorter than the minimum duration.
        let actual = |t: f64| if (1.0..1.15).contains(&t) { 1.0 } else { t };
        assert!(run(2.0, |t| t, actual).is_empty());
    }
}
