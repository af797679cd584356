//! Numbers as messages show them.

/// `v` as an error message shows it: plainly where that is short, in exponent form where
/// plain digits would run to hundreds (1e308 is 309 digits, 1e-300 302).
pub fn shown(v: f64) -> String {
    let plain = v == 0.0 || !v.is_finite() || (1e-3..1e9).contains(&v.abs());
    if plain { v.to_string() } else { format!("{v:e}") }
}

#[cfg(test)]
mod tests {
    use super::shown;

    #[test]
    fn absurd_numbers_are_shown_in_exponent_form_and_the_rest_plainly() {
        for (v, want) in [
            (1e308, "1e308"),
            (-1e308, "-1e308"),
            (1e-300, "1e-300"),
            (2.5e9, "2.5e9"),
            (0.0005, "5e-4"),
            (3.0, "3"),
            (-20.0, "-20"),
            (0.001, "0.001"),
            (123456.5, "123456.5"),
            (0.0, "0"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(shown(v), want, "{v}");
        }
    }
}
