//! The exported ONNX loads on the fast path and through tract, and the two agree.

use tinker_controller::Policy;
use tinker_controller::observation::{BASE_OBS_DIM, OBS_DIM, ObservationLayout};
use tinker_controller::onnx::{Runtime, load_policy, load_tract};
use tinker_shared::NUM_JOINTS;
use tinker_train::export::mlp_to_onnx;
use tinker_train::net::{ActorCritic, RunningNorm};

mod common;

use common::scratch;

#[test]
fn fast_path_agrees_with_tract_for_both_observations() {
    for layout in [ObservationLayout::Base, ObservationLayout::Planned] {
        fast_path_agrees_with_tract(layout);
    }
}

fn fast_path_agrees_with_tract(layout: ObservationLayout) {
    let net = ActorCritic::new(layout.dim(), 64, 0.0, 1);
    let mut norm = RunningNorm::new(layout.dim());
    let batch: Vec<[f32; OBS_DIM]> = (0..50)
        .map(|k| std::array::from_fn(|i| ((i * 7 + k * 3) as f32 * 0.37).sin() * 2.0))
        .collect();
    norm.update(&batch);
    let layers = net.actor_dense();
    let path = scratch("policy.onnx");
    std::fs::write(
        &path,
        mlp_to_onnx(&layers, &norm.mean_f32(), &norm.std(), "test"),
    )
    .unwrap();
    let (mut fast, runtime) = load_policy(&path).unwrap();
    assert_eq!(runtime, Runtime::FastMlp);
    let mut tract = load_tract(&path).unwrap();
    assert_eq!((fast.layout(), tract.layout()), (layout, layout));
    let mut worst = 0.0f32;
    for obs in &batch {
        let (mut a, mut b) = ([0.0f32; NUM_JOINTS], [0.0f32; NUM_JOINTS]);
        fast.act(obs, &mut a);
        tract.act(obs, &mut b);
        for i in 0..NUM_JOINTS {
            worst = worst.max((a[i] - b[i]).abs());
        }
        assert!(a.iter().any(|v| *v != 0.0));
    }
    assert!(worst < 1e-5, "fast path and tract differ by {worst}");
}

#[test]
fn wrong_shape_fails_with_the_expected_shape_named() {
    let net = ActorCritic::new(BASE_OBS_DIM, 16, 0.0, 1);
    let mut layers = net.actor_dense();
    // Drop three outputs: a 58 -> 7 network.
    let last = layers.last_mut().unwrap();
    last.outputs = 7;
    last.weight.truncate(7 * last.inputs);
    last.bias.truncate(7);
    let path = scratch("wrong.onnx");
    std::fs::write(
        &path,
        mlp_to_onnx(&layers, &[0.0; BASE_OBS_DIM], &[1.0; BASE_OBS_DIM], "wrong"),
    )
    .unwrap();
    let err = match load_policy(&path) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a 58 -> 7 network must be refused"),
    };
    assert!(
        err.contains("[1, 58], [1, 68] or [1, 44] to [1, 10]"),
        "{err}"
    );
    assert!(err.contains("wrong.onnx"), "{err}");
}

#[test]
fn garbage_file_is_a_clear_error() {
    let path = scratch("garbage.onnx");
    std::fs::write(&path, b"definitely not protobuf \xff\xff\xff").unwrap();
    let err = match load_policy(&path) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("garbage must be refused"),
    };
    assert!(err.contains("garbage.onnx"), "{err}");
}
