//! Linear stability in a steady curve: for each adhesion condition (Polach law) and speed,
//! finds the steady curving state of the nonlinear model on a constant curve (Newton on
//! the accelerations, numerical Jacobian), linearises the full nonlinear right-hand side
//! about it (central differences: the Polach law's tangent creep stiffness at the steady
//! creepages, the flange spring if in contact) and prints the largest real part of the
//! eigenvalues. The straight-track column is the same computation with κ = φ = 0 (it
//! reproduces `stability_scan`, whose creep slope is the Polach initial slope).
//!
//! Run: `just study-curving-stability [RADIUS_M CANT_MM]`
//! (or `cargo run --release -p adhesion-studies --bin curving_stability_scan [-- RADIUS_M CANT_MM]`;
//! default 1000 m, 100 mm).
use contact_model::{CreepLaw, Preset};
use nalgebra::{DMatrix, DVector};
use vehicle_dynamics::model::ws_lat;
use vehicle_dynamics::track::{balance_cant_rad, cant_mm_from_rad, cant_rad_from_mm};
use vehicle_dynamics::{
    CurveSpec, N_DOF, N_SITES, N_STATES, N_WHEELSETS, TrackGeometry, TrackPoint, Vehicle,
    WheelsetForces,
};

/// Accelerations (or the whole derivative) of state `x` on the track `tp`.
fn rhs(
    v: &Vehicle,
    law: &dyn CreepLaw,
    x: &[f64; N_STATES],
    tp: &[TrackPoint; N_SITES],
    speed: f64,
) -> [f64; N_STATES] {
    let mut dx = [0.0; N_STATES];
    let mut f = [WheelsetForces::default(); N_WHEELSETS];
    v.curving_rhs(
        [law; N_WHEELSETS],
        x,
        &[0.0; N_WHEELSETS],
        tp,
        speed,
        0.0,
        &mut dx,
        &mut f,
    );
    dx
}

/// Steady state (q with q̇ = 0) by Newton; None if it does not converge.
fn steady(
    v: &Vehicle,
    law: &dyn CreepLaw,
    tp: &[TrackPoint; N_SITES],
    speed: f64,
) -> Option<[f64; N_STATES]> {
    let mut x = [0.0; N_STATES];
    let h = 1e-8;
    for _ in 0..60 {
        let f0 = rhs(v, law, &x, tp, speed);
        let res: f64 = f0[N_DOF..].iter().map(|a| a * a).sum::<f64>().sqrt();
        if res < 1e-9 {
            return Some(x);
        }
        let mut j = DMatrix::zeros(N_DOF, N_DOF);
        for k in 0..N_DOF {
            let (mut xp, mut xm) = (x, x);
            xp[k] += h;
            xm[k] -= h;
            let (fp, fm) = (rhs(v, law, &xp, tp, speed), rhs(v, law, &xm, tp, speed));
            for i in 0..N_DOF {
                j[(i, k)] = (fp[N_DOF + i] - fm[N_DOF + i]) / (2.0 * h);
            }
        }
        let b = DVector::from_iterator(N_DOF, f0[N_DOF..].iter().map(|a| -a));
        let dq = j.lu().solve(&b)?;
        for k in 0..N_DOF {
            x[k] += dq[k];
        }
    }
    None
}

/// Largest real part of the eigenvalues of the Jacobian at `x`.
fn max_re(
    v: &Vehicle,
    law: &dyn CreepLaw,
    x: &[f64; N_STATES],
    tp: &[TrackPoint; N_SITES],
    speed: f64,
) -> f64 {
    let mut a = DMatrix::zeros(N_STATES, N_STATES);
    for k in 0..N_STATES {
        let h = 1e-8;
        let (mut xp, mut xm) = (*x, *x);
        xp[k] += h;
        xm[k] -= h;
        let (fp, fm) = (rhs(v, law, &xp, tp, speed), rhs(v, law, &xm, tp, speed));
        for i in 0..N_STATES {
            a[(i, k)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let radius: f64 = args
        .next()
        .map_or(1000.0, |s| s.parse().expect("radius in m"));
    let cant_mm: f64 = args
        .next()
        .map_or(100.0, |s| s.parse().expect("cant in mm"));
    let v = Vehicle::mk3();
    let geometry = TrackGeometry::from_curves(&[CurveSpec {
        start_m: 0.0,
        transition_m: 100.0,
        exit_transition_m: None,
        length_m: 10_000.0,
        radius_m: radius,
        cant_mm,
    }])
    .expect("valid curve");
    let curve = v.track_at_sites(&geometry, 5000.0);
    let straight = [TrackPoint::default(); N_SITES];
    let clearance = v.params().flange.clearance_m;
    println!(
        "R = {radius} m, cant {cant_mm} mm ({:.4} rad); max Re [1/s] straight | curve; def_mm = cant deficiency; F = steady flange contact, * = no steady state",
        cant_rad_from_mm(cant_mm)
    );
    print!("{:>7}{:>9}", "V", "def_mm");
    for p in Preset::ALL {
        print!("{:>24}", p.name());
    }
    println!();
    let mut worst = [(f64::NEG_INFINITY, 0.0, f64::NEG_INFINITY, 0.0); 4];
    for k in 0..=22 {
        let speed = 5.0 + 2.5 * k as f64;
        let deficiency_mm = cant_mm_from_rad(balance_cant_rad(speed, 1.0 / radius)) - cant_mm;
        print!("{speed:>7.1}{deficiency_mm:>9.0}");
        for (c, p) in Preset::ALL.iter().enumerate() {
            let law = contact_model::Polach::new(p.params()).expect("preset");
            let x0 = steady(&v, &law, &straight, speed).expect("straight steady state is 0");
            let s0 = max_re(&v, &law, &x0, &straight, speed);
            let (text, s1) = match steady(&v, &law, &curve, speed) {
                Some(x) => {
                    let flange = (0..N_WHEELSETS).any(|i| x[ws_lat(i)].abs() > clearance);
                    let s1 = max_re(&v, &law, &x, &curve, speed);
                    (format!("{s1:>8.4}{}", if flange { "F" } else { " " }), s1)
                }
                None => (format!("{:>8} ", "*"), f64::NAN),
            };
            if s0 > worst[c].0 {
                worst[c].0 = s0;
                worst[c].1 = speed;
            }
            if s1 > worst[c].2 {
                worst[c].2 = s1;
                worst[c].3 = speed;
            }
            print!("{:>14.4} |{text}", s0);
        }
        println!();
    }
    for (c, p) in Preset::ALL.iter().enumerate() {
        println!(
            "{}: worst straight {:.3} at {} m/s; worst in the curve {:.3} at {} m/s",
            p.name(),
            worst[c].0,
            worst[c].1,
            worst[c].2,
            worst[c].3
        );
    }
}
