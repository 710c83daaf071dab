//! Quantities with units: `22.85 mm`, `309 g`, `0.39 kg m^2`, `1e8 N/m`, `20 deg`,
//! `1500 rpm`.
//!
//! A small parser written for this project: the unit crates tried (`uom`) reject forms
//! gear data is written in (`22.85mm`, `100 N/mm`, `kg m^2`) and cost much compile time.
//!
//! Grammar: a number, then an optional unit expression. Factors are separated by spaces,
//! `*`, `.` or `·`; everything after a `/` is in the denominator (`N m/rad`); powers are
//! written `^2`, `^-1`, `²` or `³`. Units: `m`, `g`, `s`, `N`, `Pa`, `J`, `Hz` with the SI
//! prefixes `G M k c m u µ n`; and `rad`, `deg` (`°`), `rev`, `rpm`, `min`, `h`.
//! Angles are tracked as a dimension so that `rpm` and `rad/s` are speeds while `Hz` is
//! not an angular speed.
//!
//! Limits: a quantity is at most [`MAX_QUANTITY_CHARS`] characters long, a power lies
//! within `±`[`MAX_POWER`], and a value whose SI conversion is not a finite double is
//! refused by [`convert`]. Parsing takes time linear in the length of the text.

use std::f64::consts::PI;

/// The longest quantity string read, in characters. The longest real one is a few dozen
/// characters (`"0.000390 kg mm^2"`); 1000 leaves room for any spacing and digits while
/// keeping every message that quotes the text short.
pub const MAX_QUANTITY_CHARS: usize = 1000;

/// The largest power of one unit factor, in absolute value (`m^10`). Gear data needs
/// powers up to 3 (`kg m^2`, `N m/rad`, `m^3`).
pub const MAX_POWER: i32 = 10;

/// Exponents of kg, m, s and rad.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Dim {
    /// Mass exponent.
    pub kg: i32,
    /// Length exponent.
    pub m: i32,
    /// Time exponent.
    pub s: i32,
    /// Angle exponent.
    pub rad: i32,
}

impl Dim {
    const fn new(kg: i32, m: i32, s: i32, rad: i32) -> Dim {
        Dim { kg, m, s, rad }
    }

    /// `self + sign * o`, or `None` when an exponent overflows.
    fn add(self, o: Dim, sign: i32) -> Option<Dim> {
        let term = |a: i32, b: i32| a.checked_add(b.checked_mul(sign)?);
        Some(Dim::new(
            term(self.kg, o.kg)?,
            term(self.m, o.m)?,
            term(self.s, o.s)?,
            term(self.rad, o.rad)?,
        ))
    }

    /// `self * p`, or `None` when an exponent overflows.
    fn pow(self, p: i32) -> Option<Dim> {
        Some(Dim::new(
            self.kg.checked_mul(p)?,
            self.m.checked_mul(p)?,
            self.s.checked_mul(p)?,
            self.rad.checked_mul(p)?,
        ))
    }

    /// The same dimension without its angle exponent.
    pub fn without_angle(self) -> Dim {
        Dim { rad: 0, ..self }
    }
}

/// A parsed quantity: its value in SI units and its dimension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantity {
    /// Value in SI units (rad for angles).
    pub value: f64,
    /// Dimension.
    pub dim: Dim,
    /// True when the text had no unit at all (a bare number, SI by convention).
    pub bare: bool,
}

const NONE: Dim = Dim::new(0, 0, 0, 0);
const ANGLE: Dim = Dim::new(0, 0, 0, 1);

fn base_unit(name: &str) -> Option<(f64, Dim)> {
    Some(match name {
        "m" => (1.0, Dim::new(0, 1, 0, 0)),
        "g" => (1e-3, Dim::new(1, 0, 0, 0)),
        "s" => (1.0, Dim::new(0, 0, 1, 0)),
        "N" => (1.0, Dim::new(1, 1, -2, 0)),
        "Pa" => (1.0, Dim::new(1, -1, -2, 0)),
        "J" => (1.0, Dim::new(1, 2, -2, 0)),
        "Hz" => (1.0, Dim::new(0, 0, -1, 0)),
        _ => return None,
    })
}

fn plain_unit(name: &str) -> Option<(f64, Dim)> {
    Some(match name {
        "rad" => (1.0, ANGLE),
        "deg" | "°" => (PI / 180.0, ANGLE),
        "rev" => (2.0 * PI, ANGLE),
        "rpm" => (2.0 * PI / 60.0, Dim::new(0, 0, -1, 1)),
        "min" => (60.0, Dim::new(0, 0, 1, 0)),
        "Nm" => (1.0, Dim::new(1, 2, -2, 0)),
        "h" => (3600.0, Dim::new(0, 0, 1, 0)),
        "1" => (1.0, NONE),
        _ => return None,
    })
}

fn prefix(p: &str) -> Option<f64> {
    Some(match p {
        "G" => 1e9,
        "M" => 1e6,
        "k" => 1e3,
        "c" => 1e-2,
        "m" => 1e-3,
        "u" | "µ" | "μ" => 1e-6,
        "n" => 1e-9,
        _ => return None,
    })
}

fn atom(name: &str) -> Result<(f64, Dim), String> {
    if let Some(u) = plain_unit(name).or_else(|| base_unit(name)) {
        return Ok(u);
    }
    // Every prefix is one character.
    if let Some(first) = name.chars().next() {
        let (p, rest) = name.split_at(first.len_utf8());
        if let (Some(f), Some((v, d))) = (prefix(p), base_unit(rest)) {
            return Ok((f * v, d));
        }
    }
    Err(format!("unknown unit '{name}'"))
}

fn factor(token: &str) -> Result<(f64, Dim), String> {
    let (name, power) = if let Some((n, p)) = token.split_once('^') {
        let digits = p.strip_prefix(['+', '-']).unwrap_or(p);
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(format!("bad power '^{p}' in '{token}'"));
        }
        let power = p
            .parse::<i32>()
            .ok()
            .filter(|k| (-MAX_POWER..=MAX_POWER).contains(k))
            .ok_or_else(|| {
                format!(
                    "power '^{p}' in '{token}' is out of range: a unit's power lies from -{MAX_POWER} to {MAX_POWER}"
                )
            })?;
        (n, power)
    } else if let Some(n) = token.strip_suffix('²') {
        (n, 2)
    } else if let Some(n) = token.strip_suffix('³') {
        (n, 3)
    } else {
        (token, 1)
    };
    let (v, d) = atom(name)?;
    // |power| <= MAX_POWER keeps both finite: the largest factor is (1e9)^10.
    let d = d
        .pow(power)
        .ok_or_else(|| format!("the power of '{token}' overflows"))?;
    Ok((v.powi(power), d))
}

/// `Some(k)` when `v` is `10^k` (the SI prefixes and their powers, and g as 10^-3 kg).
/// A factor lies within `(1e9)^±MAX_POWER`, so `|k| <= 90` here.
fn power_of_ten(v: f64) -> Option<i32> {
    let k = v.log10().round();
    (k.abs() <= 300.0 && (10f64.powi(k as i32) - v).abs() <= 1e-12 * v).then_some(k as i32)
}

/// The number written as `text` times `10^exp10`, rounded once: `22.85 mm` is the double
/// nearest 0.02285, which neither `22.85 * 0.001` nor `22.85 / 1000` gives. `None` when
/// the exponent does not fit an `i32` (the caller then scales the parsed number).
fn shifted(text: &str, exp10: i32) -> Option<f64> {
    let clean = text.replace('_', "");
    let (mantissa, exp) = match clean.find(['e', 'E']) {
        Some(i) => (&clean[..i], clean[i + 1..].parse::<i32>().ok()?),
        None => (&clean[..], 0),
    };
    format!("{mantissa}e{}", exp.checked_add(exp10)?)
        .parse()
        .ok()
}

/// The states of [`number_length`]'s scanner of Rust's float syntax
/// `[+-]? (digits | digits '.' digits? | '.' digits) ([eE] [+-]? digits)?`.
#[derive(Clone, Copy, PartialEq)]
enum Scan {
    Start,
    Sign,
    /// Digits before any point (accepting).
    Integer,
    /// A point with no digit before it.
    LonePoint,
    /// After the point (accepting).
    Fraction,
    /// After `e`.
    Exponent,
    /// After `e` and its sign.
    ExponentSign,
    /// Exponent digits (accepting).
    ExponentDigits,
}

/// The length in bytes of the longest prefix of `text` that is a float once its `_` are
/// removed (trailing `_` included), or `None`. One pass: linear in the text.
fn number_length(text: &str) -> Option<usize> {
    let mut state = Scan::Start;
    let mut longest = None;
    for (i, c) in text.char_indices() {
        if c == '_' {
            if longest.is_some_and(|end| end == i) {
                longest = Some(i + 1);
            }
            continue;
        }
        state = match (state, c) {
            (Scan::Start, '+' | '-') => Scan::Sign,
            (Scan::Start | Scan::Sign | Scan::Integer, '0'..='9') => Scan::Integer,
            (Scan::Start | Scan::Sign, '.') => Scan::LonePoint,
            (Scan::Integer, '.') => Scan::Fraction,
            (Scan::LonePoint | Scan::Fraction, '0'..='9') => Scan::Fraction,
            (Scan::Integer | Scan::Fraction, 'e' | 'E') => Scan::Exponent,
            (Scan::Exponent, '+' | '-') => Scan::ExponentSign,
            (Scan::Exponent | Scan::ExponentSign | Scan::ExponentDigits, '0'..='9') => {
                Scan::ExponentDigits
            }
            _ => break,
        };
        if matches!(state, Scan::Integer | Scan::Fraction | Scan::ExponentDigits) {
            longest = Some(i + c.len_utf8());
        }
    }
    longest
}

/// Splits a leading number off `text`: the longest prefix that parses as a float, as
/// `(value, the number as written, the rest)` (the rest holds the unit, if any).
pub fn split_number(text: &str) -> Option<(f64, &str, &str)> {
    let k = number_length(text)?;
    let (head, rest) = text.split_at(k);
    let v = head.replace('_', "").parse::<f64>().ok()?;
    Some((v, head, rest))
}

/// Parses `"<number> <unit expression>"` into SI.
///
/// The value may overflow to infinity (`"1e400 m"`); [`convert`] refuses it.
pub fn parse(text: &str) -> Result<Quantity, String> {
    let t = text.trim();
    if t.len() > MAX_QUANTITY_CHARS {
        let n = t.chars().count();
        if n > MAX_QUANTITY_CHARS {
            return Err(format!(
                "a quantity is at most {MAX_QUANTITY_CHARS} characters long; this one has {n}"
            ));
        }
    }
    let (number, number_text, rest) =
        split_number(t).ok_or_else(|| format!("'{text}' does not start with a number"))?;
    if rest.starts_with('.') && rest[1..].starts_with(|c: char| c.is_ascii_digit()) {
        return Err(format!("'{t}': a number has at most one decimal point"));
    }
    let rest = rest.trim();
    if rest.is_empty() {
        return Ok(Quantity {
            value: number,
            dim: NONE,
            bare: true,
        });
    }
    let mut parts = rest.splitn(3, '/');
    let num = parts.next().unwrap_or("");
    let den = parts.next();
    if parts.next().is_some() {
        return Err(format!(
            "'{rest}': write at most one '/' (everything after it is the denominator)"
        ));
    }
    let mut exp10 = 0i32;
    let mut factor_product = 1.0;
    let mut dim = NONE;
    for (side, sign) in [(Some(num), 1), (den, -1)] {
        let Some(side) = side else { continue };
        let tokens: Vec<&str> = side
            .split(|c: char| c.is_whitespace() || matches!(c, '*' | '·' | '.'))
            .filter(|s| !s.is_empty())
            .collect();
        if tokens.is_empty() && sign == -1 {
            return Err(format!("'{rest}': nothing after '/'"));
        }
        for tok in tokens {
            let (v, d) = factor(tok)?;
            let overflow = || format!("'{rest}': the unit expression overflows");
            match power_of_ten(v) {
                Some(k) => exp10 = exp10.checked_add(sign * k).ok_or_else(overflow)?,
                None => {
                    factor_product = if sign > 0 {
                        factor_product * v
                    } else {
                        factor_product / v
                    }
                }
            }
            dim = dim.add(d, sign).ok_or_else(overflow)?;
        }
    }
    let value =
        shifted(number_text, exp10).unwrap_or_else(|| number * 10f64.powi(exp10)) * factor_product;
    Ok(Quantity {
        value,
        dim,
        bare: false,
    })
}

/// The physical kinds of the gearbox file's fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// m (`mm`, `cm`, ...).
    Length,
    /// kg (`g`, `kg`).
    Mass,
    /// kg m².
    Inertia,
    /// N/m.
    Stiffness,
    /// N.
    Force,
    /// N m.
    Torque,
    /// s.
    Time,
    /// Hz (a frequency, not an angular speed).
    Frequency,
    /// N m/rad.
    TorsionalStiffness,
    /// An angle, rad (`deg`, `rad`).
    Angle,
    /// An angular speed, rad/s (`rpm`, `rad/s`; `Hz` is read as revolutions per second).
    Speed,
    /// A pressure or an elastic modulus, Pa (`GPa`, `MPa`).
    Pressure,
    /// A pure number.
    Number,
}

impl Kind {
    /// Every kind.
    pub const ALL: [Kind; 13] = [
        Kind::Length,
        Kind::Mass,
        Kind::Inertia,
        Kind::Stiffness,
        Kind::Force,
        Kind::Torque,
        Kind::Time,
        Kind::Frequency,
        Kind::TorsionalStiffness,
        Kind::Angle,
        Kind::Speed,
        Kind::Pressure,
        Kind::Number,
    ];

    /// The kind whose SI dimension is `d`, if one is.
    pub fn of_dim(d: Dim) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.dim() == d)
    }

    /// The SI unit and some accepted examples, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Kind::Length => "a length (SI: m; e.g. \"22.85 mm\")",
            Kind::Mass => "a mass (SI: kg; e.g. \"309 g\")",
            Kind::Inertia => "a moment of inertia (SI: kg m^2; e.g. \"0.39 kg m^2\")",
            Kind::Stiffness => "a stiffness (SI: N/m; e.g. \"1e8 N/m\")",
            Kind::Force => "a force (SI: N; e.g. \"200 N\")",
            Kind::Torque => "a torque (SI: N m; e.g. \"100 N m\")",
            Kind::Time => "a time (SI: s; e.g. \"2 s\")",
            Kind::Frequency => "a frequency (SI: Hz; e.g. \"51.2 kHz\")",
            Kind::TorsionalStiffness => "a torsional stiffness (SI: N m/rad; e.g. \"2e7 N m/rad\")",
            Kind::Angle => "an angle (SI: rad; e.g. \"20 deg\")",
            Kind::Speed => "a speed (SI: rad/s; e.g. \"1500 rpm\")",
            Kind::Pressure => "a pressure or elastic modulus (SI: Pa; e.g. \"206 GPa\")",
            Kind::Number => "a plain number",
        }
    }

    /// The SI unit of the kind (`N m/rad`), `1` for a plain number.
    pub fn si_unit(self) -> &'static str {
        match self {
            Kind::Length => "m",
            Kind::Mass => "kg",
            Kind::Inertia => "kg m^2",
            Kind::Stiffness => "N/m",
            Kind::Force => "N",
            Kind::Torque => "N m",
            Kind::Time => "s",
            Kind::Frequency => "Hz",
            Kind::TorsionalStiffness => "N m/rad",
            Kind::Angle => "rad",
            Kind::Speed => "rad/s",
            Kind::Pressure => "Pa",
            Kind::Number => "1",
        }
    }

    fn dim(self) -> Dim {
        match self {
            Kind::Length => Dim::new(0, 1, 0, 0),
            Kind::Mass => Dim::new(1, 0, 0, 0),
            Kind::Inertia => Dim::new(1, 2, 0, 0),
            Kind::Stiffness => Dim::new(1, 0, -2, 0),
            Kind::Force => Dim::new(1, 1, -2, 0),
            Kind::Torque => Dim::new(1, 2, -2, 0),
            Kind::Time => Dim::new(0, 0, 1, 0),
            Kind::Frequency => Dim::new(0, 0, -1, 0),
            Kind::Pressure => Dim::new(1, -1, -2, 0),
            Kind::TorsionalStiffness => Dim::new(1, 2, -2, -1),
            Kind::Angle => ANGLE,
            Kind::Speed => Dim::new(0, 0, -1, 1),
            Kind::Number => NONE,
        }
    }
}

/// True when `q` has a unit (it is not a bare number) that [`convert`] accepts for `kind`.
pub fn has_unit_of(q: &Quantity, kind: Kind) -> bool {
    let want = kind.dim();
    !q.bare
        && match kind {
            Kind::Speed => q.dim == want || q.dim == Dim::new(0, 0, -1, 0),
            Kind::TorsionalStiffness => q.dim == want || q.dim == want.without_angle(),
            _ => q.dim == want,
        }
}

/// Converts a quantity to the SI value of a field of the given kind, or says why not.
///
/// Angles count as a dimension: a length is not `mm deg`. A torsional stiffness may be
/// written `N m/rad` or `N m`. A speed in `Hz` is read as revolutions per second. The
/// result is always finite: infinity, NaN and values that overflow in SI are refused.
pub fn convert(q: &Quantity, kind: Kind) -> Result<f64, String> {
    let value = if q.bare {
        q.value
    } else {
        if !has_unit_of(q, kind) {
            return Err(format!("wrong unit: expected {}", kind.describe()));
        }
        if kind == Kind::Speed && q.dim != kind.dim() {
            q.value * 2.0 * PI
        } else {
            q.value
        }
    };
    if value.is_finite() {
        Ok(value)
    } else if q.bare {
        Err("must be a finite number".into())
    } else {
        Err(format!(
            "must be a finite number: in SI units ({}) it overflows the largest double, about 1.8e308",
            kind.si_unit()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn si(text: &str, kind: Kind) -> f64 {
        convert(&parse(text).unwrap(), kind).unwrap()
    }

    #[test]
    fn decimal_values_with_prefixes_round_to_the_nearest_double() {
        assert_eq!(si("22.85 mm", Kind::Length), 0.02285);
        assert_eq!(si("309 g", Kind::Mass), 0.309);
        assert_eq!(si("45.85 mm", Kind::Length), 0.04585);
        assert_eq!(si("390 kg mm^2", Kind::Inertia), 0.00039);
    }

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-300), "{a} vs {b}");
    }

    #[test]
    fn gear_data_forms() {
        close(si("22.85 mm", Kind::Length), 0.02285);
        close(si("22.85mm", Kind::Length), 0.02285);
        close(si("309 g", Kind::Mass), 0.309);
        close(si("0.39 kg m^2", Kind::Inertia), 0.39);
        close(si("0.39 kg.m^2", Kind::Inertia), 0.39);
        close(si("0.39 kg·m²", Kind::Inertia), 0.39);
        close(si("390 kg mm^2", Kind::Inertia), 390e-6);
        close(si("1e8 N/m", Kind::Stiffness), 1e8);
        close(si("100 N/mm", Kind::Stiffness), 1e5);
        close(si("100 N/um", Kind::Stiffness), 1e8);
        close(si("20 deg", Kind::Angle), 20f64.to_radians());
        close(si("20°", Kind::Angle), 20f64.to_radians());
        close(si("1500 rpm", Kind::Speed), 1500.0 * 2.0 * PI / 60.0);
        close(si("25 Hz", Kind::Speed), 50.0 * PI);
        close(si("157 rad/s", Kind::Speed), 157.0);
        close(si("2.5e9 N m/rad", Kind::TorsionalStiffness), 2.5e9);
        close(si("2.5e9 N m", Kind::TorsionalStiffness), 2.5e9);
        assert!(convert(&parse("2.5e9 N/m").unwrap(), Kind::TorsionalStiffness).is_err());
        close(si("1_000 N/m", Kind::Stiffness), 1000.0);
        close(si("7", Kind::Mass), 7.0);
    }

    #[test]
    fn wrong_or_unknown_units_are_refused() {
        assert!(convert(&parse("3 mm").unwrap(), Kind::Mass)
            .unwrap_err()
            .contains("expected a mass"));
        assert!(convert(&parse("20 rad/s").unwrap(), Kind::Angle).is_err());
        assert!(parse("3 furlong")
            .unwrap_err()
            .contains("unknown unit 'furlong'"));
        assert!(parse("mm")
            .unwrap_err()
            .contains("does not start with a number"));
        assert!(parse("3 N/m/s").is_err());
        assert!(parse("3 m^x").unwrap_err().contains("bad power"));
    }

    /// The splitter as first written (quadratic: it re-parses every prefix), kept as the
    /// reference the linear one must agree with.
    fn split_number_reference(text: &str) -> Option<(f64, &str, &str)> {
        let end = text
            .char_indices()
            .take_while(|(_, c)| {
                c.is_ascii_digit() || matches!(c, '.' | '+' | '-' | 'e' | 'E' | '_')
            })
            .map(|(i, c)| i + c.len_utf8())
            .last()?;
        (1..=end).rev().find_map(|k| {
            let head = text[..k].replace('_', "");
            head.parse::<f64>()
                .ok()
                .map(|v| (v, &text[..k], &text[k..]))
        })
    }

    #[test]
    fn the_linear_number_splitter_agrees_with_the_reference_on_every_short_string() {
        // Every string of up to 5 characters over the characters a number is made of, plus
        // one that ends it: about 100 000 strings.
        let alphabet = ['1', '0', '.', '+', '-', 'e', 'E', '_', ' ', 'm'];
        let mut count = 0;
        for len in 0..=5u32 {
            for code in 0..alphabet.len().pow(len) {
                let mut c = code;
                let text: String = (0..len)
                    .map(|_| {
                        let ch = alphabet[c % alphabet.len()];
                        c /= alphabet.len();
                        ch
                    })
                    .collect();
                let got = split_number(&text);
                let want = split_number_reference(&text);
                match (got, want) {
                    (None, None) => {}
                    (Some((a, ah, ar)), Some((b, bh, br))) => {
                        assert!(a == b || a.is_nan() && b.is_nan(), "'{text}': {a} vs {b}");
                        assert_eq!((ah, ar), (bh, br), "'{text}'");
                    }
                    (got, want) => panic!("'{text}': {got:?} vs {want:?}"),
                }
                count += 1;
            }
        }
        assert_eq!(count, 111_111);
        // Forms the alphabet above does not reach.
        for text in ["1.e5 m", "-.5e-3_ mm", "1_000.000_1e0_1 N", "007", "1e5e5"] {
            assert_eq!(split_number(text), split_number_reference(text), "{text}");
        }
    }

    #[test]
    fn parsing_is_linear_in_the_length_of_the_text() {
        // 1 MB of "1eee..." or "1.1.1...": refused at once by the length limit, and a
        // value just under the limit is read in one pass (the reference splitter took
        // 8.6 s on 400 kB).
        for unit in ["e", ".1", "0"] {
            let long = format!("1{} mm", unit.repeat(1_000_000));
            let start = std::time::Instant::now();
            let err = parse(&long).unwrap_err();
            assert!(
                err.contains("a quantity is at most 1000 characters long; this one has"),
                "{err}"
            );
            assert!(start.elapsed().as_secs_f64() < 1.0, "{:?}", start.elapsed());
        }
        let start = std::time::Instant::now();
        for _ in 0..1000 {
            let just_under = format!("1{} mm", "0".repeat(MAX_QUANTITY_CHARS - 4));
            assert_eq!(just_under.chars().count(), MAX_QUANTITY_CHARS);
            assert!(parse(&just_under).is_ok());
            let eee = format!("1{}", "e".repeat(MAX_QUANTITY_CHARS - 1));
            assert!(parse(&eee).unwrap_err().contains("unknown unit"));
        }
        assert!(start.elapsed().as_secs_f64() < 5.0, "{:?}", start.elapsed());
    }

    #[test]
    fn the_length_limit_counts_characters_after_trimming() {
        let padded = format!("  1{} mm  ", "0".repeat(MAX_QUANTITY_CHARS - 4));
        assert!(parse(&padded).is_ok());
        // 'µ' is two bytes: the limit is in characters.
        let micro = format!("1 {}m", "µ".repeat(MAX_QUANTITY_CHARS - 3));
        assert_eq!(micro.chars().count(), MAX_QUANTITY_CHARS);
        assert!(parse(&micro).unwrap_err().contains("unknown unit"));
        let over = format!("1{} mm", "0".repeat(MAX_QUANTITY_CHARS - 3));
        assert_eq!(
            parse(&over).unwrap_err(),
            "a quantity is at most 1000 characters long; this one has 1001"
        );
    }

    #[test]
    fn a_decimal_exponent_that_overflows_is_refused_with_a_clear_message() {
        for (text, kind, unit) in [
            ("1e2147483647 km", Kind::Length, "m"),
            ("1e2147483647 kN m", Kind::Torque, "N m"),
            ("1e400 N/m", Kind::Stiffness, "N/m"),
            ("1e99999999999999 g", Kind::Mass, "kg"),
            ("1e308 Hz", Kind::Speed, "rad/s"),
            ("1e300 GN m/rad", Kind::TorsionalStiffness, "N m/rad"),
            ("-1e2147483647 mm", Kind::Length, "m"),
        ] {
            let err = convert(&parse(text).unwrap(), kind).unwrap_err();
            assert_eq!(
                err,
                format!("must be a finite number: in SI units ({unit}) it overflows the largest double, about 1.8e308"),
                "{text}"
            );
        }
        // Underflow is zero, which the sign rules of the fields then judge.
        assert_eq!(si("1e-2147483648 km", Kind::Length), 0.0);
        assert_eq!(si("0e2147483647 km", Kind::Length), 0.0);
        // Just inside the range.
        close(si("1e305 km", Kind::Length), 1e308);
        assert_eq!(si("1e-2147483645 mm", Kind::Length), 0.0);
    }

    #[test]
    fn bare_non_finite_numbers_are_refused() {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let q = Quantity {
                value: v,
                dim: Dim::default(),
                bare: true,
            };
            assert_eq!(
                convert(&q, Kind::Mass).unwrap_err(),
                "must be a finite number"
            );
        }
    }

    #[test]
    fn powers_are_bounded() {
        for text in [
            "1 N^2000000000",
            "1 N^2147483648",
            "1 N^-99999999999999999999",
            "1 kg^-2147483648",
            "0.02285 m^2147483647 m^2147483647 m^3",
            "1 m^11",
            "1 m^-11",
        ] {
            let err = parse(text).unwrap_err();
            assert!(
                err.contains("is out of range: a unit's power lies from -10 to 10"),
                "{text}: {err}"
            );
        }
        assert_eq!(
            parse("1 N^2000000000").unwrap_err(),
            "power '^2000000000' in 'N^2000000000' is out of range: a unit's power lies from -10 to 10"
        );
        close(si("1 m^10 m^-9", Kind::Length), 1.0);
        close(si("1 Gm^10/Gm^9", Kind::Length), 1e9);
        close(si("1 m^+2 kg", Kind::Inertia), 1.0);
        assert!(parse("1 m^").unwrap_err().contains("bad power '^'"));
        assert!(parse("1 m^+").unwrap_err().contains("bad power '^+'"));
        assert!(parse("1 m^2x").unwrap_err().contains("bad power '^2x'"));
    }

    #[test]
    fn many_factors_cannot_overflow_the_dimension() {
        // Within the length limit, at most about 200 factors of power 10: far from i32.
        let many = format!("1 {}", "m^10 ".repeat(190));
        let q = parse(&many).unwrap();
        assert_eq!(q.dim.m, 1900);
        assert!(q.value == 1.0);
        let err = convert(&q, Kind::Length).unwrap_err();
        assert!(err.contains("wrong unit"), "{err}");
        // Prefixed factors overflow the value, which convert refuses.
        let big = format!("1 {}/{}", "Gs^10 ".repeat(40), "Gs^10 ".repeat(40));
        close(si(&big, Kind::Number), 1.0);
        let big = format!("1 {}", "Gm^10 ".repeat(100));
        assert!(convert(&parse(&big).unwrap(), Kind::Number).is_err());
    }

    #[test]
    fn a_second_decimal_point_is_refused() {
        for text in ["1.1.1 mm", "1..5 mm", "22.85.1mm", "1.1.1.1.1"] {
            assert!(
                parse(text)
                    .unwrap_err()
                    .contains("a number has at most one decimal point"),
                "{text}"
            );
        }
        // A point between the number and a unit still separates factors.
        close(si("0.39 kg.m^2", Kind::Inertia), 0.39);
        close(si("2.kg", Kind::Mass), 2.0);
    }

    #[test]
    fn torque_per_radian_has_the_dimension_of_energy_without_angle() {
        let q = parse("2 N m/rad").unwrap();
        assert_eq!(q.dim.without_angle(), Dim::new(1, 2, -2, 0));
    }
}
