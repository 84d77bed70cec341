//! With the feature `lapack`: link the system OpenBLAS (Debian's libopenblas-dev, which
//! includes LAPACK; tools/lapack-crosscheck.sh installs it). Without it: nothing.
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_LAPACK").is_some() {
        println!("cargo:rustc-link-lib=dylib=openblas");
    }
}
