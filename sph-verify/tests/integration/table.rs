//! A written CSV table read back as numbers, for the report tests: serde's CSV writer prints
//! every f64 in its shortest round-trip form, so a number read back is the number written,
//! to the bit, and a report test can compare a table with the check's result exactly.

use std::path::Path;

/// A CSV table: its header and rows.
pub struct Table {
    /// The column names.
    pub header: Vec<String>,
    rows: Vec<csv::StringRecord>,
}

impl Table {
    /// Reads the table at `path`, plain or gzipped (`NAME.csv.gz`).
    pub fn read(path: &Path) -> Self {
        let mut reader = sph_verify::report::table_reader(path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let header = reader
            .headers()
            .expect("a header")
            .iter()
            .map(str::to_owned)
            .collect();
        let rows = reader.records().map(|r| r.expect("a row")).collect();
        Self { header, rows }
    }

    /// How many rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Column `name`'s cells.
    pub fn texts(&self, name: &str) -> Vec<String> {
        let at = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|r| r[at].to_owned()).collect()
    }

    /// Column `name` as numbers; an empty cell (a `None`) reads as NaN.
    pub fn numbers(&self, name: &str) -> Vec<f64> {
        self.texts(name)
            .iter()
            .map(|t| {
                if t.is_empty() {
                    f64::NAN
                } else {
                    t.parse()
                        .unwrap_or_else(|e| panic!("{name}: {t:?} is not a number: {e}"))
                }
            })
            .collect()
    }
}

/// Asserts that the numbers read back from column `what` are `expected`, to the bit (NaN
/// matching NaN: a missing value written as missing).
pub fn assert_same(what: &str, read: &[f64], expected: &[f64]) {
    let same = read.len() == expected.len()
        && read
            .iter()
            .zip(expected)
            .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
    assert!(
        same,
        "{what}: the table holds {read:?}, the check's result {expected:?}"
    );
}

/// Asserts that the numbers read back from column `what`, printed with `{:.3e}` (four
/// significant digits), are `expected` to that printing: within 5e-4 of their own size, half
/// a unit in the fourth digit (NaN matching NaN).
pub fn assert_printed(what: &str, read: &[f64], expected: &[f64]) {
    assert_eq!(read.len(), expected.len(), "{what}: row count");
    for (row, (&a, &b)) in read.iter().zip(expected).enumerate() {
        let same = (a.is_nan() && b.is_nan()) || (a - b).abs() <= 5e-4 * b.abs();
        assert!(
            same,
            "{what}, row {row}: the table holds {a:e}, the check's result {b:e} (bound: half a \
             unit in the fourth digit)"
        );
    }
}

/// The summary row whose item starts with `item`.
pub fn row_starting<'a>(
    rows: &'a [sph_verify::report::SummaryRow],
    item: &str,
) -> &'a sph_verify::report::SummaryRow {
    rows.iter()
        .find(|r| r.item.starts_with(item))
        .unwrap_or_else(|| panic!("no row {item:?} in {rows:#?}"))
}

/// A summary row fits its table: a note of at most 160 characters and no `|` in its cells.
pub fn assert_table_safe(row: &sph_verify::report::SummaryRow) {
    assert!(
        row.text.len() <= 160,
        "{} characters: {row:?}",
        row.text.len()
    );
    assert!(
        !row.item.contains('|') && !row.text.contains('|'),
        "a | breaks the table: {row:?}"
    );
}
