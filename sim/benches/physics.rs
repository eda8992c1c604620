//! One physics step of Tinker standing (the default solver settings).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use tinker_sim::{RobotModel, SimConfig, SimWorld};

fn step(c: &mut Criterion) {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/tinker.urdf");
    let model = RobotModel::load(urdf).expect("the shipped URDF loads");
    let mut world = SimWorld::new(&model, &SimConfig::default()).expect("world");
    c.bench_function(
        "physics step (one robot standing, 2 iterations + 2 PGS)",
        |b| {
            b.iter(|| {
                world.step();
                black_box(world.readings().joints.q[0])
            })
        },
    );
}

criterion_group!(benches, step);
criterion_main!(benches);
