//! A run started from an exported policy acts as that policy did: the actor and the normaliser
//! come back from the ONNX (the runtime network it exports again is the same), the critic's
//! warm-up leaves the actor alone while the critic learns, the critic's own rate moves the
//! critic only, and a policy of another shape is refused with both shapes named.

mod common;

use common::{frn_trainer, scratch, small_ppo};
use tinker_controller::observation::OBS_DIM;
use tinker_controller::onnx::load_mlp;
use tinker_shared::NUM_JOINTS;
use tinker_train::export::mlp_to_onnx;
use tinker_train::frn::FrnTask;
use tinker_train::ppo::{PpoConfig, Trainer};
use tinker_train::warm_start::WarmStartError;

/// Trains two iterations (so the normaliser and the weights are not the initial ones) and
/// exports the actor as `tinker train` does.
fn exported_policy(name: &str) -> std::path::PathBuf {
    let mut t = frn_trainer(small_ppo(11));
    t.iterate().unwrap();
    t.iterate().unwrap();
    let layers = t.net.actor_dense();
    let path = scratch(name);
    std::fs::write(
        &path,
        mlp_to_onnx(&layers, &t.norm.mean_f32(), &t.norm.std(), "test"),
    )
    .unwrap();
    path
}

fn actor_weights(t: &Trainer<FrnTask>) -> Vec<Vec<f32>> {
    t.net
        .actor_dense()
        .into_iter()
        .flat_map(|l| [l.weight, l.bias])
        .collect()
}

fn critic_weights(t: &Trainer<FrnTask>) -> Vec<Vec<f32>> {
    t.net
        .critic
        .layers
        .iter()
        .flat_map(|l| [l.weight.clone(), l.bias.clone()])
        .collect()
}

#[test]
fn a_warm_start_acts_as_the_exported_policy() {
    let path = exported_policy("a.onnx");
    let policy = load_mlp(&path).unwrap().expect("a plain MLP");
    let mut t = frn_trainer(small_ppo(12));
    let log_std = t.net.log_std.to_vec();
    t.warm_start(&policy).unwrap();
    // The normaliser is the file's (not only the outputs: with few samples behind it many
    // inputs clip, which would hide a wrong one), and the log-std stays the configured one.
    let (mean, std) = policy.normalisation();
    assert_eq!(t.norm.mean_f32(), mean);
    for (a, b) in t.norm.std().iter().zip(&std) {
        assert!(
            (a - b).abs() <= 1e-6 * b.abs(),
            "std {a} against the file's {b}"
        );
    }
    assert_eq!(t.net.log_std.to_vec(), log_std);
    let mut ours = t.net.runtime_mlp(&t.norm).unwrap();
    let mut theirs = policy.clone();
    let mut worst = 0.0f32;
    for k in 0..20 {
        let obs: [f32; OBS_DIM] = std::array::from_fn(|i| ((i * 5 + k * 11) as f32 * 0.31).sin());
        let (mut a, mut b) = ([0.0f32; NUM_JOINTS], [0.0f32; NUM_JOINTS]);
        ours.forward(&obs, &mut a);
        theirs.forward(&obs, &mut b);
        assert!(b.iter().any(|v| *v != 0.0));
        for i in 0..NUM_JOINTS {
            worst = worst.max((a[i] - b[i]).abs());
        }
    }
    assert!(worst < 1e-5, "warm-started actor differs by {worst}");
}

#[test]
fn the_critic_warms_up_alone() {
    let path = exported_policy("b.onnx");
    let policy = load_mlp(&path).unwrap().expect("a plain MLP");
    let mut t = frn_trainer(PpoConfig {
        critic_warmup: 1,
        ..small_ppo(13)
    });
    t.warm_start(&policy).unwrap();
    let (actor0, critic0) = (actor_weights(&t), critic_weights(&t));
    let log_std0 = t.net.log_std.to_vec();
    t.iterate().unwrap();
    assert_eq!(actor_weights(&t), actor0, "the actor moved in the warm-up");
    assert_eq!(
        t.net.log_std.to_vec(),
        log_std0,
        "the log-std moved in the warm-up"
    );
    assert_ne!(critic_weights(&t), critic0, "the critic did not learn");
    t.iterate().unwrap();
    assert_ne!(
        actor_weights(&t),
        actor0,
        "the actor did not learn after the warm-up"
    );
}

/// The critic's own rate moves the critic only: after one iteration the actor is the same bit
/// for bit (its advantages are computed before any update), the critic is not; the critic's
/// rate equal to the actor's is the same run as none given.
#[test]
fn the_critic_learns_at_its_own_rate() {
    let run = |critic_lr: Option<f64>| {
        let mut t = frn_trainer(PpoConfig {
            critic_lr,
            ..small_ppo(15)
        });
        t.iterate().unwrap();
        (actor_weights(&t), critic_weights(&t))
    };
    let lr = small_ppo(15).lr;
    let (actor, critic) = run(None);
    let (actor_fast, critic_fast) = run(Some(lr * 10.0));
    assert_eq!(actor_fast, actor, "the critic's rate moved the actor");
    assert_ne!(critic_fast, critic, "the critic's rate changed nothing");
    assert_eq!(run(Some(lr)), (actor, critic));
}

#[test]
fn another_shape_is_refused_with_both_named() {
    let path = exported_policy("c.onnx");
    let policy = load_mlp(&path).unwrap().expect("a plain MLP");
    let mut wide = frn_trainer(PpoConfig {
        hidden: 48,
        ..small_ppo(14)
    });
    let e = wide.warm_start(&policy).unwrap_err();
    assert!(matches!(e, WarmStartError::Shape { layer: 0, .. }), "{e:?}");
    let text = e.to_string();
    assert!(text.contains("32×58") && text.contains("48×58"), "{text}");
}
