//! The numbers of a run summary by their dotted `--summary-json` paths (`cycle.clutch_heat_j`,
//! `shifts.lock_up_accel_step_m_s2.max_abs`): what `optimize` judges and `sweep --column`
//! writes.

use std::collections::BTreeSet;

/// A number at a dotted path of a JSON value (`true`/`false` count as 1/0); `None` where the
/// path holds null or nothing.
pub fn at_path(v: &serde_json::Value, path: &str) -> Option<f64> {
    let mut cur = v;
    for part in path.split('.') {
        cur = match cur {
            serde_json::Value::Object(m) => m.get(part)?,
            serde_json::Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    match cur {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::Bool(b) => Some(f64::from(u8::from(*b))),
        _ => None,
    }
}

/// Every numeric (or null, or boolean) leaf path of a summary, arrays' items left out, plus
/// the optional shift and wear figures a design may lack.
pub fn known_paths(v: &serde_json::Value) -> BTreeSet<String> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut BTreeSet<String>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&p, x, out);
                }
            }
            serde_json::Value::Number(_) | serde_json::Value::Bool(_) | serde_json::Value::Null => {
                out.insert(prefix.to_string());
            }
            _ => {}
        }
    }
    let mut out = BTreeSet::new();
    walk("", v, &mut out);
    for unit in ["m_s2", "rad_s2"] {
        for (name, stats) in [
            ("lock_up_accel_step", &["count", "max_abs", "mean_abs"][..]),
            (
                "downshift_accel_step",
                &["count", "max_abs", "mean_abs"][..],
            ),
            ("upshift_accel_dip", &["count", "max"][..]),
        ] {
            for s in stats {
                out.insert(format!("shifts.{name}_{unit}.{s}"));
            }
        }
    }
    for d in ["upshift_duration_s", "downshift_duration_s"] {
        for s in ["count", "mean", "max"] {
            out.insert(format!("shifts.{d}.{s}"));
        }
    }
    for p in [
        "full_engagement.t_s",
        "full_engagement.input_rpm",
        "wear.life_km",
        "wear.life_launches",
    ] {
        out.insert(p.to_string());
    }
    out
}

/// Checks that `path` names a number of a summary whose paths are `known`; the error says
/// which path is nearest and where the numbers are (`flag` names the option in it).
pub fn check(flag: &str, path: &str, known: &BTreeSet<String>) -> Result<(), String> {
    if known.contains(path) {
        return Ok(());
    }
    let sections: BTreeSet<&str> = known.iter().filter_map(|k| k.split('.').next()).collect();
    let listed = sections.iter().copied().collect::<Vec<_>>().join(", ");
    let section = path.split('.').next().unwrap_or_default();
    if path.contains('.') && !sections.contains(section) {
        return Err(format!(
            "{flag} {path}: this scene's run summary has no `{section}` numbers (they are under {listed}; `clutchsim run SCENE --summary-json -` lists them)"
        ));
    }
    let near = known
        .iter()
        .min_by_key(|k| strsim::levenshtein(k, path))
        .cloned()
        .unwrap_or_default();
    Err(format!(
        "{flag} {path}: not a number of the run summary; did you mean {near}? (its numbers are under {listed}; `clutchsim run SCENE --summary-json -` lists them)"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_reads_numbers_booleans_and_list_items_and_nothing_else() {
        let v = serde_json::json!({
            "cycle": {"lock_ups": 3, "trace": "wmtc"},
            "engaged": true,
            "laps": [{"heat": 1.5}],
            "none": null,
        });
        assert_eq!(at_path(&v, "cycle.lock_ups"), Some(3.0));
        assert_eq!(at_path(&v, "engaged"), Some(1.0));
        assert_eq!(at_path(&v, "laps.0.heat"), Some(1.5));
        assert_eq!(at_path(&v, "cycle.trace"), None);
        assert_eq!(at_path(&v, "none"), None);
        assert_eq!(at_path(&v, "cycle.lock_upz"), None);
        let known = known_paths(&v);
        assert!(known.contains("cycle.lock_ups") && known.contains("none"));
        assert!(!known.contains("cycle.trace") && !known.contains("laps.0.heat"));
        // A design that never shifts lacks the shift figures; they are still known.
        assert!(known.contains("shifts.upshift_accel_dip_m_s2.max"));
        let e = check("--column", "cycle.lock_upz", &known).expect_err("unknown");
        assert!(e.contains("did you mean cycle.lock_ups?"), "{e}");
        assert!(check("--column", "cycle.lock_ups", &known).is_ok());
        let e = check("--column", "thermal.drum_peak_c", &known).expect_err("no such section");
        assert!(e.contains("has no `thermal` numbers"), "{e}");
    }
}
