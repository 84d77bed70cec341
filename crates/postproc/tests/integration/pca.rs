//! PCA closed-form case: a rank-one record.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
use ndarray::Array2;
use postproc::pca::{PcaModel, PcaParams, PcaScaling};

#[test]
fn rank_one_record_has_one_component() {
    let n = 500;
    let dir = [3.0, -4.0, 0.0, 12.0]; // |dir| = 13
    let offset = [1.0, 2.0, -3.0, 0.5];
    let rec = Array2::from_shape_fn((n, 4), |(i, j)| {
        let a = (i as f64 * 0.37).sin() * 2.0;
        offset[j] + a * dir[j]
    });
    let model = PcaModel::fit(rec.view(), &PcaParams::default()).expect("fits");
    // All variance in one direction: ratio 1 and the others zero to rounding (the
    // covariance entries are O(100), their eigen-solver residual ~1e-13).
    assert!((model.explained_variance_ratio[0] - 1.0).abs() < 1e-12);
    assert!(
        model
            .explained_variance_ratio
            .iter()
            .skip(1)
            .all(|r| r.abs() < 1e-12)
    );
    for j in 0..4 {
        // Unit loading along dir/13, sign convention: the largest entry (12/13) positive.
        assert!((model.loadings[(j, 0)] - dir[j] / 13.0).abs() < 1e-12);
    }
    let scores = model.scores(rec.view()).expect("same channels");
    let mean_a = (0..n).map(|i| (i as f64 * 0.37).sin() * 2.0).sum::<f64>() / n as f64;
    for i in 0..n {
        let a = (i as f64 * 0.37).sin() * 2.0;
        // Score on PC1 is the latent amplitude (centred) times |dir|.
        assert!((scores[(i, 0)] - 13.0 * (a - mean_a)).abs() < 1e-9);
    }
    // A constant channel cannot be standardised: typed error.
    assert!(
        PcaModel::fit(
            rec.view(),
            &PcaParams {
                scaling: PcaScaling::Standardised
            }
        )
        .is_err()
    );
}
