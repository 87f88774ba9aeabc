//! The reference design problem of section VII (erratum E9): end conditions fixed exactly,
//! free control points proposed by a clarabel QP (minimum acceleration) under linear sufficient
//! conditions for (62), snapped to exact decimals, then certified exactly.

use super::bernstein::{binomial, Bernstein};
use super::certificate::ReferenceCertificate;
use super::curve::Reference;
use super::ReferenceError;
use crate::exact::{rational_to_string, RMat};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use rug::{Integer, Rational};

/// Position and velocity of the flat outputs at one end of the reference.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EndCondition {
    /// (x, y) in m.
    pub position: [Rational; 2],
    /// (ẋ, ẏ) in m/s.
    pub velocity: [Rational; 2],
}

/// The constraint set (62), exact bounds:
/// x_min ≤ x_d ≤ x_max, y_min ≤ y_d ≤ y_max, v_min ≤ v_d ≤ v_max and, when
/// `heading_half_plane`, −90° ≤ θ_d ≤ 90°.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Constraints {
    /// Lower bound of x_d (m).
    pub x_min: Rational,
    /// Upper bound of x_d (m).
    pub x_max: Rational,
    /// Lower bound of y_d (m).
    pub y_min: Rational,
    /// Upper bound of y_d (m).
    pub y_max: Rational,
    /// Lower bound of v_d (m/s), ≥ 0.
    pub v_min: Rational,
    /// Upper bound of v_d (m/s).
    pub v_max: Rational,
    /// Whether θ_d = atan2(ẏ_d, ẋ_d) must stay in [−90°, 90°] (equivalently ẋ_d ≥ 0 with
    /// v_d > 0).
    pub heading_half_plane: bool,
}

/// The full design problem: degree n of (63), interval [t₀, t_f], end conditions, (62).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReferenceSpec {
    /// Degree n of the Bézier curve (paper: 11; at least 3).
    pub degree: usize,
    /// Start time t₀ (s).
    pub t0: Rational,
    /// End time t_f (s).
    pub tf: Rational,
    /// Conditions at t₀.
    pub start: EndCondition,
    /// Conditions at t_f.
    pub end: EndCondition,
    /// The constraint set (62).
    pub constraints: Constraints,
}

fn q(n: i64, d: i64) -> Rational {
    Rational::from((n, d))
}

impl ReferenceSpec {
    /// Section VII: degree 11 on [0, 5] s from (0, 0) to (4, 7) with ẋ = ẏ = 1 m/s at both ends
    /// (so X(0) = [0, 0, √2, 45°], X(5) = [4, 7, √2, 45°]), and (62): 0 ≤ x ≤ 5, 0 ≤ y ≤ 10,
    /// −90° ≤ θ_d ≤ 90°, 0.1 ≤ v_d ≤ 10.
    pub fn paper() -> Self {
        ReferenceSpec {
            degree: 11,
            t0: q(0, 1),
            tf: q(5, 1),
            start: EndCondition {
                position: [q(0, 1), q(0, 1)],
                velocity: [q(1, 1), q(1, 1)],
            },
            end: EndCondition {
                position: [q(4, 1), q(7, 1)],
                velocity: [q(1, 1), q(1, 1)],
            },
            constraints: Constraints {
                x_min: q(0, 1),
                x_max: q(5, 1),
                y_min: q(0, 1),
                y_max: q(10, 1),
                v_min: q(1, 10),
                v_max: q(10, 1),
                heading_half_plane: true,
            },
        }
    }

    /// Checks the spec once, at the door: n ≥ 3, t₀ < t_f, lower ≤ upper bounds,
    /// 0 ≤ v_min ≤ v_max, and v_min > 0 when the heading constraint is on (θ_d needs v_d > 0).
    pub fn validate(&self) -> Result<(), ReferenceError> {
        if self.degree < 3 {
            return Err(ReferenceError::DegreeTooLow {
                degree: self.degree,
            });
        }
        if self.t0 >= self.tf {
            return Err(ReferenceError::EmptyInterval {
                t0: rational_to_string(&self.t0),
                tf: rational_to_string(&self.tf),
            });
        }
        let c = &self.constraints;
        for (what, lo, hi) in [
            ("x", &c.x_min, &c.x_max),
            ("y", &c.y_min, &c.y_max),
            ("v", &c.v_min, &c.v_max),
        ] {
            if lo > hi {
                return Err(ReferenceError::InvalidBounds {
                    what,
                    lo: rational_to_string(lo),
                    hi: rational_to_string(hi),
                });
            }
        }
        if c.v_min < 0 {
            return Err(ReferenceError::InvalidBounds {
                what: "v (negative lower bound)",
                lo: rational_to_string(&c.v_min),
                hi: rational_to_string(&c.v_max),
            });
        }
        if c.heading_half_plane && c.v_min <= 0 {
            return Err(ReferenceError::HeadingNeedsPositiveSpeed {
                v_min: rational_to_string(&c.v_min),
            });
        }
        Ok(())
    }

    /// The four control points per axis fixed by the end conditions, exactly:
    /// α₀ = σ(t₀), α₁ = σ(t₀) + (t_f − t₀)/n · σ̇(t₀), α_{n−1} = σ(t_f) − (t_f − t₀)/n · σ̇(t_f),
    /// α_n = σ(t_f) (endpoint interpolation and the derivative formula). Returned as
    /// `[axis][(index, value); 4]`.
    pub fn fixed_control_points(&self) -> [[(usize, Rational); 4]; 2] {
        let n = self.degree;
        let h = Rational::from(&self.tf - &self.t0) / Rational::from(n);
        [0, 1].map(|axis| {
            let p0 = self.start.position[axis].clone();
            let v0 = &self.start.velocity[axis];
            let pf = self.end.position[axis].clone();
            let vf = &self.end.velocity[axis];
            let a1: Rational = &p0 + Rational::from(&h * v0);
            let an1: Rational = &pf - Rational::from(&h * vf);
            [(0, p0), (1, a1), (n - 1, an1), (n, pf)]
        })
    }
}

/// Options of [`design`], with documented defaults.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DesignOptions {
    /// The free control points are rounded to this many decimals (default 9) to become exact
    /// rationals.
    pub snap_decimals: u32,
    /// Subdivision budget of each exact bound check (default 4096 pieces).
    pub max_pieces: usize,
    /// Target tightness of the certified min/max enclosures (default 1e−9).
    pub range_tol: Rational,
}

impl Default for DesignOptions {
    fn default() -> Self {
        DesignOptions {
            snap_decimals: 9,
            max_pieces: 4096,
            range_tol: q(1, 1_000_000_000),
        }
    }
}

/// The QP's proposal (untrusted): all control points in f64 and the solver's report.
#[derive(Clone, Debug, PartialEq)]
pub struct QpProposal {
    /// Control points of x_d, α_{x0} … α_{xn}.
    pub x: Vec<f64>,
    /// Control points of y_d.
    pub y: Vec<f64>,
    /// clarabel's status, e.g. `Solved`.
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// The solver's objective ∫ ẍ² + ÿ² dt (f64).
    pub objective: f64,
}

/// A designed and certified reference.
#[derive(Clone, Debug)]
pub struct Design {
    /// The reference with exact control points.
    pub reference: Reference,
    /// The solver's raw proposal.
    pub proposal: QpProposal,
    /// The certificate: every claim of (62) certified (otherwise [`design`] fails).
    pub certificate: ReferenceCertificate,
}

/// The exact Gram matrix H of the acceleration cost: ∫_{t₀}^{t_f} ẍ(t)² dt = αᵀ H α for
/// x(t) = Σ αₖ B_{k,n}(t). With a = D₂α the control points of ẍ (degree m = n − 2,
/// aₖ = n(n−1)/T² (αₖ − 2α_{k+1} + α_{k+2})) and
/// M_{ij} = ∫ B_{i,m} B_{j,m} dt = T·C(m,i)C(m,j) / (C(2m,i+j)(2m+1)), H = D₂ᵀ M D₂.
///
/// Errors: [`ReferenceError::DegreeTooLow`] for n < 2, [`ReferenceError::EmptyInterval`].
pub fn acceleration_gram(
    degree: usize,
    t0: &Rational,
    tf: &Rational,
) -> Result<RMat, ReferenceError> {
    if degree < 2 {
        return Err(ReferenceError::DegreeTooLow { degree });
    }
    if t0 >= tf {
        return Err(ReferenceError::EmptyInterval {
            t0: rational_to_string(t0),
            tf: rational_to_string(tf),
        });
    }
    let n = degree;
    let m = n - 2;
    let span = Rational::from(tf - t0);
    let f = Rational::from(n * (n - 1)) / Rational::from(span.square_ref());
    let mut d2_rows = Vec::with_capacity(m + 1);
    for k in 0..=m {
        let mut row = vec![Rational::new(); n + 1];
        row[k] = f.clone();
        row[k + 1] = Rational::from(-2) * &f;
        row[k + 2] = f.clone();
        d2_rows.push(row);
    }
    let d2 = RMat::from_rows(d2_rows)?;
    let mut m_rows = Vec::with_capacity(m + 1);
    for i in 0..=m {
        let row = (0..=m)
            .map(|j| {
                let num = binomial(m, i) * binomial(m, j);
                let den = binomial(2 * m, i + j) * Integer::from(2 * m + 1);
                Rational::from((num, den)) * &span
            })
            .collect();
        m_rows.push(row);
    }
    let gram = RMat::from_rows(m_rows)?;
    Ok(d2.transpose().mul(&gram)?.mul(&d2)?)
}

/// The rational multiplier c = v_max · 7071/10000 used for the linear speed condition: with
/// |ẋ|, |ẏ| ≤ c, v² ≤ 2c² = 0.99998 v_max² ≤ v_max² (since 2 · 0.7071² < 1).
pub fn speed_box(v_max: &Rational) -> Rational {
    v_max * q(7071, 10_000)
}

fn csc_from_dense(rows: &[Vec<f64>]) -> CscMatrix<f64> {
    CscMatrix::from(rows)
}

/// Proposes all control points by a clarabel QP (untrusted):
/// minimize ∫ (ẍ² + ÿ²) dt = αₓᵀHαₓ + α_yᵀHα_y subject to the fixed end control points
/// (equalities) and the linear sufficient conditions for (62) on Bernstein control points:
/// x_min ≤ α_{xk} ≤ x_max, y_min ≤ α_{yk} ≤ y_max; the velocity control points
/// d_k = n/T (α_{k+1} − α_k) satisfy |d_{xk}|, |d_{yk}| ≤ [`speed_box`]`(v_max)` and, when the
/// heading constraint is on or v_min > 0, d_{xk} ≥ v_min (so ẋ ≥ v_min, hence v ≥ v_min and
/// θ_d ∈ (−90°, 90°)). These imply (62) by the convex-hull property (proofs/reference.md).
///
/// Errors: [`ReferenceError::QpInfeasible`] when clarabel reports primal infeasibility (with an
/// exact end-condition conflict when one exists, see [`end_conflict`]),
/// [`ReferenceError::QpFailed`] for any other non-solved status.
pub fn propose(spec: &ReferenceSpec) -> Result<QpProposal, ReferenceError> {
    spec.validate()?;
    let n = spec.degree;
    let p = qp_objective(spec)?;
    let mut rows = QpRows::default();
    rows.fixed_ends(spec);
    let n_eq = rows.a.len();
    rows.position_bounds(spec);
    rows.velocity_bounds(spec);
    let n_ineq = rows.a.len() - n_eq;
    let p_csc = csc_from_dense(&p).to_triu();
    let a_csc = csc_from_dense(&rows.a);
    let qvec = vec![0.0; 2 * (n + 1)];
    let cones = [
        SupportedConeT::ZeroConeT(n_eq),
        SupportedConeT::NonnegativeConeT(n_ineq),
    ];
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver =
        DefaultSolver::new(&p_csc, &qvec, &a_csc, &rows.b, &cones, settings).map_err(|e| {
            ReferenceError::QpSetup {
                message: e.to_string(),
            }
        })?;
    solver.solve();
    let status = solver.solution.status;
    let status_text = format!("{status:?}");
    match status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Err(ReferenceError::QpInfeasible {
                status: status_text,
                end_conflict: end_conflict(spec).map(Box::new),
            })
        }
        _ => {
            return Err(ReferenceError::QpFailed {
                status: status_text,
            })
        }
    }
    let z = &solver.solution.x;
    if let Some((index, value)) = z.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ReferenceError::NonFiniteSolution {
            index,
            value: *value,
        });
    }
    Ok(QpProposal {
        x: z[..=n].to_vec(),
        y: z[n + 1..].to_vec(),
        status: status_text,
        iterations: solver.solution.iterations,
        objective: solver.solution.obj_val,
    })
}

/// The QP's quadratic term: clarabel minimizes ½ zᵀPz, so P = 2 diag(H, H) for the exact
/// acceleration Gram matrix H (rounded to binary64: the QP only proposes).
fn qp_objective(spec: &ReferenceSpec) -> Result<Vec<Vec<f64>>, ReferenceError> {
    let n = spec.degree;
    let h = acceleration_gram(n, &spec.t0, &spec.tf)?.to_f64_rows();
    let mut p = vec![vec![0.0; 2 * (n + 1)]; 2 * (n + 1)];
    for axis in 0..2 {
        for i in 0..=n {
            for j in 0..=n {
                p[axis * (n + 1) + i][axis * (n + 1) + j] = 2.0 * h[i][j];
            }
        }
    }
    Ok(p)
}

/// The QP's constraint rows A z (= or ≤) b, z = (α_x, α_y), built in cone order.
#[derive(Default)]
struct QpRows {
    a: Vec<Vec<f64>>,
    b: Vec<f64>,
}

impl QpRows {
    fn push(&mut self, row: Vec<f64>, b: f64) {
        self.a.push(row);
        self.b.push(b);
    }

    /// Equalities (zero cone): the fixed end control points.
    fn fixed_ends(&mut self, spec: &ReferenceSpec) {
        let n = spec.degree;
        for (axis, fixed) in spec.fixed_control_points().iter().enumerate() {
            for (k, value) in fixed {
                let mut row = vec![0.0; 2 * (n + 1)];
                row[axis * (n + 1) + k] = 1.0;
                self.push(row, value.to_f64());
            }
        }
    }

    /// Inequalities (nonnegative cone on b − Az): x_min ≤ α_{xk} ≤ x_max, y_min ≤ α_{yk} ≤ y_max.
    fn position_bounds(&mut self, spec: &ReferenceSpec) {
        let n = spec.degree;
        let c = &spec.constraints;
        let bounds = [(&c.x_min, &c.x_max), (&c.y_min, &c.y_max)];
        for (axis, (lo, hi)) in bounds.iter().enumerate() {
            for k in 0..=n {
                let mut row = vec![0.0; 2 * (n + 1)];
                row[axis * (n + 1) + k] = 1.0;
                self.push(row.clone(), hi.to_f64());
                row[axis * (n + 1) + k] = -1.0;
                self.push(row, -lo.to_f64());
            }
        }
    }

    /// |d_k| ≤ [`speed_box`]`(v_max)` for the velocity control points d_k = n/T (α_{k+1} − α_k)
    /// of both axes, and d_{xk} ≥ v_min when the heading constraint is on or v_min > 0.
    fn velocity_bounds(&mut self, spec: &ReferenceSpec) {
        let n = spec.degree;
        let c = &spec.constraints;
        let scale = (Rational::from(n) / Rational::from(&spec.tf - &spec.t0)).to_f64();
        let cap = speed_box(&c.v_max).to_f64();
        let x_floor = (c.heading_half_plane || c.v_min > 0).then(|| c.v_min.to_f64());
        for axis in 0..2 {
            for k in 0..n {
                let mut row = vec![0.0; 2 * (n + 1)];
                row[axis * (n + 1) + k + 1] = scale;
                row[axis * (n + 1) + k] = -scale;
                self.push(row.clone(), cap);
                let neg: Vec<f64> = row.iter().map(|v| -v).collect();
                self.push(neg.clone(), cap);
                if axis == 0 {
                    if let Some(floor) = x_floor {
                        self.push(neg, -floor);
                    }
                }
            }
        }
    }
}

/// A constraint of (62) violated by the end conditions themselves: the exact witness holds for
/// every curve that meets the end conditions, so the design problem is infeasible.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EndConflict {
    /// The violated constraint.
    pub constraint: super::certificate::ConstraintKind,
    /// t₀ or t_f.
    pub t: Rational,
    /// The exact value of the constrained polynomial quantity there (x, y, v² or ẋ).
    pub value: Rational,
    /// The bound it violates (on the same quantity: v² bounds are squared).
    pub bound: Rational,
}

/// Checks (62) at t₀ and t_f against the end conditions alone, exactly (v² for speeds, since
/// e.g. v(0) = √2 is irrational). `Some` is an exact infeasibility proof of the whole problem.
pub fn end_conflict(spec: &ReferenceSpec) -> Option<EndConflict> {
    use super::certificate::{polynomial_bound, ConstraintKind, Quantity, Side};
    for (t, end) in [(&spec.t0, &spec.start), (&spec.tf, &spec.end)] {
        for kind in ConstraintKind::applicable(&spec.constraints) {
            let (quantity, side, bound) = polynomial_bound(&spec.constraints, kind);
            let value = match quantity {
                Quantity::X => end.position[0].clone(),
                Quantity::Y => end.position[1].clone(),
                Quantity::Dx => end.velocity[0].clone(),
                Quantity::Dy => end.velocity[1].clone(),
                Quantity::SpeedSquared => {
                    Rational::from(end.velocity[0].square_ref())
                        + Rational::from(end.velocity[1].square_ref())
                }
            };
            let ok = match side {
                Side::AtLeast => value >= bound,
                Side::AtMost => value <= bound,
            };
            if !ok {
                return Some(EndConflict {
                    constraint: kind,
                    t: t.clone(),
                    value,
                    bound,
                });
            }
        }
    }
    None
}

/// Rounds the binary64 value `v` to the nearest multiple of 10^−`decimals`, exactly.
/// `None` for NaN or infinities.
pub fn snap(v: f64, decimals: u32) -> Option<Rational> {
    let scale = Rational::from(Integer::from(Integer::u_pow_u(10, decimals)));
    let exact = Rational::from_f64(v)?;
    Some((exact * &scale).round() / scale)
}

/// The exact control points: fixed ones from the end conditions, free ones snapped from the
/// proposal. Errors: [`ReferenceError::WrongControlCount`], [`ReferenceError::NonFiniteSolution`].
pub fn snap_proposal(
    spec: &ReferenceSpec,
    proposal: &QpProposal,
    decimals: u32,
) -> Result<[Vec<Rational>; 2], ReferenceError> {
    let n = spec.degree;
    let fixed = spec.fixed_control_points();
    let mut out = [Vec::new(), Vec::new()];
    for (axis, (values, name)) in [(&proposal.x, "x"), (&proposal.y, "y")]
        .into_iter()
        .enumerate()
    {
        if values.len() != n + 1 {
            return Err(ReferenceError::WrongControlCount {
                axis: name,
                expected: n + 1,
                got: values.len(),
            });
        }
        let mut pts = Vec::with_capacity(n + 1);
        for (k, v) in values.iter().enumerate() {
            match fixed[axis].iter().find(|(i, _)| *i == k) {
                Some((_, exact)) => pts.push(exact.clone()),
                None => pts.push(snap(*v, decimals).ok_or(ReferenceError::NonFiniteSolution {
                    index: k,
                    value: *v,
                })?),
            }
        }
        out[axis] = pts;
    }
    Ok(out)
}

/// Designs the reference: [`propose`], [`snap_proposal`], then certifies every claim of (62)
/// exactly ([`ReferenceCertificate::build`]).
///
/// Errors: those of [`propose`]; [`ReferenceError::NotCertified`] (carrying the certificate with
/// its refuted or inconclusive claims) when the snapped curve is not certified — a violated
/// constraint is a failure, never a warning.
pub fn design(spec: &ReferenceSpec, opts: &DesignOptions) -> Result<Design, ReferenceError> {
    let proposal = propose(spec)?;
    let [xs, ys] = snap_proposal(spec, &proposal, opts.snap_decimals)?;
    let x = Bernstein::new(spec.t0.clone(), spec.tf.clone(), xs)?;
    let y = Bernstein::new(spec.t0.clone(), spec.tf.clone(), ys)?;
    let reference = Reference::new(x, y)?;
    let certificate = ReferenceCertificate::build(spec, &reference, opts);
    if !certificate.all_certified() {
        return Err(ReferenceError::NotCertified {
            certificate: Box::new(certificate),
        });
    }
    Ok(Design {
        reference,
        proposal,
        certificate,
    })
}
