//! The search: a best-bound-first queue of `(s, q)` boxes, the split of a
//! box in two, the incumbents tried on each box, and the end of the search
//! (gap closed, budget spent, or no box left).

use super::PhiCells;
use super::bounds::{Bound, DropAt};
use super::interval::Interval;
use super::{BnbOutcome, BnbResult, Solver};
use crate::problem::Objective;
use core::cmp::Ordering;
use std::collections::BinaryHeap;
use std::rc::Rc;

/// The first trust region of the local solve from the start points,
/// half-sides in `(s, q)`, mm (the residuals change fast along `s`, slowly along `q`).
const FIRST_POLISH_MM: (f64, f64) = (0.05, 0.5);

/// Local solves ([`Solver::polish`]) per search, from new incumbents.
const MAX_POLISHES: usize = 6;

/// Boxes narrower than this (mm, on both sides) are not split further.
const MIN_WIDTH_MM: f64 = 1e-12;

/// A box of `(s, q) = (r1 + r2, r1 - r2)` with its bound and the side to split.
#[derive(Debug, Clone)]
struct Cell {
    s: Interval,
    q: Interval,
    lb: f64,
    split_s: bool,
    /// The minimiser of the box's relaxation (least squares), for its children.
    hint: Option<[f64; 3]>,
    /// The cells of its `phi` searches, where its sub-boxes start theirs.
    phi_cells: Option<Rc<PhiCells>>,
}

impl Cell {
    fn new(s: Interval, q: Interval, b: &Bound) -> Self {
        Cell {
            s,
            q,
            lb: b.lb,
            split_s: b.split_s,
            hint: b.hint,
            phi_cells: None,
        }
    }

    /// The two halves across the side chosen by the bound.
    fn children(&self) -> [(Interval, Interval); 2] {
        if self.split_s {
            self.s.halves().map(|s| (s, self.q))
        } else {
            self.q.halves().map(|q| (self.s, q))
        }
    }
}

impl PartialEq for Cell {
    fn eq(&self, o: &Self) -> bool {
        self.lb.total_cmp(&o.lb) == Ordering::Equal
    }
}
impl Eq for Cell {}
impl PartialOrd for Cell {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cell {
    // BinaryHeap is a max-heap: the smallest bound must compare greatest.
    fn cmp(&self, o: &Self) -> Ordering {
        o.lb.total_cmp(&self.lb)
    }
}

/// The open boxes and the bounds of those already closed.
struct Queue {
    heap: BinaryHeap<Cell>,
    /// Boxes evaluated.
    boxes: usize,
    /// The smallest bound of the boxes dropped within the tolerance of the
    /// incumbent or too small to split.
    dropped_floor: f64,
    /// The floor at which the gap closed, if it did.
    closed_floor: f64,
}

impl Solver<'_> {
    /// The gap between an upper value `u` and a lower bound `l`, in the
    /// metric of the tolerance (E_max, or the RMS error).
    pub(super) fn gap(&self, u: f64, l: f64) -> f64 {
        match self.obj {
            Objective::Minimax => u - l,
            Objective::LeastSquares => (u / self.n).sqrt() - (l.max(0.0) / self.n).sqrt(),
        }
    }

    /// Whether the incumbent is within `tol` of the bound `lb`.
    pub(super) fn closes(&self, lb: f64, tol: f64) -> bool {
        self.best.is_some_and(|b| self.gap(b.value, lb) <= tol)
    }

    /// The branch and bound itself (see [`super::solve`]).
    pub(super) fn search(mut self, tol: f64, max_boxes: usize, start: &[(f64, f64)]) -> BnbOutcome {
        for &(x, y) in start {
            if self.in_root(x, y) {
                self.try_point(x, y);
            }
        }
        let mut queue = self.root_queue();
        self.polish(FIRST_POLISH_MM, tol);
        while let Some(cell) = queue.heap.pop() {
            let floor = cell.lb.min(queue.dropped_floor);
            if self.closes(floor, tol) {
                queue.closed_floor = floor;
                queue.heap.push(cell);
                break;
            }
            if queue.boxes >= max_boxes {
                queue.heap.push(cell);
                break;
            }
            if cell.s.width().max(cell.q.width()) < MIN_WIDTH_MM {
                // Too small to split further: keep its bound as part of the floor.
                queue.dropped_floor = queue.dropped_floor.min(cell.lb);
                continue;
            }
            for (cs, cq) in cell.children() {
                self.warm_cells.set(cell.phi_cells.clone());
                self.evaluate_child(&mut queue, cs, cq, cell.hint, tol);
                self.warm_cells.set(None);
            }
        }
        self.outcome(&queue)
    }

    /// The queue holding the root box (every `(r1, r2)` of the root box has
    /// `(r1 + r2, r1 - r2)` in it), its centre tried as an incumbent.
    fn root_queue(&mut self) -> Queue {
        let (r1, r2) = self.root;
        let root_s = (r1 + r2).outward();
        let root_q = (r1 - r2).outward();
        let mut queue = Queue {
            heap: BinaryHeap::new(),
            boxes: 1,
            dropped_floor: f64::INFINITY,
            closed_floor: f64::INFINITY,
        };
        if let Some(bd) = self.lower_bound(root_s, root_q, None, None) {
            queue.heap.push(Cell::new(root_s, root_q, &bd));
            self.try_centre(root_s, root_q);
        }
        queue
    }

    /// Bounds one child box, tries its incumbents, and queues it unless it
    /// is infeasible or within the tolerance of the incumbent.
    fn evaluate_child(
        &mut self,
        queue: &mut Queue,
        s: Interval,
        q: Interval,
        hint: Option<[f64; 3]>,
        tol: f64,
    ) {
        queue.boxes += 1;
        self.new_cells.set(None);
        let drop = DropAt {
            tol,
            floor: queue.dropped_floor,
        };
        let Some(bd) = self.lower_bound(s, q, hint, Some(drop)) else {
            return;
        };
        let before = self.best.map(|b| b.value);
        if self.best.is_none_or(|b| bd.lb < b.value) {
            // The model's minimiser first; the centre if there is none or
            // it is not feasible (each try may search phi along a relation).
            let tried = bd
                .guess
                .is_some_and(|(x, y)| self.in_root(x, y) && self.try_point(x, y).is_some());
            if !tried {
                self.try_centre(s, q);
            }
        }
        let after = self.best.map(|b| b.value);
        if after != before && self.polishes < MAX_POLISHES {
            // A new incumbent: solve locally from it.
            self.polishes += 1;
            self.polish((s.half_width(), q.half_width()), tol);
        }
        if self.closes(bd.lb, tol) {
            queue.dropped_floor = queue.dropped_floor.min(bd.lb);
        } else {
            let mut c = Cell::new(s, q, &bd);
            c.phi_cells = self.new_cells.take();
            queue.heap.push(c);
        }
    }

    /// The centre of an `(s, q)` box, tried as an incumbent when it lies in
    /// the root box.
    fn try_centre(&mut self, s: Interval, q: Interval) {
        let (cs, cq) = (s.mid(), q.mid());
        let (x, y) = (0.5 * (cs + cq), 0.5 * (cs - cq));
        if self.in_root(x, y) {
            self.try_point(x, y);
        }
    }

    /// What the search ends with: the incumbent with the certified floor, or
    /// why there is none.
    fn outcome(&self, queue: &Queue) -> BnbOutcome {
        let boxes = queue.boxes;
        let heap_floor = queue.heap.peek().map_or(f64::INFINITY, |c| c.lb);
        match self.best {
            Some(b) => {
                let lower = if queue.closed_floor.is_finite() {
                    queue.closed_floor
                } else {
                    heap_floor.min(queue.dropped_floor).min(b.value)
                };
                BnbOutcome::Found(BnbResult {
                    r1: b.r1,
                    r2: b.r2,
                    phi: b.phi,
                    value: b.value,
                    lower: lower.max(0.0),
                    boxes,
                })
            }
            None if queue.heap.is_empty() && !queue.dropped_floor.is_finite() => {
                BnbOutcome::Infeasible { boxes }
            }
            None => BnbOutcome::NoneFound { boxes },
        }
    }
}
