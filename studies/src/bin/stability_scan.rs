//! Prints the largest real part of the linearised Mk3's eigenvalues over speed for each
//! adhesion condition's linearised creep ((k_A + k_S)/2 × Kalker).
//! Run: `just study-stability [vehicle.toml]`
//! (or `cargo run --release -p adhesion-studies --bin stability_scan [-- vehicle.toml]`).
use contact_model::Preset;
use vehicle_dynamics::{Vehicle, VehicleParams};

fn main() {
    let params = match std::env::args().nth(1) {
        Some(p) => {
            VehicleParams::from_toml_str(&std::fs::read_to_string(p).expect("read vehicle file"))
                .expect("valid vehicle")
        }
        None => VehicleParams::mk3(),
    };
    let v = Vehicle::new(params).expect("valid vehicle");
    println!(
        "f11 = {:.3e} N, f22 = {:.3e} N, K_gy = {:.3e} N/m",
        v.wheel_rail().contact.f11_n(),
        v.wheel_rail().contact.f22_n(),
        v.wheel_rail().gravitational_stiffness_n_per_m
    );
    print!("{:>8}", "V [m/s]");
    for p in Preset::ALL {
        print!("{:>12}", p.name());
    }
    println!();
    for k in 0..=22 {
        let speed = 5.0 + 2.5 * k as f64;
        print!("{speed:>8.1}");
        for p in Preset::ALL {
            print!(
                "{:>12.4}",
                v.max_real_eigenvalue(p.params().initial_slope_factor(), speed)
            );
        }
        println!();
    }
}
