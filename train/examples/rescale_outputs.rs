//! Scales a trained policy's output rows by joint kind, so that it asks the same targets of a
//! mode whose residual reaches further: an FRN trained under `--getup-reach paper` starts a
//! fine-tune under `full` as `knee=0.5 pitch=0.8333333` (37.5°/75°, 100°/120°).
//!
//! `cargo run --release -p tinker-train --example rescale_outputs -- IN.onnx OUT.onnx KIND=F …`
//! (KIND: yaw, roll, pitch, knee or ankle; both legs' rows, weights and bias, times F).

use std::path::Path;

use tinker_controller::onnx::load_mlp;
use tinker_shared::{JOINTS, JointKind};
use tinker_train::export::mlp_to_onnx;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, output, scales @ ..] = args.as_slice() else {
        return Err("usage: rescale_outputs IN.onnx OUT.onnx KIND=F …".into());
    };
    let mlp = load_mlp(Path::new(input))
        .map_err(|e| e.to_string())?
        .ok_or_else(|| format!("{input}: not a plain MLP as `tinker train` writes it"))?;
    let mut layers = mlp.layers().to_vec();
    let last = layers
        .last_mut()
        .ok_or_else(|| format!("{input}: no layers"))?;
    for spec in scales {
        let (kind, factor) = spec
            .split_once('=')
            .ok_or_else(|| format!("{spec:?}: expected KIND=F"))?;
        let factor: f32 = factor
            .parse()
            .ok()
            .filter(|f: &f32| f.is_finite())
            .ok_or_else(|| format!("{spec:?}: {factor:?} is not a finite number"))?;
        let kind = JointKind::ALL
            .into_iter()
            .find(|k| k.name() == kind)
            .ok_or_else(|| {
                let names: Vec<_> = JointKind::ALL.map(JointKind::name).into();
                format!("{spec:?}: the kinds are {}", names.join(", "))
            })?;
        for (row, joint) in JOINTS.iter().enumerate() {
            if joint.kind == kind {
                let inputs = last.inputs;
                for w in &mut last.weight[row * inputs..(row + 1) * inputs] {
                    *w *= factor;
                }
                last.bias[row] *= factor;
            }
        }
    }
    let (mean, std) = mlp.normalisation();
    let doc = format!("{input} with its output rows scaled: {}", scales.join(" "));
    std::fs::write(output, mlp_to_onnx(&layers, &mean, &std, &doc))
        .map_err(|e| format!("{output}: {e}"))
}
