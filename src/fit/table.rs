//! A recording as CSV text: a header line naming the columns, then one row of comma-separated
//! values per sample. Lines starting with `#` and blank lines are skipped anywhere; columns are
//! found by name, so their order and any extra columns do not matter. Only the columns asked
//! for are parsed, so a column of text elsewhere in the file is harmless.

use super::FitError;

/// The parsed header and the raw rows, each with its 1-based line number in the text.
#[derive(Debug, Clone)]
pub struct Table<'a> {
    names: Vec<&'a str>,
    header_line: usize,
    rows: Vec<(usize, Vec<&'a str>)>,
}

/// A numeric column: its values and the line each came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The column's name as the header gives it.
    pub name: String,
    /// The values, one per row.
    pub values: Vec<f64>,
    /// The 1-based line of each value.
    pub lines: Vec<usize>,
}

impl<'a> Table<'a> {
    /// Splits `text` into header and rows. Refuses text without a header, a header with an
    /// empty or repeated name, and rows whose width differs from the header's.
    pub fn parse(text: &'a str) -> Result<Self, FitError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let Some((header_line, header)) = lines.next() else {
            return Err(FitError::Csv {
                line: 1,
                reason: "no header: the file has no lines other than comments".into(),
            });
        };
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        for (i, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(FitError::Csv {
                    line: header_line,
                    reason: format!("header field {} is empty", i + 1),
                });
            }
            if names[..i].contains(n) {
                return Err(FitError::Csv {
                    line: header_line,
                    reason: format!("column '{n}' is named twice in the header"),
                });
            }
        }
        let mut rows = Vec::new();
        for (line, l) in lines {
            let fields: Vec<&str> = l.split(',').map(str::trim).collect();
            if fields.len() != names.len() {
                return Err(FitError::Csv {
                    line,
                    reason: format!(
                        "{} fields where the header (line {header_line}) has {}",
                        fields.len(),
                        names.len()
                    ),
                });
            }
            rows.push((line, fields));
        }
        Ok(Table {
            names,
            header_line,
            rows,
        })
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The header's line number.
    pub fn header_line(&self) -> usize {
        self.header_line
    }

    /// Whether the header names `name`.
    pub fn has(&self, name: &str) -> bool {
        self.names.contains(&name)
    }

    /// The column `name` parsed as finite numbers. Refuses a missing column and names the line
    /// of the first value that is not a finite number.
    pub fn column(&self, name: &str) -> Result<Column, FitError> {
        let Some(j) = self.names.iter().position(|n| *n == name) else {
            return Err(FitError::MissingColumn(name.into(), self.names.join(",")));
        };
        let mut values = Vec::with_capacity(self.rows.len());
        let mut lines = Vec::with_capacity(self.rows.len());
        for (line, fields) in &self.rows {
            let raw = fields[j];
            let v: f64 = raw.parse().map_err(|_| FitError::Value {
                line: *line,
                column: name.into(),
                reason: format!("'{raw}' is not a number"),
            })?;
            if !v.is_finite() {
                return Err(FitError::Value {
                    line: *line,
                    column: name.into(),
                    reason: format!("{raw} is not a finite number"),
                });
            }
            values.push(v);
            lines.push(*line);
        }
        Ok(Column {
            name: name.into(),
            values,
            lines,
        })
    }
}

impl Column {
    /// Refuses the first value below `min`, naming its line.
    pub fn at_least(self, min: f64, what: &str) -> Result<Self, FitError> {
        if let Some(k) = self.values.iter().position(|v| *v < min) {
            return Err(FitError::Value {
                line: self.lines[k],
                column: self.name.clone(),
                reason: format!("{} is negative: {what}", self.values[k]),
            });
        }
        Ok(self)
    }
}

impl Column {
    /// The sample time, s, of a time column: refuses fewer than two samples and any step that
    /// differs from the first by more than 0.1 % (or is not forward), naming its line.
    pub fn sample_time(&self) -> Result<f64, FitError> {
        let t = &self.values;
        if t.len() < 2 {
            return Err(FitError::IllPosed(format!(
                "{} samples: a time series needs at least two",
                t.len()
            )));
        }
        let dt = t[1] - t[0];
        if dt.is_nan() || dt <= 0.0 {
            return Err(FitError::Value {
                line: self.lines[1],
                column: self.name.clone(),
                reason: format!("time does not advance ({} after {})", t[1], t[0]),
            });
        }
        for k in 2..t.len() {
            let step = t[k] - t[k - 1];
            if (step - dt).abs() > 1e-3 * dt {
                return Err(FitError::Value {
                    line: self.lines[k],
                    column: self.name.clone(),
                    reason: format!(
                        "not uniformly sampled: a step of {step} s after steps of {dt} s (lines {}–{}); resample it first",
                        self.lines[0],
                        self.lines[k - 1]
                    ),
                });
            }
        }
        Ok(dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_order_and_extra_columns() {
        let t = Table::parse("# made by hand\nthrust, note ,rpm\n\n1.5,a,1000\n# mid\n2,b,2000\n")
            .unwrap();
        assert_eq!(t.len(), 2);
        let rpm = t.column("rpm").unwrap();
        assert_eq!(rpm.values, vec![1000.0, 2000.0]);
        assert_eq!(rpm.lines, vec![4, 6]);
        assert!(t.column("note").is_err());
    }

    #[test]
    fn refusals_name_the_line_and_column() {
        let e = Table::parse("rpm,thrust\n1,2\n3\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 3: 1 fields where the header (line 1) has 2"
        );
        let t = Table::parse("rpm,thrust\n1,2\nNaN,3\n").unwrap();
        assert_eq!(
            t.column("rpm").unwrap_err().to_string(),
            "line 3, column rpm: NaN is not a finite number"
        );
        let t = Table::parse("rpm,thrust\n1,2\n-3,3\n").unwrap();
        let e = t
            .column("rpm")
            .unwrap()
            .at_least(0.0, "rotor speeds are ≥ 0");
        assert_eq!(
            e.unwrap_err().to_string(),
            "line 3, column rpm: -3 is negative: rotor speeds are ≥ 0"
        );
        assert!(matches!(
            t.column("torque"),
            Err(FitError::MissingColumn(..))
        ));
        assert!(Table::parse("# only\n\n").is_err());
        assert!(Table::parse("a,a\n1,2\n").is_err());
        let t = Table::parse("t,y\n0,1\n0.5,1\n1.0,1\n1.7,1\n").unwrap();
        let e = t.column("t").unwrap().sample_time().unwrap_err();
        assert!(
            e.to_string()
                .starts_with("line 5, column t: not uniformly sampled"),
            "{e}"
        );
    }
}
