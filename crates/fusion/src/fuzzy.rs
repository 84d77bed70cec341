//! Mamdani fuzzy inference with centroid defuzzification.
//!
//! # Model
//! A [`FuzzySystem`] has input [`LinguisticVariable`]s and one output variable, each a
//! set of named terms with a [`MembershipFunction`], and a list of [`Rule`]s
//! `IF a IS x AND b IS y THEN out IS z`. Per sample:
//!
//! 1. **Fuzzification**: every input term's membership degree μ ∈ [0, 1] is evaluated
//!    *analytically* at the crisp input (no interpolation on the input universe; inputs
//!    outside their universe are not clamped — shoulders extend to ±∞).
//! 2. **Antecedent**: `AND` = minimum, `OR` = maximum, `NOT` = 1 − μ. The result, times the
//!    rule weight (default 1), is the rule's firing strength α.
//! 3. **Implication** = minimum: the consequent term's membership function, sampled on the
//!    output universe grid, is clipped at α.
//! 4. **Aggregation** = maximum over all rules, point by point on the grid.
//! 5. **Defuzzification** = centroid of the aggregated set, computed exactly for the
//!    piecewise-linear interpolant of the grid samples (trapezoid segments: segment area
//!    `Δx·(y₁+y₂)/2`, segment centroid `x₁ + Δx·(y₁+2y₂)/(3(y₁+y₂))`). This is the same
//!    discretisation scikit-fuzzy's `defuzz(x, mf, 'centroid')` uses, so the two agree to
//!    rounding; it converges to the continuous centroid as the grid is refined.
//!
//! Besides the crisp value the output carries the **firing strength per output term**
//! (the maximum α over the rules concluding that term, i.e. the height of that term's
//! clipped set), so a caller can report the strongest term as "condition" and its strength
//! as "confidence".
//!
//! # Policies
//! * NaN or infinite inputs are rejected with [`FusionError::NonFiniteInput`] (index of the
//!   input variable); the output buffer is left unchanged.
//! * If no rule fires (aggregated area zero), the crisp value is `None`; term strengths are
//!   all zero. Nothing is invented.
//! * Only one output variable; several outputs need several systems over the same inputs.
//!
//! # Cost
//! [`FuzzySystem::new`] validates names once and compiles rules to index form, samples
//! every output term on the grid; [`FuzzySystem::infer_into`] does not allocate.

use serde::{Deserialize, Serialize};

use crate::FusionError;

/// A membership function μ(x) ∈ [0, 1].
///
/// Conventions match scikit-fuzzy (`trimf`, `trapmf`, `gaussmf`): degenerate edges
/// (`a == b`) are vertical, and the peak/plateau value is exactly 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
#[non_exhaustive]
pub enum MembershipFunction {
    /// Triangle: 0 at and below `a`, 1 at `b`, 0 at and above `c`; `a ≤ b ≤ c`.
    Triangular {
        /// Left foot.
        a: f64,
        /// Peak.
        b: f64,
        /// Right foot.
        c: f64,
    },
    /// Trapezoid: 0 below `a`, rising to 1 at `b`, 1 on `[b, c]`, falling to 0 at `d`;
    /// `a ≤ b ≤ c ≤ d`.
    Trapezoidal {
        /// Left foot.
        a: f64,
        /// Left shoulder.
        b: f64,
        /// Right shoulder.
        c: f64,
        /// Right foot.
        d: f64,
    },
    /// Gaussian `exp(−(x−mean)²/(2σ²))`, σ > 0.
    Gaussian {
        /// Centre.
        mean: f64,
        /// Standard deviation σ (> 0).
        sigma: f64,
    },
    /// Left shoulder: 1 for `x ≤ full_until`, linear to 0 at `zero_from`, 0 above;
    /// `full_until < zero_from`.
    LeftShoulder {
        /// End of the plateau.
        full_until: f64,
        /// Start of zero membership.
        zero_from: f64,
    },
    /// Right shoulder: 0 for `x ≤ zero_until`, linear to 1 at `full_from`, 1 above;
    /// `zero_until < full_from`.
    RightShoulder {
        /// End of zero membership.
        zero_until: f64,
        /// Start of the plateau.
        full_from: f64,
    },
}

impl MembershipFunction {
    /// Membership degree at `x` (finite `x`; a NaN gives 0).
    #[must_use]
    pub fn degree(&self, x: f64) -> f64 {
        match *self {
            Self::Triangular { a, b, c } => {
                if x == b {
                    1.0
                } else if x > a && x < b {
                    (x - a) / (b - a)
                } else if x > b && x < c {
                    (c - x) / (c - b)
                } else {
                    0.0
                }
            }
            Self::Trapezoidal { a, b, c, d } => {
                if x >= b && x <= c {
                    1.0
                } else if x > a && x < b {
                    (x - a) / (b - a)
                } else if x > c && x < d {
                    (d - x) / (d - c)
                } else {
                    0.0
                }
            }
            Self::Gaussian { mean, sigma } => {
                let z = (x - mean) / sigma;
                let v = (-0.5 * z * z).exp();
                if v.is_nan() { 0.0 } else { v }
            }
            Self::LeftShoulder {
                full_until,
                zero_from,
            } => {
                if x <= full_until {
                    1.0
                } else if x < zero_from {
                    (zero_from - x) / (zero_from - full_until)
                } else {
                    0.0
                }
            }
            Self::RightShoulder {
                zero_until,
                full_from,
            } => {
                if x >= full_from {
                    1.0
                } else if x > zero_until {
                    (x - zero_until) / (full_from - zero_until)
                } else {
                    0.0
                }
            }
        }
    }

    /// Check the parameters (finite, ordered, σ > 0).
    ///
    /// # Errors
    /// [`FusionError::InvalidMembership`] naming `term`.
    pub fn check(&self, term: &str) -> Result<(), FusionError> {
        let bad = |reason| {
            Err(FusionError::InvalidMembership {
                term: term.to_owned(),
                reason,
            })
        };
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match *self {
            Self::Triangular { a, b, c } => {
                if !finite(&[a, b, c]) {
                    return bad("parameters must be finite");
                }
                if !(a <= b && b <= c && a < c) {
                    return bad("triangle needs a <= b <= c and a < c");
                }
            }
            Self::Trapezoidal { a, b, c, d } => {
                if !finite(&[a, b, c, d]) {
                    return bad("parameters must be finite");
                }
                if !(a <= b && b <= c && c <= d && a < d) {
                    return bad("trapezoid needs a <= b <= c <= d and a < d");
                }
            }
            Self::Gaussian { mean, sigma } => {
                if !finite(&[mean, sigma]) {
                    return bad("parameters must be finite");
                }
                if sigma <= 0.0 {
                    return bad("gaussian needs sigma > 0");
                }
            }
            Self::LeftShoulder {
                full_until,
                zero_from,
            } => {
                if !finite(&[full_until, zero_from]) {
                    return bad("parameters must be finite");
                }
                if full_until >= zero_from {
                    return bad("left shoulder needs full_until < zero_from");
                }
            }
            Self::RightShoulder {
                zero_until,
                full_from,
            } => {
                if !finite(&[zero_until, full_from]) {
                    return bad("parameters must be finite");
                }
                if zero_until >= full_from {
                    return bad("right shoulder needs zero_until < full_from");
                }
            }
        }
        Ok(())
    }
}

/// Universe of discourse `[min, max]` discretised into `points` equally spaced samples
/// (both ends included). Only the output universe's grid is used in inference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Universe {
    /// Lower end.
    pub min: f64,
    /// Upper end (> `min`).
    pub max: f64,
    /// Number of grid points (≥ 2).
    pub points: usize,
}

impl Universe {
    /// Grid point `i` (`min + i·(max−min)/(points−1)`).
    #[must_use]
    pub fn point(&self, i: usize) -> f64 {
        // Written as a blend so the last point is exactly `max`.
        let t = i as f64 / (self.points - 1) as f64;
        self.min + t * (self.max - self.min)
    }
}

/// One named term of a linguistic variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Term {
    /// Term name (unique within the variable), e.g. `"low"`.
    pub name: String,
    /// Its membership function.
    pub membership: MembershipFunction,
}

/// A linguistic variable: a name, a universe and its terms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinguisticVariable {
    /// Variable name (unique within the system).
    pub name: String,
    /// Universe of discourse.
    pub universe: Universe,
    /// Terms, at least one.
    pub terms: Vec<Term>,
}

impl LinguisticVariable {
    /// A variable from `(term name, membership)` pairs.
    #[must_use]
    pub fn new(name: &str, universe: Universe, terms: &[(&str, MembershipFunction)]) -> Self {
        Self {
            name: name.to_owned(),
            universe,
            terms: terms
                .iter()
                .map(|(n, m)| Term {
                    name: (*n).to_owned(),
                    membership: *m,
                })
                .collect(),
        }
    }

    fn check(&self) -> Result<(), FusionError> {
        let u = self.universe;
        if !(u.min.is_finite() && u.max.is_finite() && u.min < u.max && u.points >= 2) {
            return Err(FusionError::InvalidUniverse {
                variable: self.name.clone(),
                min: u.min,
                max: u.max,
                points: u.points,
            });
        }
        if self.terms.is_empty() {
            return Err(FusionError::InvalidVariable {
                variable: self.name.clone(),
                reason: "no terms",
            });
        }
        for (i, t) in self.terms.iter().enumerate() {
            t.membership.check(&t.name)?;
            if self.terms[..i].iter().any(|o| o.name == t.name) {
                return Err(FusionError::InvalidVariable {
                    variable: self.name.clone(),
                    reason: "two terms share a name",
                });
            }
        }
        Ok(())
    }

    fn term_index(&self, term: &str) -> Option<usize> {
        self.terms.iter().position(|t| t.name == term)
    }
}

/// A rule antecedent: a tree of `IS` clauses joined by `AND` (min), `OR` (max), `NOT` (1−μ).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Antecedent {
    /// `variable IS term`.
    Is {
        /// Input variable name.
        variable: String,
        /// Term name.
        term: String,
    },
    /// Minimum over the operands (at least one).
    And(Vec<Antecedent>),
    /// Maximum over the operands (at least one).
    Or(Vec<Antecedent>),
    /// Complement `1 − μ`.
    Not(Box<Antecedent>),
}

impl Antecedent {
    /// `variable IS term`.
    #[must_use]
    pub fn is(variable: &str, term: &str) -> Self {
        Self::Is {
            variable: variable.to_owned(),
            term: term.to_owned(),
        }
    }
}

/// `IF antecedent THEN output IS term` with a weight in [0, 1] scaling the firing strength.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rule {
    /// The condition.
    pub antecedent: Antecedent,
    /// Output variable name (must be the system's output).
    pub output: String,
    /// Output term name.
    pub term: String,
    /// Weight in [0, 1] (1 in the usual Mamdani system; the default when omitted in TOML).
    #[serde(default = "unit_weight")]
    pub weight: f64,
}

fn unit_weight() -> f64 {
    1.0
}

impl Rule {
    /// A rule with weight 1.
    #[must_use]
    pub fn new(antecedent: Antecedent, output: &str, term: &str) -> Self {
        Self {
            antecedent,
            output: output.to_owned(),
            term: term.to_owned(),
            weight: 1.0,
        }
    }

    /// `IF a₁ IS t₁ AND a₂ IS t₂ … THEN output IS term` from `(variable, term)` pairs.
    #[must_use]
    pub fn all(clauses: &[(&str, &str)], output: &str, term: &str) -> Self {
        let ops = clauses
            .iter()
            .map(|(v, t)| Antecedent::is(v, t))
            .collect::<Vec<_>>();
        let antecedent = if ops.len() == 1 {
            ops.into_iter()
                .next()
                .unwrap_or(Antecedent::And(Vec::new()))
        } else {
            Antecedent::And(ops)
        };
        Self::new(antecedent, output, term)
    }
}

/// Compiled antecedent: indices into the flat input-degree buffer.
#[derive(Debug, Clone)]
enum Node {
    Is(usize),
    And(Vec<Node>),
    Or(Vec<Node>),
    Not(Box<Node>),
}

impl Node {
    fn eval(&self, degrees: &[f64]) -> f64 {
        match self {
            Self::Is(i) => degrees[*i],
            Self::And(ops) => ops.iter().fold(1.0, |m, n| m.min(n.eval(degrees))),
            Self::Or(ops) => ops.iter().fold(0.0, |m, n| m.max(n.eval(degrees))),
            Self::Not(n) => 1.0 - n.eval(degrees),
        }
    }
}

#[derive(Debug, Clone)]
struct CompiledRule {
    node: Node,
    term: usize,
    weight: f64,
}

/// A validated Mamdani system, built once and reused for every sample.
#[derive(Debug, Clone)]
pub struct FuzzySystem {
    inputs: Vec<LinguisticVariable>,
    output: LinguisticVariable,
    /// Offset of each input's first term in the flat degree buffer.
    offsets: Vec<usize>,
    n_degrees: usize,
    rules: Vec<CompiledRule>,
    /// Output grid.
    grid: Vec<f64>,
    /// Output term memberships on the grid, term-major (`terms × points`).
    term_samples: Vec<f64>,
}

/// Result of one inference; reusable buffer for [`FuzzySystem::infer_into`].
#[derive(Debug, Clone, PartialEq)]
pub struct FuzzyOutput {
    /// Centroid of the aggregated output set, `None` when no rule fired.
    pub crisp: Option<f64>,
    /// Firing strength per output term (max over rules concluding it), in output-term order.
    pub term_strengths: Vec<f64>,
    /// Aggregated output membership on the output grid.
    pub aggregated: Vec<f64>,
    /// Membership degree of every input term, inputs in order, terms in order.
    pub input_degrees: Vec<f64>,
}

impl FuzzyOutput {
    /// Index and strength of the strongest output term (first one on ties); `None` if no
    /// rule fired.
    #[must_use]
    pub fn strongest_term(&self) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (i, &s) in self.term_strengths.iter().enumerate() {
            if s > 0.0 && best.is_none_or(|(_, b)| s > b) {
                best = Some((i, s));
            }
        }
        best
    }
}

impl FuzzySystem {
    /// Validate variables and rules and compile the rule base.
    ///
    /// # Errors
    /// Invalid universes or membership functions, duplicate names, rules naming unknown
    /// variables or terms, an empty rule base, empty AND/OR lists, weights outside [0, 1].
    pub fn new(
        inputs: Vec<LinguisticVariable>,
        output: LinguisticVariable,
        rules: &[Rule],
    ) -> Result<Self, FusionError> {
        for (i, v) in inputs.iter().enumerate() {
            v.check()?;
            if inputs[..i].iter().any(|o| o.name == v.name) || v.name == output.name {
                return Err(FusionError::InvalidVariable {
                    variable: v.name.clone(),
                    reason: "two variables share a name",
                });
            }
        }
        output.check()?;
        if rules.is_empty() {
            return Err(FusionError::InvalidRuleBase { reason: "no rules" });
        }
        let mut offsets = Vec::with_capacity(inputs.len());
        let mut n_degrees = 0;
        for v in &inputs {
            offsets.push(n_degrees);
            n_degrees += v.terms.len();
        }
        let mut compiled = Vec::with_capacity(rules.len());
        for (r, rule) in rules.iter().enumerate() {
            if rule.output != output.name {
                return Err(FusionError::UnknownVariable {
                    rule: r,
                    variable: rule.output.clone(),
                });
            }
            let term = output
                .term_index(&rule.term)
                .ok_or_else(|| FusionError::UnknownTerm {
                    rule: r,
                    variable: output.name.clone(),
                    term: rule.term.clone(),
                })?;
            if !(0.0..=1.0).contains(&rule.weight) {
                return Err(FusionError::InvalidRuleBase {
                    reason: "rule weight must be in [0, 1]",
                });
            }
            let node = compile(&rule.antecedent, r, &inputs, &offsets)?;
            compiled.push(CompiledRule {
                node,
                term,
                weight: rule.weight,
            });
        }
        let u = output.universe;
        let grid: Vec<f64> = (0..u.points).map(|i| u.point(i)).collect();
        let mut term_samples = Vec::with_capacity(output.terms.len() * u.points);
        for t in &output.terms {
            term_samples.extend(grid.iter().map(|&x| t.membership.degree(x)));
        }
        Ok(Self {
            inputs,
            output,
            offsets,
            n_degrees,
            rules: compiled,
            grid,
            term_samples,
        })
    }

    /// Input variables in the order `infer_into` expects their values.
    #[must_use]
    pub fn inputs(&self) -> &[LinguisticVariable] {
        &self.inputs
    }

    /// The output variable.
    #[must_use]
    pub fn output(&self) -> &LinguisticVariable {
        &self.output
    }

    /// Output universe grid.
    #[must_use]
    pub fn grid(&self) -> &[f64] {
        &self.grid
    }

    /// A correctly sized output buffer.
    #[must_use]
    pub fn new_output(&self) -> FuzzyOutput {
        FuzzyOutput {
            crisp: None,
            term_strengths: vec![0.0; self.output.terms.len()],
            aggregated: vec![0.0; self.grid.len()],
            input_degrees: vec![0.0; self.n_degrees],
        }
    }

    /// Infer one sample; allocating convenience for [`Self::infer_into`].
    ///
    /// # Errors
    /// As [`Self::infer_into`].
    pub fn infer(&self, inputs: &[f64]) -> Result<FuzzyOutput, FusionError> {
        let mut out = self.new_output();
        self.infer_into(inputs, &mut out)?;
        Ok(out)
    }

    /// Infer one sample into `out` (from [`Self::new_output`]) without allocating.
    ///
    /// `inputs[i]` is the crisp value of input variable `i`.
    ///
    /// # Errors
    /// [`FusionError::DimensionMismatch`] for a wrong input count or a wrongly sized
    /// buffer; [`FusionError::NonFiniteInput`] for NaN or ±∞ (`out` unchanged).
    pub fn infer_into(&self, inputs: &[f64], out: &mut FuzzyOutput) -> Result<(), FusionError> {
        if inputs.len() != self.inputs.len() {
            return Err(FusionError::DimensionMismatch {
                what: "fuzzy inputs",
                expected: self.inputs.len().to_string(),
                actual: inputs.len().to_string(),
            });
        }
        if out.term_strengths.len() != self.output.terms.len()
            || out.aggregated.len() != self.grid.len()
            || out.input_degrees.len() != self.n_degrees
        {
            return Err(FusionError::DimensionMismatch {
                what: "fuzzy output buffer",
                expected: "FuzzySystem::new_output()".to_owned(),
                actual: "buffer of another system".to_owned(),
            });
        }
        if let Some((index, &value)) = inputs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FusionError::NonFiniteInput {
                what: "fuzzy inputs",
                index,
                value,
            });
        }
        for ((v, &x), &off) in self.inputs.iter().zip(inputs).zip(&self.offsets) {
            for (k, t) in v.terms.iter().enumerate() {
                out.input_degrees[off + k] = t.membership.degree(x);
            }
        }
        out.term_strengths.fill(0.0);
        for r in &self.rules {
            let alpha = r.weight * r.node.eval(&out.input_degrees);
            let s = &mut out.term_strengths[r.term];
            *s = s.max(alpha);
        }
        // Rules concluding the same term aggregate (max) to a clip at the max strength, so
        // clip each term once at its strength and take the max over terms.
        let n = self.grid.len();
        out.aggregated.fill(0.0);
        for (t, &alpha) in out.term_strengths.iter().enumerate() {
            if alpha <= 0.0 {
                continue;
            }
            let samples = &self.term_samples[t * n..(t + 1) * n];
            for (a, &m) in out.aggregated.iter_mut().zip(samples) {
                *a = a.max(m.min(alpha));
            }
        }
        out.crisp = centroid(&self.grid, &out.aggregated);
        Ok(())
    }
}

/// Centroid of the piecewise-linear interpolant of `(x, y)`; `None` if its area is zero.
///
/// Per segment (trapezoid): area `Δx (y₁+y₂)/2`, centroid `x₁ + Δx (y₁+2y₂)/(3(y₁+y₂))`.
#[must_use]
pub fn centroid(x: &[f64], y: &[f64]) -> Option<f64> {
    let mut moment = 0.0;
    let mut area = 0.0;
    for (xs, ys) in x.windows(2).zip(y.windows(2)) {
        let (x1, x2, y1, y2) = (xs[0], xs[1], ys[0], ys[1]);
        let sum = y1 + y2;
        if sum <= 0.0 {
            continue;
        }
        let dx = x2 - x1;
        let a = 0.5 * dx * sum;
        moment += a * (x1 + dx * (y1 + 2.0 * y2) / (3.0 * sum));
        area += a;
    }
    (area > 0.0).then(|| moment / area)
}

fn compile(
    a: &Antecedent,
    rule: usize,
    inputs: &[LinguisticVariable],
    offsets: &[usize],
) -> Result<Node, FusionError> {
    Ok(match a {
        Antecedent::Is { variable, term } => {
            let vi = inputs
                .iter()
                .position(|v| &v.name == variable)
                .ok_or_else(|| FusionError::UnknownVariable {
                    rule,
                    variable: variable.clone(),
                })?;
            let ti = inputs[vi]
                .term_index(term)
                .ok_or_else(|| FusionError::UnknownTerm {
                    rule,
                    variable: variable.clone(),
                    term: term.clone(),
                })?;
            Node::Is(offsets[vi] + ti)
        }
        Antecedent::And(ops) | Antecedent::Or(ops) => {
            if ops.is_empty() {
                return Err(FusionError::InvalidRuleBase {
                    reason: "empty AND/OR list in a rule",
                });
            }
            let nodes = ops
                .iter()
                .map(|o| compile(o, rule, inputs, offsets))
                .collect::<Result<Vec<_>, _>>()?;
            if matches!(a, Antecedent::And(_)) {
                Node::And(nodes)
            } else {
                Node::Or(nodes)
            }
        }
        Antecedent::Not(inner) => Node::Not(Box::new(compile(inner, rule, inputs, offsets)?)),
    })
}
