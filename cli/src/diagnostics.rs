//! Turning library errors into readable reports (file, line, column, a snippet and a hint).

use miette::{Diagnostic, LabeledSpan, NamedSource, Report, SourceSpan};
use percussim_core::model::ModelError;

/// A model error as a miette diagnostic.
#[derive(Debug)]
struct ModelDiagnostic {
    error: ModelError,
    source: Option<NamedSource<String>>,
}

impl std::fmt::Display for ModelDiagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.error.line, self.error.column) {
            (Some(l), Some(c)) => write!(f, "{}:{l}:{c}: {}", self.error.file, self.error.message),
            _ => write!(f, "{}: {}", self.error.file, self.error.message),
        }
    }
}

impl std::error::Error for ModelDiagnostic {}

impl Diagnostic for ModelDiagnostic {
    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.error
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn std::fmt::Display>)
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.source.as_ref().map(|s| s as &dyn miette::SourceCode)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let span = self.error.span.clone()?;
        self.source.as_ref()?;
        let s = SourceSpan::new(
            span.start.into(),
            span.end.saturating_sub(span.start).max(1),
        );
        Some(Box::new(std::iter::once(LabeledSpan::new_with_span(
            Some("here".into()),
            s,
        ))))
    }
}

/// A report for a model error.
pub fn model_report(error: ModelError) -> Report {
    let source = error
        .source_text
        .as_ref()
        .filter(|_| error.span.is_some())
        .map(|text| NamedSource::new(error.file.clone(), text.as_ref().clone()));
    Report::new(ModelDiagnostic { error, source })
}
