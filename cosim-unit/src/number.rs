//! How a message writes a number: as Rust shows it, but with an exponent where the plain
//! digits would run to dozens (1e308, not 309 digits; 1e-12, not a row of zeros).

/// `x` for a message: `2.5`, `-5`, `100`, `1e308`, `1.5e-9`, `NaN`, `inf`.
pub fn number_text(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-6..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordinary_numbers_as_shown_extreme_ones_with_an_exponent() {
        let cases = [
            (2.5, "2.5"),
            (-5.0, "-5"),
            (100.0, "100"),
            (0.0, "0"),
            (0.001, "0.001"),
            (1e308, "1e308"),
            (-1.7e308, "-1.7e308"),
            (1.5e-9, "1.5e-9"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        for (x, want) in cases {
            assert_eq!(number_text(x), want, "{x:?}");
        }
    }
}
