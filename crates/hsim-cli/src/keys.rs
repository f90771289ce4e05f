//! Dotted key paths into TOML documents (`controller.omega`, `obstacles[1].center`): how
//! scenario errors are located and how sweeps and the benchmark set keys.

/// One step of a key path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// An array index.
    Idx(usize),
}

/// Splits `key` into its steps; None if it is not a dotted key.
pub fn parse(key: &str) -> Option<Vec<Seg>> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() {
            return None;
        }
        out.push(Seg::Key(name.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']')?;
            if !rest.starts_with('[') {
                return None;
            }
            out.push(Seg::Idx(rest[1..close].parse().ok()?));
            rest = &rest[close + 1..];
        }
    }
    Some(out)
}

/// Sets `key` in `table` to `value`, creating tables on the way; array elements must exist.
pub fn set(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let segs = parse(key).ok_or_else(|| format!("`{key}` is not a dotted key"))?;
    let mut root = toml::Value::Table(std::mem::take(table));
    let r = set_in(&mut root, &segs, value, key);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    r
}

fn set_in(
    cur: &mut toml::Value,
    segs: &[Seg],
    value: toml::Value,
    key: &str,
) -> Result<(), String> {
    let Some((first, rest)) = segs.split_first() else {
        return Err(format!("`{key}` is empty"));
    };
    let slot = match first {
        Seg::Key(k) => {
            let t = cur
                .as_table_mut()
                .ok_or_else(|| format!("`{key}`: `{k}` is not inside a table"))?;
            if rest.is_empty() {
                t.insert(k.clone(), value);
                return Ok(());
            }
            t.entry(k.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        }
        Seg::Idx(i) => {
            let a = cur
                .as_array_mut()
                .ok_or_else(|| format!("`{key}`: not an array at [{i}]"))?;
            let len = a.len();
            a.get_mut(*i)
                .ok_or_else(|| format!("`{key}`: index {i} out of range (length {len})"))?
        }
    };
    if rest.is_empty() {
        *slot = value;
        return Ok(());
    }
    set_in(slot, rest, value, key)
}

/// 1-based line of byte `offset` in `text`.
pub fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dotted_keys_set_nested_tables_and_array_elements() {
        let mut t: toml::Table =
            toml::from_str("[a]\nb = 1\n[[obs]]\nc = [0.0, 0.0]\n[[obs]]\nc = [1.0, 1.0]\n")
                .unwrap();
        set(&mut t, "a.b", toml::Value::Integer(2)).unwrap();
        set(&mut t, "x.y", toml::Value::Float(0.5)).unwrap();
        let v = toml::Value::Array(vec![toml::Value::Float(2.0), toml::Value::Float(3.0)]);
        set(&mut t, "obs[1].c", v).unwrap();
        assert_eq!(t["a"]["b"].as_integer(), Some(2));
        assert_eq!(t["x"]["y"].as_float(), Some(0.5));
        assert_eq!(t["obs"][1]["c"][1].as_float(), Some(3.0));
        assert!(set(&mut t, "obs[5].c", toml::Value::Integer(0)).is_err());
        assert!(set(&mut t, "a.b.c", toml::Value::Integer(0)).is_err());
        assert_eq!(parse("a..b"), None);
        assert_eq!(line_of("a\nb\nc", 2), 2);
    }
}
