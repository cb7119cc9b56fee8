//! The error type of the surrogate module.

use std::path::PathBuf;

/// Everything that can go wrong when training, saving or loading the
/// engagement surrogate.
#[derive(Debug, thiserror::Error)]
pub enum SurrogateError {
    /// A [`TrainConfig`](super::TrainConfig) field is out of range.
    #[error("invalid training configuration: `{field}` is {value}, allowed: {allowed}")]
    InvalidConfig {
        /// Name of the offending field.
        field: &'static str,
        /// The rejected value, formatted.
        value: String,
        /// The allowed range, in words.
        allowed: &'static str,
    },

    /// No samples were given.
    #[error("no samples to train on")]
    NoSamples,

    /// A sample has a NaN or infinite feature.
    #[error("sample {index}: feature `{feature}` is not finite ({value})")]
    NonFiniteFeature {
        /// Index of the sample in the input slice.
        index: usize,
        /// Name of the feature, one of [`FEATURE_NAMES`](super::FEATURE_NAMES).
        feature: &'static str,
        /// The offending value.
        value: f64,
    },

    /// All samples carry the same label.
    #[error(
        "all {count} samples have engaged = {engaged}; the classifier needs both \
         engaged and non-engaged designs"
    )]
    SingleClass {
        /// The only label present.
        engaged: bool,
        /// Number of samples.
        count: usize,
    },

    /// A class is too small for the stratified split to put at least one of
    /// its samples into each of the training and the test split.
    #[error(
        "class engaged = {engaged} has {count} sample(s): with test_fraction {test_fraction} \
         the stratified split puts {test} of them in the test split and {train} in training, \
         but each split needs at least one"
    )]
    ClassTooSmall {
        /// The class label.
        engaged: bool,
        /// Number of samples of that class.
        count: usize,
        /// The requested test fraction.
        test_fraction: f64,
        /// How many would go to the test split.
        test: usize,
        /// How many would go to the training split.
        train: usize,
    },

    /// The mean training loss became NaN or infinite (learning rate too high?).
    #[error("training diverged: mean loss of epoch {epoch} is {loss}")]
    Diverged {
        /// Zero-based epoch index.
        epoch: usize,
        /// The non-finite mean loss.
        loss: f64,
    },

    /// The model file could not be written.
    #[error("cannot write model file {}: {source}", path.display())]
    Write {
        /// The model file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },

    /// The model could not be encoded (never expected in practice).
    #[error("cannot encode model for {}: {reason}", path.display())]
    Encode {
        /// The model file.
        path: PathBuf,
        /// What failed.
        reason: String,
    },

    /// The model file could not be read.
    #[error("cannot read model file {}: {source}", path.display())]
    Read {
        /// The model file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },

    /// The file is not a well-formed safetensors file.
    #[error("model file {} is not a valid safetensors file: {source}", path.display())]
    Safetensors {
        /// The model file.
        path: PathBuf,
        /// The parser's error.
        source: safetensors::SafeTensorError,
    },

    /// A required `__metadata__` entry is absent.
    #[error("model file {}: metadata entry `{key}` is missing", path.display())]
    MissingMetadata {
        /// The model file.
        path: PathBuf,
        /// The missing key.
        key: &'static str,
    },

    /// The file was written by an unknown format version.
    #[error(
        "model file {}: format_version is {found:?}, this program reads version {expected:?}",
        path.display()
    )]
    FormatVersion {
        /// The model file.
        path: PathBuf,
        /// The version found in the file.
        found: String,
        /// The version this program understands.
        expected: &'static str,
    },

    /// The `clutchsim_model` metadata entry is not valid [`ModelMetadata`](super::ModelMetadata) JSON.
    #[error("model file {}: metadata entry `clutchsim_model` is invalid: {source}", path.display())]
    MetadataJson {
        /// The model file.
        path: PathBuf,
        /// The JSON error.
        source: serde_json::Error,
    },

    /// The model was trained on other input features.
    #[error(
        "model file {}: feature names are {found:?}, expected {expected:?}",
        path.display()
    )]
    FeatureNames {
        /// The model file.
        path: PathBuf,
        /// Feature names recorded in the file.
        found: Vec<String>,
        /// The feature names this program uses.
        expected: Vec<String>,
    },

    /// A tensor the model needs is absent.
    #[error("model file {}: tensor `{tensor}` is missing", path.display())]
    MissingTensor {
        /// The model file.
        path: PathBuf,
        /// Name of the missing tensor.
        tensor: String,
    },

    /// The file holds a tensor this model layout does not have.
    #[error(
        "model file {}: unexpected tensor `{tensor}` (metadata describes hidden layers {hidden:?})",
        path.display()
    )]
    UnexpectedTensor {
        /// The model file.
        path: PathBuf,
        /// Name of the extra tensor.
        tensor: String,
        /// Hidden layer sizes from the metadata.
        hidden: Vec<usize>,
    },

    /// A tensor is not stored as F64.
    #[error("model file {}: tensor `{tensor}` has dtype {dtype}, expected F64", path.display())]
    Dtype {
        /// The model file.
        path: PathBuf,
        /// Name of the tensor.
        tensor: String,
        /// The dtype found.
        dtype: String,
    },

    /// A tensor's shape does not fit the layer chain `3 -> hidden... -> 1`.
    #[error(
        "model file {}: tensor `{tensor}` has shape {found:?}, expected {expected:?}",
        path.display()
    )]
    Shape {
        /// The model file.
        path: PathBuf,
        /// Name of the tensor.
        tensor: String,
        /// The shape the layer chain requires.
        expected: Vec<usize>,
        /// The shape found.
        found: Vec<usize>,
    },

    /// A tensor holds NaN or infinite values.
    #[error("model file {}: tensor `{tensor}` contains non-finite values", path.display())]
    NonFiniteTensor {
        /// The model file.
        path: PathBuf,
        /// Name of the tensor.
        tensor: String,
    },

    /// A scaler standard deviation is not positive.
    #[error(
        "model file {}: scaler.std[{index}] ({feature}) is {std}, must be > 0",
        path.display()
    )]
    InvalidScaler {
        /// The model file.
        path: PathBuf,
        /// Feature index.
        index: usize,
        /// Feature name.
        feature: &'static str,
        /// The offending standard deviation.
        std: f64,
    },

    /// The model was trained for another transmission configuration.
    #[error(
        "the model was trained for configuration {}, but configuration {expected} is required",
        found.map_or("(none recorded)", |c| c.name())
    )]
    ConfigurationMismatch {
        /// The configuration asked for.
        expected: crate::physics::Configuration,
        /// The configuration recorded in the model.
        found: Option<crate::physics::Configuration>,
    },
}
