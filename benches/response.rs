//! Response benchmark: correspondence + forces + masks per frame. Placeholder until the scenes
//! and the analysis core land (then it runs on the 100k-triangle sheet).
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(_c: &mut Criterion) {}

criterion_group!(benches, bench);
criterion_main!(benches);
