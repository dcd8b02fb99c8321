//! Error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong while reading a run table or drawing a figure.
///
/// Every message names the file (or the in-memory table) concerned and what is wrong with it.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },

    /// The CSV parser rejected the file (e.g. invalid UTF-8 or broken quoting).
    #[error("{}{}: malformed CSV: {source}", path.display(), line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Csv {
        /// The file concerned.
        path: PathBuf,
        /// The line where the parser stopped, when known.
        line: Option<u64>,
        /// The underlying parser error.
        #[source]
        source: csv::Error,
    },

    /// The file has no header row.
    #[error("{}: empty file, expected a header row naming the columns", path.display())]
    NoHeader {
        /// The file concerned.
        path: PathBuf,
    },

    /// A field is not a number.
    #[error("{origin}, line {line}, column `{column}`: bad value {value:?} (expected a number, NaN allowed)")]
    BadValue {
        /// The file (or table) concerned.
        origin: String,
        /// 1-based line number in the file (or 1-based row number, header excluded, for in-memory tables).
        line: u64,
        /// The name of the column.
        column: String,
        /// The offending text.
        value: String,
    },

    /// A data row has a different number of fields than the header.
    #[error("{origin}, line {line}: {found} field(s), but the header has {expected} column(s)")]
    FieldCount {
        /// The file (or table) concerned.
        origin: String,
        /// 1-based line number in the file (or 1-based row number for in-memory tables).
        line: u64,
        /// Number of columns named by the header.
        expected: usize,
        /// Number of fields found on the line.
        found: usize,
    },

    /// Two columns share a name.
    #[error("{origin}: column `{name}` appears more than once in the header")]
    DuplicateColumn {
        /// The file (or table) concerned.
        origin: String,
        /// The repeated name.
        name: String,
    },

    /// Columns needed for the figure are absent.
    #[error("{origin}: missing column(s) {}", missing.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", "))]
    MissingColumns {
        /// The file (or table) concerned.
        origin: String,
        /// The names of all the missing columns.
        missing: Vec<String>,
    },

    /// The table has no samples, so there is nothing to plot.
    #[error("{origin}: no samples (the table has a header but no data rows)")]
    NoSamples {
        /// The file (or table) concerned.
        origin: String,
    },

    /// The output path has an extension other than `.png` or `.svg`.
    #[error("{}: unsupported output format {}; use a .png or .svg file name", path.display(), extension.as_deref().map(|e| format!("`.{e}`")).unwrap_or_else(|| "(no extension)".to_string()))]
    UnsupportedFormat {
        /// The output path requested.
        path: PathBuf,
        /// Its extension, if any.
        extension: Option<String>,
    },

    /// The drawing backend failed (this includes failing to write the output file).
    #[error("{}: drawing the figure failed: {message}", path.display())]
    Draw {
        /// The output file.
        path: PathBuf,
        /// The backend's description of the failure.
        message: String,
    },

    /// The embedded font could not be loaded (a build problem, not a user error).
    #[error("the embedded font could not be loaded for rendering text")]
    Font,
}
