//! One Polach creep-force evaluation (it runs 8 times per right-hand side of the vehicle
//! model). Goal: well under 100 ns.
use contact_model::{Contact, ContactEllipse, CreepLaw, Creepage, LinearKalker, Preset};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let ellipse = ContactEllipse::new(6.0e-3, 4.5e-3).expect("valid ellipse");
    let contact = Contact::new(80_000.0, ellipse, 8.2e10, 0.28).expect("valid contact");
    let polach = Preset::Dry.condition().law();
    let linear = LinearKalker::full();
    let mut k = 0u64;
    c.bench_function("polach_force_one_contact", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let s = 1e-4 * (1 + (k & 63)) as f64;
            let cr = Creepage {
                longitudinal: s,
                lateral: -0.7 * s,
            };
            black_box(polach.force(black_box(&contact), black_box(cr), black_box(30.0)))
        })
    });
    c.bench_function("linear_kalker_force_one_contact", |b| {
        b.iter(|| {
            let cr = Creepage {
                longitudinal: 1e-3,
                lateral: -7e-4,
            };
            black_box(linear.force(black_box(&contact), black_box(cr), black_box(30.0)))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
