//! Run summary written as pretty JSON with a stable key order.

use super::atomic::write_atomic;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io;
use std::path::Path;

/// Result summary of one run or validation case.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Case name.
    pub name: String,
    /// Pass/fail verdict; `None` (JSON `null`) when the case has no acceptance test.
    pub passed: Option<bool>,
    /// Named metrics, sorted by key.
    pub metrics: BTreeMap<String, Value>,
    /// Free-form remarks.
    pub notes: Vec<String>,
}

impl Summary {
    /// Empty summary for case `name`.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            ..Self::default()
        }
    }

    /// Set a numeric metric; NaN and infinities are stored as `null`, and -0 as 0 (an
    /// empty f64 sum is -0.0, which would read "-0.0" in the file).
    pub fn set(&mut self, key: impl Into<String>, value: f64) -> &mut Self {
        let v = serde_json::Number::from_f64(value + 0.0).map_or(Value::Null, Value::Number);
        self.set_value(key, v)
    }

    /// Set a metric to any JSON value.
    pub fn set_value(&mut self, key: impl Into<String>, value: impl Into<Value>) -> &mut Self {
        self.metrics.insert(key.into(), value.into());
        self
    }

    /// Append a note.
    pub fn note(&mut self, text: impl Into<String>) -> &mut Self {
        self.notes.push(text.into());
        self
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// Write pretty JSON to `path` atomically.
    pub fn write(&self, path: &Path) -> io::Result<()> {
        let mut s = serde_json::to_string_pretty(self).map_err(io::Error::other)?;
        s.push('\n');
        write_atomic(path, s.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::atomic::tests::tmpdir;

    #[test]
    fn summary_json() {
        let d = tmpdir("summary");
        let mut s = Summary::new("dam_break");
        s.set("z_err", 0.25)
            .set("a_nan", f64::NAN)
            .set("inf", f64::INFINITY)
            .set("empty_sum", std::iter::empty::<f64>().sum());
        s.set_value("steps", 100)
            .set_value("mode", "planar")
            .note("ok");
        let p = d.join("summary.json");
        s.write(&p).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.contains("\"passed\": null"));
        assert!(text.contains("\"empty_sum\": 0.0"), "{text}");
        let keys: Vec<_> = [
            "\"a_nan\": null",
            "\"inf\": null",
            "\"mode\"",
            "\"steps\": 100",
            "\"z_err\": 0.25",
        ]
        .iter()
        .map(|k| text.find(k).unwrap())
        .collect();
        assert!(keys.windows(2).all(|w| w[0] < w[1]), "{text}");
        let back: Summary = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
        s.passed = Some(true);
        s.write(&p).unwrap();
        assert!(std::fs::read_to_string(&p)
            .unwrap()
            .contains("\"passed\": true"));
        let _ = std::fs::remove_dir_all(&d);
    }
}
