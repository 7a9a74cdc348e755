//! Moving rows between `Vec<f32>` and burn tensors, with tensor errors as [`AgentError`].

use burn::tensor::{Device, Tensor, TensorData};

use crate::error::{AgentError, Result};

/// A 1-D tensor `[v.len()]` of `v`.
pub fn tensor1(v: Vec<f32>, device: &Device) -> Tensor<1> {
    let n = v.len();
    Tensor::from_data(TensorData::new(v, [n]), device)
}

/// A row-major `[rows, cols]` tensor of `v`.
pub fn tensor2(v: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v, [rows, cols]), device)
}

/// The tensor's values, row-major.
pub fn to_vec<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>> {
    t.try_into_data()
        .map_err(|e| AgentError::Tensor(format!("{e:?}")))?
        .try_to_vec::<f32>()
        .map_err(|e| AgentError::Tensor(format!("{e:?}")))
}

/// The value of a one-element tensor.
pub fn scalar(t: Tensor<1>) -> Result<f32> {
    t.try_into_scalar::<f32>()
        .map_err(|e| AgentError::Tensor(format!("{e:?}")))
}
