//! How deeply a YAML text nests, estimated by one cheap pass before it is parsed. The YAML parser
//! is quadratic in the nesting depth (a config nested 100,000 deep took 171 s to refuse), so
//! every YAML text from outside — the configuration, parameter files, `-p` values — is measured
//! first and refused beyond [`MAX_YAML_DEPTH`].
//!
//! The estimate counts, per line: the block indentation levels open, the `- ` sequence entries
//! that open on the line, and the flow brackets `[` `{` open (brackets in quotes and comments
//! excluded). The lines of a block scalar (`|`, `>`) are text and are not counted.

/// Deepest nesting a YAML text may have: the built-in configuration measures 7, a parameter file
/// about as many; serde's own recursion limit is 128.
pub const MAX_YAML_DEPTH: usize = 64;

/// A text nesting deeper than the budget: the first line that goes over, and its depth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooDeep {
    /// 1-based line.
    pub line: usize,
    /// Nesting depth on that line.
    pub depth: usize,
}

impl std::fmt::Display for TooDeep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "line {}: YAML nested {} levels deep, above the budget of {MAX_YAML_DEPTH} (checked \
             before parsing)",
            self.line, self.depth
        )
    }
}

/// Refuses `text` if it nests deeper than [`MAX_YAML_DEPTH`]. Linear in the text's length.
pub fn check(text: &str) -> Result<(), TooDeep> {
    match depth(text, MAX_YAML_DEPTH) {
        Some(d) => Err(d),
        None => Ok(()),
    }
}

/// The first line of `text` that nests deeper than `limit`, with its depth, if any.
pub fn depth(text: &str, limit: usize) -> Option<TooDeep> {
    let mut indents: Vec<usize> = Vec::new();
    let mut flow = 0usize;
    // Block depth of the line that opened the flow collection still open.
    let mut base = 0usize;
    // Indentation of the line that opened a block scalar; deeper lines are its text.
    let mut scalar: Option<usize> = None;
    for (i, raw) in text.split('\n').enumerate() {
        let line = raw.strip_suffix('\r').unwrap_or(raw);
        let content = line.trim_start_matches(' ');
        let indent = line.len() - content.len();
        let blank = content.trim().is_empty();
        if let Some(s) = scalar {
            if blank || indent > s {
                continue;
            }
            scalar = None;
        }
        if blank || (flow == 0 && content.starts_with('#')) {
            continue;
        }
        let mut rest = content;
        if flow == 0 {
            while indents.last().is_some_and(|&top| top > indent) {
                indents.pop();
            }
            if indents.last() != Some(&indent) {
                indents.push(indent);
            }
            base = indents.len();
            // Compact nested sequences: `- - x` opens two levels on one line.
            loop {
                if let Some(r) = rest.strip_prefix("- ") {
                    base += 1;
                    rest = r.trim_start_matches(' ');
                } else if rest == "-" {
                    base += 1;
                    break;
                } else {
                    break;
                }
            }
        }
        let line_scan = scan(rest, flow);
        flow = line_scan.open;
        let d = base + line_scan.deepest;
        if d > limit {
            return Some(TooDeep {
                line: i + 1,
                depth: d,
            });
        }
        if line_scan.opens_block_scalar && flow == 0 {
            scalar = Some(indent);
        }
    }
    None
}

/// What one line holds, from the flow depth it starts at.
struct LineScan {
    /// Deepest flow depth reached.
    deepest: usize,
    /// Flow depth open at the end of the line.
    open: usize,
    /// The line ends in a block-scalar indicator (`|`, `>`, with chomping or indentation digits).
    opens_block_scalar: bool,
}

fn scan(s: &str, mut flow: usize) -> LineScan {
    let mut deepest = flow;
    let mut quote: Option<char> = None;
    let mut prev = ' ';
    let mut end = s.len();
    let mut chars = s.char_indices();
    while let Some((k, c)) = chars.next() {
        match quote {
            Some('"') if c == '\\' => {
                chars.next();
            }
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None => match c {
                '#' if prev == ' ' || prev == '\t' || k == 0 => {
                    end = k;
                    break;
                }
                // A quote opens a quoted scalar only where a scalar can start.
                '"' | '\'' if k == 0 || matches!(prev, ' ' | '\t' | '[' | '{' | ',' | ':') => {
                    quote = Some(c)
                }
                '[' | '{' => {
                    flow += 1;
                    deepest = deepest.max(flow);
                }
                ']' | '}' => flow = flow.saturating_sub(1),
                _ => {}
            },
        }
        prev = c;
    }
    let tail = s[..end]
        .trim_end()
        .trim_end_matches(|c: char| c.is_ascii_digit() || c == '-' || c == '+');
    let opens_block_scalar = quote.is_none()
        && (tail.ends_with('|') || tail.ends_with('>'))
        && (tail.len() == 1 || tail[..tail.len() - 1].ends_with(' '));
    LineScan {
        deepest,
        open: flow,
        opens_block_scalar,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The depth of `text`: the smallest limit it stays within.
    fn nesting(text: &str) -> usize {
        (0..).find(|&l| depth(text, l).is_none()).unwrap()
    }

    #[test]
    fn measures_block_flow_and_sequence_nesting() {
        assert_eq!(nesting("a: 1"), 1);
        assert_eq!(nesting("a:\n  b:\n    c: 1\nd: 2"), 3);
        assert_eq!(nesting("a: [1, [2, {b: 3}]]"), 4);
        assert_eq!(nesting("a: [1,\n  [2,\n    [3]]]\nb: 1"), 4);
        assert_eq!(nesting("- - - x"), 4);
        // Brackets in quotes and comments do not count; a block scalar's text is not YAML.
        assert_eq!(nesting("a: \"[[[[\" # [[[[\nb: '{{'\nc: it's [x]"), 2);
        assert_eq!(nesting("a: |\n    [[[[[[\n      x:\n        y:\nb: 2"), 1);
        // The built-in config: 6 levels, estimated 7 (a sequence item's keys count once more
        // than YAML does: an over-estimate is the safe side).
        assert_eq!(nesting(include_str!("../../config/default.yaml")), 7);
    }

    #[test]
    fn refuses_deep_text_fast() {
        let n = 100_000;
        let flow = format!("a: {}{}", "[".repeat(n), "]".repeat(n));
        let e = check(&flow).unwrap_err();
        assert_eq!((e.line, e.depth), (1, n + 1));
        assert!(
            e.to_string().contains("line 1") && e.to_string().contains("64"),
            "{e}"
        );
        let block: String = (0..100).map(|k| format!("{}k:\n", " ".repeat(k))).collect();
        let e = check(&block).unwrap_err();
        assert_eq!((e.line, e.depth), (MAX_YAML_DEPTH + 1, MAX_YAML_DEPTH + 1));
        let seq = format!("{}x", "- ".repeat(n));
        assert!(check(&seq).is_err());
    }
}
