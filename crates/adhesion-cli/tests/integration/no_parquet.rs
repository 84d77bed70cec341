//! A build without the `parquet` feature (`cargo test -p adhesion-cli --no-default-features`)
//! refuses `.parquet` paths, input and output, saying why.
#![allow(clippy::unwrap_used)]

use std::process::Command;

#[test]
fn a_build_without_the_feature_refuses_parquet_paths() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.parquet");
    for args in [
        vec!["estimate", "-i", "in.parquet"],
        vec!["classify", "-i", "in.Parquet"],
        vec![
            "simulate",
            "--duration",
            "1",
            "-q",
            "-o",
            out.to_str().unwrap(),
        ],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_adhesion-cli"))
            .args(&args)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(
            e.contains(
                "this build has no Parquet support (built without the cargo feature `parquet`)"
            ),
            "{args:?}: {e}"
        );
    }
    assert!(!out.exists());
}
