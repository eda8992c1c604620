//! Loading policies from ONNX files.
//!
//! Plain MLP graphs — optional observation normalisation (Sub, Div, Clip), then Gemm (or MatMul
//! and Add) layers with Tanh / Elu / Relu between — become an allocation-free [`Mlp`]: the
//! real-time path. Any other graph runs through tract-onnx, with a warning, because tract
//! allocates on every run (docs/sources.md §7). Shapes are checked at load: [1, 58], [1, 68]
//! (the observation with the plan block) or [1, 44] (a commanded walk) → [1, 10].
//! ML-Agents exports are accepted too: input `obs_0`, output `deterministic_continuous_actions`
//! (preferred) or `continuous_actions`, actions clamp(x, −3, 3)/3.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use prost::Message;
use tract_onnx::pb;
use tract_onnx::prelude::*;

use crate::mlp::{Activation, Dense, Mlp, MlpError, MlpPolicy};
use crate::observation::{BASE_OBS_DIM, COMMANDED_DIM, OBS_DIM, ObservationLayout};
use crate::policy::Policy;
use tinker_shared::NUM_JOINTS;

/// Why a policy file was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyError {
    #[error("cannot read policy {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("policy {path} is not a valid ONNX model: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("policy {path}: {source}")]
    Network {
        path: PathBuf,
        #[source]
        source: MlpError,
    },
    #[error(
        "policy {path} maps {found} but a policy must map [1, {BASE_OBS_DIM}], [1, {OBS_DIM}] or [1, {COMMANDED_DIM}] to [1, {NUM_JOINTS}]"
    )]
    Shape { path: PathBuf, found: String },
    #[error("policy {path}: tract cannot run it: {message}")]
    Tract { path: PathBuf, message: String },
}

/// How a loaded policy runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Runtime {
    /// The allocation-free MLP.
    FastMlp,
    /// tract-onnx (allocates per run).
    Tract,
}

const ML_AGENTS_CLAMP: f32 = 3.0;

fn floats(t: &pb::TensorProto) -> Option<Vec<f32>> {
    if t.data_type != pb::tensor_proto::DataType::Float as i32 {
        return None;
    }
    if !t.raw_data.is_empty() {
        return Some(
            t.raw_data
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
        );
    }
    Some(t.float_data.clone())
}

fn attr<'a>(n: &'a pb::NodeProto, name: &str) -> Option<&'a pb::AttributeProto> {
    n.attribute.iter().find(|a| a.name == name)
}

fn attr_i(n: &pb::NodeProto, name: &str, default: i64) -> i64 {
    attr(n, name).map_or(default, |a| a.i)
}

fn attr_f(n: &pb::NodeProto, name: &str, default: f32) -> f32 {
    attr(n, name).map_or(default, |a| a.f)
}

/// Which graph output is the action.
fn action_output(g: &pb::GraphProto) -> Option<(String, bool)> {
    for preferred in ["deterministic_continuous_actions", "continuous_actions"] {
        if g.output.iter().any(|o| o.name == preferred) {
            return Some((preferred.to_string(), true));
        }
    }
    g.output.first().map(|o| (o.name.clone(), false))
}

/// Tries to read the graph as a plain MLP; `None` if it is anything else.
fn mlp_from_graph(g: &pb::GraphProto) -> Option<Mlp> {
    let init: HashMap<&str, &pb::TensorProto> =
        g.initializer.iter().map(|t| (t.name.as_str(), t)).collect();
    let (output, ml_agents) = action_output(g)?;
    let input = g
        .input
        .iter()
        .find(|i| !init.contains_key(i.name.as_str()))?
        .name
        .clone();
    let mut mean = Vec::new();
    let mut std = Vec::new();
    let mut clip = f32::INFINITY;
    let mut layers: Vec<Dense> = Vec::new();
    let mut activation: Option<Activation> = None;
    let mut current = input;
    let mut pending_matmul: Option<(Vec<f32>, usize, usize)> = None;
    // Follow the chain of nodes from the input to the action output.
    loop {
        if current == output && pending_matmul.is_none() {
            break;
        }
        let node = g.node.iter().find(|n| n.input.first() == Some(&current))?;
        let other = node.input.get(1).and_then(|name| init.get(name.as_str()));
        match node.op_type.as_str() {
            "Sub" if layers.is_empty() => mean = floats(other?)?,
            "Div" if layers.is_empty() => std = floats(other?)?,
            "Clip" if layers.is_empty() => {
                let max = node
                    .input
                    .get(2)
                    .and_then(|n| init.get(n.as_str()))
                    .and_then(|t| floats(t))
                    .and_then(|v| v.first().copied());
                clip = max.unwrap_or_else(|| attr_f(node, "max", f32::INFINITY));
            }
            "Gemm" => {
                let w = init.get(node.input.get(1)?.as_str())?;
                let b = init.get(node.input.get(2)?.as_str())?;
                if attr_i(node, "transA", 0) != 0
                    || attr_f(node, "alpha", 1.0) != 1.0
                    || attr_f(node, "beta", 1.0) != 1.0
                {
                    return None;
                }
                let (d0, d1) = (*w.dims.first()? as usize, *w.dims.get(1)? as usize);
                let wv = floats(w)?;
                let (outputs, inputs, weight) = if attr_i(node, "transB", 0) != 0 {
                    (d0, d1, wv)
                } else {
                    (d1, d0, transpose(&wv, d0, d1))
                };
                layers.push(Dense {
                    inputs,
                    outputs,
                    weight,
                    bias: floats(b)?,
                });
            }
            "MatMul" => {
                let w = init.get(node.input.get(1)?.as_str())?;
                let (d0, d1) = (*w.dims.first()? as usize, *w.dims.get(1)? as usize);
                pending_matmul = Some((transpose(&floats(w)?, d0, d1), d1, d0));
            }
            "Add" if pending_matmul.is_some() => {
                let (weight, outputs, inputs) = pending_matmul.take()?;
                layers.push(Dense {
                    inputs,
                    outputs,
                    weight,
                    bias: floats(other?)?,
                });
            }
            op @ ("Tanh" | "Elu" | "Relu") => {
                let a = match op {
                    "Tanh" => Activation::Tanh,
                    "Elu" if attr_f(node, "alpha", 1.0) == 1.0 => Activation::Elu,
                    "Relu" => Activation::Relu,
                    _ => return None,
                };
                if activation.is_some_and(|x| x != a) {
                    return None;
                }
                activation = Some(a);
            }
            _ => return None,
        }
        current = node.output.first()?.clone();
        if current == output && pending_matmul.is_none() {
            break;
        }
    }
    if clip.is_infinite() {
        clip = f32::MAX;
    }
    // No normalisation nodes: the identity, as wide as the first layer.
    let inputs = layers.first()?.inputs;
    if mean.is_empty() {
        mean = vec![0.0; inputs];
    }
    if std.is_empty() {
        std = vec![1.0; inputs];
    }
    Mlp::new(
        layers,
        activation.unwrap_or(Activation::Tanh),
        mean,
        std,
        clip,
        ml_agents.then_some(ML_AGENTS_CLAMP),
    )
    .ok()
}

fn transpose(v: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut out = vec![0.0; v.len()];
    for r in 0..rows {
        for c in 0..cols {
            out[c * rows + r] = v[r * cols + c];
        }
    }
    out
}

/// A policy run by tract (any graph; allocates per run).
pub struct TractPolicy {
    name: String,
    plan: std::sync::Arc<TypedSimplePlan>,
    output: usize,
    ml_agents: bool,
    layout: ObservationLayout,
}

impl Policy for TractPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn act(&mut self, observation: &[f32; OBS_DIM], action: &mut [f32; NUM_JOINTS]) {
        action.fill(0.0);
        let n = self.layout.dim();
        let Ok(input) = tract_ndarray::Array2::from_shape_vec((1, n), observation[..n].to_vec())
        else {
            return;
        };
        let Ok(out) = self.plan.run(tvec!(Tensor::from(input).into())) else {
            return;
        };
        if let Some(t) = out.get(self.output)
            && let Ok(view) = t.to_plain_array_view::<f32>()
        {
            for (a, v) in action.iter_mut().zip(view.iter()) {
                *a = if self.ml_agents {
                    v.clamp(-ML_AGENTS_CLAMP, ML_AGENTS_CLAMP) / ML_AGENTS_CLAMP
                } else {
                    *v
                };
            }
        }
    }

    fn layout(&self) -> ObservationLayout {
        self.layout
    }
}

/// The observation a graph declares as its input's second dimension; the base one when it
/// declares none (or one no network here reads: the shape check then names it).
fn declared_layout(g: &pb::GraphProto) -> ObservationLayout {
    let dim = g
        .input
        .iter()
        .find(|i| !g.initializer.iter().any(|t| t.name == i.name))
        .and_then(|i| i.r#type.as_ref())
        .and_then(|t| match &t.value {
            Some(pb::type_proto::Value::TensorType(tt)) => tt.shape.as_ref(),
            _ => None,
        })
        .and_then(|s| s.dim.get(1))
        .and_then(|d| match d.value {
            Some(pb::tensor_shape_proto::dimension::Value::DimValue(v)) => usize::try_from(v).ok(),
            _ => None,
        });
    dim.and_then(ObservationLayout::of_inputs)
        .unwrap_or(ObservationLayout::Base)
}

/// Reads and decodes an ONNX file.
/// The file's bytes (a recording embeds them, so a replay loads the very network that ran).
pub fn read_policy_file(path: &Path) -> Result<Vec<u8>, PolicyError> {
    std::fs::read(path).map_err(|source| PolicyError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// Decodes an ONNX model; `path` names it in errors.
fn decode_model(path: &Path, bytes: &[u8]) -> Result<pb::ModelProto, PolicyError> {
    pb::ModelProto::decode(bytes).map_err(|e| PolicyError::Parse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Loads the file through tract, checking the [1, 58] → [1, 10] shape.
pub fn load_tract(path: &Path) -> Result<TractPolicy, PolicyError> {
    load_tract_bytes(path, &read_policy_file(path)?)
}

/// [`load_tract`] on a model already in memory; `path` names it. A panic inside tract on a
/// malformed graph is caught and becomes [`PolicyError::Tract`].
pub fn load_tract_bytes(path: &Path, bytes: &[u8]) -> Result<TractPolicy, PolicyError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        load_tract_unguarded(path, bytes)
    }))
    .unwrap_or_else(|panic| {
        let message = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into());
        Err(PolicyError::Tract {
            path: path.to_path_buf(),
            message: format!("tract panicked loading it: {message}"),
        })
    })
}

fn load_tract_unguarded(path: &Path, bytes: &[u8]) -> Result<TractPolicy, PolicyError> {
    let proto = decode_model(path, bytes)?;
    let graph = proto.graph.as_ref().ok_or_else(|| PolicyError::Parse {
        path: path.to_path_buf(),
        message: "no graph".into(),
    })?;
    let (output_name, ml_agents) = action_output(graph).ok_or_else(|| PolicyError::Parse {
        path: path.to_path_buf(),
        message: "no outputs".into(),
    })?;
    let layout = declared_layout(graph);
    let inputs = layout.dim();
    let terr = |e: TractError| PolicyError::Tract {
        path: path.to_path_buf(),
        message: format!("{e:#}"),
    };
    let model = tract_onnx::onnx()
        .model_for_read(&mut &bytes[..])
        .map_err(terr)?
        .with_input_fact(0, f32::fact([1, inputs]).into())
        .map_err(terr)?;
    let output = model
        .output_outlets()
        .map_err(terr)?
        .iter()
        .position(|o| {
            model.outlet_label(*o) == Some(output_name.as_str())
                || model.node(o.node).name == output_name
        })
        .unwrap_or(0);
    let typed = model.into_optimized().map_err(terr)?;
    let fact = typed.output_fact(output).map_err(terr)?;
    let shape: Vec<String> = fact.shape.iter().map(|d| d.to_string()).collect();
    if shape != ["1".to_string(), NUM_JOINTS.to_string()] {
        return Err(PolicyError::Shape {
            path: path.to_path_buf(),
            found: format!("[1, {inputs}] to [{}]", shape.join(", ")),
        });
    }
    let plan = typed.into_runnable().map_err(terr)?;
    Ok(TractPolicy {
        name: path.display().to_string(),
        plan,
        output,
        ml_agents,
        layout,
    })
}

/// The model's doc string (this project's exports say what trained them and for how long).
pub fn model_doc(path: &Path) -> Result<String, PolicyError> {
    Ok(decode_model(path, &read_policy_file(path)?)?.doc_string)
}

/// The graph as an allocation-free MLP, if it is a plain one (None: it needs tract).
pub fn load_mlp(path: &Path) -> Result<Option<Mlp>, PolicyError> {
    load_mlp_bytes(path, &read_policy_file(path)?)
}

/// [`load_mlp`] on a model already in memory; `path` names it.
pub fn load_mlp_bytes(path: &Path, bytes: &[u8]) -> Result<Option<Mlp>, PolicyError> {
    let proto = decode_model(path, bytes)?;
    let graph = proto.graph.as_ref().ok_or_else(|| PolicyError::Parse {
        path: path.to_path_buf(),
        message: "no graph".into(),
    })?;
    Ok(mlp_from_graph(graph))
}

/// Loads a policy: the allocation-free MLP when the graph is one, tract otherwise (warned).
pub fn load_policy(path: &Path) -> Result<(Box<dyn Policy>, Runtime), PolicyError> {
    load_policy_bytes(path, &read_policy_file(path)?)
}

/// [`load_policy`] on a model already in memory; `path` names it.
pub fn load_policy_bytes(
    path: &Path,
    bytes: &[u8],
) -> Result<(Box<dyn Policy>, Runtime), PolicyError> {
    if let Some(mlp) = load_mlp_bytes(path, bytes)? {
        return Ok((
            Box::new(MlpPolicy::new(path.display().to_string(), mlp)),
            Runtime::FastMlp,
        ));
    }
    let tract = load_tract_bytes(path, bytes)?;
    eprintln!(
        "warning: policy {} is not a plain MLP; it runs through tract-onnx, which allocates on every tick",
        path.display()
    );
    Ok((Box::new(tract), Runtime::Tract))
}
