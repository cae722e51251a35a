//! CSV batches: read named columns, write the input back with results appended, and report a
//! bad row by its line number, stopping or going on as the user chose.

use std::path::Path;

pub struct Batch {
    pub headers: csv::StringRecord,
    reader: csv::Reader<std::fs::File>,
    writer: csv::Writer<std::fs::File>,
    input: String,
    pub keep_going: bool,
    pub failures: usize,
}

impl Batch {
    pub fn open(
        input: &Path,
        output: &Path,
        required: &[&str],
        added: &[&str],
        keep_going: bool,
    ) -> Result<Self, String> {
        let mut reader = csv::ReaderBuilder::new()
            .flexible(true)
            .from_path(input)
            .map_err(|e| format!("{}: {e}", input.display()))?;
        let headers = reader.headers().map_err(|e| format!("{}: {e}", input.display()))?.clone();
        let missing: Vec<&str> = required.iter().copied().filter(|c| !headers.iter().any(|h| h.trim() == *c)).collect();
        if !missing.is_empty() {
            return Err(format!("{}: missing column(s) {}", input.display(), missing.join(", ")));
        }
        let mut writer = csv::Writer::from_path(output).map_err(|e| format!("{}: {e}", output.display()))?;
        let mut out_headers = headers.clone();
        for a in added {
            out_headers.push_field(a);
        }
        writer.write_record(&out_headers).map_err(|e| format!("{}: {e}", output.display()))?;
        Ok(Self { headers, reader, writer, input: input.display().to_string(), keep_going, failures: 0 })
    }

    /// Calls `row` for every record with a column getter; its fields are appended.
    pub fn run(
        &mut self,
        added: usize,
        mut row: impl FnMut(&dyn Fn(&str) -> Result<String, String>) -> Result<Vec<String>, String>,
    ) -> Result<usize, String> {
        let mut count = 0;
        let headers = self.headers.clone();
        for (i, rec) in self.reader.records().enumerate() {
            let line = i + 2; // the header is line 1
            let rec = match rec {
                Ok(r) => r,
                Err(e) => {
                    fail(&self.input, self.keep_going, &mut self.failures, line, &e.to_string())?;
                    continue;
                }
            };
            let get = |name: &str| -> Result<String, String> {
                let k = headers.iter().position(|h| h.trim() == name).ok_or_else(|| format!("no column {name}"))?;
                rec.get(k).map(|v| v.trim().to_string()).ok_or_else(|| format!("column {name} is missing on this row"))
            };
            let fields = match row(&get) {
                Ok(f) => f,
                Err(e) => {
                    fail(&self.input, self.keep_going, &mut self.failures, line, &e)?;
                    vec![String::new(); added]
                }
            };
            let mut out = rec.clone();
            for f in fields {
                out.push_field(&f);
            }
            self.writer.write_record(&out).map_err(|e| e.to_string())?;
            count += 1;
        }
        self.writer.flush().map_err(|e| e.to_string())?;
        if self.failures > 0 {
            return Err(format!("{}: {} row(s) failed (the others were written)", self.input, self.failures));
        }
        Ok(count)
    }
}

/// A bad row: an error that stops the run, or a report and a count with --keep-going.
fn fail(input: &str, keep_going: bool, failures: &mut usize, line: usize, what: &str) -> Result<(), String> {
    let msg = format!("{input} line {line}: {what}");
    if !keep_going {
        return Err(msg);
    }
    eprintln!("error: {msg}");
    *failures += 1;
    Ok(())
}

pub fn number(get: &dyn Fn(&str) -> Result<String, String>, name: &str) -> Result<f64, String> {
    let v = get(name)?;
    let x: f64 = v.parse().map_err(|_| format!("{name} '{v}' is not a number"))?;
    if !x.is_finite() {
        return Err(format!("{name} '{v}' is not finite"));
    }
    Ok(x)
}
