//! The second-order lower bound of `E_max` on a box, by LP duality on the
//! affine pieces of the centred form.

use super::Solver;
use super::bounds::{Centred, Linear};

/// Pieces (largest at the box centre) combined in the minimax dual bound.
/// On the `random_joints` bench 6 needed 0.3 % fewer boxes at 4 % more work
/// (the singles, pairs and triples of 6 pieces are 56 duals, of 5 only 35).
const TOP_PIECES: usize = 5;

/// An affine lower bound `c + gs delta_s + gq delta_q` of one piece of the
/// minimax objective.
#[derive(Debug, Clone, Copy)]
pub(super) struct Piece {
    c: f64,
    gs: f64,
    gq: f64,
}

impl Piece {
    fn new(c: f64, gs: f64, gq: f64) -> Self {
        Piece { c, gs, gq }
    }
}

/// The affine pieces on the box: `(a_i - a_j)/2`, `a_i + Plo`, `-a_i - Phi`
/// with `Plo`, `Phi` as box constants, then with their linearisations where
/// there are any, then zero; each minus its remainders.
fn fill_pieces(
    f: &mut Vec<Piece>,
    c: &Centred,
    plo: f64,
    phi_hi: f64,
    (lo_lin, hi_lin): (Option<Linear>, Option<Linear>),
) {
    f.clear();
    let n = c.n;
    let row = |i: usize| c.rows[i];
    for i in 0..n {
        for j in 0..n {
            if i != j {
                let (a, b) = (row(i), row(j));
                f.push(Piece::new(
                    0.5 * (a[0] - b[0]) - 0.5 * (c.w[i] + c.w[j]),
                    0.5 * (a[1] - b[1]),
                    0.5 * (a[2] - b[2]),
                ));
            }
        }
        let a = row(i);
        f.push(Piece::new(a[0] + plo - c.w[i], a[1], a[2]));
        f.push(Piece::new(-a[0] - phi_hi - c.w[i], -a[1], -a[2]));
    }
    for i in 0..n {
        let a = row(i);
        if let Some(l) = lo_lin {
            f.push(Piece::new(
                a[0] + l.value - c.w[i] - l.rem,
                a[1] + l.ds,
                a[2] + l.dq,
            ));
        }
        if let Some(l) = hi_lin {
            f.push(Piece::new(
                -a[0] - l.value - c.w[i] - l.rem,
                -a[1] - l.ds,
                -a[2] - l.dq,
            ));
        }
    }
    f.push(Piece::new(0.0, 0.0, 0.0));
}

/// The indices of the (at most [`TOP_PIECES`]) pieces largest at the centre,
/// largest first: the likely active set.
fn top_pieces(f: &[Piece]) -> ([usize; TOP_PIECES], usize) {
    let mut top = [usize::MAX; TOP_PIECES];
    let mut nt = 0;
    for k in 0..f.len() {
        let mut pos = nt;
        while pos > 0 && f[top[pos - 1]].c < f[k].c {
            pos -= 1;
        }
        if pos < TOP_PIECES {
            let end = nt.min(TOP_PIECES - 1);
            for q in (pos..end).rev() {
                top[q + 1] = top[q];
            }
            top[pos] = k;
            nt = (nt + 1).min(TOP_PIECES);
        }
    }
    (top, nt)
}

/// The best dual value over weights on the single pieces, pairs and triples
/// of `idx`, and the triple that gave it (if a triple did).
fn best_dual(f: &[Piece], idx: &[usize], half: (f64, f64)) -> (f64, Option<(usize, usize, usize)>) {
    let (h1, h2) = half;
    let dual = |lam: &[(usize, f64)]| -> f64 {
        let (mut v, mut g1, mut g2) = (0.0, 0.0, 0.0);
        for &(k, l) in lam {
            v += l * f[k].c;
            g1 += l * f[k].gs;
            g2 += l * f[k].gq;
        }
        v - g1.abs() * h1 - g2.abs() * h2
    };
    let mut best = f64::NEG_INFINITY;
    let mut vertex = None;
    for (ai, &k) in idx.iter().enumerate() {
        best = best.max(dual(&[(k, 1.0)]));
        for (bi, &l) in idx.iter().enumerate().skip(ai + 1) {
            // The dual along the pair is concave piecewise linear in t:
            // try the ends and the kinks where a gradient component vanishes.
            for (gk, gl) in [(f[k].gs, f[l].gs), (f[k].gq, f[l].gq)] {
                let den = gk - gl;
                if den.abs() > 1e-300 {
                    let t = -gl / den;
                    if t > 0.0 && t < 1.0 {
                        best = best.max(dual(&[(k, t), (l, 1.0 - t)]));
                    }
                }
            }
            for &m in idx.iter().skip(bi + 1) {
                // Weights cancelling the gradient: the barycentric
                // coordinates of the origin in the triangle of the gradients.
                let cross = |a: usize, b: usize| f[a].gs * f[b].gq - f[a].gq * f[b].gs;
                let (x, y, z) = (cross(l, m), cross(m, k), cross(k, l));
                let den = x + y + z;
                if den.abs() > 1e-300 {
                    let lam = [x / den, y / den, z / den];
                    if lam.iter().all(|v| *v >= 0.0) {
                        let v = dual(&[(k, lam[0]), (l, lam[1]), (m, lam[2])]);
                        if v > best {
                            best = v;
                            vertex = Some((k, l, m));
                        }
                    }
                }
            }
        }
    }
    (best, vertex)
}

/// Where the three pieces meet, clipped into the box: the minimiser of the
/// affine model, a candidate incumbent.
fn meeting_point(
    f: &[Piece],
    (k, l, m): (usize, usize, usize),
    (h1, h2): (f64, f64),
) -> Option<(f64, f64)> {
    let (a1, a2, b1) = (f[k].gs - f[l].gs, f[k].gq - f[l].gq, f[l].c - f[k].c);
    let (c1, c2, e1) = (f[k].gs - f[m].gs, f[k].gq - f[m].gq, f[m].c - f[k].c);
    let det = a1 * c2 - a2 * c1;
    (det.abs() > 1e-300).then(|| {
        (
            ((b1 * c2 - a2 * e1) / det).clamp(-h1, h1),
            ((a1 * e1 - b1 * c1) / det).clamp(-h2, h2),
        )
    })
}

/// The minimiser over the box `|delta| <= half` of the maximum of the
/// pieces, among the candidate vertices that the pieces largest at the
/// centre make: the corners, the points of the edges where two of them meet
/// and the points inside where three meet (the minimum of a maximum of
/// affine functions over a rectangle is at one of these). The maximum is
/// taken over every piece. A heuristic (a piece left out may meet the others
/// elsewhere), for the local solves of [`Solver::polish`].
fn model_minimiser(f: &[Piece], half: (f64, f64)) -> Option<((f64, f64), f64)> {
    let (h1, h2) = half;
    let (top, nt) = top_pieces(f);
    let idx = &top[..nt];
    // The minimum is at least the largest minimum of a piece over the box:
    // a piece whose maximum over the box is below that never decides it.
    let floor = f.iter().fold(f64::NEG_INFINITY, |m, p| {
        m.max(p.c - p.gs.abs() * h1 - p.gq.abs() * h2)
    });
    let live: Vec<Piece> = f
        .iter()
        .filter(|p| p.c + p.gs.abs() * h1 + p.gq.abs() * h2 >= floor)
        .copied()
        .collect();
    let value = |x: f64, y: f64| {
        live.iter()
            .fold(f64::NEG_INFINITY, |m, p| m.max(p.c + p.gs * x + p.gq * y))
    };
    let mut best: Option<(f64, (f64, f64))> = None;
    let mut consider = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() && x.abs() <= h1 && y.abs() <= h2 {
            let v = value(x, y);
            if best.is_none_or(|(b, _)| v < b) {
                best = Some((v, (x, y)));
            }
        }
    };
    for (x, y) in [(-h1, -h2), (-h1, h2), (h1, -h2), (h1, h2)] {
        consider(x, y);
    }
    for (ai, &k) in idx.iter().enumerate() {
        for (bi, &l) in idx.iter().enumerate().skip(ai + 1) {
            let (dc, ds, dq) = (f[k].c - f[l].c, f[k].gs - f[l].gs, f[k].gq - f[l].gq);
            // Where the two meet on each edge.
            for e in [-h1, h1] {
                if dq != 0.0 {
                    consider(e, -(dc + ds * e) / dq);
                }
            }
            for e in [-h2, h2] {
                if ds != 0.0 {
                    consider(-(dc + dq * e) / ds, e);
                }
            }
            for &m in idx.iter().skip(bi + 1) {
                if let Some((x, y)) = meeting_point(f, (k, l, m), (f64::INFINITY, f64::INFINITY)) {
                    consider(x, y);
                }
            }
        }
    }
    best.map(|(v, p)| (p, v))
}

impl Solver<'_> {
    /// A second-order lower bound of `E_max` on a box. For every `r` the best
    /// `phi` in `[Plo(r), Phi(r)]` gives `max((max a - min a)/2, max a + Plo, -min a - Phi)`;
    /// with the centred form each of the pieces `(a_i - a_j)/2`, `a_i + Plo`,
    /// `-a_i - Phi` is bounded below by an affine function of `delta = (s, q) - c`
    /// minus its remainder (`Plo`, `Phi` both as box constants and, where the
    /// bound functions are smooth, linearised). The minimum over the box of the
    /// maximum of affine functions `f_k` is bounded below by LP duality: for any
    /// weights `lambda >= 0` summing to 1, `sum lambda_k f_k(0) - sum_d |sum lambda_k grad f_k|_d h_d`.
    /// Weights are tried on the single pieces, pairs and triples of the pieces
    /// largest at the centre; each gives a valid bound and the best is kept
    /// (less a rounding allowance). Where the three pieces of the best triple
    /// meet is the affine model's minimiser, a candidate incumbent.
    pub(super) fn centred_minimax(
        &mut self,
        c: &Centred,
        plo: f64,
        phi_hi: f64,
        lin: (Option<Linear>, Option<Linear>),
    ) -> f64 {
        let mut f = core::mem::take(&mut self.pieces);
        fill_pieces(&mut f, c, plo, phi_hi, lin);
        if self.polishing {
            // A local solve needs the minimiser; its value (the model's
            // minimum, up to the pieces left out) only tells it when to stop,
            // and is no bound of the certificate.
            let m = model_minimiser(&f, c.half);
            self.guess = m.map(|(p, _)| p);
            self.pieces = f;
            return m.map_or(0.0, |(_, v)| v);
        }
        let (top, nt) = top_pieces(&f);
        let (best, vertex) = best_dual(&f, &top[..nt], c.half);
        self.guess = vertex.and_then(|v| meeting_point(&f, v, c.half));
        self.pieces = f;
        // The pieces are sums of a few terms below 2 pi: a few ulps each.
        (best.max(0.0) * (1.0 - 1e-9) - 1e-14).max(0.0)
    }
}
