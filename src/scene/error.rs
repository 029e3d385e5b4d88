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
        let text = &source[line_start..line_end];
        let snippet = format!(
            "{line:>5} | {text}\n      | {pad}^",
            pad = " ".repeat(column - 1)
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
}
