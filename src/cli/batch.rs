//! CSV batches: read named columns, write the input back with results appended, and report a
//! bad row by its line number, stopping or going on as the user chose. Reading and writing go
//! through any `Read`/`Write`, so the fuzzer drives the same code from memory; files are
//! written atomically (a run that stops leaves the previous output, or none).

use std::io::{Read, Write};
use std::path::Path;

use crate::output::atomic::AtomicFile;

/// Columns a batch needs and the columns it appends.
pub struct Columns {
    pub required: &'static [&'static str],
    pub added: &'static [&'static str],
}

/// A column getter handed to a row function: the trimmed field, or an error naming the column.
pub type Get<'a> = dyn Fn(&str) -> Result<String, String> + 'a;

/// A finished batch: rows written, rows that failed (with `keep_going`), and the output.
pub struct Done<W> {
    pub rows: usize,
    pub failures: usize,
    pub writer: W,
}

pub struct Batch<R: Read, W: Write> {
    headers: csv::StringRecord,
    reader: csv::Reader<R>,
    writer: csv::Writer<W>,
    input: String,
    added: usize,
    pub keep_going: bool,
    pub failures: usize,
}

impl<R: Read, W: Write> Batch<R, W> {
    /// `input_name` names the input in messages.
    pub fn new(input: R, input_name: &str, output: W, columns: &Columns, keep_going: bool) -> Result<Self, String> {
        let mut reader = csv::ReaderBuilder::new().flexible(true).from_reader(input);
        let headers = reader.headers().map_err(|e| format!("{input_name}: {e}"))?.clone();
        let missing: Vec<&str> =
            columns.required.iter().copied().filter(|c| !headers.iter().any(|h| h.trim() == *c)).collect();
        if !missing.is_empty() {
            return Err(format!(
                "{input_name}: missing column(s) {} (the header line has: {})",
                missing.join(", "),
                headers.iter().collect::<Vec<_>>().join(",")
            ));
        }
        // Flexible: a short row (reported as bad) is written back as it came, with empty results.
        let mut writer = csv::WriterBuilder::new().flexible(true).from_writer(output);
        let mut out_headers = headers.clone();
        for a in columns.added {
            out_headers.push_field(a);
        }
        writer.write_record(&out_headers).map_err(|e| e.to_string())?;
        Ok(Self {
            headers,
            reader,
            writer,
            input: input_name.to_string(),
            added: columns.added.len(),
            keep_going,
            failures: 0,
        })
    }

    /// Calls `row` for every record with a column getter; its fields are appended. Stops at the
    /// first bad row unless `keep_going`; otherwise returns what was written, failures counted.
    pub fn run(mut self, mut row: impl FnMut(&Get) -> Result<Vec<String>, String>) -> Result<Done<W>, String> {
        let mut count = 0;
        let headers = self.headers.clone();
        let mut record = csv::StringRecord::new();
        let mut line = 1; // the header is line 1
        loop {
            // The line a record starts on, as the reader counts them (blank lines included).
            let next_line = |line: usize, p: Option<&csv::Position>| p.map_or(line + 1, |p| p.line() as usize);
            match self.reader.read_record(&mut record) {
                Ok(true) => line = next_line(line, record.position()),
                Ok(false) => break,
                Err(e) => {
                    // A malformed record (bad UTF-8, a broken quote) cannot be written back.
                    line = next_line(line, e.position());
                    self.fail(line, &e.to_string())?;
                    continue;
                }
            }
            // A line of white space only is a blank line (the reader skips empty ones).
            if record.iter().all(|f| f.trim().is_empty()) && record.len() == 1 {
                continue;
            }
            let rec = &record;
            let get = |name: &str| -> Result<String, String> {
                let k = headers.iter().position(|h| h.trim() == name).ok_or_else(|| format!("no column {name}"))?;
                rec.get(k).map(|v| v.trim().to_string()).ok_or_else(|| format!("column {name} is missing on this row"))
            };
            let fields = match row(&get) {
                Ok(f) => f,
                Err(e) => {
                    self.fail(line, &e)?;
                    vec![String::new(); self.added]
                }
            };
            let mut out = record.clone();
            for f in fields {
                out.push_field(&f);
            }
            self.writer.write_record(&out).map_err(|e| e.to_string())?;
            count += 1;
        }
        let writer = self.writer.into_inner().map_err(|e| e.to_string())?;
        Ok(Done { rows: count, failures: self.failures, writer })
    }

    /// A bad row: an error that stops the run, or a report and a count with --keep-going.
    fn fail(&mut self, line: usize, what: &str) -> Result<(), String> {
        let msg = format!("{} line {line}: {what}", self.input);
        if !self.keep_going {
            return Err(msg);
        }
        eprintln!("error: {msg}");
        self.failures += 1;
        Ok(())
    }
}

/// Runs a batch from the file `input` into the file `output`. The output appears only when
/// the run ends: complete, or with `--keep-going` holding every good row (bad rows with empty
/// results; the run still fails). A run that stops leaves the previous output untouched.
pub fn run_files(
    input: &Path,
    output: &Path,
    columns: &Columns,
    keep_going: bool,
    row: impl FnMut(&Get) -> Result<Vec<String>, String>,
) -> Result<usize, String> {
    let file = std::fs::File::open(input).map_err(|e| format!("{}: {e}", input.display()))?;
    let (writer, guard) = AtomicFile::create(output)?;
    let name = input.display().to_string();
    let done = Batch::new(std::io::BufReader::new(file), &name, writer, columns, keep_going)?.run(row)?;
    guard.commit(done.writer)?;
    if done.failures > 0 {
        return Err(format!("{name}: {} row(s) failed (the others were written)", done.failures));
    }
    Ok(done.rows)
}

pub fn number(get: &Get, name: &str) -> Result<f64, String> {
    parse_number(name, &get(name)?)
}

/// The finite number in column `name`'s field `v`, or an error naming both.
pub fn parse_number(name: &str, v: &str) -> Result<f64, String> {
    let x: f64 = v.parse().map_err(|_| format!("{name} '{v}' is not a number"))?;
    if !x.is_finite() {
        return Err(format!("{name} '{v}' is not finite"));
    }
    Ok(x)
}
