//! ONNX export of a policy: input `obs` [1, 58] → Sub(mean) → Div(std) → Clip(±5) → Gemm → Tanh
//! → Gemm → Tanh → Gemm → output `actions` [1, 10]. Built from the prost types tract-onnx
//! re-exports (opset 13, IR 8), weights as little-endian raw data; the runtime's fast path reads
//! exactly this pattern, and tract loads it too (docs/sources.md §8).

use prost::Message;
use tinker_controller::mlp::Dense;
use tract_onnx::pb;

use crate::net::OBS_CLIP;

fn tensor(name: &str, dims: &[i64], values: &[f32]) -> pb::TensorProto {
    pb::TensorProto {
        name: name.to_string(),
        dims: dims.to_vec(),
        data_type: pb::tensor_proto::DataType::Float as i32,
        raw_data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        ..Default::default()
    }
}

fn value_info(name: &str, dims: &[i64]) -> pb::ValueInfoProto {
    pb::ValueInfoProto {
        name: name.to_string(),
        r#type: Some(pb::TypeProto {
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: pb::tensor_proto::DataType::Float as i32,
                shape: Some(pb::TensorShapeProto {
                    dim: dims
                        .iter()
                        .map(|d| pb::tensor_shape_proto::Dimension {
                            value: Some(pb::tensor_shape_proto::dimension::Value::DimValue(*d)),
                            ..Default::default()
                        })
                        .collect(),
                }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

fn node(op: &str, inputs: &[&str], output: &str, attrs: Vec<pb::AttributeProto>) -> pb::NodeProto {
    pb::NodeProto {
        op_type: op.to_string(),
        name: output.to_string(),
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.to_string()],
        attribute: attrs,
        ..Default::default()
    }
}

fn int_attr(name: &str, v: i64) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.to_string(),
        i: v,
        r#type: pb::attribute_proto::AttributeType::Int as i32,
        ..Default::default()
    }
}

/// Serialises the MLP (`layers` row-major `[out][in]`, tanh hidden) with its normalisation.
pub fn mlp_to_onnx(layers: &[Dense], mean: &[f32], std: &[f32], doc: &str) -> Vec<u8> {
    let inputs = layers[0].inputs as i64;
    let outputs = layers.last().map(|l| l.outputs).unwrap_or(0) as i64;
    let mut init = vec![
        tensor("obs_mean", &[inputs], mean),
        tensor("obs_std", &[inputs], std),
        tensor("clip_min", &[], &[-OBS_CLIP]),
        tensor("clip_max", &[], &[OBS_CLIP]),
    ];
    let mut nodes = vec![
        node("Sub", &["obs", "obs_mean"], "centred", vec![]),
        node("Div", &["centred", "obs_std"], "scaled", vec![]),
        node("Clip", &["scaled", "clip_min", "clip_max"], "h0", vec![]),
    ];
    let mut current = "h0".to_string();
    for (i, l) in layers.iter().enumerate() {
        let w = format!("l{i}.weight");
        let b = format!("l{i}.bias");
        init.push(tensor(&w, &[l.outputs as i64, l.inputs as i64], &l.weight));
        init.push(tensor(&b, &[l.outputs as i64], &l.bias));
        let last = i + 1 == layers.len();
        let gemm_out = if last {
            "actions".to_string()
        } else {
            format!("g{i}")
        };
        nodes.push(node(
            "Gemm",
            &[&current, &w, &b],
            &gemm_out,
            vec![int_attr("transB", 1)],
        ));
        if !last {
            let t = format!("h{}", i + 1);
            nodes.push(node("Tanh", &[&gemm_out], &t, vec![]));
            current = t;
        }
    }
    let model = pb::ModelProto {
        ir_version: 8,
        producer_name: "tinker-train".into(),
        doc_string: doc.to_string(),
        opset_import: vec![pb::OperatorSetIdProto {
            domain: String::new(),
            version: 13,
        }],
        graph: Some(pb::GraphProto {
            name: "policy".into(),
            node: nodes,
            initializer: init,
            input: vec![value_info("obs", &[1, inputs])],
            output: vec![value_info("actions", &[1, outputs])],
            ..Default::default()
        }),
        ..Default::default()
    };
    model.encode_to_vec()
}
