//! Association arithmetic: IoU cost matrices and ByteTrack's thresholded linear assignment.
//!
//! ByteTrack solves each association with `lap.lapjv(cost, extend_cost=True,
//! cost_limit=thresh)`: the cost matrix is padded so that leaving a row and a column
//! unmatched costs `thresh` together, which makes the optimum the matching that minimises
//! Σ (cost − thresh) over matched pairs with cost < thresh. The same optimum is a *maximum
//! weight* matching with weights max(0, thresh − cost), which is what [`linear_assignment`]
//! hands to `pathfinding`'s Kuhn–Munkres (Hungarian) solver, on integers (the solver wants an
//! exact, totally ordered weight type; micro-units of cost are far below any meaningful
//! difference). Pairs of weight 0 are reported unmatched, so a pair is matched only when its
//! cost is strictly under the threshold.
//!
//! Disallowed pairs (different category, failed motion gate) are given cost +∞ by the caller;
//! non-finite costs never reach the solver.

use pathfinding::kuhn_munkres::kuhn_munkres;
use pathfinding::matrix::Matrix;

/// A dense row-major cost matrix, rows = tracks, columns = detections.
#[derive(Debug, Clone, PartialEq)]
pub struct CostMatrix {
    pub rows: usize,
    pub cols: usize,
    pub cost: Vec<f32>,
}

impl CostMatrix {
    /// `rows × cols` costs from a function of (row, column).
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> f32) -> Self {
        let mut cost = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            for c in 0..cols {
                cost.push(f(r, c));
            }
        }
        Self { rows, cols, cost }
    }

    pub fn get(&self, r: usize, c: usize) -> f32 {
        self.cost[r * self.cols + c]
    }
}

/// The outcome of one association: matched (row, column) pairs in row order, and the rows and
/// columns left over, each ascending.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Assignment {
    pub matches: Vec<(usize, usize)>,
    pub unmatched_rows: Vec<usize>,
    pub unmatched_cols: Vec<usize>,
}

/// Scale from cost units to the solver's integers.
const SCALE: f32 = 1.0e6;

/// ByteTrack's `linear_assignment(cost, thresh)`: the optimal one-to-one matching among pairs
/// whose cost is below `thresh` (see the module docs for why this equals lapjv's padded
/// problem).
pub fn linear_assignment(costs: &CostMatrix, thresh: f32) -> Assignment {
    let (rows, cols) = (costs.rows, costs.cols);
    let none = || Assignment {
        matches: Vec::new(),
        unmatched_rows: (0..rows).collect(),
        unmatched_cols: (0..cols).collect(),
    };
    if rows == 0 || cols == 0 || !thresh.is_finite() {
        return none();
    }
    let weight = |r: usize, c: usize| -> i64 {
        let cost = costs.get(r, c);
        if cost.is_finite() && cost < thresh {
            // In (0, SCALE * (thresh + 1)] for costs in [-1, thresh): no overflow for any
            // matrix a tracker builds.
            (((thresh - cost) * SCALE).round() as i64).max(1)
        } else {
            0
        }
    };
    // The solver assigns every row, so it needs rows ≤ columns: transpose when it is not so.
    let transposed = rows > cols;
    let (n, m) = if transposed {
        (cols, rows)
    } else {
        (rows, cols)
    };
    let matrix = Matrix::from_fn(n, m, |(i, j)| {
        if transposed {
            weight(j, i)
        } else {
            weight(i, j)
        }
    });
    let (_, assigned) = kuhn_munkres(&matrix);
    let mut row_match = vec![None; rows];
    let mut col_taken = vec![false; cols];
    for (i, &j) in assigned.iter().enumerate() {
        let (r, c) = if transposed { (j, i) } else { (i, j) };
        if weight(r, c) > 0 {
            row_match[r] = Some(c);
            col_taken[c] = true;
        }
    }
    let mut out = Assignment::default();
    for (r, m) in row_match.iter().enumerate() {
        match m {
            Some(c) => out.matches.push((r, *c)),
            None => out.unmatched_rows.push(r),
        }
    }
    out.unmatched_cols = (0..cols).filter(|&c| !col_taken[c]).collect();
    out
}

/// Intersection over union of two `[x1, y1, x2, y2]` boxes; 0 when either has no area or a
/// coordinate is not finite.
pub fn iou(a: [f32; 4], b: [f32; 4]) -> f32 {
    let area = |b: [f32; 4]| (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0);
    let (aa, ab) = (area(a), area(b));
    if !(aa > 0.0 && ab > 0.0) {
        return 0.0;
    }
    let iw = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let ih = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = iw * ih;
    let union = aa + ab - inter;
    if union > 0.0 && inter.is_finite() {
        (inter / union).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The box grown by `fraction` of its width and height on every side (C-BIoU's buffer).
pub fn buffered(b: [f32; 4], fraction: f32) -> [f32; 4] {
    let (dw, dh) = ((b[2] - b[0]) * fraction, (b[3] - b[1]) * fraction);
    [b[0] - dw, b[1] - dh, b[2] + dw, b[3] + dh]
}

/// ByteTrack's `fuse_score`: cost 1 − IoU·score in place of 1 − IoU.
pub fn fuse_score(iou: f32, score: f32) -> f32 {
    1.0 - iou * score
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, cols: usize, v: &[f32]) -> CostMatrix {
        CostMatrix {
            rows,
            cols,
            cost: v.to_vec(),
        }
    }

    #[test]
    fn picks_the_global_optimum_not_the_greedy_one() {
        // Greedy would take (0,0) = 0.1 and leave row 1 with 0.9 (rejected at 0.8): one
        // match. The optimum under the threshold is (0,1) + (1,0) = 0.5 + 0.3.
        let a = linear_assignment(&m(2, 2, &[0.1, 0.5, 0.3, 0.9]), 0.8);
        assert_eq!(a.matches, vec![(0, 1), (1, 0)]);
        assert!(a.unmatched_rows.is_empty() && a.unmatched_cols.is_empty());
    }

    #[test]
    fn rejects_costs_at_or_above_threshold() {
        let a = linear_assignment(
            &m(2, 3, &[0.8, 0.95, 0.2, f32::INFINITY, 0.79, f32::NAN]),
            0.8,
        );
        assert_eq!(a.matches, vec![(0, 2), (1, 1)]);
        assert_eq!(a.unmatched_cols, vec![0]);
        let b = linear_assignment(&m(1, 1, &[0.8]), 0.8);
        assert!(b.matches.is_empty());
        assert_eq!((b.unmatched_rows, b.unmatched_cols), (vec![0], vec![0]));
    }

    #[test]
    fn more_rows_than_columns_and_empty() {
        let a = linear_assignment(&m(3, 1, &[0.6, 0.1, 0.4]), 0.8);
        assert_eq!(a.matches, vec![(1, 0)]);
        assert_eq!(a.unmatched_rows, vec![0, 2]);
        let e = linear_assignment(&m(0, 2, &[]), 0.8);
        assert_eq!(e.unmatched_cols, vec![0, 1]);
        let e = linear_assignment(&m(2, 0, &[]), 0.8);
        assert_eq!(e.unmatched_rows, vec![0, 1]);
    }

    #[test]
    fn iou_basics() {
        assert!((iou([0.0, 0.0, 2.0, 2.0], [1.0, 0.0, 3.0, 2.0]) - 1.0 / 3.0).abs() < 1e-6);
        assert_eq!(iou([0.0, 0.0, 1.0, 1.0], [2.0, 2.0, 3.0, 3.0]), 0.0);
        assert_eq!(iou([0.0, 0.0, f32::NAN, 1.0], [0.0, 0.0, 1.0, 1.0]), 0.0);
        assert_eq!(iou([1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0]), 0.0);
        assert!(
            iou(
                buffered([0.0, 0.0, 1.0, 1.0], 0.5),
                buffered([1.2, 0.0, 2.2, 1.0], 0.5)
            ) > 0.0
        );
    }
}
