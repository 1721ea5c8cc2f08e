//! One table builder: cells are strings the caller has formatted (units and
//! digits are the caller's business); the layout is this module's.

use std::fmt::Write as _;

/// A table with a header row.
#[derive(Debug, Clone, Default)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headings.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Table {
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row; missing cells are left empty, extra cells are kept.
    pub fn row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) -> &mut Self {
        self.rows.push(cells.into_iter().map(Into::into).collect());
        self
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    fn columns(&self) -> usize {
        self.rows
            .iter()
            .map(Vec::len)
            .chain(std::iter::once(self.header.len()))
            .max()
            .unwrap_or(0)
    }

    /// GitHub Markdown: `| a | b |`, a `|---|` rule, one line per row, each line
    /// ending in a newline.
    pub fn markdown(&self) -> String {
        let n = self.columns();
        let mut s = String::new();
        let line = |s: &mut String, cells: &[String]| {
            s.push('|');
            for i in 0..n {
                let _ = write!(s, " {} |", cells.get(i).map_or("", String::as_str));
            }
            s.push('\n');
        };
        line(&mut s, &self.header);
        s.push('|');
        for _ in 0..n {
            s.push_str("---|");
        }
        s.push('\n');
        for r in &self.rows {
            line(&mut s, r);
        }
        s
    }

    /// Aligned text for a terminal: the first column left-aligned, the others
    /// right-aligned, columns two spaces apart; no trailing newline.
    pub fn text(&self) -> String {
        let n = self.columns();
        let width = |i: usize| {
            std::iter::once(&self.header)
                .chain(&self.rows)
                .filter_map(|r| r.get(i))
                .map(|c| c.chars().count())
                .max()
                .unwrap_or(0)
        };
        let widths: Vec<usize> = (0..n).map(width).collect();
        let lines: Vec<String> = std::iter::once(&self.header)
            .chain(&self.rows)
            .map(|cells| {
                let mut s = String::new();
                for (i, w) in widths.iter().enumerate() {
                    let c = cells.get(i).map_or("", String::as_str);
                    if i == 0 {
                        let _ = write!(s, "{c:<w$}");
                    } else {
                        let _ = write!(s, "  {c:>w$}");
                    }
                }
                s.trim_end().to_string()
            })
            .collect();
        lines.join("\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_has_a_rule_per_column_and_one_line_per_row() {
        let mut t = Table::new(["metric", "smc"]);
        t.row(["RMS e_y (m)", "12.5"]);
        assert_eq!(
            t.markdown(),
            "| metric | smc |\n|---|---|\n| RMS e_y (m) | 12.5 |\n"
        );
    }

    #[test]
    fn text_aligns_numbers_right_and_names_left() {
        let mut t = Table::new(["name", "n"]);
        t.row(["a", "100"]).row(["longer", "1"]);
        assert_eq!(t.text(), "name      n\na       100\nlonger    1");
    }

    #[test]
    fn short_rows_are_padded_with_empty_cells() {
        let mut t = Table::new(["a", "b"]);
        t.row(["x"]);
        assert_eq!(t.markdown(), "| a | b |\n|---|---|\n| x |  |\n");
    }
}
