//! What each table of a scene may hold: its keys and the kind of value each takes, declared
//! once beside the raw structs (`scene/raw.rs`). A scene (file and `--set` overrides merged) is
//! checked against it before serde sees it, so unknown keys and wrong types get clutchsim's
//! own messages (with a did-you-mean) and the file's line, not serde's wording.

use super::spans::join;

/// The kind of value a key takes.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    /// A number (a TOML integer or float).
    Number,
    /// A whole number.
    Integer,
    /// Text in quotes.
    Text,
    /// `true` or `false`.
    Bool,
    /// A list of numbers.
    Numbers,
    /// A table with these keys.
    Table(&'static [Key]),
    /// A list of tables with these keys (`[[load.phases]]`).
    Tables(&'static [Key]),
    /// `[load]`: its keys depend on its `kind`.
    Load,
}

/// One key of a table.
pub type Key = (&'static str, Kind);

/// A key that breaks the schema: its dotted path and what is wrong (clutchsim's words).
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The dotted key (or table) to blame.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// The kinds of `[load]` and the keys each allows.
pub const LOAD_KINDS: [(&str, &[Key]); 3] = [
    ("phases", super::drive::PHASES_LOAD_KEYS),
    ("scooter", super::drive::RawScooter::KEYS),
    ("cycle", super::drive::RawScooter::KEYS),
];

/// Checks `table` (at dotted `path`) against `keys`.
pub fn check(table: &toml::Table, keys: &[Key], path: &str) -> Result<(), Violation> {
    for (name, value) in table {
        let dotted = join(path, name);
        let Some(&(_, kind)) = keys.iter().find(|(k, _)| k == name) else {
            return Err(unknown(name, value, keys, dotted));
        };
        check_value(value, kind, &dotted)?;
    }
    Ok(())
}

fn check_value(value: &toml::Value, kind: Kind, dotted: &str) -> Result<(), Violation> {
    let bad = |message: String| {
        Err(Violation {
            key: dotted.to_string(),
            message,
        })
    };
    let shown = shown(value);
    match (kind, value) {
        (Kind::Number, toml::Value::Float(_) | toml::Value::Integer(_))
        | (Kind::Integer, toml::Value::Integer(_))
        | (Kind::Text, toml::Value::String(_))
        | (Kind::Bool, toml::Value::Boolean(_)) => Ok(()),
        (Kind::Number | Kind::Integer, toml::Value::String(_)) => {
            bad(format!("{shown} is text: write the number without quotes"))
        }
        (Kind::Number, _) => bad(format!("{shown} is not a number")),
        (Kind::Integer, _) => bad(format!("{shown} is not a whole number")),
        (Kind::Text, _) => bad(format!("{shown} is not text in quotes")),
        (Kind::Bool, _) => bad(format!("{shown} is not true or false")),
        (Kind::Numbers, toml::Value::Array(items)) => {
            match items
                .iter()
                .find(|v| !matches!(v, toml::Value::Float(_) | toml::Value::Integer(_)))
            {
                Some(v) => bad(format!("{} in the list is not a number", self::shown(v))),
                None => Ok(()),
            }
        }
        (Kind::Numbers, _) => bad(format!("{shown} is not a list [..]")),
        (Kind::Table(keys), toml::Value::Table(t)) => check(t, keys, dotted),
        (Kind::Load, toml::Value::Table(t)) => check_load(t, dotted),
        (Kind::Table(_) | Kind::Load, _) => bad(format!("{shown} is a value, not a table")),
        (Kind::Tables(keys), toml::Value::Array(items)) => {
            for (i, item) in items.iter().enumerate() {
                let entry = format!("{dotted}.{i}");
                match item {
                    toml::Value::Table(t) => check(t, keys, &entry)?,
                    other => {
                        return Err(Violation {
                            key: entry,
                            message: format!("{} is not a table", self::shown(other)),
                        });
                    }
                }
            }
            Ok(())
        }
        (Kind::Tables(_), _) => bad(format!("{shown} is not a list of tables")),
    }
}

/// `[load]`: `kind` first, then the keys of that kind.
fn check_load(t: &toml::Table, dotted: &str) -> Result<(), Violation> {
    let Some(kind) = t.get("kind") else {
        return Err(Violation {
            key: dotted.to_string(),
            message: "needs the key `kind`".into(),
        });
    };
    check_value(kind, Kind::Text, &join(dotted, "kind"))?;
    let name = kind.as_str().unwrap_or_default();
    let Some((_, keys)) = LOAD_KINDS.iter().find(|(k, _)| *k == name) else {
        return Err(Violation {
            key: join(dotted, "kind"),
            message: format!(
                "\"{name}\" is not a known kind: allowed {}",
                LOAD_KINDS.map(|(k, _)| format!("\"{k}\"")).join(" or ")
            ),
        });
    };
    let mut rest = t.clone();
    rest.remove("kind");
    check(&rest, keys, dotted)
}

/// The violation of an unknown key `name` (a table if its value is one), with the nearest known
/// key, or the known keys when none is near.
fn unknown(name: &str, value: &toml::Value, keys: &[Key], dotted: String) -> Violation {
    let known: Vec<&str> = keys.iter().map(|(k, _)| *k).collect();
    let near = known
        .iter()
        .map(|k| (strsim::levenshtein(name, k), *k))
        .min()
        .filter(|(d, k)| *d <= 3.max(k.len() / 3))
        .map(|(_, k)| k);
    let table = matches!(value, toml::Value::Table(_));
    let message = match (table, near) {
        (true, Some(k)) => format!("unknown table [{name}] (did you mean [{k}]?)"),
        (true, None) => format!("unknown table [{name}]; known here: {}", known.join(", ")),
        (false, Some(k)) => format!("unknown key `{name}` (did you mean `{k}`?)"),
        (false, None) => format!("unknown key `{name}`; known here: {}", known.join(", ")),
    };
    Violation {
        key: dotted,
        message,
    }
}

/// A value as a person wrote it: `4.5`, `"0.1"` shown as 0.1, `true`, `[..]`.
fn shown(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => s.clone(),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => format!("{f:?}"),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Datetime(d) => d.to_string(),
        toml::Value::Array(_) => "a list".into(),
        toml::Value::Table(_) => "a table".into(),
    }
}
