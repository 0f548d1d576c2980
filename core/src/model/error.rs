//! Model errors with file, line, column and what was expected.

use std::ops::Range;
use std::sync::Arc;

/// An error in a model, pointing at where it is (the details behind one pointer, so results
/// that carry it stay small).
#[derive(Clone, Debug)]
pub struct ModelError(Box<ModelErrorDetails>);

impl std::ops::Deref for ModelError {
    type Target = ModelErrorDetails;
    fn deref(&self) -> &ModelErrorDetails {
        &self.0
    }
}

impl std::ops::DerefMut for ModelError {
    fn deref_mut(&mut self) -> &mut ModelErrorDetails {
        &mut self.0
    }
}

/// What a [`ModelError`] says.
#[derive(Clone, Debug)]
pub struct ModelErrorDetails {
    /// File (or `--set ...` for command-line overrides).
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column (in characters), when known.
    pub column: Option<usize>,
    /// What is wrong.
    pub message: String,
    /// What was expected or would be right.
    pub help: Option<String>,
    /// Byte range in the source.
    pub span: Option<Range<usize>>,
    /// The source text, for rendering a snippet.
    pub source_text: Option<Arc<String>>,
}

impl ModelError {
    /// An error at a byte range of `source`.
    pub fn at(
        file: &str,
        source: &Arc<String>,
        span: Option<Range<usize>>,
        message: String,
        help: Option<String>,
    ) -> Self {
        let (line, column) = match &span {
            Some(r) => {
                let (l, c) = line_column(source, r.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        ModelError(Box::new(ModelErrorDetails {
            file: file.to_string(),
            line,
            column,
            message,
            help,
            span,
            source_text: Some(source.clone()),
        }))
    }
    /// An error with no position.
    pub fn plain(file: String, message: String) -> Self {
        ModelError(Box::new(ModelErrorDetails {
            file,
            line: None,
            column: None,
            message,
            help: None,
            span: None,
            source_text: None,
        }))
    }
    /// Adds a help line.
    pub fn with_help(mut self, help: Option<String>) -> Self {
        self.help = help;
        self
    }
}

/// 1-based line and column (characters) of byte offset `pos`.
pub fn line_column(source: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(source.len());
    let before = &source[..pos];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, col)
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, "{}:{l}:{c}: {}", self.file, self.message)?,
            _ => write!(f, "{}: {}", self.file, self.message)?,
        }
        if let Some(h) = &self.help {
            write!(f, "\n  help: {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ModelError {}
