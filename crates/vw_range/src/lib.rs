//! The range rules config values are checked against, each written once with its message.
//! A check returns a [`RangeError`] naming the field, the value as given and the rule;
//! every crate maps it into its own config error (`From`), keeping that crate's wording
//! around the rule's.

use std::fmt;

/// A rule a value must meet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Finite and strictly positive.
    Positive,
    /// Finite and not negative.
    NonNegative,
    /// In `[0, 1]` (so finite).
    Unit,
}

impl Rule {
    /// What the rule asks, as the error messages say it.
    pub fn reason(self) -> &'static str {
        match self {
            Self::Positive => "must be finite and > 0",
            Self::NonNegative => "must be finite and >= 0",
            Self::Unit => "must be in [0, 1]",
        }
    }

    /// Whether `v` meets the rule.
    pub fn holds(self, v: f64) -> bool {
        match self {
            Self::Positive => v.is_finite() && v > 0.0,
            Self::NonNegative => v.is_finite() && v >= 0.0,
            Self::Unit => (0.0..=1.0).contains(&v),
        }
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.reason())
    }
}

/// A value outside its rule.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid `{field}` = {value}: {rule}")]
pub struct RangeError {
    /// The field as the config names it (dotted where the crate's messages are).
    pub field: String,
    /// The value, printed in its own type (`0.3` for an `f32`, not its `f64` widening).
    pub value: String,
    /// The rule it broke.
    pub rule: Rule,
}

/// A float a rule can check: `f32` or `f64`.
pub trait Real: Copy + fmt::Display + Into<f64> {}
impl Real for f32 {}
impl Real for f64 {}

/// `field = v` checked against `rule`.
pub fn check<T: Real>(rule: Rule, field: &str, v: T) -> Result<(), RangeError> {
    if rule.holds(v.into()) {
        Ok(())
    } else {
        Err(RangeError {
            field: field.to_string(),
            value: v.to_string(),
            rule,
        })
    }
}

/// `field = v` is finite and > 0.
pub fn positive<T: Real>(field: &str, v: T) -> Result<(), RangeError> {
    check(Rule::Positive, field, v)
}

/// `field = v` is finite and >= 0.
pub fn non_negative<T: Real>(field: &str, v: T) -> Result<(), RangeError> {
    check(Rule::NonNegative, field, v)
}

/// `field = v` is in `[0, 1]`.
pub fn unit<T: Real>(field: &str, v: T) -> Result<(), RangeError> {
    check(Rule::Unit, field, v)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn each_rule_takes_its_range_and_refuses_the_rest() {
        let cases: [(Rule, &[f64], &[f64]); 3] = [
            (
                Rule::Positive,
                &[1e-9, 1.0, 1e30],
                &[0.0, -1.0, f64::NAN, f64::INFINITY],
            ),
            (
                Rule::NonNegative,
                &[0.0, 2.5],
                &[-1e-9, f64::NAN, f64::INFINITY],
            ),
            (
                Rule::Unit,
                &[0.0, 0.5, 1.0],
                &[-0.1, 1.01, f64::NAN, f64::INFINITY],
            ),
        ];
        for (rule, good, bad) in cases {
            assert!(good.iter().all(|&v| rule.holds(v)), "{rule:?}");
            assert!(bad.iter().all(|&v| !rule.holds(v)), "{rule:?}");
        }
    }

    #[test]
    fn an_error_names_the_field_the_value_in_its_own_type_and_the_rule() {
        let e = unit("ppo.gamma", 1.5f32).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid `ppo.gamma` = 1.5: must be in [0, 1]"
        );
        let e = positive("weight", -0.3f32).unwrap_err();
        assert_eq!(e.value, "-0.3", "not the f64 widening -0.30000001192092896");
        assert_eq!(e.rule, Rule::Positive);
        assert_eq!(non_negative("x", f64::NAN).unwrap_err().value, "NaN");
        assert!(positive("x", 2.0f64).is_ok());
    }
}
