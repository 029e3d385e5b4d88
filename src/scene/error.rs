//! Scene errors: the file, the line and column, and what is wrong (pbrt's `FileLoc`).

use std::ops::Range;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read the scene file: {error}")]
    Read { path: String, error: std::io::Error },
    /// The file is too large to parse within the memory limit.
    #[error("{path}: {message}")]
    TooLarge { path: String, message: String },
    #[error("{path}:{line}:{column}: {message}\n{snippet}")]
    Invalid {
        path: String,
        line: usize,
        column: usize,
        message: String,
        /// The offending source line with a caret under the column.
        snippet: String,
    },
}

impl SceneError {
    /// An error about the bytes `span` of `source`, the text of the file at `path`.
    pub fn at(path: &Path, source: &str, span: Range<usize>, message: impl Into<String>) -> Self {
        let start = span.start.min(source.len());
        let line_start = source[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = source[start..]
            .find('\n')
            .map_or(source.len(), |i| start + i);
        let line = source[..start].matches('\n').count() + 1;
        let column = source[line_start..start].chars().count() + 1;
        let (text, caret) = excerpt(&source[line_start..line_end], column - 1);
        let snippet = format!(
            "{line:>5} | {text}\n      | {pad}^",
            pad = " ".repeat(caret)
        );
        SceneError::Invalid {
            path: path.display().to_string(),
            line,
            column,
            message: message.into(),
            snippet,
        }
    }

    /// The line and column of an [`SceneError::Invalid`].
    pub fn location(&self) -> Option<(usize, usize)> {
        match self {
            SceneError::Invalid { line, column, .. } => Some((*line, *column)),
            SceneError::Read { .. } | SceneError::TooLarge { .. } => None,
        }
    }
}

/// Characters of a source line an error shows, at most: a long line (a mesh written on
/// one line, say) is cut to a window around the column.
const EXCERPT: usize = 100;

/// The part of `line` an error shows, around the character `column` (from 0), and the
/// caret's place in it: the whole line if it is short, else [`EXCERPT`] characters
/// around the column, with "…" where it was cut.
fn excerpt(line: &str, column: usize) -> (String, usize) {
    let chars = line.chars().count();
    if chars <= EXCERPT {
        return (line.to_string(), column);
    }
    let first = column.saturating_sub(EXCERPT / 2).min(chars - EXCERPT);
    let window: String = line.chars().skip(first).take(EXCERPT).collect();
    let (before, after) = (first > 0, first + EXCERPT < chars);
    let text = format!(
        "{}{window}{}",
        if before { "…" } else { "" },
        if after { "…" } else { "" }
    );
    (text, column - first + usize::from(before))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_from_one() {
        let src = "a = 1\nbb = oops\n";
        let e = SceneError::at(Path::new("x.toml"), src, 11..15, "bad value");
        assert_eq!(e.location(), Some((2, 6)));
        let text = e.to_string();
        assert!(text.starts_with("x.toml:2:6: bad value\n"), "{text}");
        assert!(text.contains("    2 | bb = oops\n      |      ^"), "{text}");
    }

    /// A long line is shown as a window around the column, the caret under the same
    /// character; the line and column still count the whole line.
    #[test]
    fn long_lines_are_cut_around_the_column() {
        let line = format!("m = [{}X{}]", "1, ".repeat(5000), ", 2".repeat(5000));
        let at = line.find('X').unwrap();
        let e = SceneError::at(Path::new("m.toml"), &line, at..at + 1, "bad");
        assert_eq!(e.location(), Some((1, at + 1)));
        let text = e.to_string();
        let lines: Vec<&str> = text.lines().collect();
        let (shown, caret) = (lines[1], lines[2]);
        assert!(shown.chars().count() < EXCERPT + 12, "{shown}");
        assert!(
            shown.starts_with("    1 | …") && shown.ends_with('…'),
            "{shown}"
        );
        let under = caret.chars().count() - 1;
        assert_eq!(caret.chars().last(), Some('^'));
        assert_eq!(shown.chars().nth(under), Some('X'), "{shown}\n{caret}");
        // Near either end of a long line the window stops at that end.
        let e = SceneError::at(Path::new("m.toml"), &line, 0..1, "bad").to_string();
        assert!(
            e.lines().nth(1).unwrap().starts_with("    1 | m = [1, "),
            "{e}"
        );
        assert!(e.lines().nth(2).unwrap().ends_with("| ^"), "{e}");
        let end = line.len() - 1;
        let e = SceneError::at(Path::new("m.toml"), &line, end..end, "bad").to_string();
        let (shown, caret) = (e.lines().nth(1).unwrap(), e.lines().nth(2).unwrap());
        assert!(shown.ends_with(", 2]") && !shown.ends_with('…'), "{shown}");
        assert_eq!(shown.chars().nth(caret.chars().count() - 1), Some(']'));
    }
}
