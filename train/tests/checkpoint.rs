//! A checkpoint restores what the policy is: weights, log-std, normaliser, counters and the
//! caller's curriculum state; a damaged one is refused with the file named. A std ceiling
//! (`--max-std`, the late low-noise fine-tune) holds on a resumed run's policy too.

mod common;

use common::small_frn_trainer;
use tinker_train::frn::FrnTask;
use tinker_train::ppo::Trainer;

fn trainer(seed: u64) -> Trainer<FrnTask> {
    small_frn_trainer(seed, None, 1)
}

fn trainer_with(seed: u64, max_std: Option<f32>) -> Trainer<FrnTask> {
    small_frn_trainer(seed, max_std, 1)
}

#[test]
fn checkpoint_round_trip_restores_the_policy() {
    let dir = std::env::temp_dir().join(format!("tinker-ckpt-test-{}", std::process::id()));
    let mut a = trainer(1);
    a.iterate().unwrap();
    a.iterate().unwrap();
    a.save_checkpoint(&dir, serde_json::json!({ "assist_n": 30.0 }))
        .unwrap();

    let mut b = trainer(2);
    assert_ne!(a.net.actor_dense()[0].weight, b.net.actor_dense()[0].weight);
    let curriculum = b.load_checkpoint(&dir).unwrap();
    assert_eq!(curriculum["assist_n"], 30.0);
    assert_eq!(b.env_steps, a.env_steps);
    assert_eq!(b.iteration, 2);
    assert_eq!(b.norm.mean, a.norm.mean);
    assert_eq!(b.norm.var, a.norm.var);
    assert_eq!(b.net.log_std.to_vec(), a.net.log_std.to_vec());
    for (la, lb) in a.net.actor_dense().iter().zip(b.net.actor_dense().iter()) {
        assert_eq!(la.weight, lb.weight);
        assert_eq!(la.bias, lb.bias);
    }
    // And it trains on from there.
    let stats = b.iterate().unwrap();
    assert_eq!(stats.iteration, 3);
    assert_eq!(stats.env_steps, a.env_steps + 32);

    // A damaged state file names itself.
    std::fs::write(dir.join("state.json"), "{ not json").unwrap();
    let e = trainer(3).load_checkpoint(&dir).unwrap_err().to_string();
    assert!(e.contains("state.json"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_std_ceiling_caps_a_resumed_policy() {
    let dir = std::env::temp_dir().join(format!("tinker-ckpt-std-{}", std::process::id()));
    // Saved at std 1.0 (log-std 0, the default start).
    let mut a = trainer(1);
    a.iterate().unwrap();
    a.save_checkpoint(&dir, serde_json::json!({})).unwrap();
    assert!(a.net.log_std.to_vec().iter().all(|l| l.abs() < 0.02));

    let mut b = trainer_with(2, Some(0.3));
    b.load_checkpoint(&dir).unwrap();
    b.iterate().unwrap();
    // The rollout sampled at ≤ 0.3; one iteration's Adam steps (12 at lr 3e-4) move the log-std
    // by well under 0.01 from there.
    let ceiling = 0.3f32.ln() + 0.01;
    for l in b.net.log_std {
        assert!(l <= ceiling, "log-std {l} above the ceiling {ceiling}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
