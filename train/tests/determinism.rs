//! A training run is a function of its seed: two fresh trainers of one seed start from the same
//! weights and stay bit-identical through rollouts (two threads pulling environments) and PPO
//! updates (actor and critic side by side); another seed starts elsewhere. And the whole run —
//! `tinker train frn`'s loop — writes a byte-identical ONNX and the same curve (all but its
//! wall-time columns). (Both once failed: the first trainer's initial weights came from an
//! unseeded generator, and its gradient clip summed the variables in hash order.)

mod common;

use common::small_frn_trainer;
use tinker_train::frn::FrnTask;
use tinker_train::ppo::Trainer;

/// Every actor and critic weight, the log-std and the normaliser, as bits.
fn fingerprint(t: &Trainer<FrnTask>) -> Vec<u64> {
    let mut bits: Vec<u64> = t
        .net
        .actor
        .params()
        .chain(t.net.critic.params())
        .chain(t.net.log_std.iter())
        .map(|x| x.to_bits() as u64)
        .collect();
    bits.extend(t.norm.mean.iter().map(|x| x.to_bits()));
    bits.extend(t.norm.var.iter().map(|x| x.to_bits()));
    bits
}

/// How many of the figures `fingerprint` reads differ between `a` and `b`.
fn differing(a: &Trainer<FrnTask>, b: &Trainer<FrnTask>) -> usize {
    let (fa, fb) = (fingerprint(a), fingerprint(b));
    assert_eq!(fa.len(), fb.len());
    fa.iter().zip(&fb).filter(|(x, y)| x != y).count()
}

#[test]
fn one_seed_trains_the_same_network_twice() {
    let mut a = small_frn_trainer(7, None, 2);
    let mut b = small_frn_trainer(7, None, 2);
    assert_eq!(differing(&a, &b), 0, "initial weights differ");
    for i in 1..=3 {
        let sa = a.iterate().unwrap();
        let sb = b.iterate().unwrap();
        assert_eq!(
            sa.mean_reward_per_step.to_bits(),
            sb.mean_reward_per_step.to_bits(),
            "rollout {i} differs"
        );
        assert_eq!(differing(&a, &b), 0, "update {i} differs");
    }
    let (c, d) = (small_frn_trainer(7, None, 2), small_frn_trainer(8, None, 2));
    assert!(differing(&c, &d) > 0, "another seed should start elsewhere");
}

/// `tinker train frn`'s loop for 3 iterations of 2 environments into `dir`.
fn short_run(dir: &std::path::Path) -> (Vec<u8>, String) {
    use tinker_sim::SimConfig;
    use tinker_train::run::frn::{FrnOptions, train_frn};
    use tinker_train::run::{RunOptions, Silent};
    let out = dir.join("frn.onnx");
    let options = FrnOptions::new(RunOptions {
        envs: 2,
        steps: Some(2 * 400 * 3),
        seed: 5,
        out: Some(out.clone()),
        save_every: 2,
        ..RunOptions::new(common::model(), SimConfig::default())
    });
    let summary = train_frn(&options, &mut Silent).unwrap();
    assert_eq!(summary.iterations, 3);
    let onnx = std::fs::read(&out).unwrap();
    let curve = std::fs::read_to_string(&summary.files.csv).unwrap();
    (onnx, curve)
}

/// The curve without the columns that time the run (wall_s, steps_per_s, rollout_s, update_s).
fn untimed(curve: &str) -> String {
    let header: Vec<&str> = curve.lines().next().unwrap().split(',').collect();
    let timed = ["wall_s", "steps_per_s", "rollout_s", "update_s"];
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !timed.contains(&header[i]))
        .collect();
    assert_eq!(
        keep.len() + timed.len(),
        header.len(),
        "every timed column is there"
    );
    curve
        .lines()
        .map(|row| {
            let f: Vec<&str> = row.split(',').collect();
            keep.iter().map(|&i| f[i]).collect::<Vec<_>>().join(",")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn one_seed_writes_the_same_policy_and_curve_twice() {
    let (a, b) = (common::scratch("det-a"), common::scratch("det-b"));
    for d in [&a, &b] {
        std::fs::create_dir_all(d).unwrap();
    }
    let (onnx_a, curve_a) = short_run(&a);
    let (onnx_b, curve_b) = short_run(&b);
    assert!(onnx_a == onnx_b, "the ONNX files differ");
    assert_eq!(untimed(&curve_a), untimed(&curve_b));
    assert_eq!(curve_a.lines().count(), 4, "a header and 3 rows");
}
