//! Every problem of a scenario, collected with its key, its value and the rule it breaks.

use std::fmt;

/// One broken rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub key: String,
    pub value: String,
    pub rule: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` = {}: {}", self.key, self.value, self.rule)
    }
}

/// Collects the problems of one scenario file.
#[derive(Default)]
pub(super) struct Validator {
    pub(super) problems: Vec<Problem>,
}

impl Validator {
    pub(super) fn push(&mut self, key: &str, value: impl fmt::Display, rule: &str) {
        self.problems.push(Problem {
            key: key.into(),
            value: value.to_string(),
            rule: rule.into(),
        });
    }

    pub(super) fn finite(&mut self, key: &str, x: f64) -> bool {
        if x.is_finite() {
            true
        } else {
            self.push(key, x, "must be a finite number");
            false
        }
    }

    pub(super) fn positive(&mut self, key: &str, x: f64) {
        if self.finite(key, x) && x <= 0.0 {
            self.push(key, x, "must be > 0");
        }
    }

    pub(super) fn non_negative(&mut self, key: &str, x: f64) {
        if self.finite(key, x) && x < 0.0 {
            self.push(key, x, "must be >= 0");
        }
    }
}
