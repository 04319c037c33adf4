//! Train/validation split by source image: crops cut from one photo (`crop001001a..f`) must land on the same
//! side, or validation measures memory instead of generalisation.

use crate::rng::SplitMix64;
use crate::{Result, TrainError};
use std::collections::BTreeMap;

/// The source-image key of a file name: the stem without extension and trailing lower-case letters
/// when what remains ends in a digit (`crop001001c.png` → `crop001001`, `person_044a.png` → `person_044`);
/// any other stem is its own key (`street.jpg` → `street`).
///
/// ```
/// assert_eq!(sunlit_train::split::source_key("crop001001c.png"), "crop001001");
/// assert_eq!(sunlit_train::split::source_key("person_044ab.png"), "person_044");
/// assert_eq!(sunlit_train::split::source_key("street.jpg"), "street");
/// ```
pub fn source_key(file_name: &str) -> &str {
    let stem = match file_name.rfind('.') {
        Some(i) if i > 0 => &file_name[..i],
        _ => file_name,
    };
    let trimmed = stem.trim_end_matches(|c: char| c.is_ascii_lowercase());
    if trimmed.ends_with(|c: char| c.is_ascii_digit()) {
        trimmed
    } else {
        stem
    }
}

/// Which side of the split an item is on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Split {
    /// Indices (into the input) of training items, ascending.
    pub train: Vec<usize>,
    /// Indices of validation items, ascending.
    pub validation: Vec<usize>,
    /// Number of distinct groups on each side: `(train, validation)`.
    pub groups: (usize, usize),
}

/// Splits items by group key: `round(fraction · groups)` whole groups (at least one when `fraction > 0` and there
/// are two groups or more, and never all of them) go to validation, chosen by `seed`. The result does not depend on the input order.
pub fn split_by_group<S: AsRef<str>>(
    keys: &[S],
    validation_fraction: f64,
    seed: u64,
) -> Result<Split> {
    if !(0.0..1.0).contains(&validation_fraction) {
        return Err(TrainError::Invalid {
            field: "validation_fraction",
            reason: format!("must be in [0, 1), got {validation_fraction}"),
        });
    }
    if keys.is_empty() {
        return Err(TrainError::Empty {
            what: "item list to split",
            hint: String::new(),
        });
    }
    let mut groups: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, k) in keys.iter().enumerate() {
        groups.entry(k.as_ref()).or_default().push(i);
    }
    let mut names: Vec<&str> = groups.keys().copied().collect();
    SplitMix64::derive(seed, 0x5B11).shuffle(&mut names);
    let n = names.len();
    let mut n_val = (validation_fraction * n as f64).round() as usize;
    if n < 2 {
        n_val = 0;
    } else if validation_fraction > 0.0 {
        n_val = n_val.clamp(1, n - 1);
    }
    let mut train = Vec::new();
    let mut validation = Vec::new();
    for (rank, name) in names.iter().enumerate() {
        let members = groups.get(name).map(Vec::as_slice).unwrap_or(&[]);
        if rank < n_val {
            validation.extend_from_slice(members);
        } else {
            train.extend_from_slice(members);
        }
    }
    train.sort_unstable();
    validation.sort_unstable();
    Ok(Split {
        train,
        validation,
        groups: (n - n_val, n_val),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_never_straddle_and_fraction_is_met() {
        let names: Vec<String> = (0..100)
            .flat_map(|g| {
                (0..(1 + g % 4)).map(move |v| format!("crop{g:06}{}.png", (b'a' + v as u8) as char))
            })
            .collect();
        let keys: Vec<&str> = names.iter().map(|n| source_key(n)).collect();
        let s = split_by_group(&keys, 0.2, 42).unwrap();
        assert_eq!(s.groups, (80, 20));
        assert_eq!(s.train.len() + s.validation.len(), names.len());
        for v in &s.validation {
            for t in &s.train {
                assert_ne!(keys[*v], keys[*t]);
            }
        }
        // Another seed gives another split; the same seed the same one, whatever the input order.
        assert_ne!(split_by_group(&keys, 0.2, 43).unwrap(), s);
        let mut rev = keys.clone();
        rev.reverse();
        let r = split_by_group(&rev, 0.2, 42).unwrap();
        let val_r: std::collections::BTreeSet<&str> =
            r.validation.iter().map(|&i| rev[i]).collect();
        let val_s: std::collections::BTreeSet<&str> =
            s.validation.iter().map(|&i| keys[i]).collect();
        assert_eq!(val_r, val_s);
    }

    #[test]
    fn edge_cases() {
        assert!(split_by_group::<&str>(&[], 0.2, 0).is_err());
        assert!(split_by_group(&["a"], 1.0, 0).is_err());
        assert!(split_by_group(&["a"], f64::NAN, 0).is_err());
        let s = split_by_group(&["a", "b"], 0.01, 0).unwrap();
        assert_eq!(s.groups, (1, 1));
        let s = split_by_group(&["a", "a"], 0.5, 0).unwrap();
        assert_eq!(s.groups, (1, 0));
        assert_eq!(source_key("abc"), "abc");
        assert_eq!(source_key(".hidden"), ".hidden");
        assert_eq!(
            source_key("img_0001.JPG"),
            "img_0001.JPG".trim_end_matches(".JPG")
        );
    }
}
