//! The policy as one ONNX graph: crop -> SWAE encoder -> standardised latent, joined with
//! the heading error and speed (and roll, pitch for a `tilt_input` policy) -> observation
//! normaliser -> actor MLP -> clip to `[-1, 1]` -> action scale.

use tract_onnx::pb::ModelProto;

use crate::onnx::{Attr, GraphBuilder};
use crate::weights::{DenseWeights, EncoderWeights, NormWeights};

/// Name of the crop input `[N, S, S]` (metres, relative to the ground under the vehicle).
pub const CROP: &str = "crop";
/// Name of the heading error input `[N, 1]` (rad).
pub const HEADING_ERROR: &str = "heading_error";
/// Name of the speed input `[N, 1]` (m/s).
pub const SPEED: &str = "speed";
/// Name of the roll input `[N, 1]` (rad; `tilt_input` policies only).
pub const ROLL: &str = "roll";
/// Name of the pitch input `[N, 1]` (rad; `tilt_input` policies only).
pub const PITCH: &str = "pitch";
/// Name of the output `[N, 2]`: the environment's normalised `[speed, steering]`.
pub const ACTION: &str = "action";

/// Everything the graph is made of.
#[derive(Debug, Clone)]
pub struct PolicyGraph {
    /// The frozen encoder.
    pub encoder: EncoderWeights,
    /// The observation normaliser (`None`: the run did not normalise).
    pub norm: Option<NormWeights>,
    /// The actor's layers, input first.
    pub actor: Vec<DenseWeights>,
    /// From the clipped actor output to the environment's action (`gain * a + offset`).
    pub action_map: vw_policy::ActionMap,
    /// Whether roll and pitch follow the speed in the feature row.
    pub tilt_input: bool,
}

impl PolicyGraph {
    /// Feature rows the actor reads: latent + heading error + speed (+ roll, pitch).
    pub fn feature_dim(&self) -> usize {
        self.encoder.latent() + 2 + if self.tilt_input { 2 } else { 0 }
    }

    /// Names of the graph's inputs, in order.
    pub fn input_names(&self) -> Vec<&'static str> {
        let mut names = vec![CROP, HEADING_ERROR, SPEED];
        if self.tilt_input {
            names.extend([ROLL, PITCH]);
        }
        names
    }

    /// The ONNX model, with `metadata` as its properties.
    pub fn to_onnx(&self, metadata: &[(&str, String)]) -> ModelProto {
        let mut g = GraphBuilder::new("vertiwheel_policy");
        let s = self.encoder.crop_size as i64;
        let crop = g.input(
            CROP,
            &[None, Some(s), Some(s)],
            "elevation crop, metres relative to the ground under the vehicle; row 0 ahead, column 0 left",
        );
        let mut scalars = vec![
            g.input(HEADING_ERROR, &[None, Some(1)], "rad, goal to the left > 0"),
            g.input(SPEED, &[None, Some(1)], "m/s along the heading"),
        ];
        if self.tilt_input {
            scalars.push(g.input(ROLL, &[None, Some(1)], "chassis roll, rad"));
            scalars.push(g.input(PITCH, &[None, Some(1)], "chassis pitch, rad"));
        }
        let latent = self.encoder_nodes(&mut g, &crop);
        let mut parts: Vec<&str> = vec![&latent];
        parts.extend(scalars.iter().map(String::as_str));
        let mut x = g.node("Concat", &parts, vec![("axis", Attr::Int(1))], None);
        if let Some(n) = &self.norm {
            x = norm_nodes(&mut g, &x, n);
        }
        let mean = self.actor_nodes(&mut g, &x);
        let lo = g.weight("action_low", &[], vec![-1.0]);
        let hi = g.weight("action_high", &[], vec![1.0]);
        let clipped = g.node("Clip", &[&mean, &lo, &hi], vec![], None);
        let map = &self.action_map;
        let scale = g.weight("action_scale", &[2], map.gain.to_vec());
        let action = if map.offset == [0.0; 2] {
            g.node("Mul", &[&clipped, &scale], vec![], Some(ACTION))
        } else {
            // A forward-only speed: [-1, 1] onto [0, scale].
            let scaled = g.node("Mul", &[&clipped, &scale], vec![], None);
            let offset = g.weight("action_offset", &[2], map.offset.to_vec());
            g.node("Add", &[&scaled, &offset], vec![], Some(ACTION))
        };
        g.output(
            &action,
            &[None, Some(2)],
            "normalised [speed, steering]: the clipped output times action_scale, plus action_offset",
        );
        g.finish(
            "Vertiwheel driving policy: SWAE encoder, observation normaliser, actor mean",
            metadata,
        )
    }

    /// Crop -> standardised latent `[N, latent]`.
    fn encoder_nodes(&self, g: &mut GraphBuilder, crop: &str) -> String {
        let e = &self.encoder;
        let inv = g.weight("height_inv_scale", &[], vec![1.0 / e.height_scale]);
        let scaled = g.node("Mul", &[crop, &inv], vec![], None);
        let axes = g.ints("channel_axis", vec![1]);
        let mut h = g.node("Unsqueeze", &[&scaled, &axes], vec![], None);
        for (i, c) in e.convs.iter().enumerate() {
            let w = g.weight(
                &format!("enc_conv{i}_w"),
                &c.weight.dims,
                c.weight.data.clone(),
            );
            let b = g.weight(&format!("enc_conv{i}_b"), &c.bias.dims, c.bias.data.clone());
            let k = c.weight.dims[2..].iter().map(|&d| d as i64).collect();
            let y = g.node(
                "Conv",
                &[&h, &w, &b],
                vec![
                    ("kernel_shape", Attr::Ints(k)),
                    (
                        "strides",
                        Attr::Ints(c.stride.iter().map(|&v| v as i64).collect()),
                    ),
                    (
                        "pads",
                        Attr::Ints(c.pads.iter().map(|&v| v as i64).collect()),
                    ),
                    ("dilations", Attr::Ints(vec![1, 1])),
                    ("group", Attr::Int(1)),
                ],
                None,
            );
            h = g.node(
                "LeakyRelu",
                &[&y],
                vec![("alpha", Attr::Float(e.slope))],
                None,
            );
        }
        let flat = g.node("Flatten", &[&h], vec![("axis", Attr::Int(1))], None);
        let z = dense_nodes(g, "enc_head", &flat, &e.head);
        let mean = g.weight("latent_mean", &[e.latent()], e.mean.clone());
        let inv_std = g.weight("latent_inv_std", &[e.latent()], e.inv_std.clone());
        let centred = g.node("Sub", &[&z, &mean], vec![], None);
        g.node("Mul", &[&centred, &inv_std], vec![], Some("latent"))
    }

    /// Normalised features -> the actor's mean `[N, 2]` (tanh between layers).
    fn actor_nodes(&self, g: &mut GraphBuilder, x: &str) -> String {
        let last = self.actor.len().saturating_sub(1);
        let mut h = x.to_string();
        for (i, l) in self.actor.iter().enumerate() {
            h = dense_nodes(g, &format!("actor{i}"), &h, l);
            if i < last {
                h = g.node("Tanh", &[&h], vec![], None);
            }
        }
        h
    }
}

/// `x W + b` as MatMul and Add.
fn dense_nodes(g: &mut GraphBuilder, name: &str, x: &str, l: &DenseWeights) -> String {
    let w = g.weight(&format!("{name}_w"), &l.weight.dims, l.weight.data.clone());
    let b = g.weight(&format!("{name}_b"), &l.bias.dims, l.bias.data.clone());
    let y = g.node("MatMul", &[x, &w], vec![], None);
    g.node("Add", &[&y, &b], vec![], None)
}

/// `clip((x - mean) * inv_std, -clip, clip)`.
fn norm_nodes(g: &mut GraphBuilder, x: &str, n: &NormWeights) -> String {
    let d = n.mean.len();
    let mean = g.weight("obs_mean", &[d], n.mean.clone());
    let inv = g.weight("obs_inv_std", &[d], n.inv_std.clone());
    let lo = g.weight("obs_clip_low", &[], vec![-n.clip]);
    let hi = g.weight("obs_clip_high", &[], vec![n.clip]);
    let centred = g.node("Sub", &[x, &mean], vec![], None);
    let z = g.node("Mul", &[&centred, &inv], vec![], None);
    g.node("Clip", &[&z, &lo, &hi], vec![], Some("features"))
}
