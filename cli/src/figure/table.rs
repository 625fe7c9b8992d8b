//! Tables of named `f64` columns, read from CSV files (`series.csv`, `continuum.csv`).

use std::error::Error as StdError;
use std::fmt;
use std::io;
use std::path::Path;

/// A table of named `f64` columns, stored column by column; missing values are NaN.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    names: Vec<String>,
    data: Vec<Vec<f64>>,
}

/// Failure to build or read a [`Table`].
#[derive(Debug)]
pub enum TableError {
    /// The file could not be read.
    Io(io::Error),
    /// The CSV could not be parsed.
    Csv(String),
    /// A cell is neither empty nor a number.
    Parse {
        /// 1-based line number in the file.
        line: u64,
        /// Column name.
        column: String,
        /// Cell text.
        value: String,
    },
    /// Columns of different lengths, or a row with more cells than the header.
    Shape(String),
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TableError::Io(e) => write!(f, "cannot read table: {e}"),
            TableError::Csv(e) => write!(f, "bad CSV: {e}"),
            TableError::Parse {
                line,
                column,
                value,
            } => {
                write!(
                    f,
                    "line {line}, column {column:?}: {value:?} is not a number"
                )
            }
            TableError::Shape(e) => write!(f, "bad table shape: {e}"),
        }
    }
}

impl StdError for TableError {
    fn source(&self) -> Option<&(dyn StdError + 'static)> {
        match self {
            TableError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl Table {
    /// A table from `(name, values)` pairs, all of the same length.
    pub fn from_columns<S: Into<String>>(columns: Vec<(S, Vec<f64>)>) -> Result<Table, TableError> {
        let mut t = Table::default();
        for (name, values) in columns {
            let name = name.into();
            if let Some(first) = t.data.first()
                && first.len() != values.len()
            {
                return Err(TableError::Shape(format!(
                    "column {name:?} has {} values, expected {}",
                    values.len(),
                    first.len()
                )));
            }
            t.names.push(name);
            t.data.push(values);
        }
        Ok(t)
    }

    /// Read a CSV file with a header row. Empty cells are NaN; `nan`, `inf` are accepted;
    /// a row shorter than the header (e.g. a line still being written) is padded with NaN.
    pub fn from_csv(path: &Path) -> Result<Table, TableError> {
        let file = std::fs::File::open(path).map_err(TableError::Io)?;
        Table::from_csv_reader(io::BufReader::new(file))
    }

    /// As [`Table::from_csv`], from any reader.
    pub fn from_csv_reader<R: io::Read>(reader: R) -> Result<Table, TableError> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(reader);
        let names: Vec<String> = rdr
            .headers()
            .map_err(|e| TableError::Csv(e.to_string()))?
            .iter()
            .map(str::to_owned)
            .collect();
        let mut data = vec![Vec::new(); names.len()];
        for record in rdr.records() {
            let record = record.map_err(|e| TableError::Csv(e.to_string()))?;
            let line = record.position().map_or(0, |p| p.line());
            if record.len() > names.len() {
                return Err(TableError::Shape(format!(
                    "line {line} has {} cells, the header {}",
                    record.len(),
                    names.len()
                )));
            }
            if record.iter().all(str::is_empty) {
                continue; // blank line
            }
            for (j, column) in data.iter_mut().enumerate() {
                let cell = record.get(j).unwrap_or("");
                let v = if cell.is_empty() {
                    f64::NAN
                } else {
                    cell.parse::<f64>().map_err(|_| TableError::Parse {
                        line,
                        column: names[j].clone(),
                        value: cell.to_owned(),
                    })?
                };
                column.push(v);
            }
        }
        Ok(Table { names, data })
    }

    /// The values of column `name` (the first, if the name is repeated).
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|j| self.data[j].as_slice())
    }

    /// Column names in order.
    pub fn column_names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_from_csv_reads_gaps_and_truncated_rows() {
        let csv = "t, sigma_xx ,sigma_zz\n0,1,2\n0.5,,3\n1.0,nan,4\n\n1.5,7\n";
        let t = Table::from_csv_reader(csv.as_bytes()).unwrap();
        assert_eq!(t.column_names(), ["t", "sigma_xx", "sigma_zz"]);
        assert_eq!(t.n_rows(), 4);
        assert_eq!(t.column("t").unwrap(), [0.0, 0.5, 1.0, 1.5]);
        let sxx = t.column("sigma_xx").unwrap();
        assert_eq!(sxx[0], 1.0);
        assert!(sxx[1].is_nan() && sxx[2].is_nan());
        assert_eq!(sxx[3], 7.0);
        assert!(t.column("sigma_zz").unwrap()[3].is_nan());
        assert!(t.column("nope").is_none());

        let err = Table::from_csv_reader("t,a\n0,x\n".as_bytes()).unwrap_err();
        assert!(
            matches!(&err, TableError::Parse { line: 2, column, value } if column == "a" && value == "x"),
            "{err}"
        );
        assert!(matches!(
            Table::from_csv_reader("t\n0,1\n".as_bytes()),
            Err(TableError::Shape(_))
        ));
        assert!(matches!(
            Table::from_columns(vec![("a", vec![1.0]), ("b", vec![])]),
            Err(TableError::Shape(_))
        ));

        let dir = std::env::temp_dir().join(format!("shearcell-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        std::fs::write(&path, csv).unwrap();
        assert_eq!(
            Table::from_csv(&path).unwrap().column("t").unwrap(),
            [0.0, 0.5, 1.0, 1.5]
        );
        assert!(matches!(
            Table::from_csv(&dir.join("missing.csv")),
            Err(TableError::Io(_))
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
