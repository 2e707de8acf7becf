//! Between the trainer's flat `f32` buffers and burn's tensors, and from `f32` to the
//! `f64` the statistics are kept in.

use burn::tensor::{Device, Tensor, TensorData};

/// A `rows × cols` matrix from row-major values.
pub(super) fn tensor2(values: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values, [rows, cols]), device)
}

/// A vector of the values.
pub(super) fn tensor1(values: Vec<f32>, device: &Device) -> Tensor<1> {
    let n = values.len();
    Tensor::from_data(TensorData::new(values, [n]), device)
}

/// A tensor's values, row-major.
pub(super) fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().unwrap_or_default()
}

/// An observation widened to `f64`, as the normaliser's statistics take it.
pub(super) fn widen(o: &[f32]) -> Vec<f64> {
    o.iter().map(|v| f64::from(*v)).collect()
}
