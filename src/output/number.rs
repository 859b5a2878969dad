//! Text for people: numbers with a fixed number of decimals, the trailing zeros (and a
//! bare trailing point) dropped and no `-0`; and input echoed safely.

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

/// `text` as it may be echoed to a terminal: control characters (ESC, NUL, newlines…)
/// escaped as Rust does (`\u{1b}`, `\0`, `\n`), and cut to `max_chars` characters with a
/// trailing `…` (a 50 MB field is not printed whole).
pub fn printable(text: &str, max_chars: usize) -> String {
    let mut out = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == max_chars {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_debug());
        } else {
            out.push(c);
        }
    }
    out
}

/// How many characters of an input value messages echo.
pub const ECHO_CHARS: usize = 80;

#[cfg(test)]
mod tests {
    use super::{printable, trimmed};

    #[test]
    fn control_characters_are_escaped_and_long_text_cut() {
        assert_eq!(printable("desk\u{1b}[2J\0\nx", 80), "desk\\u{1b}[2J\\0\\nx");
        assert_eq!(printable("Büro", 80), "Büro");
        let long = "9".repeat(10_000);
        let p = printable(&long, 80);
        assert_eq!(p.chars().count(), 81);
        assert!(p.ends_with('…'));
    }

    #[test]
    fn drops_trailing_zeros_and_negative_zero() {
        assert_eq!(trimmed(1.25, 4), "1.25");
        assert_eq!(trimmed(2.0, 3), "2");
        assert_eq!(trimmed(-0.00001, 3), "0");
        assert_eq!(trimmed(-1.23456, 3), "-1.235");
        assert_eq!(trimmed(100.0, 0), "100");
    }
}
