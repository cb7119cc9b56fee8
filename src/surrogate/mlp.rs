//! The multilayer perceptron: dense layers with ReLU and one logit output,
//! the hand-written backward pass of binary cross-entropy, and Adam.
//!
//! Activations are batch-major matrices (`[rows, width]`, one design per
//! row), so every layer is one matrix product that nalgebra hands to its
//! gemm kernel. Weights are stored `[out, in]` as in the model file.
//!
//! Every product is between plain column-major matrices: the transposes it
//! needs are copied into preallocated buffers (cheap next to the product).
//! Strided transposed views would avoid the copy, but nalgebra 0.35's
//! fallback kernel for small dimensions (<= 5) indexes a row-strided left
//! operand out of bounds.

use nalgebra::{DMatrix, DVector};

use super::FEATURE_NAMES;
use super::rng::Rng;

/// Adam's first-moment decay rate.
const ADAM_BETA1: f64 = 0.9;
/// Adam's second-moment decay rate.
const ADAM_BETA2: f64 = 0.999;
/// Adam's denominator offset.
const ADAM_EPSILON: f64 = 1e-8;

/// Layer widths of the network with `hidden` layers: the three features in,
/// one logit out.
pub(super) fn layer_widths(hidden: &[usize]) -> Vec<usize> {
    [FEATURE_NAMES.len()]
        .into_iter()
        .chain(hidden.iter().copied())
        .chain([1])
        .collect()
}

/// Numerically stable logistic function.
pub(super) fn sigmoid(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

/// Binary cross-entropy of the logit `z` against the target `y` in {0, 1},
/// computed without forming the probability:
/// `max(z, 0) - z*y + ln(1 + exp(-|z|))`.
pub(super) fn bce_with_logits(z: f64, y: f64) -> f64 {
    z.max(0.0) - z * y + (-z.abs()).exp().ln_1p()
}

/// ReLU that keeps NaN visible (unlike `f64::max`). Written branch-free
/// over the contiguous storage so it vectorises.
fn relu_in_place(m: &mut DMatrix<f64>) {
    for x in m.as_mut_slice() {
        *x = if *x < 0.0 { 0.0 } else { *x };
    }
}

/// One fully connected layer, `y = x·Wᵀ + b`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    weight: DMatrix<f64>,
    bias: DVector<f64>,
}

impl Dense {
    /// A layer from its weight (`[out, in]`) and bias (`[out]`); the caller
    /// guarantees the shapes agree.
    pub(super) fn from_parts(weight: DMatrix<f64>, bias: DVector<f64>) -> Self {
        debug_assert_eq!(weight.nrows(), bias.len());
        Self { weight, bias }
    }

    fn zeros(inputs: usize, outputs: usize) -> Self {
        Self {
            weight: DMatrix::zeros(outputs, inputs),
            bias: DVector::zeros(outputs),
        }
    }

    /// He (Kaiming) uniform initialisation for ReLU networks:
    /// `W ~ U(-sqrt(6/fan_in), sqrt(6/fan_in))`, zero bias.
    fn he_uniform(inputs: usize, outputs: usize, rng: &mut Rng) -> Self {
        let bound = (6.0 / inputs as f64).sqrt();
        // Filled row by row so the draw order matches the `[out, in]` file layout.
        let weight = DMatrix::from_row_iterator(
            outputs,
            inputs,
            std::iter::repeat_with(|| rng.uniform(-bound, bound)).take(inputs * outputs),
        );
        Self {
            weight,
            bias: DVector::zeros(outputs),
        }
    }

    /// Weight matrix, shape `[out, in]`.
    pub fn weight(&self) -> &DMatrix<f64> {
        &self.weight
    }

    /// Bias vector, length `out`.
    pub fn bias(&self) -> &DVector<f64> {
        &self.bias
    }

    /// Number of inputs (`in`).
    pub fn inputs(&self) -> usize {
        self.weight.ncols()
    }

    /// Number of outputs (`out`).
    pub fn outputs(&self) -> usize {
        self.weight.nrows()
    }

    /// `out = input·Wᵀ + b` for a `[rows, in]` input into a `[rows, out]`
    /// buffer; `weight_t` must hold `Wᵀ` (`[in, out]`).
    fn affine_into(&self, input: &DMatrix<f64>, weight_t: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        let rows = out.nrows();
        if rows == 0 {
            return;
        }
        for (column, &b) in out
            .as_mut_slice()
            .chunks_exact_mut(rows)
            .zip(self.bias.iter())
        {
            column.fill(b);
        }
        out.gemm(1.0, input, weight_t, 1.0);
    }
}

/// The network: ReLU after every layer but the last, whose single output is
/// the logit of the engagement probability.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Mlp {
    pub(super) layers: Vec<Dense>,
}

impl Mlp {
    /// A He-initialised network with layer widths `widths` (input first,
    /// output last).
    pub(super) fn he_init(widths: &[usize], rng: &mut Rng) -> Self {
        let layers = widths
            .windows(2)
            .map(|w| Dense::he_uniform(w[0], w[1], rng))
            .collect();
        Self { layers }
    }

    /// Zero tensors of the same shapes as the layers.
    pub(super) fn zeros_like(&self) -> Vec<Dense> {
        self.layers
            .iter()
            .map(|l| Dense::zeros(l.inputs(), l.outputs()))
            .collect()
    }

    /// Logits (`[rows, 1]`) of a batch of standardised inputs (`[rows, 3]`).
    pub(super) fn logits(&self, input: DMatrix<f64>) -> DMatrix<f64> {
        let last = self.layers.len().saturating_sub(1);
        let mut h = input;
        for (l, layer) in self.layers.iter().enumerate() {
            let mut z = DMatrix::zeros(h.nrows(), layer.outputs());
            layer.affine_into(&h, &layer.weight.transpose(), &mut z);
            if l != last {
                relu_in_place(&mut z);
            }
            h = z;
        }
        h
    }

    /// Forward and backward pass over the batch loaded in `ws`.
    ///
    /// Writes the gradient of the *mean* BCE over the batch into `grads`
    /// (same shapes as the layers) and returns the *sum* of the per-sample
    /// losses.
    pub(super) fn loss_and_gradient(&self, ws: &mut Workspace, grads: &mut [Dense]) -> f64 {
        let last = self.layers.len() - 1;

        for (l, layer) in self.layers.iter().enumerate() {
            let (before, from_l) = ws.activations.split_at_mut(l);
            let input = before.last().unwrap_or(&ws.input);
            layer.weight.transpose_to(&mut ws.weights_t[l]);
            layer.affine_into(input, &ws.weights_t[l], &mut from_l[0]);
            if l != last {
                relu_in_place(&mut from_l[0]);
            }
        }

        // dL/dz of the mean BCE is (sigmoid(z) - y) / rows.
        let scale = 1.0 / ws.targets.len() as f64;
        let mut loss = 0.0;
        let logits = ws.activations[last].as_slice();
        let delta = ws.deltas[last].as_mut_slice();
        for ((&z, &y), d) in logits.iter().zip(&ws.targets).zip(delta) {
            loss += bce_with_logits(z, y);
            *d = (sigmoid(z) - y) * scale;
        }

        for l in (0..=last).rev() {
            let input = if l == 0 {
                &ws.input
            } else {
                &ws.activations[l - 1]
            };
            let (below, from_l) = ws.deltas.split_at_mut(l);
            let delta = &from_l[0];
            let grad = &mut grads[l];
            delta.transpose_to(&mut ws.deltas_t[l]);
            grad.weight.gemm(1.0, &ws.deltas_t[l], input, 0.0);
            for (b, column) in grad.bias.iter_mut().zip(delta.column_iter()) {
                *b = column.sum();
            }
            if let Some(delta_below) = below.last_mut() {
                delta_below.gemm(1.0, delta, &self.layers[l].weight, 0.0);
                // ReLU derivative: 1 where the unit was active, else 0.
                for (d, &a) in delta_below.as_mut_slice().iter_mut().zip(input.as_slice()) {
                    *d = if a > 0.0 { *d } else { 0.0 };
                }
            }
        }
        loss
    }
}

/// One zero matrix per layer, of the shape `shape` gives for that layer.
fn zeros_per_layer(mlp: &Mlp, shape: impl Fn(&Dense) -> (usize, usize)) -> Vec<DMatrix<f64>> {
    mlp.layers
        .iter()
        .map(|l| {
            let (rows, cols) = shape(l);
            DMatrix::zeros(rows, cols)
        })
        .collect()
}

/// Preallocated buffers of one batch size for [`Mlp::loss_and_gradient`].
pub(super) struct Workspace {
    /// Standardised inputs, `[rows, 3]`.
    pub(super) input: DMatrix<f64>,
    /// Targets in {0, 1}, one per row.
    pub(super) targets: Vec<f64>,
    /// Output of every layer after its activation (logits for the last).
    activations: Vec<DMatrix<f64>>,
    /// Loss gradient with respect to every layer's pre-activation.
    deltas: Vec<DMatrix<f64>>,
    /// Transposes of `deltas`.
    deltas_t: Vec<DMatrix<f64>>,
    /// Transposes of the layer weights, `[in, out]`.
    weights_t: Vec<DMatrix<f64>>,
}

impl Workspace {
    pub(super) fn new(mlp: &Mlp, rows: usize) -> Self {
        let inputs = mlp.layers.first().map_or(0, Dense::inputs);
        Self {
            input: DMatrix::zeros(rows, inputs),
            targets: vec![0.0; rows],
            activations: zeros_per_layer(mlp, |l| (rows, l.outputs())),
            deltas: zeros_per_layer(mlp, |l| (rows, l.outputs())),
            deltas_t: zeros_per_layer(mlp, |l| (l.outputs(), rows)),
            weights_t: zeros_per_layer(mlp, |l| (l.inputs(), l.outputs())),
        }
    }

    /// Number of rows (the batch size) this workspace holds.
    pub(super) fn rows(&self) -> usize {
        self.targets.len()
    }

    /// Copies the rows `indices` of `x` and `y` into the batch buffers;
    /// `indices.len()` must equal [`Self::rows`].
    pub(super) fn load(&mut self, indices: &[usize], x: &[[f64; 3]], y: &[f64]) {
        debug_assert_eq!(indices.len(), self.rows());
        for (r, &i) in indices.iter().enumerate() {
            for (f, &value) in x[i].iter().enumerate() {
                self.input[(r, f)] = value;
            }
            self.targets[r] = y[i];
        }
    }
}

/// Gradients and first moments below this magnitude (and second moments
/// below its square) are set to zero in Adam. Such values cannot move a
/// parameter (the step would be ~1e-145 or less), but once a network fits
/// separable data they decay into subnormal numbers, whose arithmetic is
/// roughly a hundred times slower.
const TINY: f64 = 1e-150;

/// `x`, or 0 if `|x| < threshold`.
fn flush(x: f64, threshold: f64) -> f64 {
    if x.abs() < threshold { 0.0 } else { x }
}

/// Adam (Kingma & Ba) with bias correction, in PyTorch's formulation.
pub(super) struct Adam {
    learning_rate: f64,
    first_moment: Vec<Dense>,
    second_moment: Vec<Dense>,
    beta1_power: f64,
    beta2_power: f64,
}

impl Adam {
    pub(super) fn new(mlp: &Mlp, learning_rate: f64) -> Self {
        Self {
            learning_rate,
            first_moment: mlp.zeros_like(),
            second_moment: mlp.zeros_like(),
            beta1_power: 1.0,
            beta2_power: 1.0,
        }
    }

    /// One update of all parameters of `mlp` from `grads`.
    pub(super) fn step(&mut self, mlp: &mut Mlp, grads: &[Dense]) {
        self.beta1_power *= ADAM_BETA1;
        self.beta2_power *= ADAM_BETA2;
        let step_size = self.learning_rate / (1.0 - self.beta1_power);
        let bias2_sqrt = (1.0 - self.beta2_power).sqrt();
        let update = |p: &mut [f64], g: &[f64], m: &mut [f64], v: &mut [f64]| {
            for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m).zip(v) {
                let g = flush(g, TINY);
                *m = flush(ADAM_BETA1 * *m + (1.0 - ADAM_BETA1) * g, TINY);
                *v = flush(ADAM_BETA2 * *v + (1.0 - ADAM_BETA2) * g * g, TINY * TINY);
                *p -= step_size * *m / (v.sqrt() / bias2_sqrt + ADAM_EPSILON);
            }
        };
        let moments = self.first_moment.iter_mut().zip(&mut self.second_moment);
        for ((layer, grad), (m, v)) in mlp.layers.iter_mut().zip(grads).zip(moments) {
            update(
                layer.weight.as_mut_slice(),
                grad.weight.as_slice(),
                m.weight.as_mut_slice(),
                v.weight.as_mut_slice(),
            );
            update(
                layer.bias.as_mut_slice(),
                grad.bias.as_slice(),
                m.bias.as_mut_slice(),
                v.bias.as_mut_slice(),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::rng::Stream;
    use super::*;

    #[test]
    fn stable_loss_and_sigmoid() {
        assert!((sigmoid(0.0) - 0.5).abs() < 1e-15);
        assert_eq!(sigmoid(-1000.0), 0.0);
        assert_eq!(sigmoid(1000.0), 1.0);
        assert!((bce_with_logits(0.0, 1.0) - std::f64::consts::LN_2).abs() < 1e-15);
        // Huge logits neither overflow nor lose the linear tail.
        assert_eq!(bce_with_logits(1000.0, 0.0), 1000.0);
        assert_eq!(bce_with_logits(-1000.0, 1.0), 1000.0);
        assert_eq!(bce_with_logits(1000.0, 1.0), 0.0);
        let z: f64 = 2.5;
        let p = sigmoid(z);
        assert!((bce_with_logits(z, 1.0) + p.ln()).abs() < 1e-14);
        assert!((bce_with_logits(z, 0.0) + (1.0 - p).ln()).abs() < 1e-14);
    }

    /// Mean BCE of the network on the batch in `ws`.
    fn mean_loss(mlp: &Mlp, ws: &Workspace) -> f64 {
        let logits = mlp.logits(ws.input.clone());
        let sum: f64 = logits
            .iter()
            .zip(&ws.targets)
            .map(|(&z, &y)| bce_with_logits(z, y))
            .sum();
        sum / ws.rows() as f64
    }

    /// Parameter `k` of a layer: the weights (column-major), then the biases.
    fn param(layer: &mut Dense, k: usize) -> &mut f64 {
        let n_weights = layer.weight.len();
        if k < n_weights {
            &mut layer.weight.as_mut_slice()[k]
        } else {
            &mut layer.bias.as_mut_slice()[k - n_weights]
        }
    }

    #[test]
    fn backward_pass_matches_central_differences() {
        let mut rng = Rng::new(3, Stream::Init);
        let mut mlp = Mlp::he_init(&[3, 5, 4, 1], &mut rng);
        // Non-zero biases so every parameter is exercised.
        for layer in &mut mlp.layers {
            layer
                .bias
                .iter_mut()
                .for_each(|b| *b = rng.uniform(-0.5, 0.5));
        }
        let rows = 8;
        let mut ws = Workspace::new(&mlp, rows);
        for r in 0..rows {
            for f in 0..3 {
                ws.input[(r, f)] = rng.uniform(-2.0, 2.0);
            }
            ws.targets[r] = f64::from(u8::from(r % 3 == 0));
        }
        let mut grads = mlp.zeros_like();
        let loss_sum = mlp.loss_and_gradient(&mut ws, &mut grads);
        assert!((loss_sum / rows as f64 - mean_loss(&mlp, &ws)).abs() < 1e-14);

        let h = 1e-5;
        let mut checked = 0;
        let mut worst: f64 = 0.0;
        for (l, grad) in grads.iter_mut().enumerate() {
            for k in 0..grad.weight.len() + grad.bias.len() {
                let analytic = *param(grad, k);
                let shifted = |delta: f64| {
                    let mut m = mlp.clone();
                    *param(&mut m.layers[l], k) += delta;
                    mean_loss(&m, &ws)
                };
                let numeric = (shifted(h) - shifted(-h)) / (2.0 * h);
                // Relative error; the scale is floored at 1e-4 because the
                // central difference itself carries ~1e-11 of rounding noise.
                let scale = analytic.abs().max(numeric.abs()).max(1e-4);
                let error = (analytic - numeric).abs() / scale;
                assert!(
                    error < 1e-6,
                    "layer {l} parameter {k}: analytic {analytic}, numeric {numeric}"
                );
                worst = worst.max(error);
                checked += 1;
            }
        }
        assert_eq!(checked, (3 * 5 + 5) + (5 * 4 + 4) + (4 + 1));
        println!("gradient check: {checked} parameters, worst relative error {worst:.2e}");
    }

    #[test]
    fn adam_first_step_moves_each_parameter_by_learning_rate() {
        let mut rng = Rng::new(1, Stream::Init);
        let mut mlp = Mlp::he_init(&[3, 2, 1], &mut rng);
        let before = mlp.clone();
        let mut grads = mlp.zeros_like();
        grads[0].weight.fill(0.3);
        grads[0].bias.fill(-2.0);
        let mut adam = Adam::new(&mlp, 1e-3);
        adam.step(&mut mlp, &grads);
        // With bias correction the first step is lr * g / (|g| + eps').
        for (a, b) in mlp.layers[0]
            .weight
            .iter()
            .zip(before.layers[0].weight.iter())
        {
            assert!((b - a - 1e-3).abs() < 1e-10);
        }
        for (a, b) in mlp.layers[0].bias.iter().zip(before.layers[0].bias.iter()) {
            assert!((a - b - 1e-3).abs() < 1e-10);
        }
        assert_eq!(mlp.layers[1], before.layers[1]);
    }
}
