//! A training run is a function of its seed: two fresh trainers of one seed start from the same
//! weights and stay bit-identical through rollouts (two threads) and PPO updates; another seed
//! starts elsewhere. (Both once failed: candle's initial weights came from an unseeded
//! generator, and the gradient clip summed the VarMap's variables in hash order.)

mod common;

use common::small_frn_trainer;
use tinker_train::frn::FrnTask;
use tinker_train::ppo::Trainer;

/// Every actor and critic weight, the log-std and the normaliser, as bits.
fn fingerprint(t: &Trainer<FrnTask>) -> Vec<u64> {
    let mut bits = Vec::new();
    for v in t.net.actor_vars().iter().chain(t.net.critic_vars().iter()) {
        let values = v
            .as_tensor()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        bits.extend(values.iter().map(|x| x.to_bits() as u64));
    }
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
