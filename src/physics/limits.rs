//! The allowed range of a parameter, in the unit of its scene key: one form for every range
//! rule of clutchsim. A [`Limit`] knows its key, its two ends (open, closed, free, or the value
//! of another key) and says itself in words (`0 < shoe_mass_kg <= 10`, `>= 0`). The clutch's
//! limits are below; the gearbox's are [`super::gearbox`]'s; those of keys that only scenes
//! have live with their tables in `scene/`.

use crate::units::fmt_num;

/// One end of a range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// No bound on this side.
    Free,
    /// The value must be strictly beyond this.
    Open(f64),
    /// The value may equal this.
    Closed(f64),
    /// Strictly beyond another key's value: (its value, its key).
    OpenAt(f64, &'static str),
    /// Up to and including another key's value: (its value, its key).
    ClosedAt(f64, &'static str),
}

impl Bound {
    /// The bound's value and whether it may be equalled, without its words.
    fn value(self) -> Option<(f64, bool)> {
        match self {
            Bound::Free => None,
            Bound::Open(x) | Bound::OpenAt(x, _) => Some((x, false)),
            Bound::Closed(x) | Bound::ClosedAt(x, _) => Some((x, true)),
        }
    }

    /// (the value, whether it may be equalled, how it is written).
    fn parts(self) -> Option<(f64, bool, String)> {
        let (x, closed) = self.value()?;
        let words = match self {
            Bound::OpenAt(_, key) | Bound::ClosedAt(_, key) => format!("{key} = {}", fmt_num(x)),
            _ => fmt_num(x),
        };
        Some((x, closed, words))
    }
}

/// A range for one named parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// The scene key.
    pub key: &'static str,
    /// Lower end.
    pub low: Bound,
    /// Upper end.
    pub high: Bound,
}

/// A value outside its [`Limit`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key} = {} is out of range: allowed {allowed}", fmt_num(*value))]
pub struct OutOfRange {
    /// The scene key.
    pub key: &'static str,
    /// The value, in the key's unit.
    pub value: f64,
    /// The range in words.
    pub allowed: String,
}

impl Limit {
    /// The range `low` to `high` of `key`.
    pub const fn new(key: &'static str, low: Bound, high: Bound) -> Limit {
        Limit { key, low, high }
    }

    /// Whether `v` is finite and inside the range.
    pub fn allows(&self, v: f64) -> bool {
        // Checked for every value of every scene (and of every design of a sweep): the bounds'
        // words are formatted only for a refusal.
        let lo = match self.low.value() {
            None => true,
            Some((x, true)) => v >= x,
            Some((x, false)) => v > x,
        };
        let hi = match self.high.value() {
            None => true,
            Some((x, true)) => v <= x,
            Some((x, false)) => v < x,
        };
        v.is_finite() && lo && hi
    }

    /// The range in words, e.g. `0 < shoe_mass_kg <= 10`, `ambient_c = 25 < lining_max_c <=
    /// 1000` or `>= 0`.
    pub fn allowed(&self) -> String {
        let low = self
            .low
            .parts()
            .map(|(_, closed, a)| (if closed { "<=" } else { "<" }, a));
        let high = self
            .high
            .parts()
            .map(|(_, closed, b)| (if closed { "<=" } else { "<" }, b));
        match (low, high) {
            (Some((op, a)), Some((hop, b))) => format!("{a} {op} {} {hop} {b}", self.key),
            (Some((op, a)), None) => format!("{} {a}", if op == "<" { ">" } else { ">=" }),
            (None, Some((op, b))) => format!("{op} {b}"),
            (None, None) => "any finite value".into(),
        }
    }

    /// `Ok(value)` when it is allowed, else the error naming this key.
    pub fn check(&self, value: f64) -> Result<f64, OutOfRange> {
        if self.allows(value) {
            Ok(value)
        } else {
            Err(OutOfRange {
                key: self.key,
                value,
                allowed: self.allowed(),
            })
        }
    }
}

use Bound::{Closed, Open};

const fn limit(key: &'static str, low: Bound, high: Bound) -> Limit {
    Limit::new(key, low, high)
}

/// n, shoes.
pub const SHOES: Limit = limit("shoes", Closed(2.0), Closed(12.0));
/// m, kg: from a gram to 10 kg.
pub const SHOE_MASS_KG: Limit = limit("shoe_mass_kg", Closed(1e-3), Closed(10.0));
/// F_pre, N.
pub const SPRING_PRELOAD_N: Limit = limit("spring_preload_n", Closed(0.0), Closed(1e5));
/// k, N/mm.
pub const SPRING_RATE_N_PER_MM: Limit = limit("spring_rate_n_per_mm", Closed(0.0), Closed(1e5));
/// The smallest geometry scale.
pub const GEO_SCALE_MIN: f64 = 0.5;
/// The largest geometry scale.
pub const GEO_SCALE_MAX: f64 = 2.0;
/// Geometry scale.
pub const GEO_SCALE: Limit = limit("geo_scale", Closed(GEO_SCALE_MIN), Closed(GEO_SCALE_MAX));
/// μ_d (μ_s has the cross rule μ_d <= μ_s <= 2).
pub const MU_DYNAMIC: Limit = limit("mu_dynamic", Closed(0.01), Closed(2.0));
/// Upper end of μ_s.
pub const MU_MAX: f64 = 2.0;
/// θ1, deg (θ2 has the cross rule θ1 < θ2 <= 180).
pub const LINING_START_DEG: Limit = limit("lining_start_deg", Closed(0.0), Open(180.0));
/// Upper end of θ2, deg.
pub const LINING_END_MAX_DEG: f64 = 180.0;
/// F_rbr, N.
pub const RUBBER_BLOCK_FORCE_N: Limit = limit("rubber_block_force_n", Closed(0.0), Closed(1e4));
/// The carrier's hub and plate, kg·m².
pub const CARRIER_INERTIA_KG_M2: Limit = limit("carrier_inertia_kg_m2", Closed(0.0), Closed(1.0));
/// The drum, kg·m².
pub const DRUM_INERTIA_KG_M2: Limit = limit("drum_inertia_kg_m2", Closed(0.0), Closed(1.0));

/// A length of the clutch that must be there, mm: from 0.01 mm to a metre.
pub const fn length(key: &'static str) -> Limit {
    limit(key, Closed(0.01), Closed(1000.0))
}

/// A length of the clutch that may be zero, mm: up to a metre.
pub const fn length_or_zero(key: &'static str) -> Limit {
    limit(key, Closed(0.0), Closed(1000.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_range_allows_its_ends_as_they_are_written() {
        // Closed ends admit the end itself, open ones do not, on both sides.
        let l = limit("x", Closed(1.0), Open(2.0));
        assert!(l.allows(1.0) && !l.allows(1.0 - 1e-12));
        assert!(l.allows(2.0 - 1e-12) && !l.allows(2.0));
        let m = limit("x", Open(1.0), Closed(2.0));
        assert!(!m.allows(1.0) && m.allows(1.0 + 1e-12));
        assert!(m.allows(2.0) && !m.allows(2.0 + 1e-12));
        assert!(!l.allows(f64::NAN) && !l.allows(f64::INFINITY));
        let free = limit("x", Bound::Free, Bound::Free);
        assert!(free.allows(-1e300) && !free.allows(f64::NEG_INFINITY));
        let named = limit(
            "y",
            Bound::OpenAt(25.0, "ambient_c"),
            Bound::ClosedAt(3.0, "t_mm"),
        );
        assert!(!named.allows(25.0) && !named.allows(3.5));
    }

    #[test]
    fn a_range_says_itself_in_words() {
        assert_eq!(SHOE_MASS_KG.allowed(), "0.001 <= shoe_mass_kg <= 10");
        assert_eq!(limit("k", Open(0.0), Bound::Free).allowed(), "> 0");
        assert_eq!(limit("k", Closed(0.0), Bound::Free).allowed(), ">= 0");
        assert_eq!(limit("k", Bound::Free, Open(5.0)).allowed(), "< 5");
        assert_eq!(
            limit("k", Bound::Free, Bound::Free).allowed(),
            "any finite value"
        );
        assert_eq!(
            limit(
                "lining_max_c",
                Bound::OpenAt(30.0, "ambient_c"),
                Closed(1000.0)
            )
            .allowed(),
            "ambient_c = 30 < lining_max_c <= 1000"
        );
        let e = SHOE_MASS_KG.check(0.0).expect_err("below");
        assert_eq!(
            e.to_string(),
            "shoe_mass_kg = 0 is out of range: allowed 0.001 <= shoe_mass_kg <= 10"
        );
        assert_eq!(SHOE_MASS_KG.check(0.1), Ok(0.1));
    }
}
