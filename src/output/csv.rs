//! CSV time series: a streaming writer for long runs and a one-shot atomic writer.
//!
//! Numbers are written in shortest round-trip form (`0.25`, `1.5e-7`), so reading them back
//! gives the exact f64; NaN and infinities appear as `NaN`, `inf`, `-inf`.

use super::atomic::AtomicFile;
use std::io::{self, Write};
use std::path::Path;

/// Shortest round-trip text for `x`: plain decimal for moderate magnitudes, exponent otherwise.
pub fn format_f64(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e15).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn write_head(f: &mut AtomicFile, header: &[&str], comments: &[&str]) -> io::Result<()> {
    for c in comments.iter().flat_map(|c| c.lines()) {
        writeln!(f, "# {}", c.trim_start_matches('#').trim_start())?;
    }
    if let Some(bad) = header.iter().find(|h| h.contains([',', '\n', '\r'])) {
        let msg = format!(
            "{}: column name {bad:?} contains ',' or a newline",
            f.path().display()
        );
        return Err(io::Error::new(io::ErrorKind::InvalidInput, msg));
    }
    writeln!(f, "{}", header.join(","))
}

fn write_row(f: &mut AtomicFile, ncols: usize, row: &[f64]) -> io::Result<()> {
    if row.len() != ncols {
        let msg = format!(
            "{}: row has {} values, header has {ncols}",
            f.path().display(),
            row.len()
        );
        return Err(io::Error::new(io::ErrorKind::InvalidInput, msg));
    }
    let line: Vec<String> = row.iter().map(|&x| format_f64(x)).collect();
    writeln!(f, "{}", line.join(","))
}

/// Streaming CSV writer for a time series.
///
/// Rows go to `<path>.partial` and are flushed to the OS every `flush_every` rows, so a run
/// that crashes keeps its data up to the last flush in the `.partial` file (it is kept, not
/// deleted, if the writer is dropped without finishing). [`CsvSeries::finish`] fsyncs and
/// renames it to the final `path`; only finished series appear under the final name.
#[derive(Debug)]
pub struct CsvSeries {
    file: AtomicFile,
    ncols: usize,
    flush_every: usize,
    pending: usize,
}

impl CsvSeries {
    /// Start a series: `# comment` lines, then the header line from `header`.
    /// `flush_every` = 1 flushes every row (0 is treated as 1).
    pub fn create(
        path: &Path,
        header: &[&str],
        comments: &[&str],
        flush_every: usize,
    ) -> io::Result<Self> {
        let mut file = AtomicFile::create_partial(path)?;
        write_head(&mut file, header, comments)?;
        file.flush()?;
        Ok(Self {
            file,
            ncols: header.len(),
            flush_every: flush_every.max(1),
            pending: 0,
        })
    }

    /// Append one row; it must have as many values as the header has columns.
    pub fn row(&mut self, values: &[f64]) -> io::Result<()> {
        write_row(&mut self.file, self.ncols, values)?;
        self.pending += 1;
        if self.pending >= self.flush_every {
            self.flush()?;
        }
        Ok(())
    }

    /// Flush buffered rows to the `.partial` file now.
    pub fn flush(&mut self) -> io::Result<()> {
        self.pending = 0;
        self.file.flush()
    }

    /// Path of the file being written (`<path>.partial`).
    pub fn partial_path(&self) -> &Path {
        self.file.temp_path()
    }

    /// Flush, fsync and rename to the final path.
    pub fn finish(self) -> io::Result<()> {
        self.file.commit()
    }
}

/// Write a whole CSV file atomically: `# comment` lines, header, rows.
pub fn write_csv(
    path: &Path,
    header: &[&str],
    comments: &[&str],
    rows: &[Vec<f64>],
) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    write_head(&mut f, header, comments)?;
    for r in rows {
        write_row(&mut f, header.len(), r)?;
    }
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::atomic::tests::tmpdir;
    use std::fs;

    #[test]
    fn csv_series_and_write_csv() {
        let d = tmpdir("csv");
        let p = d.join("e.csv");
        let mut s = CsvSeries::create(&p, &["t", "E"], &["energy", "# dt=1e-9"], 2).unwrap();
        let vals = [0.1 + 0.2, 1e-300, -0.0, 12345.678, f64::NAN];
        s.row(&[0.0, vals[0]]).unwrap();
        assert!(s.row(&[1.0]).is_err());
        s.row(&[1.0, vals[1]]).unwrap(); // second row: flushed
        let partial = fs::read_to_string(s.partial_path()).unwrap();
        assert_eq!(partial.lines().count(), 5, "{partial}");
        assert!(!p.exists());
        for v in &vals[2..] {
            s.row(&[2.0, *v]).unwrap();
        }
        s.finish().unwrap();
        let text = fs::read_to_string(&p).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(&lines[..3], ["# energy", "# dt=1e-9", "t,E"]);
        let back: Vec<f64> = lines[3..]
            .iter()
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect();
        for (a, b) in back.iter().zip(vals) {
            assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{a} {b}"
            );
        }
        assert!(!d.join("e.csv.partial").exists());

        let q = d.join("w.csv");
        write_csv(&q, &["a", "b"], &[], &[vec![1.0, 2.5e-7], vec![3.0, 4.0]]).unwrap();
        assert_eq!(fs::read_to_string(&q).unwrap(), "a,b\n1,2.5e-7\n3,4\n");
        assert!(write_csv(&q, &["a"], &[], &[vec![1.0, 2.0]]).is_err());
        assert!(write_csv(&d.join("x.csv"), &["a,b"], &[], &[]).is_err());
        assert_eq!(fs::read_to_string(&q).unwrap(), "a,b\n1,2.5e-7\n3,4\n");
        let _ = fs::remove_dir_all(&d);
    }
}
