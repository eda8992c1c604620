//! Left–right symmetry as data: each transition of a rollout also teaches its mirror image
//! (`tinker_controller::mirror`) — the mirrored observation and action, with the same advantage
//! and value target, since the image of a state is worth what the state is. The clipped
//! surrogate stays a ratio against the policy that acted: the image's old log-probability is
//! the rollout policy's at the mirrored observation, not the acting one's (Mittal et al.,
//! "Symmetry considerations for learning task symmetric robot policies", ICRA 2024:
//! augmentation alone, without a symmetry loss).

use tinker_controller::mirror;
use tinker_controller::observation::OBS_DIM;
use tinker_shared::NUM_JOINTS;

use crate::dense::{Net, Work};
use crate::net::RunningNorm;
use crate::update::{Batch, gaussian_log_prob};

/// Appends to `batch` the mirror image of each of its rows. `image_raw` holds the images' raw
/// observations (`mirror::observation` of the rows', in order), `norm` the normaliser the
/// rollout used and `actor`, `log_std` the rollout's policy (before the update).
pub fn append_images(
    batch: &mut Batch,
    image_raw: &[[f32; OBS_DIM]],
    norm: &RunningNorm,
    actor: &Net,
    log_std: &[f32; NUM_JOINTS],
    work: &mut Work,
) {
    let n = batch.len();
    assert_eq!(image_raw.len(), n, "one image observation per row");
    let w = batch.inputs;
    let start = batch.obs.len();
    for r in image_raw {
        batch.obs.extend_from_slice(&norm.normalise(r)[..w]);
    }
    let means = actor.forward(&batch.obs[start..], n, work);
    let std = log_std.map(f32::exp);
    for i in 0..n {
        let a: [f32; NUM_JOINTS] = std::array::from_fn(|j| batch.actions[i * NUM_JOINTS + j]);
        let image = mirror::action(&a);
        let mu = &means[i * NUM_JOINTS..(i + 1) * NUM_JOINTS];
        let (_, logp) = gaussian_log_prob(&image, mu, &std, log_std);
        batch.actions.extend_from_slice(&image);
        batch.old_logp.push(logp);
    }
    batch.advantages.extend_from_within(..n);
    batch.returns.extend_from_within(..n);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::ActorCritic;

    #[test]
    fn an_image_row_is_the_mirrored_row_with_the_same_advantage() {
        let net = ActorCritic::new(58, 16, -0.5, 3);
        let mut norm = RunningNorm::new(58);
        let raw: Vec<[f32; OBS_DIM]> = (0..4)
            .map(|k| std::array::from_fn(|i| ((i * 7 + k * 3) % 11) as f32 * 0.1 - 0.5))
            .collect();
        norm.update(&raw);
        let mut work = Work::default();
        let mut batch = Batch {
            inputs: 58,
            ..Batch::default()
        };
        for r in &raw {
            batch.obs.extend_from_slice(&norm.normalise(r)[..58]);
        }
        batch.actions = (0..4 * NUM_JOINTS).map(|i| i as f32 * 0.01).collect();
        batch.old_logp = vec![-3.0; 4];
        batch.advantages = vec![0.5, -1.0, 2.0, 0.0];
        batch.returns = vec![1.0, 2.0, 3.0, 4.0];
        let image_raw: Vec<_> = raw.iter().map(mirror::observation).collect();
        append_images(
            &mut batch,
            &image_raw,
            &norm,
            &net.actor,
            &net.log_std,
            &mut work,
        );
        assert_eq!(batch.len(), 8);
        assert_eq!(batch.obs.len(), 8 * 58);
        assert_eq!(batch.advantages[4..], batch.advantages[..4]);
        assert_eq!(batch.returns[4..], batch.returns[..4]);
        // Row 4 is row 0's image: its action on the other leg negated, its observation the
        // mirrored raw one normalised.
        assert_eq!(batch.actions[4 * NUM_JOINTS], -batch.actions[5]);
        let image = norm.normalise(&mirror::observation(&raw[0]));
        assert_eq!(batch.obs[4 * 58..5 * 58], image[..58]);
        // Its log-probability is the policy's at the image (a policy that acted there would
        // give a ratio of 1 for the image's action at its own mean).
        let means = net
            .actor
            .forward(&batch.obs[4 * 58..5 * 58], 1, &mut work)
            .to_vec();
        let mut want = 0.0f32;
        for j in 0..NUM_JOINTS {
            let z = (batch.actions[4 * NUM_JOINTS + j] - means[j]) / net.log_std[j].exp();
            want += -0.5 * z * z - net.log_std[j] - 0.5 * (2.0 * std::f32::consts::PI).ln();
        }
        assert!((batch.old_logp[4] - want).abs() < 1e-5);
    }
}
