//! The model file: one safetensors file holding the layers, the scaler and
//! the metadata.
//!
//! Tensors (all F64, little-endian, row-major): `layer{i}.weight` `[out, in]`
//! and `layer{i}.bias` `[out]` for `i = 0..=hidden.len()`, `scaler.mean` and
//! `scaler.std` `[3]`. The safetensors `__metadata__` map holds
//! `"format_version"` ([`FORMAT_VERSION`]) and `"clutchsim_model"`, the
//! [`ModelMetadata`] as JSON.

use std::collections::{BTreeSet, HashMap};
use std::fs;
use std::path::Path;

use nalgebra::{DMatrix, DVector};
use safetensors::tensor::TensorView;
use safetensors::{Dtype, SafeTensors};

use super::FEATURE_NAMES;
use super::error::SurrogateError;
use super::mlp::{Dense, Mlp, layer_widths};
use super::model::{Model, ModelMetadata};
use super::scaler::StandardScaler;

/// Version of the model file layout written by [`Model::save`] and required
/// by [`Model::load`].
pub const FORMAT_VERSION: &str = "1";

const FORMAT_KEY: &str = "format_version";
const METADATA_KEY: &str = "clutchsim_model";
const SCALER_MEAN: &str = "scaler.mean";
const SCALER_STD: &str = "scaler.std";

fn weight_name(layer: usize) -> String {
    format!("layer{layer}.weight")
}

fn bias_name(layer: usize) -> String {
    format!("layer{layer}.bias")
}

fn le_bytes<'a>(values: impl IntoIterator<Item = &'a f64>) -> Vec<u8> {
    values.into_iter().flat_map(|v| v.to_le_bytes()).collect()
}

impl Model {
    /// Writes the model to `path` as one safetensors file.
    ///
    /// Tensors, all F64 little-endian in row-major order: `layer{i}.weight`
    /// (shape `[out, in]`) and `layer{i}.bias` (`[out]`) for every layer
    /// `i`, input layer first, and `scaler.mean`, `scaler.std` (`[3]`, in the
    /// features' units). The safetensors `__metadata__` map holds
    /// `"format_version"` = [`FORMAT_VERSION`] and `"clutchsim_model"` = the
    /// [`ModelMetadata`] as JSON.
    ///
    /// The bytes go to a temporary file in the same directory that is then
    /// renamed over `path`, so the model file is either complete or absent.
    pub fn save(&self, path: &Path) -> Result<(), SurrogateError> {
        let encode = |reason: String| SurrogateError::Encode {
            path: path.to_owned(),
            reason,
        };
        let mut tensors: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
        for (i, layer) in self.layers().iter().enumerate() {
            // nalgebra is column-major; safetensors is row-major.
            let row_major = layer.weight().transpose();
            tensors.push((
                weight_name(i),
                vec![layer.outputs(), layer.inputs()],
                le_bytes(row_major.as_slice()),
            ));
            tensors.push((
                bias_name(i),
                vec![layer.outputs()],
                le_bytes(layer.bias().as_slice()),
            ));
        }
        tensors.push((SCALER_MEAN.to_owned(), vec![3], le_bytes(&self.scaler.mean)));
        tensors.push((SCALER_STD.to_owned(), vec![3], le_bytes(&self.scaler.std)));

        let views = tensors
            .iter()
            .map(|(name, shape, bytes)| {
                TensorView::new(Dtype::F64, shape.clone(), bytes).map(|view| (name.as_str(), view))
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| encode(e.to_string()))?;
        let json = serde_json::to_string(&self.metadata).map_err(|e| encode(e.to_string()))?;
        let info = HashMap::from([
            (FORMAT_KEY.to_owned(), FORMAT_VERSION.to_owned()),
            (METADATA_KEY.to_owned(), json),
        ]);
        let bytes = safetensors::serialize(views, Some(info)).map_err(|e| encode(e.to_string()))?;
        write_atomically(path, &canonical_header(bytes))
    }

    /// Reads and validates a model written by [`Model::save`]: format
    /// version, feature names equal to [`FEATURE_NAMES`], exactly the
    /// expected tensors, all F64, shapes chaining `3 -> hidden... -> 1` as
    /// recorded in the metadata, finite values and positive scaler standard
    /// deviations.
    pub fn load(path: &Path) -> Result<Model, SurrogateError> {
        let bytes = fs::read(path).map_err(|source| SurrogateError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::from_bytes(&bytes, path)
    }

    /// Validates a model from the bytes of its file, as [`Model::load`] does; `path` names it
    /// in errors (a shipped model is compiled into the binary).
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Model, SurrogateError> {
        let safetensors_error = |source| SurrogateError::Safetensors {
            path: path.to_owned(),
            source,
        };
        let (_, header) = SafeTensors::read_metadata(bytes).map_err(safetensors_error)?;
        let tensors = SafeTensors::deserialize(bytes).map_err(safetensors_error)?;

        let info = header.metadata().as_ref();
        let entry = |key: &'static str| {
            info.and_then(|m| m.get(key))
                .ok_or_else(|| SurrogateError::MissingMetadata {
                    path: path.to_owned(),
                    key,
                })
        };
        let version = entry(FORMAT_KEY)?;
        if version != FORMAT_VERSION {
            return Err(SurrogateError::FormatVersion {
                path: path.to_owned(),
                found: version.clone(),
                expected: FORMAT_VERSION,
            });
        }
        let metadata: ModelMetadata =
            serde_json::from_str(entry(METADATA_KEY)?).map_err(|source| {
                SurrogateError::MetadataJson {
                    path: path.to_owned(),
                    source,
                }
            })?;
        if metadata.feature_names != FEATURE_NAMES {
            return Err(SurrogateError::FeatureNames {
                path: path.to_owned(),
                found: metadata.feature_names,
                expected: FEATURE_NAMES.iter().map(|&s| s.to_owned()).collect(),
            });
        }

        let reader = TensorReader {
            path,
            tensors: &tensors,
        };
        let n_layers = metadata.hidden.len() + 1;
        let mut expected: BTreeSet<String> = (0..n_layers)
            .flat_map(|i| [weight_name(i), bias_name(i)])
            .collect();
        expected.extend([SCALER_MEAN.to_owned(), SCALER_STD.to_owned()]);
        let extra = tensors
            .names()
            .into_iter()
            .filter(|n| !expected.contains(*n))
            .min();
        if let Some(extra) = extra {
            return Err(SurrogateError::UnexpectedTensor {
                path: path.to_owned(),
                tensor: extra.to_owned(),
                hidden: metadata.hidden,
            });
        }

        let mut layers = Vec::with_capacity(n_layers);
        for (i, w) in layer_widths(&metadata.hidden).windows(2).enumerate() {
            let (inputs, outputs) = (w[0], w[1]);
            let weight = reader.read(&weight_name(i), &[outputs, inputs])?;
            let bias = reader.read(&bias_name(i), &[outputs])?;
            layers.push(Dense::from_parts(
                DMatrix::from_row_slice(outputs, inputs, &weight),
                DVector::from_vec(bias),
            ));
        }

        let mean = reader.read_features(SCALER_MEAN)?;
        let std = reader.read_features(SCALER_STD)?;
        if let Some(index) = std.iter().position(|&s| s <= 0.0) {
            return Err(SurrogateError::InvalidScaler {
                path: path.to_owned(),
                index,
                feature: FEATURE_NAMES[index],
                std: std[index],
            });
        }

        Ok(Model {
            scaler: StandardScaler { mean, std },
            mlp: Mlp { layers },
            metadata,
        })
    }
}

/// Typed, validated access to the tensors of one file.
struct TensorReader<'a> {
    path: &'a Path,
    tensors: &'a SafeTensors<'a>,
}

impl TensorReader<'_> {
    /// The values of tensor `name`, which must be F64 of `shape` and finite.
    fn read(&self, name: &str, shape: &[usize]) -> Result<Vec<f64>, SurrogateError> {
        let path = self.path.to_owned();
        let tensor = self
            .tensors
            .tensor(name)
            .map_err(|_| SurrogateError::MissingTensor {
                path: path.clone(),
                tensor: name.to_owned(),
            })?;
        if tensor.dtype() != Dtype::F64 {
            return Err(SurrogateError::Dtype {
                path,
                tensor: name.to_owned(),
                dtype: tensor.dtype().to_string(),
            });
        }
        if tensor.shape() != shape {
            return Err(SurrogateError::Shape {
                path,
                tensor: name.to_owned(),
                expected: shape.to_vec(),
                found: tensor.shape().to_vec(),
            });
        }
        // safetensors has checked that the byte length matches the shape.
        let values: Vec<f64> = tensor
            .data()
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
            .collect();
        if values.iter().any(|v| !v.is_finite()) {
            return Err(SurrogateError::NonFiniteTensor {
                path,
                tensor: name.to_owned(),
            });
        }
        Ok(values)
    }

    fn read_features(&self, name: &str) -> Result<[f64; 3], SurrogateError> {
        let values = self.read(name, &[3])?;
        Ok([values[0], values[1], values[2]])
    }
}

/// Writes the file complete or not at all.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), SurrogateError> {
    crate::atomic::write(path, bytes).map_err(|e| SurrogateError::Write {
        path: path.to_owned(),
        source: match e {
            crate::atomic::WriteError::Io { source, .. } => source,
            missing @ crate::atomic::WriteError::MissingFolder { .. } => {
                std::io::Error::new(std::io::ErrorKind::NotFound, missing.to_string())
            }
        },
    })
}

/// Rewrites the safetensors JSON header with its keys sorted, so that the same model gives the
/// same bytes (safetensors takes the metadata as a `HashMap`, whose order is random). The header
/// keeps its length, so every data offset stays valid; on anything unexpected the bytes are
/// returned unchanged.
fn canonical_header(mut bytes: Vec<u8>) -> Vec<u8> {
    let Some(len) = bytes
        .get(..8)
        .and_then(|b| <[u8; 8]>::try_from(b).ok())
        .map(u64::from_le_bytes)
    else {
        return bytes;
    };
    let Ok(len) = usize::try_from(len) else {
        return bytes;
    };
    let Some(header) = bytes.get(8..8 + len) else {
        return bytes;
    };
    // serde_json's map is ordered by key (no preserve_order feature here).
    let Ok(value) = serde_json::from_slice::<serde_json::Value>(header) else {
        return bytes;
    };
    let Ok(sorted) = serde_json::to_vec(&value) else {
        return bytes;
    };
    if sorted.len() > len {
        return bytes;
    }
    let mut padded = sorted;
    padded.resize(len, b' ');
    bytes[8..8 + len].copy_from_slice(&padded);
    bytes
}

#[cfg(test)]
mod tests {
    use super::super::train::tests::{small_config, synthetic};
    use super::super::{TrainConfig, train};
    use super::*;

    fn trained() -> Model {
        let cfg = TrainConfig {
            epochs: 3,
            ..small_config()
        };
        let mut model = train(&synthetic(200, 4), &cfg, &mut |_, _| {})
            .expect("trains")
            .model;
        model.metadata.configuration = Some(crate::physics::Configuration::A);
        model.metadata.data_sha256 = super::super::sha256_hex(b"data");
        model
    }

    fn grid() -> Vec<[f64; 3]> {
        (0..50)
            .map(|i| {
                let t = f64::from(i) / 49.0;
                [200.0 + 1000.0 * t, 0.25 - 0.2 * t, 0.8 + 0.4 * t]
            })
            .collect()
    }

    #[test]
    fn round_trip_gives_identical_predictions() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("engagement.safetensors");
        let model = trained();
        model.save(&path).expect("saves");
        let loaded = Model::load(&path).expect("loads");
        // Tensors are binary and round-trip exactly.
        assert_eq!(loaded.layers(), model.layers());
        assert_eq!(loaded.scaler, model.scaler);
        // serde_json (without its `float_roundtrip` feature) may parse a
        // 17-digit float one ulp off, so metadata floats are compared loosely.
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
        let (m, l) = (&model.metadata, &loaded.metadata);
        assert!(close(m.learning_rate, l.learning_rate));
        let (mt, lt) = (m.test_metrics, l.test_metrics);
        assert_eq!((mt.tp, mt.fp, mt.tn, mt.fn_), (lt.tp, lt.fp, lt.tn, lt.fn_));
        for (a, b) in [
            (mt.accuracy, lt.accuracy),
            (mt.precision, lt.precision),
            (mt.recall, lt.recall),
            (mt.f1, lt.f1),
            (mt.roc_auc, lt.roc_auc),
        ] {
            assert!(close(a, b), "{a} vs {b}");
        }
        let (mr, lr) = (
            m.feature_ranges.expect("recorded"),
            l.feature_ranges.expect("read back"),
        );
        for (a, b) in mr.iter().flatten().zip(lr.iter().flatten()) {
            assert!(close(*a, *b), "{a} vs {b}");
        }
        let exact = ModelMetadata {
            learning_rate: m.learning_rate,
            test_metrics: m.test_metrics,
            feature_ranges: m.feature_ranges,
            ..l.clone()
        };
        assert_eq!(&exact, m);
        let (a, b) = (model.predict_many(&grid()), loaded.predict_many(&grid()));
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
        // No temporary file is left behind.
        let names: Vec<_> = fs::read_dir(dir.path())
            .expect("lists")
            .map(|e| e.map(|e| e.file_name()))
            .collect::<Result<_, _>>()
            .expect("lists");
        assert_eq!(names, ["engagement.safetensors"]);
        // The file is plain safetensors with the documented layout.
        let bytes = fs::read(&path).expect("reads");
        let st = SafeTensors::deserialize(&bytes).expect("parses");
        let w = st.tensor("layer0.weight").expect("present");
        assert_eq!(w.shape(), [16, 3]);
        let first = f64::from_le_bytes(w.data()[..8].try_into().expect("8 bytes"));
        let second = f64::from_le_bytes(w.data()[8..16].try_into().expect("8 bytes"));
        assert_eq!(first, model.layers()[0].weight()[(0, 0)]);
        assert_eq!(second, model.layers()[0].weight()[(0, 1)]);
        assert_eq!(st.tensor("layer2.bias").expect("present").shape(), [1]);
    }

    #[test]
    fn tampered_shape_is_rejected() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("m.safetensors");
        let mut model = trained();
        // Layer 1 claims 15 inputs while layer 0 has 16 outputs.
        let layer = &model.mlp.layers[1];
        let weight = layer.weight().columns(0, 15).into_owned();
        model.mlp.layers[1] = Dense::from_parts(weight, layer.bias().clone());
        model.save(&path).expect("saves");
        match Model::load(&path) {
            Err(SurrogateError::Shape {
                tensor,
                expected,
                found,
                ..
            }) => {
                assert_eq!(tensor, "layer1.weight");
                assert_eq!(expected, [16, 16]);
                assert_eq!(found, [16, 15]);
            }
            other => panic!("expected a shape error, got {other:?}"),
        }
    }

    #[test]
    fn metadata_hidden_must_match_layers() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("m.safetensors");
        let mut model = trained();
        model.metadata.hidden = vec![16, 8];
        model.save(&path).expect("saves");
        let err = Model::load(&path).expect_err("rejected");
        assert!(
            matches!(&err, SurrogateError::Shape { tensor, expected, .. }
                if tensor == "layer1.weight" && expected == &[8, 16]),
            "{err}"
        );
        assert!(err.to_string().contains("m.safetensors"), "{err}");

        model.metadata.hidden = vec![16];
        model.save(&path).expect("saves");
        let err = Model::load(&path).expect_err("rejected");
        assert!(
            matches!(&err, SurrogateError::UnexpectedTensor { tensor, .. } if tensor.starts_with("layer2.")),
            "{err}"
        );
    }

    #[test]
    fn wrong_feature_names_are_rejected() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("m.safetensors");
        let mut model = trained();
        model.metadata.feature_names[1] = "shoe_mass_g".to_owned();
        model.save(&path).expect("saves");
        let err = Model::load(&path).expect_err("rejected");
        assert!(matches!(err, SurrogateError::FeatureNames { .. }), "{err}");
        let message = err.to_string();
        assert!(
            message.contains("m.safetensors") && message.contains("shoe_mass_g"),
            "{message}"
        );
    }

    #[test]
    fn other_configuration_needs_explicit_permission() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("m.safetensors");
        let mut model = trained();
        model.metadata.configuration = Some(crate::physics::Configuration::B);
        model.save(&path).expect("saves");
        let loaded = Model::load(&path).expect("loads");
        assert!(
            loaded
                .ensure_configuration(crate::physics::Configuration::B, false)
                .is_ok()
        );
        assert!(
            loaded
                .ensure_configuration(crate::physics::Configuration::A, true)
                .is_ok()
        );
        match loaded.ensure_configuration(crate::physics::Configuration::A, false) {
            Err(SurrogateError::ConfigurationMismatch { expected, found }) => {
                assert_eq!(
                    (expected, found),
                    (
                        crate::physics::Configuration::A,
                        Some(crate::physics::Configuration::B)
                    )
                );
            }
            other => panic!("expected a configuration mismatch, got {other:?}"),
        }
    }

    #[test]
    fn non_finite_weights_wrong_version_and_garbage_are_rejected() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("m.safetensors");
        let mut model = trained();
        let layer = &model.mlp.layers[0];
        let mut weight = layer.weight().clone();
        weight[(2, 1)] = f64::INFINITY;
        model.mlp.layers[0] = Dense::from_parts(weight, layer.bias().clone());
        model.save(&path).expect("saves");
        assert!(matches!(
            Model::load(&path),
            Err(SurrogateError::NonFiniteTensor { tensor, .. }) if tensor == "layer0.weight"
        ));

        // A valid safetensors file of another format version.
        let bytes = safetensors::serialize(
            Vec::<(&str, TensorView<'_>)>::new(),
            Some(HashMap::from([(FORMAT_KEY.to_owned(), "2".to_owned())])),
        )
        .expect("serialises");
        fs::write(&path, bytes).expect("writes");
        assert!(matches!(
            Model::load(&path),
            Err(SurrogateError::FormatVersion { found, .. }) if found == "2"
        ));

        fs::write(&path, b"not a model").expect("writes");
        assert!(matches!(
            Model::load(&path),
            Err(SurrogateError::Safetensors { .. })
        ));
        assert!(matches!(
            Model::load(&dir.path().join("absent.safetensors")),
            Err(SurrogateError::Read { .. })
        ));
    }

    #[test]
    fn failed_save_leaves_no_file() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("no-such-dir").join("m.safetensors");
        assert!(matches!(
            trained().save(&path),
            Err(SurrogateError::Write { .. })
        ));
        assert!(!path.exists());
    }
}
