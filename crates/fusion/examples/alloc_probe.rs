//! Allocation probe: builds an IMM, a bank and a fuzzy system, then runs `N` per-sample
//! calls (`N` from the first argument, default 1000). Run under
//! `valgrind --tool=memcheck` with two values of `N`: equal "total heap usage" counts show
//! that per-sample calls do not allocate (see docs/fusion.md).

use fusion::{
    BankParams, FuzzySystem, Imm, LinearModel, LinguisticVariable, MembershipFunction as Mf,
    ModelBank, Rule, Universe,
};
use nalgebra::DMatrix;

fn main() -> Result<(), fusion::FusionError> {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let (n, m, r) = (4, 2, 3);
    let models: Vec<LinearModel> = (0..r)
        .map(|j| LinearModel {
            phi: DMatrix::from_fn(
                n,
                n,
                |a, b| {
                    if a == b { 0.9 - 0.1 * j as f64 } else { 0.01 }
                },
            ),
            h: DMatrix::from_fn(m, n, |a, b| if a == b { 1.0 } else { 0.2 }),
            q: DMatrix::identity(n, n) * 0.01,
            r: DMatrix::identity(m, m) * 0.1,
        })
        .collect();
    let mut pi = DMatrix::from_element(r, r, 0.025);
    pi.fill_diagonal(0.95);
    let mut imm = Imm::new(models.clone(), pi, vec![1.0 / r as f64; r])?;
    let mut bank = ModelBank::new(
        models,
        BankParams {
            window_s: 0.5,
            sample_rate_hz: 100.0,
        },
    )?;
    let unit = Universe {
        min: 0.0,
        max: 1.0,
        points: 101,
    };
    let sys = FuzzySystem::new(
        vec![LinguisticVariable::new(
            "x",
            unit,
            &[(
                "hi",
                Mf::RightShoulder {
                    zero_until: 0.0,
                    full_from: 1.0,
                },
            )],
        )],
        LinguisticVariable::new(
            "y",
            unit,
            &[(
                "t",
                Mf::Gaussian {
                    mean: 0.5,
                    sigma: 0.2,
                },
            )],
        ),
        &[Rule::all(&[("x", "hi")], "y", "t")],
    )?;
    let mut out = sys.new_output();
    let mut acc = 0.0;
    for k in 0..steps {
        let z = [(k % 7) as f64 * 0.1, (k % 5) as f64 * -0.1];
        acc += imm.step(&z)?[0];
        acc += bank.step(&z)? as f64;
        sys.infer_into(&[(k % 10) as f64 / 10.0], &mut out)?;
        acc += out.crisp.unwrap_or(0.0);
    }
    std::hint::black_box(acc);
    Ok(())
}
