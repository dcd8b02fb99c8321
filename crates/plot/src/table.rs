//! The column table read from a simulator `run.csv` file.

use std::collections::HashMap;
use std::fs::File;
use std::path::Path;

use crate::PlotError;

/// The columns of a simulator `run.csv` file, in the order the simulator writes them
/// (defined once, by the writer: [`hydrohil_sim::COLUMNS`]).
///
/// [`RunTable`] finds columns by name, so files with extra or reordered columns are read too.
pub const RUN_CSV_COLUMNS: [&str; 28] = hydrohil_sim::COLUMNS;

/// A numeric table with named columns, one row per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTable {
    /// Where the table came from, for error messages (a file path or "in-memory table").
    origin: String,
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    index: HashMap<String, usize>,
    len: usize,
}

impl RunTable {
    /// Reads a CSV file with a header row and one numeric row per sample.
    ///
    /// Fields are trimmed; `NaN` (any case), `inf` and `-inf` are accepted. Errors name the
    /// file, and for bad data the line number, the column and the offending value.
    pub fn from_csv_path(path: &Path) -> Result<RunTable, PlotError> {
        let file = File::open(path).map_err(|source| PlotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let origin = path.display().to_string();
        let csv_err = |source: csv::Error| {
            let line = source.position().map(|p| p.line());
            if source.is_io_error() {
                if let csv::ErrorKind::Io(source) = source.into_kind() {
                    return PlotError::Io {
                        path: path.to_path_buf(),
                        source,
                    };
                }
                unreachable!("is_io_error() implies ErrorKind::Io");
            }
            PlotError::Csv {
                path: path.to_path_buf(),
                line,
                source,
            }
        };

        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(std::io::BufReader::new(file));

        let headers = reader.headers().map_err(csv_err)?.clone();
        if headers.is_empty() || (headers.len() == 1 && headers[0].is_empty()) {
            return Err(PlotError::NoHeader {
                path: path.to_path_buf(),
            });
        }
        let names: Vec<String> = headers.iter().map(str::to_string).collect();
        let mut table = RunTable::empty(origin, names)?;

        let mut record = csv::StringRecord::new();
        loop {
            match reader.read_record(&mut record) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => return Err(csv_err(e)),
            }
            let line = record.position().map(|p| p.line()).unwrap_or(0);
            // Tolerate blank lines (csv already skips empty ones; a line of only spaces trims to one empty field).
            if record.len() == 1 && record[0].is_empty() {
                continue;
            }
            if record.len() != table.names.len() {
                return Err(PlotError::FieldCount {
                    origin: table.origin.clone(),
                    line,
                    expected: table.names.len(),
                    found: record.len(),
                });
            }
            for (i, field) in record.iter().enumerate() {
                let value = parse_value(field).ok_or_else(|| PlotError::BadValue {
                    origin: table.origin.clone(),
                    line,
                    column: table.names[i].clone(),
                    value: field.to_string(),
                })?;
                table.columns[i].push(value);
            }
            table.len += 1;
        }
        Ok(table)
    }

    /// Builds a table from column names and rows of samples (each row has one value per name).
    pub fn from_columns(names: &[&str], rows: &[Vec<f64>]) -> Result<RunTable, PlotError> {
        let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
        let mut table = RunTable::empty("in-memory table".to_string(), names)?;
        for (r, row) in rows.iter().enumerate() {
            if row.len() != table.names.len() {
                return Err(PlotError::FieldCount {
                    origin: table.origin.clone(),
                    line: r as u64 + 1,
                    expected: table.names.len(),
                    found: row.len(),
                });
            }
            for (col, &v) in table.columns.iter_mut().zip(row) {
                col.push(v);
            }
        }
        table.len = rows.len();
        Ok(table)
    }

    fn empty(origin: String, names: Vec<String>) -> Result<RunTable, PlotError> {
        let mut index = HashMap::with_capacity(names.len());
        for (i, name) in names.iter().enumerate() {
            if index.insert(name.clone(), i).is_some() {
                return Err(PlotError::DuplicateColumn {
                    origin,
                    name: name.clone(),
                });
            }
        }
        Ok(RunTable {
            origin,
            columns: vec![Vec::new(); names.len()],
            names,
            index,
            len: 0,
        })
    }

    /// The values of the column with this header name, one per sample.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.index.get(name).map(|&i| self.columns[i].as_slice())
    }

    /// The number of samples (rows).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the table has no samples.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The column names, in file order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.names.iter().map(String::as_str)
    }

    /// Where the table came from: the file path, or "in-memory table".
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The named columns, in the order asked, or an error naming every absent one.
    pub fn require<'a>(&'a self, names: &[&str]) -> Result<Vec<&'a [f64]>, PlotError> {
        let missing: Vec<String> = names
            .iter()
            .filter(|n| !self.index.contains_key(**n))
            .map(|n| n.to_string())
            .collect();
        if !missing.is_empty() {
            return Err(PlotError::MissingColumns {
                origin: self.origin.clone(),
                missing,
            });
        }
        Ok(names
            .iter()
            .map(|n| self.column(n).expect("checked above"))
            .collect())
    }
}

/// Parses one field: any `f64` literal Rust accepts (including `NaN`, `inf`), case-insensitively for NaN.
fn parse_value(field: &str) -> Option<f64> {
    field.parse::<f64>().ok()
}
