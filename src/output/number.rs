//! Numbers for people and for hand-edited files: a fixed number of decimals with the
//! trailing zeros (and a bare trailing point) dropped, and no `-0`.

/// `x` with at most `places` decimals: 1.2500 → "1.25", 2.0 → "2", -0.00001 → "0".
pub(crate) fn trimmed(x: f64, places: usize) -> String {
    let s = format!("{x:.places$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::trimmed;

    #[test]
    fn drops_trailing_zeros_and_negative_zero() {
        assert_eq!(trimmed(1.25, 4), "1.25");
        assert_eq!(trimmed(2.0, 3), "2");
        assert_eq!(trimmed(-0.00001, 3), "0");
        assert_eq!(trimmed(-1.23456, 3), "-1.235");
        assert_eq!(trimmed(100.0, 0), "100");
    }
}
