//! `adhesion-cli summarize`: the acceptance tables of a sweep summary CSV, as Markdown.
//!
//! Pools the cases' confusion counts (so accuracies are per scored sample, over every
//! case), weights each method's per-case accuracy by the case's scored samples, groups the
//! fused accuracy by speed, irregularity scale and condition, and reports the changes of
//! condition in the `patches` cases (detection, delays), the false alarms at constant
//! adhesion and the low-adhesion alarm (detection, delay, false alarms; dry runs with any
//! low-adhesion sample).

use adhesion::io::{Output, OutputTarget};
use anyhow::{Context, Result, bail};
use clap::Args;
use fusion::calibration::Method;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;

/// Arguments of `summarize`.
#[derive(Debug, Args)]
pub struct SummarizeArgs {
    /// Sweep summary CSV (from `adhesion-cli sweep` or `merge`).
    #[arg(long, short)]
    pub input: String,
    /// Markdown report, or - for standard output (files are written atomically).
    #[arg(long, short, default_value = "-")]
    pub output: String,
}

const CLASSES: [&str; 4] = ["dry", "wet", "low", "very-low"];

struct Row {
    fields: BTreeMap<String, String>,
    line: u64,
}

impl Row {
    fn text(&self, k: &str) -> &str {
        self.fields.get(k).map_or("", String::as_str)
    }
    fn num(&self, k: &str) -> f64 {
        self.text(k).parse().unwrap_or(f64::NAN)
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    fusion::evaluate::median(&mut v)
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.1} %", 100.0 * x)
    } else {
        "–".into()
    }
}

/// Runs the command.
pub fn run(a: &SummarizeArgs) -> Result<()> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(&a.input)
        .with_context(|| format!("cannot open {}", a.input))?;
    let headers: Vec<String> = r
        .headers()
        .with_context(|| format!("{}: cannot read the header", a.input))?
        .iter()
        .map(str::to_string)
        .collect();
    for need in [
        "status",
        "condition",
        "speed_mps",
        "irregularity_scale",
        "n_dry_as_dry",
    ] {
        if !headers.iter().any(|h| h == need) {
            bail!(
                "{}: not a sweep summary with classification columns (no '{need}' column)",
                a.input
            );
        }
    }
    let mut rows = Vec::new();
    let mut failed = 0;
    for (k, rec) in r.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: line {}", a.input, k + 2))?;
        let row = Row {
            fields: headers
                .iter()
                .cloned()
                .zip(rec.iter().map(str::to_string))
                .collect(),
            line: k as u64 + 2,
        };
        if row.text("status") == "ok" {
            rows.push(row);
        } else {
            failed += 1;
        }
    }
    if rows.is_empty() {
        bail!("{}: no successful case", a.input);
    }
    let count = |row: &Row, t: &str, p: &str| -> Result<u64> {
        row.text(&format!("n_{t}_as_{p}")).parse().with_context(|| {
            format!(
                "{}: line {}: n_{t}_as_{p} is not a count",
                a.input, row.line
            )
        })
    };
    let mut conf = [[0u64; 4]; 4];
    let mut weights = Vec::with_capacity(rows.len());
    for row in &rows {
        let mut w = 0;
        for (i, t) in CLASSES.iter().enumerate() {
            for (j, p) in CLASSES.iter().enumerate() {
                let n = count(row, t, p)?;
                conf[i][j] += n;
                w += n;
            }
        }
        weights.push(w as f64);
    }
    let total: u64 = conf.iter().flatten().sum();
    let hits: u64 = (0..4).map(|i| conf[i][i]).sum();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} cases ({failed} failed), {total} scored samples.\n",
        rows.len()
    );
    let _ = writeln!(
        s,
        "**Fused accuracy over the four classes: {}**\n",
        pct(hits as f64 / total.max(1) as f64)
    );
    let _ = writeln!(
        s,
        "| truth \\ classified as | dry | wet | low | very-low | recall |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (i, t) in CLASSES.iter().enumerate() {
        let n: u64 = conf[i].iter().sum();
        let _ = writeln!(
            s,
            "| {t} | {} | {} | {} | {} | {} |",
            conf[i][0],
            conf[i][1],
            conf[i][2],
            conf[i][3],
            pct(conf[i][i] as f64 / n.max(1) as f64)
        );
    }
    let weighted = |key: &str| -> f64 {
        let mut num = 0.0;
        let mut den = 0.0;
        for (row, w) in rows.iter().zip(&weights) {
            let v = row.num(key);
            if v.is_finite() {
                num += v * w;
                den += w;
            }
        }
        if den > 0.0 { num / den } else { f64::NAN }
    };
    let _ = writeln!(
        s,
        "\n| method | accuracy (4 classes) | low-adhesion alarm accuracy |"
    );
    let _ = writeln!(s, "|---|---|---|");
    let _ = writeln!(
        s,
        "| **fused** | **{}** | **{}** |",
        pct(hits as f64 / total.max(1) as f64),
        pct(weighted("low_alarm_accuracy"))
    );
    for m in Method::ALL {
        let acc = weighted(&format!("accuracy_{}", m.name()));
        if acc.is_finite() {
            let _ = writeln!(
                s,
                "| {} | {} | {} |",
                m.name(),
                pct(acc),
                pct(weighted(&format!("low_alarm_accuracy_{}", m.name())))
            );
        }
    }
    // Accuracy by speed, irregularity scale and condition: fused and each method.
    let present: Vec<Method> = Method::ALL
        .into_iter()
        .filter(|m| weighted(&format!("accuracy_{}", m.name())).is_finite())
        .collect();
    for (key, title) in [
        ("speed_mps", "speed [m/s]"),
        ("irregularity_scale", "irregularity scale"),
        ("condition", "condition / layout"),
        ("irregularity_level", "irregularity level (ERRI B176)"),
        ("sensor_preset", "sensor errors"),
        ("route", "route"),
    ] {
        // Older summaries lack the later descriptor columns.
        if !headers.iter().any(|h| h == key) {
            continue;
        }
        let mut groups: Vec<String> = Vec::new();
        for row in &rows {
            let g = row.text(key).to_string();
            if !groups.contains(&g) {
                groups.push(g);
            }
        }
        groups.sort_by(|x, y| match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(a), Ok(b)) => a.total_cmp(&b),
            _ => x.cmp(y),
        });
        let optional = matches!(key, "irregularity_level" | "sensor_preset" | "route");
        if optional && groups.len() < 2 {
            continue;
        }
        let _ = write!(s, "\n| {title} | fused |");
        for m in &present {
            let _ = write!(s, " {} |", m.name());
        }
        let _ = write!(s, "\n|---|---|");
        for _ in &present {
            let _ = write!(s, "---|");
        }
        let _ = writeln!(s);
        for g in &groups {
            let acc = |col: &str| -> f64 {
                let (mut n, mut d) = (0.0, 0.0);
                for (row, w) in rows.iter().zip(&weights) {
                    let v = row.num(col);
                    if row.text(key) == g && v.is_finite() {
                        n += v * w;
                        d += w;
                    }
                }
                if d > 0.0 { n / d } else { f64::NAN }
            };
            let _ = write!(s, "| {g} | {} |", pct(acc("accuracy")));
            for m in &present {
                let _ = write!(s, " {} |", pct(acc(&format!("accuracy_{}", m.name()))));
            }
            let _ = writeln!(s);
        }
    }
    let sum = |rs: &[&Row], k: &str| {
        rs.iter()
            .map(|r| r.num(k))
            .filter(|v| v.is_finite())
            .sum::<f64>()
    };
    let patches: Vec<&Row> = rows
        .iter()
        .filter(|r| r.text("condition") == "patches")
        .collect();
    let all: Vec<&Row> = rows.iter().collect();
    let _ = writeln!(s, "\n| changes of condition (patch layouts) | value |");
    let _ = writeln!(s, "|---|---|");
    let _ = writeln!(
        s,
        "| changes detected | {:.0} of {:.0} |",
        sum(&patches, "changes_detected"),
        sum(&patches, "changes")
    );
    let _ = writeln!(
        s,
        "| median over cases of the median delay (all wheelsets on the new condition) | {:.2} s |",
        median(patches.iter().map(|r| r.num("median_delay_s")).collect())
    );
    let _ = writeln!(
        s,
        "| the same from wheelset 1's entry | {:.2} s |",
        median(
            patches
                .iter()
                .map(|r| r.num("median_delay_from_leading_s"))
                .collect()
        )
    );
    let fa: f64 = all
        .iter()
        .map(|r| r.num("false_alarms_per_km") * r.num("exposure_km"))
        .filter(|v| v.is_finite())
        .sum();
    let km = sum(&all, "exposure_km");
    let _ = writeln!(
        s,
        "| false alarms at constant adhesion (any wrong class held ≥ min-alarm) | {fa:.0} over {km:.1} km = {:.2} per km |",
        fa / km
    );
    let _ = writeln!(
        s,
        "\n| low-adhesion alarm (low or very low vs dry or wet) | value |"
    );
    let _ = writeln!(s, "|---|---|");
    let _ = writeln!(
        s,
        "| entries into low adhesion detected | {:.0} of {:.0} |",
        sum(&patches, "low_alarm_detected"),
        sum(&patches, "low_alarm_changes")
    );
    let _ = writeln!(
        s,
        "| median over cases of the median delay | {:.2} s |",
        median(
            patches
                .iter()
                .map(|r| r.num("low_alarm_median_delay_s"))
                .collect()
        )
    );
    let lfa = sum(&all, "low_alarm_false_alarms");
    let lkm = sum(&all, "low_alarm_exposure_km");
    let _ = writeln!(
        s,
        "| false low-adhesion alarms on dry/wet | {lfa:.0} over {lkm:.1} km = {:.3} per km |",
        lfa / lkm
    );
    let dry: Vec<&Row> = rows
        .iter()
        .filter(|r| r.text("condition") == "dry")
        .collect();
    let mut dry_low = 0;
    for r in &dry {
        if count(r, "dry", "low")? + count(r, "dry", "very-low")? > 0 {
            dry_low += 1;
        }
    }
    let _ = writeln!(
        s,
        "| dry runs with any sample classified low or very low | {dry_low} of {} |",
        dry.len()
    );
    let mut out = Output::open(&OutputTarget::parse(&a.output))?;
    out.write_all(s.as_bytes())?;
    Ok(out.commit()?)
}
