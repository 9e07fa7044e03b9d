//! Writing CSV lines: floats in their shortest form that reads back as the same double
//! (Rust's `Display` for `f64`), missing values as empty cells.

use std::fmt::{Display, Write};

/// Builds one CSV line in a reused buffer, cell by cell.
#[derive(Debug)]
pub struct CsvLine<'a> {
    line: &'a mut String,
    empty: bool,
}

impl<'a> CsvLine<'a> {
    /// Starts a new line in `buffer` (its old content is dropped).
    pub fn new(buffer: &'a mut String) -> Self {
        buffer.clear();
        Self { line: buffer, empty: true }
    }

    fn separate(&mut self) {
        if !self.empty {
            self.line.push(',');
        }
        self.empty = false;
    }

    /// Appends a cell; floats are written so that they read back as the same double.
    pub fn cell(&mut self, value: impl Display) -> &mut Self {
        self.separate();
        let _ = write!(self.line, "{value}");
        self
    }

    /// Appends a cell, empty for `None`.
    pub fn opt(&mut self, value: Option<impl Display>) -> &mut Self {
        self.separate();
        if let Some(v) = value {
            let _ = write!(self.line, "{v}");
        }
        self
    }

    /// Ends the line with a newline; returns its text.
    pub fn finish(&mut self) -> &str {
        self.line.push('\n');
        self.line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_round_trip_exactly() {
        for x in [0.1 + 0.2, 1e-300, -123456.789e10, std::f64::consts::PI, 5e-324, -0.0] {
            let mut buffer = String::new();
            let text = CsvLine::new(&mut buffer).cell(x).finish().trim_end().to_string();
            assert_eq!(text.parse::<f64>().expect("parses").to_bits(), x.to_bits());
        }
    }

    #[test]
    fn cells_are_separated_and_missing_values_empty() {
        let mut buffer = String::from("old");
        let line = CsvLine::new(&mut buffer).cell(1).opt(None::<f64>).cell("a").opt(Some(2.5)).finish().to_string();
        assert_eq!(line, "1,,a,2.5\n");
    }
}
