//! LAPACK for the estimator's cross-check (feature `lapack`; without it the crate is
//! empty): the eigen-decomposition of a general real matrix by `dgeev`, with the
//! eigenvectors of complex-conjugate pairs unpacked. Used only by this crate's test
//! `tests/crosscheck.rs` (the eigenvector method for the CARE, Laub 1979), run by
//! `tools/lapack-crosscheck.sh`.

#[cfg(feature = "lapack")]
mod eig {
    use nalgebra::{Complex, DMatrix};
    use std::ffi::{c_char, c_int};

    /// Eigenvalues and the matching right eigenvectors (one column each).
    pub type Eigen = (Vec<Complex<f64>>, DMatrix<Complex<f64>>);

    /// Eigenvalues and right eigenvectors of a square real matrix: `(values, vectors)`
    /// with `a · vectors[:, k] = values[k] · vectors[:, k]` (columns normalised to unit
    /// 2-norm by LAPACK). A complex pair `(wr ± i·wi)` comes as two columns, the second the
    /// conjugate of the first.
    ///
    /// # Errors
    /// A non-square matrix, or LAPACK's `info` (the QR algorithm failed to converge).
    pub fn eig_general(a: &DMatrix<f64>) -> Result<Eigen, String> {
        let n = a.nrows();
        if a.ncols() != n || n == 0 {
            return Err(format!(
                "need a non-empty square matrix, got {}×{}",
                n,
                a.ncols()
            ));
        }
        let n_c = c_int::try_from(n).map_err(|_| format!("matrix too large for LAPACK ({n})"))?;
        // nalgebra stores column-major, as LAPACK expects; dgeev overwrites its input.
        let mut work_a = a.clone();
        let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
        let mut vr = DMatrix::<f64>::zeros(n, n);
        let mut vl = [0.0f64; 1];
        let (jobvl, jobvr) = (b'N' as c_char, b'V' as c_char);
        let one: c_int = 1;
        let mut info: c_int = 0;
        let mut query = [0.0f64; 1];
        let mut run = |work: &mut [f64], lwork: c_int, info: &mut c_int| {
            // SAFETY: every pointer is to a buffer of the size LAPACK's dgeev documents for
            // these arguments (A, VR n×n with leading dimension n; WR, WI n; VL 1×1 with
            // JOBVL = 'N' and LDVL = 1; WORK `lwork`, or 1 for the size query with
            // LWORK = -1), all alive for the call, which keeps no pointer after it returns.
            unsafe {
                lapack_sys::dgeev_(
                    &jobvl,
                    &jobvr,
                    &n_c,
                    work_a.as_mut_ptr(),
                    &n_c,
                    wr.as_mut_ptr(),
                    wi.as_mut_ptr(),
                    vl.as_mut_ptr(),
                    &one,
                    vr.as_mut_ptr(),
                    &n_c,
                    work.as_mut_ptr(),
                    &lwork,
                    info,
                );
            }
        };
        run(&mut query, -1, &mut info);
        if info != 0 {
            return Err(format!("dgeev workspace query: info = {info}"));
        }
        let lwork = (query[0] as usize).max(4 * n);
        let mut work = vec![0.0; lwork];
        let lwork_c =
            c_int::try_from(lwork).map_err(|_| format!("workspace too large ({lwork})"))?;
        run(&mut work, lwork_c, &mut info);
        if info != 0 {
            return Err(format!(
                "dgeev: info = {info} (QR algorithm did not converge)"
            ));
        }
        let values: Vec<Complex<f64>> = (0..n).map(|k| Complex::new(wr[k], wi[k])).collect();
        let mut vectors = DMatrix::<Complex<f64>>::zeros(n, n);
        let mut k = 0;
        while k < n {
            if wi[k] == 0.0 {
                for i in 0..n {
                    vectors[(i, k)] = Complex::new(vr[(i, k)], 0.0);
                }
                k += 1;
            } else {
                // LAPACK: v_k = VR[:,k] + i·VR[:,k+1], v_{k+1} = its conjugate.
                for i in 0..n {
                    let z = Complex::new(vr[(i, k)], vr[(i, k + 1)]);
                    vectors[(i, k)] = z;
                    vectors[(i, k + 1)] = z.conj();
                }
                k += 2;
            }
        }
        Ok((values, vectors))
    }
}

#[cfg(feature = "lapack")]
pub use eig::{Eigen, eig_general};
