//! The trainer's networks: tanh MLPs on flat f32 buffers, with a batched forward that keeps its
//! activations and the backward pass into gradient buffers, both over the `gemm` crate's
//! f32 kernels (single-threaded: the trainer runs its two networks' steps side by side).
//! Why not a tensor library: on 128-wide layers and 3 200-sample minibatches the PPO update
//! is a dozen small products per step, and a general autograd spent more time in per-op
//! overhead, temporaries and a scalar tanh than in the products themselves.

use tinker_controller::wide::wide;

/// One dense layer, weights row-major `[outputs][inputs]` (as the runtime and the ONNX export).
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    pub inputs: usize,
    pub outputs: usize,
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

impl Layer {
    pub fn zeros(inputs: usize, outputs: usize) -> Self {
        Self {
            inputs,
            outputs,
            weight: vec![0.0; inputs * outputs],
            bias: vec![0.0; outputs],
        }
    }
}

/// A tanh MLP: every layer but the last followed by tanh.
#[derive(Debug, Clone, PartialEq)]
pub struct Net {
    pub layers: Vec<Layer>,
}

/// Gradients of a [`Net`]'s parameters, one [`Layer`] of them per layer.
pub type Grads = Net;

impl Net {
    /// A net of these widths (inputs first), all parameters zero.
    pub fn zeros(widths: &[usize]) -> Self {
        Self {
            layers: widths
                .windows(2)
                .map(|w| Layer::zeros(w[0], w[1]))
                .collect(),
        }
    }

    pub fn inputs(&self) -> usize {
        self.layers.first().map_or(0, |l| l.inputs)
    }

    pub fn outputs(&self) -> usize {
        self.layers.last().map_or(0, |l| l.outputs)
    }

    /// Every parameter, layer by layer (bias then weight, as the checkpoint's names sort).
    pub fn params(&self) -> impl Iterator<Item = &f32> {
        self.layers
            .iter()
            .flat_map(|l| l.bias.iter().chain(&l.weight))
    }

    /// Every layer's bias and weight as slices, in [`Net::params`]' order (for a gradient
    /// clip over all of them).
    pub fn slices_mut(&mut self) -> Vec<&mut [f32]> {
        self.layers
            .iter_mut()
            .flat_map(|l| [l.bias.as_mut_slice(), l.weight.as_mut_slice()])
            .collect()
    }

    pub fn params_mut(&mut self) -> impl Iterator<Item = &mut f32> {
        self.layers
            .iter_mut()
            .flat_map(|l| l.bias.iter_mut().chain(l.weight.iter_mut()))
    }

    /// The forward pass over `batch` rows of `x` (row-major `[batch][inputs]`); every layer's
    /// output stays in `work` for [`Net::backward`]. Returns the output rows.
    pub fn forward<'w>(&self, x: &[f32], batch: usize, work: &'w mut Work) -> &'w [f32] {
        assert_eq!(x.len(), batch * self.inputs(), "input size");
        work.size(self, batch);
        let last = self.layers.len() - 1;
        for (k, layer) in self.layers.iter().enumerate() {
            let (before, after) = work.acts.split_at_mut(k);
            let input: &[f32] = if k == 0 { x } else { &before[k - 1] };
            let out = &mut after[0][..batch * layer.outputs];
            for row in out.chunks_exact_mut(layer.outputs) {
                row.copy_from_slice(&layer.bias);
            }
            // out [batch × outputs] += input [batch × inputs] · weightᵀ [inputs × outputs]
            gemm(
                (batch, layer.inputs, layer.outputs),
                (input, layer.inputs as isize, 1),
                (&layer.weight, 1, layer.inputs as isize),
                1.0,
                (out, layer.outputs as isize),
            );
            if k < last {
                tanh_in_place(out);
            }
        }
        &work.acts[last][..batch * self.outputs()]
    }

    /// The backward pass of the last [`Net::forward`] over `x`: `d_out` is the loss's
    /// gradient with respect to the outputs (`[batch][outputs]`); the parameters' gradients
    /// are written into `grads` (overwritten, not added).
    pub fn backward(
        &self,
        x: &[f32],
        batch: usize,
        d_out: &[f32],
        work: &mut Work,
        grads: &mut Grads,
    ) {
        assert_eq!(d_out.len(), batch * self.outputs(), "output gradient size");
        work.delta[..d_out.len()].copy_from_slice(d_out);
        for k in (0..self.layers.len()).rev() {
            let layer = &self.layers[k];
            let input: &[f32] = if k == 0 { x } else { &work.acts[k - 1] };
            let input = &input[..batch * layer.inputs];
            let delta = &work.delta[..batch * layer.outputs];
            let g = &mut grads.layers[k];
            // dW [outputs × inputs] = deltaᵀ [outputs × batch] · input [batch × inputs]
            gemm(
                (layer.outputs, batch, layer.inputs),
                (delta, 1, layer.outputs as isize),
                (input, layer.inputs as isize, 1),
                0.0,
                (&mut g.weight, layer.inputs as isize),
            );
            wide(|| sum_rows(delta, &mut g.bias));
            if k == 0 {
                break;
            }
            // d input [batch × inputs] = delta [batch × outputs] · W [outputs × inputs],
            // then through the tanh: × (1 − h²).
            let d_in = &mut work.delta_in[..batch * layer.inputs];
            gemm(
                (batch, layer.outputs, layer.inputs),
                (delta, layer.outputs as isize, 1),
                (&layer.weight, layer.inputs as isize, 1),
                0.0,
                (d_in, layer.inputs as isize),
            );
            wide(|| through_tanh(d_in, input));
            std::mem::swap(&mut work.delta, &mut work.delta_in);
        }
    }
}

/// A forward pass's activations and a backward pass's deltas, reused across calls.
#[derive(Debug, Default)]
pub struct Work {
    acts: Vec<Vec<f32>>,
    delta: Vec<f32>,
    delta_in: Vec<f32>,
}

impl Work {
    /// Grows the buffers for `batch` rows of `net` (never shrinks them).
    fn size(&mut self, net: &Net, batch: usize) {
        self.acts.resize_with(net.layers.len(), Vec::new);
        let mut widest = net.inputs();
        for (a, l) in self.acts.iter_mut().zip(&net.layers) {
            if a.len() < batch * l.outputs {
                a.resize(batch * l.outputs, 0.0);
            }
            widest = widest.max(l.outputs);
        }
        for d in [&mut self.delta, &mut self.delta_in] {
            if d.len() < batch * widest {
                d.resize(batch * widest, 0.0);
            }
        }
    }
}

/// `c [m × n] = alpha_c · c + a [m × k] · b [k × n]` with the given (row, column) strides of
/// `a` and `b` and `c`'s row stride (its columns contiguous). The slices' lengths are checked
/// against the shapes, so the kernel never reads or writes outside them.
fn gemm(
    (m, k, n): (usize, usize, usize),
    (a, rsa, csa): (&[f32], isize, isize),
    (b, rsb, csb): (&[f32], isize, isize),
    beta: f32,
    (c, rsc): (&mut [f32], isize),
) {
    let reach = |rows: usize, cols: usize, rs: isize, cs: isize| {
        if rows == 0 || cols == 0 {
            0
        } else {
            (rows as isize - 1) * rs + (cols as isize - 1) * cs + 1
        }
    };
    assert!(
        reach(m, k, rsa, csa) as usize <= a.len(),
        "gemm: a too short"
    );
    assert!(
        reach(k, n, rsb, csb) as usize <= b.len(),
        "gemm: b too short"
    );
    assert!(reach(m, n, rsc, 1) as usize <= c.len(), "gemm: c too short");
    // SAFETY: the strides are positive and the asserts above keep every element the kernel
    // touches inside its slice; `c` is borrowed mutably, so it aliases neither `a` nor `b`.
    // gemm's arguments: dst, then its column and row strides, whether to read it, lhs and rhs
    // likewise (column stride first), then the scales of dst and of the product.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr(),
            1,
            rsc,
            beta != 0.0,
            a.as_ptr(),
            csa,
            rsa,
            b.as_ptr(),
            csb,
            rsb,
            beta,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

/// tanh of every element, [`fast_tanh`]: a loop the compiler vectorises.
pub fn tanh_in_place(xs: &mut [f32]) {
    wide(|| {
        for x in xs.iter_mut() {
            *x = fast_tanh(*x);
        }
    });
}

/// `sums[j] = Σ_rows rows[r][j]`, rows of `sums.len()` (a layer's bias gradient).
#[inline(always)]
fn sum_rows(rows: &[f32], sums: &mut [f32]) {
    sums.fill(0.0);
    for row in rows.chunks_exact(sums.len()) {
        for (s, d) in sums.iter_mut().zip(row) {
            *s += d;
        }
    }
}

/// `d[i] ×= 1 − h[i]²`: a gradient back through the tanh whose outputs are `h`.
#[inline(always)]
fn through_tanh(d: &mut [f32], h: &[f32]) {
    for (d, h) in d.iter_mut().zip(h) {
        *d *= 1.0 - h * h;
    }
}

/// tanh within ~2e-7 of the exact value (measured in the tests), branch-free:
/// 1 − 2 / (e^{2x} + 1), e^{2x} as 2^n · 2^f with a degree-7 polynomial for 2^f. Beyond
/// |x| = 9 it holds tanh(±9), within an ulp of ±1.
#[inline(always)]
pub fn fast_tanh(x: f32) -> f32 {
    const ROUND: f32 = 12_582_912.0; // 1.5 · 2^23: adding and subtracting it rounds to an integer.
    let x = x.clamp(-9.0, 9.0);
    let t = x * (2.0 * std::f32::consts::LOG2_E);
    // t + ROUND holds round(t) in its low mantissa bits: n as a float, and as an integer
    // from the bits (integer lanes, so the loop stays vectorised; `as i32` would not).
    let shifted = t + ROUND;
    let n = shifted - ROUND;
    let u = (t - n) * std::f32::consts::LN_2;
    // e^u for |u| ≤ ln2 / 2, Taylor to u^7 (remainder < 4e-9).
    let p = 1.0
        + u * (1.0
            + u * (0.5
                + u * (1.0 / 6.0
                    + u * (1.0 / 24.0
                        + u * (1.0 / 120.0 + u * (1.0 / 720.0 + u * (1.0 / 5040.0)))))));
    let k = shifted.to_bits().wrapping_sub(ROUND.to_bits());
    let scale = f32::from_bits(k.wrapping_add(127) << 23);
    1.0 - 2.0 / (p * scale + 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_tanh_is_within_a_few_ulp_of_tanh() {
        let mut worst = 0.0f64;
        let mut x = -12.0f64;
        while x <= 12.0 {
            let got = fast_tanh(x as f32) as f64;
            worst = worst.max((got - x.tanh()).abs());
            x += 1e-4;
        }
        assert!(worst < 3e-7, "max abs error {worst}");
        assert_eq!(fast_tanh(0.0), 0.0);
        for (x, y) in [(100.0f32, 1.0f32), (-100.0, -1.0), (f32::MAX, 1.0)] {
            assert!((fast_tanh(x) - y).abs() <= f32::EPSILON, "tanh({x})");
        }
    }

    /// The wide (AVX2) loops give the bits of the scalar function, element by element.
    #[test]
    fn the_wide_tanh_is_the_scalar_one_bit_for_bit() {
        let xs: Vec<f32> = (0..100_003)
            .map(|i| (i as f32 - 50_000.0) * 2.3e-4)
            .collect();
        let mut tanhs = xs.clone();
        tanh_in_place(&mut tanhs);
        for (x, y) in xs.iter().zip(&tanhs) {
            assert_eq!(fast_tanh(*x).to_bits(), y.to_bits(), "tanh({x})");
        }
        let h: Vec<f32> = xs.iter().map(|x| fast_tanh(*x)).collect();
        let mut d = xs.clone();
        wide(|| through_tanh(&mut d, &h));
        let mut sums = vec![0.0; 7];
        wide(|| sum_rows(&xs[..7 * 1000], &mut sums));
        for (i, (d, (x, h))) in d.iter().zip(xs.iter().zip(&h)).enumerate() {
            assert_eq!(d.to_bits(), (x * (1.0 - h * h)).to_bits(), "element {i}");
        }
        for (j, s) in sums.iter().enumerate() {
            let mut plain = 0.0f32;
            for r in 0..1000 {
                plain += xs[r * 7 + j];
            }
            assert_eq!(s.to_bits(), plain.to_bits(), "column {j}");
        }
    }

    /// A small net's backward pass against central differences of a scalar loss.
    #[test]
    fn backward_matches_finite_differences() {
        let mut net = Net::zeros(&[3, 4, 2]);
        let mut seed = 1u32;
        let mut next = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
        };
        for p in net.params_mut() {
            *p = next();
        }
        let batch = 5;
        let x: Vec<f32> = (0..batch * 3).map(|_| next() * 2.0).collect();
        let target: Vec<f32> = (0..batch * 2).map(|_| next()).collect();
        let loss = |net: &Net| -> f64 {
            let mut work = Work::default();
            let y = net.forward(&x, batch, &mut work);
            y.iter()
                .zip(&target)
                .map(|(y, t)| 0.5 * ((y - t) as f64).powi(2))
                .sum()
        };
        let mut work = Work::default();
        let y = net.forward(&x, batch, &mut work).to_vec();
        let d_out: Vec<f32> = y.iter().zip(&target).map(|(y, t)| y - t).collect();
        let mut grads = Net::zeros(&[3, 4, 2]);
        net.backward(&x, batch, &d_out, &mut work, &mut grads);
        let analytic: Vec<f32> = grads.params().copied().collect();
        for (i, a) in analytic.iter().enumerate() {
            let h = 1e-2f32;
            let mut plus = net.clone();
            *plus.params_mut().nth(i).unwrap() += h;
            let mut minus = net.clone();
            *minus.params_mut().nth(i).unwrap() -= h;
            let numeric = (loss(&plus) - loss(&minus)) / (2.0 * h as f64);
            assert!(
                (numeric - *a as f64).abs() < 2e-3,
                "parameter {i}: analytic {a}, numeric {numeric}"
            );
        }
    }
}
