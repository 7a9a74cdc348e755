//! Moving rows between `Vec<f32>` and burn tensors, with tensor errors as [`RlError`].

use burn::tensor::{Device, Tensor, TensorData};

use crate::error::{Result, RlError};

/// A 1-D tensor `[v.len()]` of `v`.
pub(crate) fn tensor1(v: Vec<f32>, device: &Device) -> Tensor<1> {
    let n = v.len();
    Tensor::from_data(TensorData::new(v, [n]), device)
}

/// A row-major `[rows, cols]` tensor of `v`.
pub(crate) fn tensor2(v: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v, [rows, cols]), device)
}

/// The tensor's values, row-major.
pub(crate) fn to_vec<const D: usize>(t: Tensor<D>) -> Result<Vec<f32>> {
    t.try_into_data()
        .map_err(|e| RlError::Tensor(format!("{e:?}")))?
        .try_to_vec::<f32>()
        .map_err(|e| RlError::Tensor(format!("{e:?}")))
}

/// The value of a one-element tensor.
pub(crate) fn scalar(t: Tensor<1>) -> Result<f32> {
    t.try_into_scalar::<f32>()
        .map_err(|e| RlError::Tensor(format!("{e:?}")))
}
