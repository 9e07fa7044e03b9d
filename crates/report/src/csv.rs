//! Writing CSV cells: floats in their shortest form that reads back as the same double,
//! missing values as empty cells.

use std::fmt::Write;

/// Appends `x` so that parsing the text gives back exactly `x` (Rust's shortest round-trip
/// formatting).
pub fn push_f64(line: &mut String, x: f64) {
    let _ = write!(line, "{x}");
}

/// Appends `x`, or nothing for `None`.
pub fn push_opt(line: &mut String, x: Option<f64>) {
    if let Some(x) = x {
        push_f64(line, x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_round_trip_exactly() {
        for x in [0.1 + 0.2, 1e-300, -123456.789e10, std::f64::consts::PI, 5e-324] {
            let mut s = String::new();
            push_f64(&mut s, x);
            assert_eq!(s.parse::<f64>().expect("parses"), x);
        }
    }
}
