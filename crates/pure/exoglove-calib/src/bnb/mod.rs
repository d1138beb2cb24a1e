//! Deterministic global optimisation with a certificate: branch and bound
//! over `(s, q) = (r1 + r2, r1 - r2)`, with `phi` handled in closed form.
//!
//! The residuals are `a_i(r1, r2) + phi`, so for fixed `(r1, r2)` the best
//! `phi` is known exactly (centre of the spread, or minus the mean) and the
//! objective is convex in `phi`. The bounds on `h1..h4` confine `beta2 = atan(h1/h2)`
//! to an interval `I2(r1)` and `beta3` to `I3(r2)`, both with monotone ends, so
//! `phi = beta2 + beta3` lies in `I2(r1) + I3(r2)`.
//!
//! **Why `(s, q)`.** The residuals depend on `(r1, r2)` through
//! `g_i = (s^2 + q^2 - 2 AC_i^2) / (s^2 - q^2)`: fast along `s`, slowly along `q`,
//! so the nearly equally good `(r1, r2)` form a valley along `r1 + r2 = const`.
//! Boxes axis-aligned in `(r1, r2)` must be small in both directions there;
//! boxes in `(s, q)` are split along the side that carries more of the
//! remainder (below) and stay long in `q`. `g_i` is also monotone in `s` and in
//! `|q|`, so its range over a box is exact at the corners. The root box covers
//! the `(r1, r2)` root box; each box works with the `(r1, r2)` ranges of its
//! points inside the root box.
//!
//! On a box:
//! * **Lower bound** ([`bounds`]). Exact ranges of every `g_i` (corners in
//!   `(s, |q|)`, and corners plus edge stationary points in `(r1, r2)`,
//!   intersected), so an interval for every `a_i`. The range of `phi` comes
//!   from the ends of `I2`, `I3` (exact, from their monotone pieces), narrowed
//!   by a search over `(beta2, beta3)` cells on which relations and Eqs 7, 8,
//!   10 are checked in interval arithmetic ([`phi`]), and intersected with the
//!   affine end bounds below taken over the box. The minimum over `phi`
//!   of the relaxed objective is exact, a valid but first-order bound. The
//!   second-order bound uses the centred form
//!   `a_i = a_i(c) + grad a_i(c) . delta + e_i`, `|e_i| <= w_i`, with the
//!   ends of `phi` linearised the same way: for minimax by LP
//!   duality on the affine pieces ([`minimax_dual`]), for least squares by
//!   Lagrangian duality on the per-residual relaxation
//!   `sum dist(0, [L_i - w_i, L_i + w_i])^2` ([`lsq_dual`]; valid for any
//!   multipliers, which come from a small active-set solve).
//! * **Postures at their reach limit.** Where `|g_i|` comes close to 1 on a
//!   box the gradient of `a_i = acos g_i - ...` is unbounded and the centred
//!   form fails; there the row of that posture is the chord form of `acos`
//!   (between its chord over the range of `g_i` and the parallel tangent,
//!   `acos` being convex on `[-1, 0]` and concave on `[0, 1]`) composed with
//!   the centred form of `g_i`, so the other postures keep their
//!   second-order rows. Random joints whose 90 deg posture is nearly
//!   straight at the optimum needed thousands of first-order boxes before.
//! * **Ends of `phi`.** The bound-limited ends (`asin(h1_hi / r1) + ...`)
//!   and, where a bound and a relation between the sides meet, the vertex
//!   bounds of [`vertex`] (`asin(h1_hi / r1) + asin(h1_hi / r2)` for `h1` at
//!   its upper bound with `h3 < h1`, and the like): each holds at every
//!   feasible point, so the tightest at the box centre is linearised with a
//!   mean-value remainder, and the relation-limited end is second order too.
//! * **Pruning.** A box is dropped when a posture is out of reach everywhere in
//!   it, when no `(beta2, beta3)` cell can be feasible or the affine end
//!   bounds cross, or when its bound is within the tolerance of the incumbent.
//!   The bounds without the cell search are taken first, and a box they
//!   already close is dropped on them when that bound is at least the
//!   smallest bound dropped so far (the certified floor is that minimum, so
//!   it is unchanged); about half the boxes close that way, and the cell
//!   search narrows `phi` on only a tenth of the boxes it runs on.
//! * **Wide boxes** ([`crate::lp::box_excludes`]). Where the bound is far
//!   below the incumbent (the remainders of a wide box exceed the residuals),
//!   the LP relaxation in `(A, B, C)` of the unconstrained fit, with the box
//!   in `(s, |q|, phi)` as more rows, is tested at the floor: where nothing
//!   in the box fits within it, the box is dropped with the floor as its
//!   bound. It is exact in the data term and relaxes only the box and the
//!   bounds on `h1..h4`; on the `random_joints` bench it drops a fifth of the boxes.
//! * **Incumbent** ([`incumbent`]). At the minimiser of the box's affine model
//!   (else at the box centre), the best `phi` for the bounds, clipped to the
//!   vertex bounds at the point (tightened by the margin), is taken and
//!   checked with the exact feasible set of the family ([`crate::family`]);
//!   where a bound and a relation pin the end that clipped `phi` is feasible
//!   at once. Otherwise (Eq 7-10 or a relation within a side cut it) the
//!   nearest feasible `phi` is searched, with the exact test where the
//!   sampled one fails (near a pinned family it misses the few feasible members).
//! * **Local solve** ([`Solver::polish`]). From the start points and from
//!   each new incumbent (a few times per search), trust-region steps on the
//!   affine model of a small box around the incumbent (the model's minimiser
//!   over the box, linearised ends of `phi` included) find the optimum
//!   within the first boxes; the search then only has to prove it.
//!
//! Boxes are processed best bound first ([`search`]); the certified gap is
//! the incumbent minus the smallest bound left (or dropped within tolerance).
//!
//! **Why the certificate is rigorous.** Every quantity a bound rests on is an
//! enclosure: ranges of monotone functions at the ends of their monotone
//! pieces, interval arithmetic ([`interval`]) for products and sums, and
//! remainders of the centred forms from enclosures of the first and second
//! derivatives over the whole box (the chord form from the convexity of
//! `acos` on the widened range of `g_i`); each is widened by an allowance
//! larger than its rounding error. The vertex bounds drop constraints, so
//! they are relaxations, and so is the LP test of a wide box (each of its
//! rows holds at every linkage of the box, and its clipping errs towards
//! feasible). The dual bounds hold for any multipliers, so the
//! approximate solves that choose them cannot make them invalid. A box is
//! only called infeasible when a posture or a constraint provably fails on
//! all of it. The incumbent (local solves included) is checked with the
//! exact feasible set, so the reported value is attained.
//!
//! * **Eq 8.** `r1^2 + r2^2 + 2 r1 r2 sin phi < 4 l1^2` is `sin phi < u(r1, r2)`:
//!   on a box whose `phi` lies above 90 deg it bounds `phi` below by
//!   `pi - asin u`, below 90 deg above by `asin u`, linearised the same way
//!   ([`vertex::eq8_linear`]) and used by the incumbent in closed form. Three
//!   joints of seed 5 of the `random_joints` bench (Eq 8 limiting `phi`)
//!   ran to the box budget with gaps up to 0.16 deg before.
//!
//! * **The cell search from the parent's cells** ([`phi::PhiCells`]). The
//!   cells the searches of a box end with cover every `(beta2, beta3)` that
//!   may be feasible on it, so its sub-boxes start their searches from them
//!   instead of from their hulls: a third fewer cell tests.
//!
//! todo: the `(beta2, beta3)` cell search is still about a tenth of the
//! solve on the `random_joints` bench, and it decides the bound where a
//! relation limits `phi` (skipping it on sub-boxes of a box where it did not
//! narrow `phi` left 1 % of the joints unproven). An early stop that can tell
//! the boxes where it matters apart would save most of it.
//! todo: wide boxes still get a zero bound from the centred form, and the
//! LP relaxation above only says whether a box can be dropped at the floor.
//! A cheaper test (its polygon clipping is most of its cost) could run on
//! every box that does not hold the incumbent: run there it drops a quarter
//! of the boxes, but costs more than it saves.
//! todo: the local solve ([`Solver::polish`], about a sixth of the solve)
//! walks a valley along `q` in steps of its trust region, which only grows
//! until its first failure; on some joints it ends about 1e-5 rad above the
//! optimum, which the search then finds. A region that grows again (tried)
//! zigzags across the valley and saves nothing; a second-order step along the
//! valley (or a Newton step on the active pieces) is the next thing to try,
//! and the likely way to the paper's MP joint under 100 us.

mod bounds;
mod incumbent;
mod interval;
mod lsq_dual;
mod minimax_dual;
mod phi;
mod qp;
mod search;
mod vertex;

#[cfg(test)]
mod golden;
#[cfg(test)]
mod tests;

use crate::problem::{Objective, Prepared};
use interval::Interval;
use phi::{CellQueue, PhiCells};

/// Result of the branch and bound.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BnbResult {
    pub r1: f64,
    pub r2: f64,
    pub phi: f64,
    /// Objective at the incumbent (rad, or rad^2 for least squares).
    pub value: f64,
    /// Proven lower bound of the objective over the feasible set.
    pub lower: f64,
    /// Boxes evaluated.
    pub boxes: usize,
}

/// What the branch and bound ends with.
#[derive(Debug, Clone, Copy)]
pub(crate) enum BnbOutcome {
    /// A feasible optimum (possibly with an open gap).
    Found(BnbResult),
    /// Every box was proven infeasible.
    Infeasible { boxes: usize },
    /// The budget ran out before a feasible point was found.
    NoneFound { boxes: usize },
}

/// Runs the branch and bound. `tol` is the gap at which it stops, in the
/// units of the gap metric (E_max for minimax, the RMS error for least
/// squares, rad); `start` are points `(r1, r2)` tried first as incumbents.
pub(crate) fn solve(
    p: &Prepared,
    obj: Objective,
    tol: f64,
    max_boxes: usize,
    start: &[(f64, f64)],
) -> BnbOutcome {
    Solver::new(p, obj).search(tol, max_boxes, start)
}

/// Postures up to which the centred (second-order) bounds are used.
const MAX_CENTRED: usize = 32;

/// The best feasible point found so far.
#[derive(Debug, Clone, Copy)]
struct Incumbent {
    r1: f64,
    r2: f64,
    phi: f64,
    /// Its objective.
    value: f64,
}

/// The state of one branch and bound: the problem, the incumbent, and
/// scratch space reused from box to box.
struct Solver<'a> {
    p: &'a Prepared,
    obj: Objective,
    /// Postures, as a float.
    n: f64,
    /// Scratch for the `a_i` of a point.
    buf: Vec<f64>,
    /// Lower and upper ends of every `a_i` over the current box.
    lo_a: Vec<f64>,
    hi_a: Vec<f64>,
    /// Range of every `g_i` over the whole `(s, q)` box (for the centred form).
    g_rng: Vec<Interval>,
    /// The affine pieces of the minimax dual (kept for their allocation).
    pieces: Vec<minimax_dual::Piece>,
    best: Option<Incumbent>,
    /// The root ranges of `r1` and `r2` (from the bounds).
    root: (Interval, Interval),
    /// The minimiser of the last box's affine model, `(delta_s, delta_q)`.
    guess: Option<(f64, f64)>,
    /// Least squares: where to start the relaxation's minimisation on the
    /// next box (the parent's minimiser, `(s, q, phi)`); set to this box's.
    hint: Option<[f64; 3]>,
    /// The cells of the search in [`Solver::phi_end`] (kept for their allocation).
    cells: core::cell::RefCell<CellQueue>,
    /// The bounds on the ends of `phi` where a bound and a relation meet.
    vertices: Vec<vertex::Vertex>,
    /// Local solves done from new incumbents.
    polishes: usize,
    /// In a local solve: the guess of a box is the minimiser of its whole
    /// affine model (else where the pieces of the best dual meet).
    polishing: bool,
    /// The cells the parent box's `phi` searches ended with, for this box's.
    warm_cells: core::cell::Cell<Option<std::rc::Rc<PhiCells>>>,
    /// The cells this box's `phi` searches ended with, for its sub-boxes.
    new_cells: core::cell::Cell<Option<std::rc::Rc<PhiCells>>>,
    /// The buffers of [`crate::lp::box_excludes`].
    lp: crate::lp::Scratch,
}

impl<'a> Solver<'a> {
    /// A solver for `p`, with no incumbent yet; the root box is the range of
    /// `(r1, r2)` that the bounds on `h1..h4` allow.
    fn new(p: &'a Prepared, obj: Objective) -> Self {
        let b = &p.bounds.h_mm;
        let r1 = Interval::new(b[0].0.hypot(b[1].0), b[0].1.hypot(b[1].1));
        let r2 = Interval::new(b[2].0.hypot(b[3].0), b[2].1.hypot(b[3].1));
        Solver {
            p,
            obj,
            n: p.t.len() as f64,
            buf: Vec::new(),
            lo_a: Vec::new(),
            hi_a: Vec::new(),
            g_rng: Vec::new(),
            pieces: Vec::new(),
            best: None,
            root: (r1, r2),
            guess: None,
            hint: None,
            cells: Default::default(),
            vertices: vertex::vertices(p),
            polishes: 0,
            polishing: false,
            warm_cells: Default::default(),
            new_cells: Default::default(),
            lp: Default::default(),
        }
    }

    /// Whether `(r1, r2)` lies in the root box.
    fn in_root(&self, r1: f64, r2: f64) -> bool {
        self.root.0.contains(r1) && self.root.1.contains(r2)
    }
}
