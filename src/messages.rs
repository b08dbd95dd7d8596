//! One-line user messages: every rejection of input is one line naming the key and value.

/// Control characters (a newline or carriage return in a quoted key or string of a file)
/// escaped, so that a message stays on one line.
pub fn one_line(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            c if c.is_control() => c.escape_default().to_string(),
            c => c.to_string(),
        })
        .collect()
}

/// toml's messages span several lines (position, the source line, a caret, the reason); keep
/// them on one line: "TOML parse error at line L, column C: `source line`: reason".
pub fn flatten_toml_error(msg: &str) -> String {
    let mut out: Vec<String> = Vec::new();
    for l in msg.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if let Some((num, src)) = l.split_once('|') {
            let num = num.trim();
            let src = src.trim();
            if !num.is_empty() && num.chars().all(|c| c.is_ascii_digit()) && !src.is_empty() {
                out.push(format!("`{src}`"));
            }
            continue; // gutter and caret lines
        }
        out.push(l.to_string());
    }
    one_line(&out.join(": "))
}
