//! Adam over a flat list of parameters (β 0.9 / 0.999, ε 1e-8, no weight decay), with the
//! gradient-norm clip PPO applies before each step.

/// Adam's state for one set of parameters.
#[derive(Debug, Clone)]
pub struct Adam {
    pub lr: f64,
    first: Vec<f32>,
    second: Vec<f32>,
    steps: i32,
}

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPS: f64 = 1e-8;

impl Adam {
    /// For `len` parameters.
    pub fn new(len: usize, lr: f64) -> Self {
        Self {
            lr,
            first: vec![0.0; len],
            second: vec![0.0; len],
            steps: 0,
        }
    }

    /// One step of `params` along `grads` (both in the same order, `len` long).
    pub fn step<'a>(
        &mut self,
        params: impl Iterator<Item = &'a mut f32>,
        grads: impl Iterator<Item = &'a f32>,
    ) {
        self.steps += 1;
        let scale_m = (1.0 / (1.0 - BETA1.powi(self.steps))) as f32;
        let scale_v = (1.0 / (1.0 - BETA2.powi(self.steps))) as f32;
        let (b1, b2) = (BETA1 as f32, BETA2 as f32);
        let (lr, eps) = (self.lr as f32, EPS as f32);
        let mut n = 0;
        for (((p, g), m), v) in params
            .zip(grads)
            .zip(self.first.iter_mut())
            .zip(self.second.iter_mut())
        {
            *m = *m * b1 + g * (1.0 - b1);
            *v = *v * b2 + g * g * (1.0 - b2);
            let m_hat = *m * scale_m;
            let v_hat = *v * scale_v;
            *p -= m_hat / (v_hat.sqrt() + eps) * lr;
            n += 1;
        }
        debug_assert_eq!(n, self.first.len(), "one moment per parameter");
    }
}

/// Scales `grads` so their global L2 norm is at most `max_norm` (a non-finite norm is left
/// alone: the step then carries it and the run's figures show it).
pub fn clip_grad_norm(grads: &mut [&mut [f32]], max_norm: f32) {
    let norm = grads
        .iter()
        .map(|g| g.iter().map(|x| x * x).sum::<f32>())
        .sum::<f32>()
        .sqrt();
    if norm > max_norm && norm.is_finite() {
        let scale = max_norm / norm;
        for g in grads.iter_mut() {
            for x in g.iter_mut() {
                *x *= scale;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_step_moves_each_parameter_by_the_rate() {
        // Bias-corrected, Adam's first step is lr · g / (|g| + ε): the rate, signed.
        let mut adam = Adam::new(3, 0.01);
        let mut params = [1.0f32, 2.0, 3.0];
        let grads = [0.5f32, -2.0, 0.0];
        adam.step(params.iter_mut(), grads.iter());
        assert!((params[0] - 0.99).abs() < 1e-6);
        assert!((params[1] - 2.01).abs() < 1e-6);
        assert_eq!(params[2], 3.0);
    }
}
