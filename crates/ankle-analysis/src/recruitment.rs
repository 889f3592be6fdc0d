//! Recruitment statistics: how many PMAs each side had recruited, and when
//! (the paper's Fig. 10(b), 12(b)–14(b)).

use serde::{Deserialize, Serialize};

/// Highest PMA count per side the statistics keep a bin for (the bench has up
/// to 4 per side, docs/model.md §1); larger reported counts go to the last bin.
pub const MAX_PMAS_PER_SIDE: usize = 4;

/// Samples per recruited count, per side: `side_a[n]` = number of samples
/// with n_A = n (n = 0..=4; index 4 also holds any larger count).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RecruitmentHistogram {
    /// Samples per n_A.
    pub side_a: [u64; MAX_PMAS_PER_SIDE + 1],
    /// Samples per n_B.
    pub side_b: [u64; MAX_PMAS_PER_SIDE + 1],
}

impl RecruitmentHistogram {
    fn count(&mut self, n_a: u8, n_b: u8) {
        self.side_a[bin(n_a)] += 1;
        self.side_b[bin(n_b)] += 1;
    }
}

fn bin(n: u8) -> usize {
    usize::from(n).min(MAX_PMAS_PER_SIDE)
}

/// An interval of constant recruitment, times relative to the first sample.
///
/// `end_s` is the time of the sample where the count changed (the next
/// segment's `start_s`), or of the last sample for the last segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RecruitmentSegment {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// PMAs recruited on side A during the segment.
    pub n_a: u8,
    /// PMAs recruited on side B during the segment.
    pub n_b: u8,
}

/// Streaming builder of the histogram and the time line.
#[derive(Debug, Clone, Default)]
pub struct RecruitmentTracker {
    histogram: RecruitmentHistogram,
    timeline: Vec<RecruitmentSegment>,
}

impl RecruitmentTracker {
    /// Add one sample at `t_s` (relative to the first sample, non-decreasing).
    pub fn push(&mut self, t_s: f64, n_a: u8, n_b: u8) {
        self.histogram.count(n_a, n_b);
        match self.timeline.last_mut() {
            Some(last) if last.n_a == n_a && last.n_b == n_b => last.end_s = t_s,
            Some(last) => {
                last.end_s = t_s;
                self.timeline.push(RecruitmentSegment {
                    start_s: t_s,
                    end_s: t_s,
                    n_a,
                    n_b,
                });
            }
            None => self.timeline.push(RecruitmentSegment {
                start_s: t_s,
                end_s: t_s,
                n_a,
                n_b,
            }),
        }
    }

    /// The histogram and the time line.
    pub fn finish(self) -> (RecruitmentHistogram, Vec<RecruitmentSegment>) {
        (self.histogram, self.timeline)
    }
}

/// The time line with every segment shorter than `min_duration_s` absorbed
/// into the segment before it (the first segment is always kept), then
/// neighbours of equal counts merged: the recruitment "as the eye reads it"
/// in the paper's Fig. 10(b), without the 50 ms chatter of a count that
/// flips at the error band.
pub fn summarize_timeline(
    timeline: &[RecruitmentSegment],
    min_duration_s: f64,
) -> Vec<RecruitmentSegment> {
    let mut out: Vec<RecruitmentSegment> = Vec::new();
    for seg in timeline {
        match out.last_mut() {
            Some(last) if seg.end_s - seg.start_s < min_duration_s => last.end_s = seg.end_s,
            Some(last) if last.n_a == seg.n_a && last.n_b == seg.n_b => last.end_s = seg.end_s,
            _ => out.push(*seg),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_split_where_the_count_changes() {
        let mut r = RecruitmentTracker::default();
        for (i, (a, b)) in [(1, 1), (1, 1), (2, 1), (2, 1), (2, 1), (1, 1), (7, 0)]
            .into_iter()
            .enumerate()
        {
            r.push(i as f64 * 0.5, a, b);
        }
        let (hist, line) = r.finish();
        assert_eq!(hist.side_a, [0, 3, 3, 0, 1]);
        assert_eq!(hist.side_b, [1, 6, 0, 0, 0]);
        let summary: Vec<_> = line
            .iter()
            .map(|s| (s.start_s, s.end_s, s.n_a, s.n_b))
            .collect();
        assert_eq!(
            summary,
            vec![
                (0.0, 1.0, 1, 1),
                (1.0, 2.5, 2, 1),
                (2.5, 3.0, 1, 1),
                (3.0, 3.0, 7, 0)
            ]
        );
    }

    #[test]
    fn summary_absorbs_short_segments_and_merges_equal_neighbours() {
        let seg = |start_s, end_s, n_a| RecruitmentSegment {
            start_s,
            end_s,
            n_a,
            n_b: 1,
        };
        let line = [
            seg(0.0, 1.0, 1),
            seg(1.0, 1.05, 2),
            seg(1.05, 1.2, 1),
            seg(1.2, 2.4, 2),
            seg(2.4, 2.45, 1),
            seg(2.45, 2.5, 2),
            seg(2.5, 4.0, 1),
        ];
        let s = summarize_timeline(&line, 0.1);
        let got: Vec<_> = s.iter().map(|s| (s.start_s, s.end_s, s.n_a)).collect();
        assert_eq!(got, vec![(0.0, 1.2, 1), (1.2, 2.5, 2), (2.5, 4.0, 1)]);
    }
}
