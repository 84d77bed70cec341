//! Adhesion conditions: named Polach parameter sets.
//!
//! | name | k_A | k_S | μ0 | A | B \[s/m\] | provenance |
//! |---|---|---|---|---|---|---|
//! | `dry` | 1.00 | 0.40 | 0.55 | 0.40 | 0.60 | Polach, Wear 258 (2005), Table 2 |
//! | `wet` | 0.30 | 0.10 | 0.30 | 0.40 | 0.20 | Polach, Wear 258 (2005), Table 2 |
//! | `low` | 0.10 | 0.03 | 0.10 | 0.40 | 0.20 | **project assumption** |
//! | `very-low` | 0.05 | 0.015 | 0.05 | 0.40 | 0.20 | **project assumption** |
//!
//! The paper's own low and very-low sets are in its reference \[15\], which the project does
//! not have. The two assumed sets follow the usual railway reading (low adhesion ≈ μ
//! 0.05–0.1 from leaf film, very low < 0.05) with a proportionally reduced initial slope.
//! Note that with these sets `very-low` gives exactly half the force of `low` at every
//! creepage below saturation of the friction term (both k's and μ0 halve, A and B equal):
//! magnitudes alone cannot tell the two apart from a doubled irregularity.
//!
//! User sets are TOML tables under `[conditions.<name>]` with the keys of
//! [`PolachParams`] and an optional `source`; unknown keys are rejected.
//!
//! ```toml
//! [conditions.leaf-film]
//! k_a = 0.08
//! k_s = 0.02
//! mu_0 = 0.07
//! limit_friction_ratio = 0.4
//! friction_decay_s_per_m = 0.2
//! source = "our own calibration, 2026"
//! ```

use crate::creep::{Polach, PolachParams};
use crate::error::ContactError;
use serde::Deserialize;
use std::collections::BTreeMap;

/// A named adhesion condition with its Polach parameters and their provenance.
#[derive(Debug, Clone, PartialEq)]
pub struct AdhesionCondition {
    name: String,
    params: PolachParams,
    source: String,
}

impl AdhesionCondition {
    /// A validated condition. `name`: lower-case letters, digits and '-'.
    pub fn new(name: &str, params: PolachParams, source: &str) -> Result<Self, ContactError> {
        check_name(name)?;
        params.check().map_err(|e| ContactError::InCondition {
            condition: name.to_string(),
            source: Box::new(e),
        })?;
        Ok(Self {
            name: name.to_string(),
            params,
            source: source.to_string(),
        })
    }
    /// The condition's name, e.g. `very-low`.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Its Polach parameters.
    pub fn params(&self) -> &PolachParams {
        &self.params
    }
    /// Where the parameters come from.
    pub fn source(&self) -> &str {
        &self.source
    }
    /// The creep law of this condition.
    pub fn law(&self) -> Polach {
        // Parameters were validated on construction.
        Polach::new_prevalidated(self.params)
    }
}

fn check_name(name: &str) -> Result<(), ContactError> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
        && !name.starts_with('-');
    if ok {
        Ok(())
    } else {
        Err(ContactError::InvalidConditionName {
            name: name.to_string(),
        })
    }
}

/// The four built-in presets, in order of decreasing adhesion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Preset {
    /// Dry rail (Polach 2005).
    Dry,
    /// Wet rail (Polach 2005).
    Wet,
    /// Low adhesion (project assumption).
    Low,
    /// Very low adhesion (project assumption).
    VeryLow,
}

impl Preset {
    /// All presets, from the best adhesion to the worst.
    pub const ALL: [Preset; 4] = [Preset::Dry, Preset::Wet, Preset::Low, Preset::VeryLow];

    /// The preset's name as used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Dry => "dry",
            Preset::Wet => "wet",
            Preset::Low => "low",
            Preset::VeryLow => "very-low",
        }
    }

    /// Index 0 (dry) … 3 (very low).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The preset of a name, if it is one.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The preset's Polach parameters.
    pub fn params(self) -> PolachParams {
        let (k_a, k_s, mu_0, a, b) = match self {
            Preset::Dry => (1.00, 0.40, 0.55, 0.40, 0.60),
            Preset::Wet => (0.30, 0.10, 0.30, 0.40, 0.20),
            Preset::Low => (0.10, 0.03, 0.10, 0.40, 0.20),
            Preset::VeryLow => (0.05, 0.015, 0.05, 0.40, 0.20),
        };
        PolachParams {
            k_a,
            k_s,
            mu_0,
            limit_friction_ratio: a,
            friction_decay_s_per_m: b,
        }
    }

    /// Where the preset's values come from.
    pub fn source(self) -> &'static str {
        match self {
            Preset::Dry | Preset::Wet => "Polach, Wear 258 (2005) 992-1000",
            Preset::Low | Preset::VeryLow => {
                "project assumption (the paper's ref. [15] values are not available)"
            }
        }
    }

    /// The preset as a condition.
    pub fn condition(self) -> AdhesionCondition {
        AdhesionCondition {
            name: self.name().to_string(),
            params: self.params(),
            source: self.source().to_string(),
        }
    }
}

/// A set of named conditions: the presets, plus any loaded from TOML (which may override a
/// preset of the same name).
#[derive(Debug, Clone, PartialEq)]
pub struct AdhesionSet {
    conditions: Vec<AdhesionCondition>,
}

impl Default for AdhesionSet {
    fn default() -> Self {
        Self::presets()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSet {
    conditions: BTreeMap<String, FileConditionStrict>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileConditionStrict {
    k_a: f64,
    k_s: f64,
    mu_0: f64,
    limit_friction_ratio: f64,
    friction_decay_s_per_m: f64,
    #[serde(default)]
    source: Option<String>,
}

impl AdhesionSet {
    /// The four presets.
    pub fn presets() -> Self {
        Self {
            conditions: Preset::ALL.iter().map(|p| p.condition()).collect(),
        }
    }

    /// Parses a TOML document of conditions (see the module docs) and adds them to the set,
    /// replacing conditions of the same name. Nothing is added if any condition is invalid.
    pub fn merge_toml(&mut self, text: &str) -> Result<(), ContactError> {
        let file: FileSet = toml::from_str(text).map_err(|e| ContactError::Toml {
            message: e.to_string(),
        })?;
        let mut parsed = Vec::with_capacity(file.conditions.len());
        for (name, c) in file.conditions {
            let params = PolachParams {
                k_a: c.k_a,
                k_s: c.k_s,
                mu_0: c.mu_0,
                limit_friction_ratio: c.limit_friction_ratio,
                friction_decay_s_per_m: c.friction_decay_s_per_m,
            };
            let source = c.source.unwrap_or_else(|| "user file".to_string());
            parsed.push(AdhesionCondition::new(&name, params, &source)?);
        }
        for c in parsed {
            self.insert(c);
        }
        Ok(())
    }

    /// Adds or replaces a condition.
    pub fn insert(&mut self, condition: AdhesionCondition) {
        match self
            .conditions
            .iter_mut()
            .find(|c| c.name == condition.name)
        {
            Some(slot) => *slot = condition,
            None => self.conditions.push(condition),
        }
    }

    /// The condition of that name, or an error listing the known names.
    pub fn get(&self, name: &str) -> Result<&AdhesionCondition, ContactError> {
        self.conditions
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| ContactError::UnknownCondition {
                name: name.to_string(),
                known: self.names().join(", "),
            })
    }

    /// The names, presets first, then user conditions in the order they were added.
    pub fn names(&self) -> Vec<&str> {
        self.conditions.iter().map(|c| c.name.as_str()).collect()
    }

    /// All conditions.
    pub fn iter(&self) -> impl Iterator<Item = &AdhesionCondition> {
        self.conditions.iter()
    }
}
