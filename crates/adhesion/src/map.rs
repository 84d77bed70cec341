//! The route map: many passes' per-sample classifications (adhesion CSVs from
//! `classify`) fused into per-bin posterior probabilities of each condition along the
//! route, with evidence aging, and the low-adhesion stretches found on it
//! (`docs/map.md` has the model and every parameter).
//!
//! Model, per distance bin `b` and class `c` (K classes, prior `π`):
//!
//! ```text
//! sample s:      p_s = conf_s · onehot(label_s) + (1 − conf_s) / K            (fuzzy)
//!                p_s ← (1 − w_imm) p_s + w_imm · imm_s        (where IMM present)
//!                q_s = (1 − ε) p_s + ε / K                     (reliability floor)
//! pass k, bin b: ℓ_kb(c) = β · mean_{s in k,b} ln q_s(c)       (tempered likelihood)
//! filter over the passes in time order (t_kb: the pass's latest sample in the bin),
//! from P = π:
//!   predict:     P ← w P + (1 − w) π,   w = 2^(−Δt / T½)       (aging)
//!   update:      P(c) ← P(c) · exp ℓ_kb(c) / Z
//! and predicted once more from the last pass to t_now.
//! ```
//!
//! The condition of a bin is modelled as a Markov process that, at the rate ln 2 / T½, is
//! drawn anew from the prior (a leaf film forms, traffic or rain cleans it off): over a
//! gap Δt the belief relaxes towards the prior, its distance from the prior halving every
//! half-life, and the passes are fused by the forward (filter) recursion of that hidden
//! Markov model, which is exact Bayes for it. Old evidence thus fades instead of
//! outvoting a change: a patch that appeared an hour ago is found from the passes since.
//!
//! The samples of one pass inside one bin (about 70 at 200 Hz, 30 m/s, 10 m bins) come
//! from classifier windows of seconds, i.e. much longer than a bin: they are one
//! observation, not 70 independent ones. Multiplying their likelihoods would make one pass
//! certain; the geometric mean (a power likelihood with exponent `β / n`) counts `β`
//! independent looks per pass and bin. Passes are independent (different trains or days,
//! different sensor noise). A bin with no pass is the prior.
//!
//! Distances: each pass's `distance_m` is mapped into the route frame by its
//! [`Alignment`] (`crate::align`) before binning; `latency_s` places each sample's
//! evidence where the train was `latency_s` earlier (the classifier's windows look back).

use crate::align::Alignment;
use crate::bail;
use crate::error::Result;
use crate::io::ColumnReader;
use std::fmt::Write as _;

/// The classes counted as low adhesion by default.
pub const LOW_CLASSES: [&str; 2] = ["low", "very-low"];

/// One pass's evidence, read from an adhesion CSV.
#[derive(Debug, Clone)]
pub struct PassEvidence {
    /// The source's name for messages.
    pub name: String,
    /// The classes (from the `imm_p_<class>` columns), in calibration order.
    pub classes: Vec<String>,
    /// `time_s` of each sample \[s\] (a clock common to all passes, e.g. Unix time).
    pub time_s: Vec<f64>,
    /// `distance_m` of each sample \[m\] (the pass's odometer).
    pub distance_m: Vec<f64>,
    /// The class index of each sample.
    pub condition: Vec<usize>,
    /// `confidence` of each sample \[-\], [0, 1].
    pub confidence: Vec<f64>,
    /// IMM mode probabilities, `classes.len()` per sample (NaN where absent).
    pub imm: Vec<f64>,
}

impl PassEvidence {
    /// Reads an adhesion CSV (`time_s`, `distance_m`, `condition`, `confidence`,
    /// `imm_p_<class>`; other columns ignored).
    ///
    /// # Errors
    /// A missing column, a cell that is not a number or not finite, a confidence outside
    /// [0, 1], an unknown condition, time that does not increase or distance that
    /// decreases (file, line and column named), no data rows.
    pub fn read(mut reader: ColumnReader) -> Result<Self> {
        let name = reader.name().to_string();
        let classes: Vec<String> = reader
            .headers()
            .iter()
            .filter_map(|h| h.strip_prefix("imm_p_").map(str::to_string))
            .collect();
        if classes.is_empty() {
            bail!(
                "{name}: no imm_p_<class> columns: not an adhesion CSV of classify (columns present: {})",
                reader.headers().join(", ")
            );
        }
        let mut wanted: Vec<String> = ["time_s", "distance_m", "confidence"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        wanted.extend(classes.iter().map(|c| format!("imm_p_{c}")));
        let mut idx = Vec::with_capacity(wanted.len());
        for w in wanted.iter().map(String::as_str).chain(["condition"]) {
            match reader.position(w) {
                Some(i) => idx.push(i),
                None => bail!(
                    "{name}: missing column '{w}' (columns present: {})",
                    reader.headers().join(", ")
                ),
            }
        }
        let cond_col = idx.pop().unwrap_or(0);
        let k = classes.len();
        let mut row = vec![0.0; wanted.len()];
        let mut p = Self {
            name: name.clone(),
            classes,
            time_s: Vec::new(),
            distance_m: Vec::new(),
            condition: Vec::new(),
            confidence: Vec::new(),
            imm: Vec::new(),
        };
        reader.set_empty_as_nan(false);
        while let Some(line) = reader.next_row(&mut [])? {
            reader.numbers_at(&idx, &mut row)?;
            for (j, v) in row.iter().enumerate().take(3) {
                if !v.is_finite() {
                    bail!(
                        "{name}: line {line}, column '{}': {v} is not a finite number",
                        wanted[j]
                    );
                }
            }
            let (t, d, conf) = (row[0], row[1], row[2]);
            if !(0.0..=1.0).contains(&conf) {
                bail!("{name}: line {line}, column 'confidence': {conf} is outside [0, 1]");
            }
            if let (Some(&t0), Some(&d0)) = (p.time_s.last(), p.distance_m.last()) {
                if t <= t0 {
                    bail!(
                        "{name}: line {line}, column 'time_s': {t} after {t0}; time must increase"
                    );
                }
                if d < d0 {
                    bail!(
                        "{name}: line {line}, column 'distance_m': {d} after {d0}; distance must not decrease (a pass runs one way: split a reversal into two passes)"
                    );
                }
            }
            let label = reader.text(cond_col);
            let Some(c) = p.classes.iter().position(|x| x == label) else {
                bail!(
                    "{name}: line {line}, column 'condition': '{label}' is not one of the classes {}",
                    p.classes.join(", ")
                );
            };
            let imm = &row[3..3 + k];
            // IMM probabilities are used only when all are finite and sum to about one.
            let ok = imm
                .iter()
                .all(|v| v.is_finite() && (-1e-9..=1.0 + 1e-9).contains(v))
                && (imm.iter().sum::<f64>() - 1.0).abs() < 1e-3;
            p.imm.extend(
                imm.iter()
                    .map(|&v| if ok { v.clamp(0.0, 1.0) } else { f64::NAN }),
            );
            p.time_s.push(t);
            p.distance_m.push(d);
            p.confidence.push(conf);
            p.condition.push(c);
        }
        if p.time_s.is_empty() {
            bail!("{name}: no data rows after the header");
        }
        Ok(p)
    }

    /// The pass's distance at time `t` (linear interpolation, held at the ends).
    fn distance_at(&self, t: f64) -> f64 {
        let i = self.time_s.partition_point(|&x| x < t);
        if i == 0 {
            return self.distance_m[0];
        }
        if i >= self.time_s.len() {
            return self.distance_m[self.distance_m.len() - 1];
        }
        let (t0, t1) = (self.time_s[i - 1], self.time_s[i]);
        let f = (t - t0) / (t1 - t0);
        self.distance_m[i - 1] * (1.0 - f) + self.distance_m[i] * f
    }
}

/// The fusion's parameters (`docs/map.md`: units, defaults, ranges).
#[derive(Debug, Clone, PartialEq)]
pub struct MapParams {
    /// Bin length \[m\], [1, 1000]. Default 10.
    pub bin_m: f64,
    /// Half-life of evidence \[s\], [60, 2.6e6]. Default 10 800 (3 h).
    pub half_life_s: f64,
    /// Prior probability of each class (same order as the passes' classes), each > 0,
    /// summing to 1.
    pub prior: Vec<f64>,
    /// Independent looks per pass and bin `β` \[-\], (0, 10]. Default 1.
    pub looks_per_pass: f64,
    /// Reliability floor `ε` \[-\], (0, 1]. Default 0.05.
    pub floor: f64,
    /// Weight of the IMM probabilities in a sample's distribution \[-\], [0, 1]. Default 0.9
    /// (chosen on the demo's seed-2 track, docs/map.md).
    pub imm_weight: f64,
    /// Classifier latency \[s\], [0, 60]: evidence placed where the train was this long
    /// before. Default 0.3 (chosen on the demo's seed-2 track).
    pub latency_s: f64,
    /// Names of the classes counted as low adhesion.
    pub low_classes: Vec<String>,
    /// Low-adhesion probability from which a bin is in a stretch \[-\], (0, 1). Default 0.5
    /// (low adhesion more probable than not).
    pub threshold: f64,
    /// Shortest stretch reported \[m\], [0, 1e5]. Default 20.
    pub min_stretch_m: f64,
    /// The time the map is for \[s\] (same clock as `time_s`); default the latest
    /// evidence. Later evidence is left out.
    pub now_s: Option<f64>,
    /// Stretches absent from the map as it was at this time \[s\] are flagged new.
    pub since_s: Option<f64>,
}

impl MapParams {
    /// The defaults for `classes` (prior: `default_prior`).
    pub fn for_classes(classes: &[String]) -> Self {
        Self {
            bin_m: 10.0,
            half_life_s: 10_800.0,
            prior: default_prior(classes),
            looks_per_pass: 1.0,
            floor: 0.05,
            imm_weight: 0.9,
            latency_s: 0.3,
            low_classes: LOW_CLASSES.iter().map(|s| s.to_string()).collect(),
            threshold: 0.5,
            min_stretch_m: 20.0,
            now_s: None,
            since_s: None,
        }
    }

    /// Checks ranges against `classes`; returns the low classes' indices.
    ///
    /// # Errors
    /// A parameter outside its range, named with the range; a low class that is not a class.
    pub fn validate(&self, classes: &[String]) -> Result<Vec<usize>> {
        let ok = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
        if !ok(self.bin_m, 1.0, 1000.0) {
            bail!("bin length {} m outside [1, 1000] m", self.bin_m);
        }
        if !ok(self.half_life_s, 60.0, 2.6e6) {
            bail!("half-life {} s outside [60, 2.6e6] s", self.half_life_s);
        }
        if self.prior.len() != classes.len()
            || self.prior.iter().any(|&p| !(p > 0.0 && p < 1.0))
            || (self.prior.iter().sum::<f64>() - 1.0).abs() > 1e-6
        {
            bail!(
                "prior {:?}: need one probability in (0, 1) per class ({}) summing to 1",
                self.prior,
                classes.join(", ")
            );
        }
        if !(self.looks_per_pass > 0.0 && self.looks_per_pass <= 10.0) {
            bail!("looks per pass {} outside (0, 10]", self.looks_per_pass);
        }
        if !(self.floor > 0.0 && self.floor <= 1.0) {
            bail!("reliability floor {} outside (0, 1]", self.floor);
        }
        if !ok(self.imm_weight, 0.0, 1.0) {
            bail!("IMM weight {} outside [0, 1]", self.imm_weight);
        }
        if !ok(self.latency_s, 0.0, 60.0) {
            bail!("classifier latency {} s outside [0, 60] s", self.latency_s);
        }
        if !(self.threshold > 0.0 && self.threshold < 1.0) {
            bail!("stretch threshold {} outside (0, 1)", self.threshold);
        }
        if !ok(self.min_stretch_m, 0.0, 1e5) {
            bail!(
                "shortest stretch {} m outside [0, 1e5] m",
                self.min_stretch_m
            );
        }
        for (what, v) in [("--now", self.now_s), ("--since", self.since_s)] {
            if v.is_some_and(|v| !v.is_finite()) {
                bail!("{what}: time must be finite");
            }
        }
        self.low_classes
            .iter()
            .map(|n| {
                classes.iter().position(|c| c == n).ok_or_else(|| {
                    crate::invalid!(
                        "low-adhesion class '{n}' is not one of the classes {}",
                        classes.join(", ")
                    )
                })
            })
            .collect()
    }
}

/// The default prior: 0.85 dry, 0.09 wet, 0.045 low, 0.015 very low for the four preset
/// classes (a project choice: mostly good rail, low adhesion the exception); a uniform
/// prior for any other class set.
pub fn default_prior(classes: &[String]) -> Vec<f64> {
    let preset = [
        ("dry", 0.85),
        ("wet", 0.09),
        ("low", 0.045),
        ("very-low", 0.015),
    ];
    let mine: Option<Vec<f64>> = classes
        .iter()
        .map(|c| preset.iter().find(|(n, _)| n == c).map(|(_, p)| *p))
        .collect();
    match mine {
        Some(p) if classes.len() == 4 => p,
        _ => vec![1.0 / classes.len() as f64; classes.len()],
    }
}

/// One distance bin of the map.
#[derive(Debug, Clone, PartialEq)]
pub struct Bin {
    /// Start \[m\] (route frame); the bin ends at `start_m + bin_m`.
    pub start_m: f64,
    /// Posterior probability of each class.
    pub posterior: Vec<f64>,
    /// Passes with evidence in the bin.
    pub passes: u32,
    /// Time of the latest evidence \[s\] (NaN: none).
    pub last_seen_s: f64,
}

/// A stretch of low adhesion.
#[derive(Debug, Clone, PartialEq)]
pub struct Stretch {
    /// Start \[m\].
    pub start_m: f64,
    /// End \[m\].
    pub end_m: f64,
    /// The most probable low class over the stretch (class index).
    pub condition: usize,
    /// Mean low-adhesion probability over the stretch's bins.
    pub probability: f64,
    /// Fewest passes in any of its bins.
    pub passes: u32,
    /// Latest evidence \[s\].
    pub last_seen_s: f64,
    /// Not in the map as it was at `since_s` (false without `since_s`).
    pub new: bool,
}

/// The fused map.
#[derive(Debug, Clone)]
pub struct RouteMap {
    /// The classes.
    pub classes: Vec<String>,
    /// The parameters.
    pub params: MapParams,
    /// The time the map is for \[s\].
    pub now_s: f64,
    /// The bins, in distance order.
    pub bins: Vec<Bin>,
    /// Low-adhesion stretches, in distance order.
    pub stretches: Vec<Stretch>,
    /// Stretches of the map at `since_s` that are gone now.
    pub cleared: Vec<Stretch>,
    /// Indices of the low classes.
    pub low: Vec<usize>,
}

/// Fuses `passes`, each mapped into the route frame by `to_route` (one per pass).
///
/// # Errors
/// Invalid parameters; passes with different classes; no evidence at or before `now_s`.
pub fn fuse(
    passes: &[PassEvidence],
    to_route: &[Alignment],
    params: &MapParams,
) -> Result<RouteMap> {
    let Some(first) = passes.first() else {
        bail!("no passes to map");
    };
    let classes = first.classes.clone();
    for p in passes {
        if p.classes != classes {
            bail!(
                "{} has the classes {} but {} has {}: passes classified with different calibrations cannot be fused",
                p.name,
                p.classes.join(", "),
                first.name,
                classes.join(", ")
            );
        }
    }
    if to_route.len() != passes.len() {
        bail!("{} alignments for {} passes", to_route.len(), passes.len());
    }
    let low = params.validate(&classes)?;
    let latest = passes
        .iter()
        .filter_map(|p| p.time_s.last().copied())
        .fold(f64::NEG_INFINITY, f64::max);
    let now = params.now_s.unwrap_or(latest);
    let mut map = fuse_at(passes, to_route, params, &classes, now)?;
    map.low.clone_from(&low);
    map.stretches = stretches(&map.bins, &low, params);
    if let Some(since) = params.since_s {
        let before = fuse_at(passes, to_route, params, &classes, since)
            .map(|m| stretches(&m.bins, &low, params))
            .unwrap_or_default();
        let overlaps = |a: &Stretch, b: &Stretch| a.start_m < b.end_m && b.start_m < a.end_m;
        for s in &mut map.stretches {
            s.new = !before.iter().any(|b| overlaps(s, b));
        }
        map.cleared = before
            .into_iter()
            .filter(|b| !map.stretches.iter().any(|s| overlaps(s, b)))
            .collect();
    }
    Ok(map)
}

/// The map from the evidence up to `now`, aged to `now` (no stretches yet).
fn fuse_at(
    passes: &[PassEvidence],
    to_route: &[Alignment],
    params: &MapParams,
    classes: &[String],
    now: f64,
) -> Result<RouteMap> {
    let k = classes.len();
    let bin = params.bin_m;
    // The route distance of each sample's evidence.
    let place = |p: &PassEvidence, a: &Alignment, i: usize| -> f64 {
        let d = if params.latency_s > 0.0 {
            p.distance_at(p.time_s[i] - params.latency_s)
        } else {
            p.distance_m[i]
        };
        a.apply(d)
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (p, a) in passes.iter().zip(to_route) {
        for i in 0..p.time_s.len() {
            if p.time_s[i] <= now {
                let d = place(p, a, i);
                lo = lo.min(d);
                hi = hi.max(d);
            }
        }
    }
    if !lo.is_finite() {
        bail!("no evidence at or before time {now} s");
    }
    let first = (lo / bin).floor();
    let n = ((hi / bin).floor() - first) as usize + 1;
    // Per bin, each pass's evidence: (its latest sample time, ℓ_kb per class).
    let mut evidence: Vec<Vec<(f64, Vec<f64>)>> = vec![Vec::new(); n];
    // Per pass: sums of ln q, counts and latest time per bin.
    let mut sum = vec![0.0; n * k];
    let mut count = vec![0u32; n];
    let mut t_last = vec![f64::NEG_INFINITY; n];
    let mut q = vec![0.0; k];
    for (p, a) in passes.iter().zip(to_route) {
        sum.fill(0.0);
        count.fill(0);
        t_last.fill(f64::NEG_INFINITY);
        for i in 0..p.time_s.len() {
            let t = p.time_s[i];
            if t > now {
                continue;
            }
            let b = (((place(p, a, i) / bin).floor() - first) as usize).min(n - 1);
            sample_distribution(p, i, params, &mut q);
            for (s, v) in sum[b * k..(b + 1) * k].iter_mut().zip(&q) {
                *s += v.ln();
            }
            count[b] += 1;
            t_last[b] = t_last[b].max(t);
        }
        for (b, ev) in evidence.iter_mut().enumerate() {
            if count[b] > 0 {
                let w = params.looks_per_pass / f64::from(count[b]);
                ev.push((
                    t_last[b],
                    sum[b * k..(b + 1) * k].iter().map(|s| w * s).collect(),
                ));
            }
        }
    }
    let bins = evidence
        .iter_mut()
        .enumerate()
        .map(|(b, ev)| {
            // Time order; the filter (module docs): relax towards the prior over each gap,
            // then multiply by the pass's tempered likelihood.
            ev.sort_by(|x, y| x.0.total_cmp(&y.0));
            let mut post = params.prior.clone();
            let mut t_prev: Option<f64> = None;
            for (t, ell) in ev.iter() {
                if let Some(tp) = t_prev {
                    relax(&mut post, &params.prior, (t - tp) / params.half_life_s);
                }
                let m = ell.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                for (p, l) in post.iter_mut().zip(ell) {
                    *p *= (l - m).exp();
                }
                let z: f64 = post.iter().sum();
                for p in &mut post {
                    *p /= z;
                }
                t_prev = Some(*t);
            }
            if let Some(tp) = t_prev {
                relax(&mut post, &params.prior, (now - tp) / params.half_life_s);
            }
            Bin {
                start_m: (first + b as f64) * bin,
                posterior: post,
                passes: ev.len() as u32,
                last_seen_s: t_prev.unwrap_or(f64::NAN),
            }
        })
        .collect();
    Ok(RouteMap {
        classes: classes.to_vec(),
        params: params.clone(),
        now_s: now,
        bins,
        stretches: Vec::new(),
        cleared: Vec::new(),
        low: Vec::new(),
    })
}

/// Sample `i`'s class distribution `q` (module docs).
fn sample_distribution(p: &PassEvidence, i: usize, params: &MapParams, q: &mut [f64]) {
    let k = q.len();
    let kf = k as f64;
    let conf = p.confidence[i];
    for (c, v) in q.iter_mut().enumerate() {
        *v = (1.0 - conf) / kf + if c == p.condition[i] { conf } else { 0.0 };
    }
    let imm = &p.imm[i * k..(i + 1) * k];
    if params.imm_weight > 0.0 && imm[0].is_finite() {
        let s: f64 = imm.iter().sum();
        for (v, m) in q.iter_mut().zip(imm) {
            *v = (1.0 - params.imm_weight) * *v + params.imm_weight * m / s;
        }
    }
    for v in q.iter_mut() {
        *v = (1.0 - params.floor) * *v + params.floor / kf;
    }
}

/// The prediction over `half_lives` half-lives: `p ← w p + (1 − w) π`, `w = 2^−half_lives`.
fn relax(p: &mut [f64], prior: &[f64], half_lives: f64) {
    let w = 0.5f64.powf(half_lives.max(0.0));
    for (v, pi) in p.iter_mut().zip(prior) {
        *v = w * *v + (1.0 - w) * pi;
    }
}

/// The low-adhesion probability of a bin.
pub fn low_probability(bin: &Bin, low: &[usize]) -> f64 {
    low.iter().map(|&c| bin.posterior[c]).sum()
}

/// Runs of bins with low-adhesion probability ≥ the threshold, at least `min_stretch_m` long.
fn stretches(bins: &[Bin], low: &[usize], params: &MapParams) -> Vec<Stretch> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < bins.len() {
        if low_probability(&bins[i], low) < params.threshold {
            i += 1;
            continue;
        }
        let j = (i..bins.len())
            .find(|&j| low_probability(&bins[j], low) < params.threshold)
            .unwrap_or(bins.len());
        let run = &bins[i..j];
        let (start, end) = (run[0].start_m, run[run.len() - 1].start_m + params.bin_m);
        if end - start >= params.min_stretch_m {
            let mass = |c: usize| run.iter().map(|b| b.posterior[c]).sum::<f64>();
            let condition = low
                .iter()
                .copied()
                .max_by(|&a, &b| mass(a).total_cmp(&mass(b)))
                .unwrap_or(0);
            out.push(Stretch {
                start_m: start,
                end_m: end,
                condition,
                probability: run.iter().map(|b| low_probability(b, low)).sum::<f64>()
                    / run.len() as f64,
                passes: run.iter().map(|b| b.passes).min().unwrap_or(0),
                last_seen_s: run
                    .iter()
                    .map(|b| b.last_seen_s)
                    .filter(|t| t.is_finite())
                    .fold(f64::NAN, f64::max),
                new: false,
            });
        }
        i = j;
    }
    out
}

/// The industry's adhesion bands by friction coefficient μ (`docs/map.md` has the source
/// and the mapping of the classes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Band {
    /// μ ≥ 0.15.
    Good,
    /// 0.10 ≤ μ < 0.15.
    Moderate,
    /// 0.05 ≤ μ < 0.10.
    Poor,
    /// μ < 0.05.
    VeryPoor,
}

impl Band {
    /// The band of a friction coefficient.
    pub fn of_mu(mu: f64) -> Self {
        if mu >= 0.15 {
            Self::Good
        } else if mu >= 0.10 {
            Self::Moderate
        } else if mu >= 0.05 {
            Self::Poor
        } else {
            Self::VeryPoor
        }
    }

    /// The band of a class: that of its preset's low-slip friction coefficient μ₀
    /// (dry 0.55, wet 0.30 → good; low 0.10 → moderate; very low 0.05 → poor); `None`
    /// for a class that is not a preset.
    pub fn of_class(name: &str) -> Option<Self> {
        contact_model::adhesion::Preset::from_name(name).map(|p| Self::of_mu(p.params().mu_0))
    }

    /// The band's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Good => "good",
            Self::Moderate => "moderate",
            Self::Poor => "poor",
            Self::VeryPoor => "very-poor",
        }
    }
}

impl RouteMap {
    /// The per-bin CSV: `start_m, end_m, p_<class>…, p_low_adhesion, condition, passes,
    /// last_seen_s` (empty when no evidence).
    pub fn bins_csv(&self) -> String {
        let mut s = String::from("start_m,end_m");
        for c in &self.classes {
            let _ = write!(s, ",p_{c}");
        }
        s.push_str(",p_low_adhesion,condition,passes,last_seen_s\n");
        for b in &self.bins {
            let _ = write!(
                s,
                "{},{}",
                b.start_m + 0.0,
                b.start_m + self.params.bin_m + 0.0
            );
            for p in &b.posterior {
                let _ = write!(s, ",{p}");
            }
            let _ = writeln!(
                s,
                ",{},{},{},{}",
                low_probability(b, &self.low),
                self.classes[argmax(&b.posterior)],
                b.passes,
                fmt_time(b.last_seen_s)
            );
        }
        s
    }

    /// The stretches CSV: `start_m, end_m, length_m, condition, band, probability,
    /// passes, last_seen_s, new`.
    pub fn stretches_csv(&self) -> String {
        let mut s = String::from(
            "start_m,end_m,length_m,condition,band,probability,passes,last_seen_s,new\n",
        );
        for x in &self.stretches {
            let c = &self.classes[x.condition];
            let _ = writeln!(
                s,
                "{},{},{},{c},{},{},{},{},{}",
                x.start_m + 0.0,
                x.end_m + 0.0,
                x.end_m - x.start_m,
                Band::of_class(c).map_or("unknown", Band::name),
                x.probability,
                x.passes,
                fmt_time(x.last_seen_s),
                x.new
            );
        }
        s
    }

    /// The readable report of the stretches.
    pub fn report(&self) -> String {
        let mut s = String::new();
        let covered = self.bins.iter().filter(|b| b.passes > 0).count();
        let _ = writeln!(
            s,
            "map at t = {} s: {} bins of {} m ({} with evidence), {:.1}–{:.1} m; half-life {} s",
            self.now_s,
            self.bins.len(),
            self.params.bin_m,
            covered,
            self.bins.first().map_or(0.0, |b| b.start_m),
            self.bins
                .last()
                .map_or(0.0, |b| b.start_m + self.params.bin_m),
            self.params.half_life_s
        );
        let _ = writeln!(
            s,
            "low-adhesion stretches (P(low) ≥ {}, ≥ {} m): {}",
            self.params.threshold,
            self.params.min_stretch_m,
            self.stretches.len()
        );
        for x in &self.stretches {
            let c = &self.classes[x.condition];
            let _ = writeln!(
                s,
                "  {:.0}–{:.0} m ({:.0} m): {c} ({}), P = {:.3}, {} passes, last seen {} s{}",
                x.start_m,
                x.end_m,
                x.end_m - x.start_m,
                Band::of_class(c).map_or("unknown band", Band::name),
                x.probability,
                x.passes,
                fmt_time(x.last_seen_s),
                if x.new { ", NEW" } else { "" }
            );
        }
        if let Some(since) = self.params.since_s {
            let _ = writeln!(s, "cleared since {since} s: {}", self.cleared.len());
            for x in &self.cleared {
                let _ = writeln!(s, "  {:.0}–{:.0} m", x.start_m, x.end_m);
            }
        }
        s
    }
}

fn argmax(v: &[f64]) -> usize {
    (0..v.len())
        .max_by(|&a, &b| v[a].total_cmp(&v[b]))
        .unwrap_or(0)
}

fn fmt_time(t: f64) -> String {
    if t.is_finite() {
        format!("{t}")
    } else {
        String::new()
    }
}

/// Each pass's own map (the pass alone, at its own latest time, so not aged), as one
/// long CSV: `pass` (1-based), `name`, `start_m`, `end_m`, `p_<class>`…, `p_low_adhesion`,
/// `condition` — the rows of the route-map figure, beside the fused map.
///
/// # Errors
/// As [`fuse`].
pub fn per_pass_csv(
    passes: &[PassEvidence],
    to_route: &[Alignment],
    params: &MapParams,
) -> Result<String> {
    let mut s = String::from("pass,name,start_m,end_m");
    if let Some(p) = passes.first() {
        for c in &p.classes {
            let _ = write!(s, ",p_{c}");
        }
    }
    s.push_str(",p_low_adhesion,condition\n");
    let mut own = params.clone();
    own.since_s = None;
    for (k, (p, a)) in passes.iter().zip(to_route).enumerate() {
        own.now_s = p.time_s.last().copied();
        let m = fuse(std::slice::from_ref(p), std::slice::from_ref(a), &own)?;
        for b in m.bins.iter().filter(|b| b.passes > 0) {
            let _ = write!(s, "{},", k + 1);
            // A name with a comma or quote would break the row: quoted as CSV.
            if p.name.contains([',', '"']) {
                let _ = write!(s, "\"{}\"", p.name.replace('"', "\"\""));
            } else {
                s.push_str(&p.name);
            }
            let _ = write!(s, ",{},{}", b.start_m + 0.0, b.start_m + params.bin_m + 0.0);
            for v in &b.posterior {
                let _ = write!(s, ",{v}");
            }
            let _ = writeln!(
                s,
                ",{},{}",
                low_probability(b, &m.low),
                m.classes[argmax(&b.posterior)]
            );
        }
    }
    Ok(s)
}

/// Where the route's distances come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Datum {
    /// The reference pass's odometer.
    Reference,
    /// The mean of all passes' odometers (odometry errors averaged out: for n passes with
    /// independent errors, the datum's error is about 1/√n of one pass's).
    Consensus,
}

/// Each pass's mapping into the route frame from its alignment to the reference
/// (`d_reference = a_k + s_k d_k`, the reference's own being the identity).
///
/// With [`Datum::Consensus`], the route frame is the one in which the passes' odometer
/// errors `d_k = o_k + c_k d` have mean offset 0 and mean scale 1: `c_ref = 1 / mean(1 /
/// s_k)`, `o_ref = c_ref · mean(a_k / s_k)`, `d = (d_reference − o_ref) / c_ref`.
pub fn to_route(alignments: &[Alignment], datum: Datum) -> Vec<Alignment> {
    match datum {
        Datum::Reference => alignments.to_vec(),
        Datum::Consensus => {
            let n = alignments.len() as f64;
            let inv = alignments.iter().map(|a| 1.0 / a.scale).sum::<f64>() / n;
            let c0 = 1.0 / inv;
            let o0 = c0 * alignments.iter().map(|a| a.offset_m / a.scale).sum::<f64>() / n;
            alignments
                .iter()
                .map(|a| Alignment {
                    offset_m: (a.offset_m - o0) / c0,
                    scale: a.scale / c0,
                    correlation: a.correlation,
                })
                .collect()
        }
    }
}

/// A route: its name and a polyline of distance → latitude, longitude (`ROUTE.toml`).
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Route {
    /// The route's name.
    pub name: String,
    /// The polyline, distance increasing.
    pub point: Vec<RoutePoint>,
}

/// One polyline point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoutePoint {
    /// Route distance \[m\] (the map's frame).
    pub distance_m: f64,
    /// Latitude \[°\] (WGS 84), −90–90.
    pub lat_deg: f64,
    /// Longitude \[°\] (WGS 84), −180–180.
    pub lon_deg: f64,
}

impl Route {
    /// Parses and checks a route TOML.
    ///
    /// # Errors
    /// TOML errors (line and column); fewer than 2 points; a distance that does not
    /// increase, a latitude or longitude out of range (the point named).
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let r: Self = toml::from_str(text)?;
        if r.point.len() < 2 {
            bail!("a route needs at least 2 [[point]]s, has {}", r.point.len());
        }
        for (i, p) in r.point.iter().enumerate() {
            let n = i + 1;
            if !p.distance_m.is_finite() || (i > 0 && p.distance_m <= r.point[i - 1].distance_m) {
                bail!(
                    "[[point]] {n}: distance_m = {} must be finite and larger than the previous point's",
                    p.distance_m
                );
            }
            let inside = |v: f64, lim: f64| v.is_finite() && v.abs() <= lim;
            if !inside(p.lat_deg, 90.0) || !inside(p.lon_deg, 180.0) {
                bail!(
                    "[[point]] {n}: lat_deg {} / lon_deg {} outside ±90° / ±180°",
                    p.lat_deg,
                    p.lon_deg
                );
            }
        }
        Ok(r)
    }

    /// The polyline's distance range \[m\].
    pub fn span_m(&self) -> (f64, f64) {
        (
            self.point[0].distance_m,
            self.point[self.point.len() - 1].distance_m,
        )
    }

    /// `[lon, lat]` at distance `d` (linear between points, inside the span).
    fn at(&self, d: f64) -> (f64, f64) {
        let i = self
            .point
            .partition_point(|p| p.distance_m < d)
            .clamp(1, self.point.len() - 1);
        let (a, b) = (self.point[i - 1], self.point[i]);
        let f = ((d - a.distance_m) / (b.distance_m - a.distance_m)).clamp(0.0, 1.0);
        (
            a.lon_deg + f * (b.lon_deg - a.lon_deg),
            a.lat_deg + f * (b.lat_deg - a.lat_deg),
        )
    }

    /// The polyline from `a` to `b` (inner vertices included).
    fn segment(&self, a: f64, b: f64) -> Vec<(f64, f64)> {
        let mut v = vec![self.at(a)];
        v.extend(
            self.point
                .iter()
                .filter(|p| p.distance_m > a && p.distance_m < b)
                .map(|p| (p.lon_deg, p.lat_deg)),
        );
        v.push(self.at(b));
        v
    }
}

impl RouteMap {
    /// The map as GeoJSON (RFC 7946): a FeatureCollection of LineString features, one per
    /// bin with evidence (`kind` "bin") and one per stretch (`kind` "stretch"), with the
    /// properties `condition`, `probability` (of that condition; for a stretch, of low
    /// adhesion), `passes`, `last_seen` (time_s of the latest evidence), `start_m`,
    /// `end_m`, `band` and, for stretches, `new`.
    ///
    /// # Errors
    /// Bins with evidence lying outside the route's polyline (more than one bin beyond
    /// its ends): the map and the route do not match.
    pub fn geojson(&self, route: &Route) -> Result<String> {
        let (lo, hi) = route.span_m();
        let bin = self.params.bin_m;
        let seen: Vec<&Bin> = self.bins.iter().filter(|b| b.passes > 0).collect();
        if let (Some(f), Some(l)) = (seen.first(), seen.last())
            && (f.start_m < lo - bin || l.start_m + bin > hi + bin)
        {
            bail!(
                "the map has evidence over {:.1}–{:.1} m but the route '{}' covers {lo}–{hi} m: not this route's map, or the route's polyline is too short",
                f.start_m,
                l.start_m + bin,
                route.name
            );
        }
        let mut s = String::from("{\"type\":\"FeatureCollection\",\"name\":");
        json_string(&mut s, &route.name);
        s.push_str(",\"features\":[");
        let mut first = true;
        let mut feature = |s: &mut String, a: f64, b: f64, props: &str| {
            let (a, b) = (a.max(lo), b.min(hi));
            if b <= a {
                return;
            }
            if !first {
                s.push(',');
            }
            first = false;
            s.push_str(
                "{\"type\":\"Feature\",\"geometry\":{\"type\":\"LineString\",\"coordinates\":[",
            );
            for (i, (x, y)) in route.segment(a, b).iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                let _ = write!(s, "[{x:.7},{y:.7}]");
            }
            let _ = write!(s, "]}},\"properties\":{{{props}}}}}");
        };
        for b in seen {
            let c = argmax(&b.posterior);
            let name = &self.classes[c];
            let mut props = String::from("\"kind\":\"bin\",\"condition\":");
            json_string(&mut props, name);
            let _ = write!(
                props,
                ",\"probability\":{},\"p_low_adhesion\":{},\"passes\":{},\"last_seen\":{},\"start_m\":{},\"end_m\":{},\"band\":\"{}\"",
                b.posterior[c],
                low_probability(b, &self.low),
                b.passes,
                b.last_seen_s,
                b.start_m + 0.0,
                b.start_m + bin + 0.0,
                Band::of_class(name).map_or("unknown", Band::name)
            );
            feature(&mut s, b.start_m, b.start_m + bin, &props);
        }
        for x in &self.stretches {
            let name = &self.classes[x.condition];
            let mut props = String::from("\"kind\":\"stretch\",\"condition\":");
            json_string(&mut props, name);
            let _ = write!(
                props,
                ",\"probability\":{},\"passes\":{},\"last_seen\":{},\"start_m\":{},\"end_m\":{},\"band\":\"{}\",\"new\":{}",
                x.probability,
                x.passes,
                if x.last_seen_s.is_finite() {
                    x.last_seen_s.to_string()
                } else {
                    "null".into()
                },
                x.start_m + 0.0,
                x.end_m + 0.0,
                Band::of_class(name).map_or("unknown", Band::name),
                x.new
            );
            feature(&mut s, x.start_m, x.end_m, &props);
        }
        s.push_str("]}\n");
        Ok(s)
    }
}

/// Appends `v` as a JSON string.
fn json_string(s: &mut String, v: &str) {
    s.push('"');
    for ch in v.chars() {
        match ch {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(s, "\\u{:04x}", c as u32);
            }
            c => s.push(c),
        }
    }
    s.push('"');
}

#[cfg(test)]
// Closed-form checks read best with explicit class indices.
#[allow(clippy::unwrap_used, clippy::needless_range_loop)]
mod tests {
    use super::*;

    fn classes() -> Vec<String> {
        ["dry", "wet", "low", "very-low"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// A pass of samples every 0.5 m over `len` at 25 m/s from time `t0`, class `f(d)`
    /// with confidence `conf`, no IMM.
    fn pass(t0: f64, len: f64, conf: f64, f: impl Fn(f64) -> usize) -> PassEvidence {
        let n = (len / 0.5) as usize;
        let d: Vec<f64> = (0..n).map(|i| 0.5 * i as f64).collect();
        PassEvidence {
            name: "p".into(),
            classes: classes(),
            time_s: d.iter().map(|x| t0 + x / 25.0).collect(),
            condition: d.iter().map(|&x| f(x)).collect(),
            distance_m: d,
            confidence: vec![conf; n],
            imm: vec![f64::NAN; 4 * n],
        }
    }

    /// One pass, every sample "low" with confidence 0.8: by hand, p = (0.05, 0.05, 0.85,
    /// 0.05), q = 0.95 p + 0.0125 = (0.06, 0.06, 0.82, 0.06); posterior ∝ π · q =
    /// (0.051, 0.0054, 0.0369, 0.0009) / 0.0942, relaxed towards π by the bin's age.
    #[test]
    fn one_pass_gives_the_posterior_computed_by_hand() {
        let p = pass(0.0, 20.0, 0.8, |_| 2);
        let params = MapParams::for_classes(&classes());
        let m = fuse(&[p], &[Alignment::IDENTITY], &params).unwrap();
        let q = [0.06, 0.06, 0.82, 0.06];
        let pi = [0.85, 0.09, 0.045, 0.015];
        let z: f64 = (0..4).map(|c| q[c] * pi[c]).sum();
        assert!((z - 0.0942).abs() < 1e-12);
        for b in &m.bins {
            // The first bin is 0.4 s older than the map's time (exact, if negligible).
            let w = 0.5f64.powf((m.now_s - b.last_seen_s) / params.half_life_s);
            for c in 0..4 {
                let want = w * pi[c] * q[c] / z + (1.0 - w) * pi[c];
                assert!((b.posterior[c] - want).abs() < 1e-12, "{b:?}");
            }
            assert!((b.posterior[2] - 0.0369 / 0.0942).abs() < 1e-4);
            assert_eq!(b.passes, 1);
        }
        assert_eq!(m.bins.len(), 2);
    }

    /// Aging: after one half-life without evidence, the posterior's distance from the
    /// prior is half what it was, in every class.
    #[test]
    fn aging_halves_the_distance_from_the_prior_after_one_half_life() {
        let p = pass(0.0, 10.0, 0.9, |_| 3);
        let mut params = MapParams::for_classes(&classes());
        let fresh = fuse(std::slice::from_ref(&p), &[Alignment::IDENTITY], &params).unwrap();
        params.now_s = Some(fresh.now_s + params.half_life_s);
        let aged = fuse(&[p], &[Alignment::IDENTITY], &params).unwrap();
        let pi = &params.prior;
        for c in 0..4 {
            let (a, b) = (
                fresh.bins[0].posterior[c] - pi[c],
                aged.bins[0].posterior[c] - pi[c],
            );
            assert!(a.abs() > 0.01);
            assert!((b - 0.5 * a).abs() < 1e-12, "class {c}: {a} → {b}");
        }
    }

    /// The fusion against a naive control: every bin recomputed from all samples by
    /// multiplying tempered probabilities in linear space.
    #[test]
    fn matches_a_naive_implementation() {
        let cls = classes();
        let mut params = MapParams::for_classes(&cls);
        params.imm_weight = 0.3;
        params.latency_s = 0.0;
        let mut passes = Vec::new();
        for k in 0..5u32 {
            let mut p = pass(
                3600.0 * f64::from(k),
                300.0,
                0.2 + 0.15 * f64::from(k),
                |d| {
                    if (100.0..160.0).contains(&d) {
                        2
                    } else {
                        ((d / 7.0) as usize + k as usize) % 4
                    }
                },
            );
            for i in 0..p.time_s.len() {
                if i % 3 == 0 {
                    let v = [0.1, 0.2, 0.6, 0.1];
                    p.imm[4 * i..4 * i + 4].copy_from_slice(&v);
                }
            }
            passes.push(p);
        }
        let al: Vec<Alignment> = (0..5)
            .map(|k| Alignment {
                offset_m: 3.0 * k as f64,
                scale: 1.0 + 0.002 * k as f64,
                correlation: 1.0,
            })
            .collect();
        let m = fuse(&passes, &al, &params).unwrap();
        for b in &m.bins {
            // Each pass's likelihood in linear space, then the filter in time order.
            let mut looks: Vec<(f64, Vec<f64>)> = Vec::new();
            for (p, a) in passes.iter().zip(&al) {
                let idx: Vec<usize> = (0..p.time_s.len())
                    .filter(|&i| {
                        let d = a.apply(p.distance_m[i]);
                        d >= b.start_m && d < b.start_m + params.bin_m
                    })
                    .collect();
                if idx.is_empty() {
                    continue;
                }
                let t = idx.iter().map(|&i| p.time_s[i]).fold(f64::MIN, f64::max);
                let mut like = vec![1.0; 4];
                for (c, l) in like.iter_mut().enumerate() {
                    for &i in &idx {
                        let conf = p.confidence[i];
                        let mut q =
                            (1.0 - conf) / 4.0 + if p.condition[i] == c { conf } else { 0.0 };
                        if p.imm[4 * i].is_finite() {
                            q = 0.7 * q + 0.3 * p.imm[4 * i + c];
                        }
                        q = 0.95 * q + 0.0125;
                        *l *= q.powf(1.0 / idx.len() as f64);
                    }
                }
                looks.push((t, like));
            }
            looks.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap());
            let mut post = params.prior.clone();
            let mut last: Option<f64> = None;
            for (t, like) in &looks {
                if let Some(tp) = last {
                    let w = 0.5f64.powf((t - tp) / params.half_life_s);
                    for c in 0..4 {
                        post[c] = w * post[c] + (1.0 - w) * params.prior[c];
                    }
                }
                let z: f64 = (0..4).map(|c| post[c] * like[c]).sum();
                for c in 0..4 {
                    post[c] = post[c] * like[c] / z;
                }
                last = Some(*t);
            }
            let w = 0.5f64.powf((m.now_s - last.unwrap()) / params.half_life_s);
            for c in 0..4 {
                let want = w * post[c] + (1.0 - w) * params.prior[c];
                assert!((b.posterior[c] - want).abs() < 1e-9, "{b:?} vs {post:?}");
            }
            assert_eq!(b.passes as usize, looks.len());
        }
    }

    /// Stretches: found where the passes say low, not on dry rail; a patch only in the
    /// last 3 of 6 hourly passes is found (old dry evidence fades) and is new with `since`.
    #[test]
    fn finds_stretches_and_new_ones() {
        let mut passes = Vec::new();
        for k in 0..6 {
            passes.push(pass(3600.0 * k as f64, 600.0, 0.9, |d| {
                if (100.0..200.0).contains(&d) || (k >= 3 && (400.0..460.0).contains(&d)) {
                    2
                } else {
                    0
                }
            }));
        }
        let al = vec![Alignment::IDENTITY; 6];
        let mut params = MapParams::for_classes(&classes());
        params.latency_s = 0.0;
        params.since_s = Some(3.5 * 3600.0);
        let m = fuse(&passes, &al, &params).unwrap();
        assert_eq!(m.stretches.len(), 2, "{}", m.report());
        let (a, b) = (&m.stretches[0], &m.stretches[1]);
        assert_eq!((a.start_m, a.end_m, a.new), (100.0, 200.0, false));
        assert_eq!((b.start_m, b.end_m, b.new), (400.0, 460.0, true));
        assert_eq!(m.classes[a.condition], "low");
        assert_eq!(b.passes, 6);
        assert!(m.cleared.is_empty());
        assert!(m.stretches_csv().lines().nth(2).unwrap().ends_with(",true"));
        assert_eq!(m.bins_csv().lines().count(), m.bins.len() + 1);
    }

    /// The latency places evidence where the train was: 0.4 s at 25 m/s is 10 m back.
    #[test]
    fn latency_moves_the_evidence_back() {
        let p = pass(0.0, 400.0, 0.9, |d| {
            if (100.0..200.0).contains(&d) { 2 } else { 0 }
        });
        let mut params = MapParams::for_classes(&classes());
        params.latency_s = 0.0;
        let m = fuse(std::slice::from_ref(&p), &[Alignment::IDENTITY], &params).unwrap();
        assert_eq!(
            (m.stretches[0].start_m, m.stretches[0].end_m),
            (100.0, 200.0)
        );
        params.latency_s = 0.4;
        let m = fuse(&[p], &[Alignment::IDENTITY], &params).unwrap();
        assert_eq!(
            (m.stretches[0].start_m, m.stretches[0].end_m),
            (90.0, 190.0)
        );
    }

    #[test]
    fn bands_follow_the_limits() {
        assert_eq!(Band::of_mu(0.15), Band::Good);
        assert_eq!(Band::of_mu(0.1499), Band::Moderate);
        assert_eq!(Band::of_mu(0.05), Band::Poor);
        assert_eq!(Band::of_mu(0.049), Band::VeryPoor);
        assert_eq!(Band::of_class("wet"), Some(Band::Good));
        assert_eq!(Band::of_class("low"), Some(Band::Moderate));
        assert_eq!(Band::of_class("very-low"), Some(Band::Poor));
        assert_eq!(Band::of_class("slush"), None);
    }

    fn read(text: &str) -> Result<PassEvidence> {
        let r = ColumnReader::from_reader(
            Box::new(std::io::Cursor::new(text.to_string())),
            "a.csv".into(),
            &[],
        )?;
        PassEvidence::read(r)
    }

    #[test]
    fn refuses_bad_adhesion_csvs_naming_file_line_and_field() {
        let h = "time_s,distance_m,condition,confidence,imm_p_dry,imm_p_low\n";
        let cases = [
            (
                "time_s,distance_m\n0,0\n",
                "a.csv: no imm_p_<class> columns",
            ),
            (
                "time_s,condition,confidence,imm_p_dry\n0,dry,1,1\n",
                "a.csv: missing column 'distance_m'",
            ),
            (
                &format!("{h}0,0,dry,0.5,0.5,0.5\n1,nan,dry,0.5,0.5,0.5\n") as &str,
                "a.csv: line 3, column 'distance_m': NaN",
            ),
            (
                &format!("{h}0,5,dry,0.5,0.5,0.5\n1,4,dry,0.5,0.5,0.5\n"),
                "a.csv: line 3, column 'distance_m': 4 after 5",
            ),
            (
                &format!("{h}0,5,dry,0.5,0.5,0.5\n0,6,dry,0.5,0.5,0.5\n"),
                "a.csv: line 3, column 'time_s'",
            ),
            (
                &format!("{h}0,5,ice,0.5,0.5,0.5\n"),
                "a.csv: line 2, column 'condition': 'ice'",
            ),
            (
                &format!("{h}0,5,dry,1.5,0.5,0.5\n"),
                "a.csv: line 2, column 'confidence'",
            ),
            (h, "a.csv: no data rows"),
            ("", "a.csv: empty file"),
        ];
        for (text, want) in cases {
            let e = read(text).unwrap_err().to_string();
            assert!(e.starts_with(want), "{e:?} does not start with {want:?}");
        }
        let ok = read(&format!("{h}0,5,dry,0.5,0.5,0.5\n1,6,low,0.5,,\n"));
        assert!(ok.is_err(), "an empty cell is refused");
    }

    fn demo_route() -> Route {
        Route::from_toml_str(include_str!("../../../fixtures/routes/demo.toml")).unwrap()
    }

    /// The GeoJSON checked against RFC 7946's structure by parsing it: a FeatureCollection
    /// of Features with LineString geometries of ≥ 2 [lon, lat] positions in range, and
    /// the properties condition, probability, passes, last_seen.
    #[test]
    fn geojson_follows_rfc_7946() {
        let passes: Vec<PassEvidence> = (0..3)
            .map(|k| {
                pass(1800.0 * f64::from(k), 600.0, 0.9, |d| {
                    if (100.0..200.0).contains(&d) { 3 } else { 0 }
                })
            })
            .collect();
        let m = fuse(
            &passes,
            &[Alignment::IDENTITY; 3],
            &MapParams::for_classes(&classes()),
        )
        .unwrap();
        let text = m.geojson(&demo_route()).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["type"], "FeatureCollection");
        let features = v["features"].as_array().unwrap();
        assert_eq!(
            features.len(),
            m.bins.iter().filter(|b| b.passes > 0).count() + m.stretches.len()
        );
        let mut stretches = 0;
        for f in features {
            assert_eq!(f["type"], "Feature");
            assert_eq!(f["geometry"]["type"], "LineString");
            let c = f["geometry"]["coordinates"].as_array().unwrap();
            assert!(c.len() >= 2);
            for pos in c {
                let pos = pos.as_array().unwrap();
                assert_eq!(pos.len(), 2);
                let (lon, lat) = (pos[0].as_f64().unwrap(), pos[1].as_f64().unwrap());
                assert!((-180.0..=180.0).contains(&lon) && (-90.0..=90.0).contains(&lat));
                // The demo route is near 52° N, 1.5° W: [lon, lat] order, not [lat, lon].
                assert!(
                    (lat - 52.0).abs() < 0.1 && (lon + 1.5).abs() < 0.1,
                    "{pos:?}"
                );
            }
            let p = &f["properties"];
            assert!(classes().iter().any(|c| p["condition"] == c.as_str()));
            let prob = p["probability"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&prob));
            assert!(p["passes"].as_u64().unwrap() >= 1);
            assert!(p["last_seen"].is_number());
            if p["kind"] == "stretch" {
                stretches += 1;
                assert_eq!(p["condition"], "very-low");
                assert_eq!(p["band"], "poor");
            }
        }
        assert_eq!(stretches, 1);
        // A route that does not cover the map is refused.
        let short = Route::from_toml_str(
            "name = \"short\"\n[[point]]\ndistance_m = 0.0\nlat_deg = 52.0\nlon_deg = -1.5\n[[point]]\ndistance_m = 300.0\nlat_deg = 52.001\nlon_deg = -1.5\n",
        )
        .unwrap();
        let e = m.geojson(&short).unwrap_err().to_string();
        assert!(e.contains("not this route's map"), "{e}");
    }

    #[test]
    fn refuses_bad_routes() {
        for (text, want) in [
            (
                "name = \"r\"\n[[point]]\ndistance_m = 0.0\nlat_deg = 1.0\nlon_deg = 1.0\n",
                "at least 2",
            ),
            (
                "name = \"r\"\n[[point]]\ndistance_m = 5.0\nlat_deg = 1.0\nlon_deg = 1.0\n[[point]]\ndistance_m = 5.0\nlat_deg = 1.0\nlon_deg = 1.0\n",
                "[[point]] 2: distance_m",
            ),
            (
                "name = \"r\"\n[[point]]\ndistance_m = 0.0\nlat_deg = 91.0\nlon_deg = 1.0\n[[point]]\ndistance_m = 5.0\nlat_deg = 1.0\nlon_deg = 1.0\n",
                "[[point]] 1: lat_deg",
            ),
            ("name = \"r\"\npoints = 3\n", "unknown field"),
        ] {
            let e = Route::from_toml_str(text).unwrap_err().to_string();
            assert!(e.contains(want), "{e:?} lacks {want:?}");
        }
    }

    /// The consensus datum undoes odometer errors whose mean is zero.
    #[test]
    fn consensus_datum_averages_the_odometers() {
        // True odometers d_k = o_k + c_k d with mean o = 0, mean c = 1; the alignments to
        // pass 0 follow: s_k = c_0 / c_k, a_k = o_0 − s_k o_k.
        let (o, c) = ([12.0, -20.0, 8.0], [1.01, 0.995, 0.995]);
        let al: Vec<Alignment> = (0..3)
            .map(|k| {
                let s = c[0] / c[k];
                Alignment {
                    offset_m: o[0] - s * o[k],
                    scale: s,
                    correlation: 1.0,
                }
            })
            .collect();
        let r = to_route(&al, Datum::Consensus);
        for k in 0..3 {
            // With mean offset 0 and mean scale 1, the route frame is the true distance.
            for d in [0.0, 1000.0] {
                let pass_d = o[k] + c[k] * d;
                assert!(
                    (r[k].apply(pass_d) - d).abs() < 1e-9,
                    "pass {k} at {d}: {}",
                    r[k].apply(pass_d)
                );
            }
        }
    }
}
