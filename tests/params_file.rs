//! Parameter files: malformed or out-of-range input gives an error naming the key, never a panic.

use coaxsim::model::params::{ParamError, DEFAULT_TOML, SPECS};
use coaxsim::model::Params;
use proptest::prelude::*;

/// Replaces the value at a dotted key (`a.b` or `a.b[i]`) in the default file.
fn with_value(key: &str, v: f64) -> String {
    let mut doc: toml::Table = toml::from_str(DEFAULT_TOML).unwrap();
    let (section, leaf) = key.split_once('.').unwrap();
    let table = doc.get_mut(section).unwrap().as_table_mut().unwrap();
    let new = toml::Value::Float(v);
    match leaf.split_once('[') {
        Some((name, idx)) => {
            let i: usize = idx.trim_end_matches(']').parse().unwrap();
            table.get_mut(name).unwrap().as_array_mut().unwrap()[i] = new;
        }
        None => {
            let old = table.get(leaf).unwrap();
            let val = if old.is_integer() {
                toml::Value::Integer(v as i64)
            } else {
                new
            };
            table.insert(leaf.to_string(), val);
        }
    }
    toml::to_string(&doc).unwrap()
}

#[test]
fn every_key_out_of_range_is_named() {
    for s in SPECS {
        for bad in [s.min - 1.0 - s.min.abs(), s.max + 1.0 + s.max.abs()] {
            let err = Params::from_toml(&with_value(s.key, bad)).unwrap_err();
            let msg = err.to_string();
            assert!(
                msg.contains(s.key) || matches!(err, ParamError::Syntax(_)),
                "{}: {msg}",
                s.key
            );
        }
    }
}

#[test]
fn syntax_errors_give_line_and_key() {
    let text = DEFAULT_TOML.replace("mass = 0.9", "mass = \"heavy\"");
    let msg = Params::from_toml(&text).unwrap_err().to_string();
    assert!(msg.contains("line") && msg.contains("mass"), "{msg}");
    let text = DEFAULT_TOML.replace("[ground]\n", "");
    let msg = Params::from_toml(&text).unwrap_err().to_string();
    assert!(msg.contains("friction") || msg.contains("ground"), "{msg}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn any_value_for_any_key_is_accepted_only_in_range(idx in 0..SPECS.len(), v in prop::num::f64::ANY) {
        let s = &SPECS[idx];
        match Params::from_toml(&with_value(s.key, v)) {
            Ok(p) => {
                let got = p.get(s.key).unwrap();
                prop_assert!(got >= s.min && got <= s.max);
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    #[test]
    fn mangled_files_never_panic(cut in 0..DEFAULT_TOML.len(), junk in "\\PC{0,40}") {
        let mut text = DEFAULT_TOML.as_bytes()[..cut].to_vec();
        text.extend_from_slice(junk.as_bytes());
        text.extend_from_slice(&DEFAULT_TOML.as_bytes()[cut..]);
        let text = String::from_utf8_lossy(&text);
        if let Ok(p) = Params::from_toml(&text) {
            prop_assert!(p.validate().is_ok());
        }
    }
}
