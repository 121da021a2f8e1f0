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

/// A value as a problem shows it: numbers in their short form ([`crate::short`]).
pub(super) trait Shown {
    fn shown(&self) -> String;
}

impl Shown for f64 {
    fn shown(&self) -> String {
        crate::short(*self)
    }
}

macro_rules! shown_by_display {
    ($($t:ty),*) => {$(
        impl Shown for $t {
            fn shown(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
shown_by_display!(i64, u64, usize, &str, String);

impl Validator {
    pub(super) fn push(&mut self, key: &str, value: impl Shown, rule: &str) {
        self.problems.push(Problem {
            key: key.into(),
            value: value.shown(),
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
