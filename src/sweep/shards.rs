//! What a `sweep --shard K/N` output says it is, and whether a set of parts is one whole.

use crate::design::DesignPoint;

/// What a `sweep --shard K/N` output is, kept beside it in `<out>.meta.json` so `merge` can
/// tell a complete set from a partial one, and parts of one grid and scene from a mix.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardMeta {
    /// Always [`SHARD_FORMAT`].
    pub format: String,
    /// K, 1-based.
    pub shard: usize,
    /// N.
    pub shards: usize,
    /// Rows in this part's CSV.
    pub rows: usize,
    /// SHA-256 of this part's CSV bytes.
    pub csv_sha256: String,
    /// Designs in the whole grid.
    pub grid_designs: usize,
    /// The grid's axes, as a person reads them.
    pub grid: String,
    /// SHA-256 of the grid's canonical text.
    pub grid_sha256: String,
    /// The scene's name, with its overrides.
    pub scene: String,
    /// SHA-256 of the scene file's text and its `--set` overrides.
    pub scene_sha256: String,
}

/// The format tag of [`ShardMeta`].
pub const SHARD_FORMAT: &str = "clutchsim-sweep-shard/1";

/// The sidecar path of a shard's CSV: `<out>.meta.json`.
pub fn meta_path(csv: &std::path::Path) -> std::path::PathBuf {
    let mut name = csv.as_os_str().to_owned();
    name.push(".meta.json");
    std::path::PathBuf::from(name)
}

/// The grid's canonical text (the axes after sorting and de-duplication, shortest numbers),
/// with the swept scene keys' axes after the design's.
pub fn grid_text(points: &[DesignPoint], keys: &[String], axes: &[Vec<f64>]) -> String {
    let text = |v: &[f64]| {
        super::grid::unique(v)
            .iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(",")
    };
    let axis = |f: &dyn Fn(&DesignPoint) -> f64| text(&points.iter().map(f).collect::<Vec<_>>());
    let mut configs: Vec<&str> = points.iter().map(|p| p.config.name()).collect();
    configs.dedup();
    let mut out = format!(
        "config {}; spring_preload_n {}; shoe_mass_kg {}; geo_scale {}",
        configs.join(","),
        axis(&|p| p.preload),
        axis(&|p| p.mass),
        axis(&|p| p.scale)
    );
    for (k, a) in keys.iter().zip(axes) {
        out += &format!("; {k} {}", text(a));
    }
    out
}

/// Checks that `metas` (one per part, named) form one complete set of shards of one grid and
/// scene. Returns what is missing when `allow_partial` lets a partial set through.
pub fn check_shards(
    metas: &[(String, ShardMeta)],
    allow_partial: bool,
) -> Result<Vec<String>, String> {
    let Some((first_name, first)) = metas.first() else {
        return Err("no parts given".into());
    };
    for (name, m) in metas {
        if m.format != SHARD_FORMAT {
            return Err(format!("{name}: unknown shard format {:?}", m.format));
        }
        if m.shards != first.shards {
            return Err(format!(
                "{name} is shard {}/{}, but {first_name} is of {}: parts of different shardings cannot be merged",
                m.shard, m.shards, first.shards
            ));
        }
        if m.grid_sha256 != first.grid_sha256 {
            return Err(format!(
                "{name} comes from another grid than {first_name}: {} vs {}",
                m.grid, first.grid
            ));
        }
        if m.scene_sha256 != first.scene_sha256 {
            return Err(format!(
                "{name} comes from another scene than {first_name} ({} vs {}): mixed scenes cannot be merged",
                m.scene, first.scene
            ));
        }
    }
    let mut seen = vec![None::<&str>; first.shards + 1];
    for (name, m) in metas {
        if m.shard == 0 || m.shard > first.shards {
            return Err(format!(
                "{name}: shard {}/{} is out of range",
                m.shard, m.shards
            ));
        }
        if let Some(other) = seen[m.shard] {
            return Err(format!(
                "shard {}/{} is given twice: {other} and {name}",
                m.shard, m.shards
            ));
        }
        seen[m.shard] = Some(name);
    }
    let missing: Vec<String> = (1..=first.shards)
        .filter(|&k| seen[k].is_none())
        .map(|k| format!("{k}/{}", first.shards))
        .collect();
    if !missing.is_empty() && !allow_partial {
        return Err(format!(
            "missing {} ({} of {} shards given); pass --allow-partial to merge them anyway",
            missing.join(", "),
            metas.len(),
            first.shards
        ));
    }
    Ok(missing)
}
