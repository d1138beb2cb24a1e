//! The paper's method: a real-coded genetic algorithm over `h1..h4` inside
//! the bounds.
//!
//! Binary tournament selection with Deb's feasibility rules (a feasible
//! individual beats an infeasible one; two feasible ones compare by objective;
//! two infeasible ones by total constraint violation), simulated binary
//! crossover (SBX) and polynomial mutation (Deb and Agrawal), and elitism.
//! The generator is ChaCha8 seeded by the caller, so a run is reproducible.

use crate::problem::{GaOptions, Objective, Prepared, STRICT_MARGIN_MM};
use crate::residual;
use exoglove_core::Geometry;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What the GA found.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GaResult {
    pub h_mm: [f64; 4],
    pub value: f64,
    pub generations: usize,
    pub evaluations: usize,
}

#[derive(Debug, Clone, Copy)]
struct Ind {
    h: [f64; 4],
    violation: f64,
    value: f64,
}

impl Ind {
    /// Deb's rules: is `self` better than `o`?
    fn better(&self, o: &Ind) -> bool {
        match (self.violation == 0.0, o.violation == 0.0) {
            (true, true) => self.value < o.value,
            (true, false) => true,
            (false, true) => false,
            (false, false) => self.violation < o.violation,
        }
    }
}

fn evaluate(p: &Prepared, obj: Objective, h: [f64; 4], buf: &mut Vec<f64>) -> Ind {
    let m = STRICT_MARGIN_MM;
    let short = |margin: f64| (m - margin).max(0.0);
    let mut violation = 0.0;
    for r in &p.relations {
        violation += short(r.margin_mm(&h));
    }
    let c = Geometry::new(p.l1_mm, h).constraints();
    violation += short(c.eq7_margin_mm) + short(c.eq8_margin_mm) + short(c.eq9_margin_mm);
    violation += short(c.eq10_margin_mm);
    let r1 = h[0].hypot(h[1]);
    let r2 = h[2].hypot(h[3]);
    let phi = h[0].atan2(h[1]) + h[2].atan2(h[3]);
    let value = if residual::a_values(p, r1, r2, buf) {
        residual::objective(buf, phi, obj)
    } else {
        // Out of reach at some posture: measure how far (mm of |AC|).
        let reach: f64 =
            p.d.iter()
                .map(|d| {
                    let ac = d.sqrt();
                    (ac - (r1 + r2)).max(0.0) + ((r1 - r2).abs() - ac).max(0.0)
                })
                .sum();
        violation += reach.max(m);
        f64::INFINITY
    };
    Ind {
        h,
        violation,
        value,
    }
}

/// Runs the GA: `o.generations` generations, or fewer when
/// `o.stall_generations` is set and the best individual (by Deb's rules) has
/// not improved for that many generations in a row.
pub(crate) fn run(p: &Prepared, obj: Objective, o: &GaOptions) -> GaResult {
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed);
    let m = STRICT_MARGIN_MM;
    let lo: [f64; 4] = p.bounds.h_mm.map(|(l, _)| l + m);
    let hi: [f64; 4] = p.bounds.h_mm.map(|(_, h)| h - m);
    let n = o.population.max(4);
    let mut buf = Vec::with_capacity(p.t.len());
    let mut evaluations = 0usize;
    let mut pop: Vec<Ind> = (0..n)
        .map(|_| {
            let h: [f64; 4] = core::array::from_fn(|k| rng.random_range(lo[k]..=hi[k]));
            evaluations += 1;
            evaluate(p, obj, h, &mut buf)
        })
        .collect();
    let pm = 0.25;
    let best_of = |pop: &[Ind]| {
        pop.iter()
            .copied()
            .reduce(|a, b| if b.better(&a) { b } else { a })
    };
    let mut best_so_far = best_of(&pop);
    let mut stalled = 0usize;
    let mut generations = 0usize;
    for _ in 0..o.generations {
        if o.stall_generations.is_some_and(|k| stalled >= k.max(1)) {
            break;
        }
        generations += 1;
        pop.sort_by(|a, b| {
            if a.better(b) {
                core::cmp::Ordering::Less
            } else if b.better(a) {
                core::cmp::Ordering::Greater
            } else {
                core::cmp::Ordering::Equal
            }
        });
        let mut next: Vec<Ind> = pop.iter().take(o.elites.min(n)).copied().collect();
        while next.len() < n {
            let pick = |rng: &mut ChaCha8Rng| {
                let a = pop[rng.random_range(0..n)];
                let b = pop[rng.random_range(0..n)];
                if b.better(&a) { b } else { a }
            };
            let (pa, pb) = (pick(&mut rng), pick(&mut rng));
            let (mut c1, mut c2) = (pa.h, pb.h);
            if rng.random::<f64>() < o.crossover_probability {
                for k in 0..4 {
                    if rng.random::<f64>() < 0.5 {
                        let u: f64 = rng.random();
                        let beta = if u <= 0.5 {
                            (2.0 * u).powf(1.0 / (o.eta_crossover + 1.0))
                        } else {
                            (1.0 / (2.0 * (1.0 - u))).powf(1.0 / (o.eta_crossover + 1.0))
                        };
                        let (x, y) = (c1[k], c2[k]);
                        c1[k] = 0.5 * ((1.0 + beta) * x + (1.0 - beta) * y);
                        c2[k] = 0.5 * ((1.0 - beta) * x + (1.0 + beta) * y);
                    }
                }
            }
            for c in [&mut c1, &mut c2] {
                for k in 0..4 {
                    if rng.random::<f64>() < pm {
                        let u: f64 = rng.random();
                        let e = 1.0 / (o.eta_mutation + 1.0);
                        let delta = if u < 0.5 {
                            (2.0 * u).powf(e) - 1.0
                        } else {
                            1.0 - (2.0 * (1.0 - u)).powf(e)
                        };
                        c[k] += delta * (hi[k] - lo[k]);
                    }
                    c[k] = c[k].clamp(lo[k], hi[k]);
                }
            }
            for c in [c1, c2] {
                if next.len() < n {
                    evaluations += 1;
                    next.push(evaluate(p, obj, c, &mut buf));
                }
            }
        }
        pop = next;
        let gen_best = best_of(&pop);
        match (gen_best, best_so_far) {
            (Some(g), Some(b)) if g.better(&b) => {
                best_so_far = Some(g);
                stalled = 0;
            }
            _ => stalled += 1,
        }
    }
    let best = best_of(&pop).unwrap_or(pop[0]);
    GaResult {
        h_mm: best.h,
        value: if best.violation == 0.0 {
            best.value
        } else {
            f64::INFINITY
        },
        generations,
        evaluations,
    }
}
