//! Errors that point into a `.body` file. Values carry the path, the span and the message;
//! rendering with an excerpt (codespan-reporting) happens only at the edge, in `Display`.

use crate::spec::SrcSpan;
use std::fmt;
use std::path::PathBuf;

/// One problem at one place.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub span: SrcSpan,
    /// What is wrong, e.g. "expected `;` after the parameter value".
    pub message: String,
}

/// Every problem found in one source file (validation reports all of them, not only the first).
#[derive(Clone, Debug, PartialEq)]
pub struct SourceError {
    pub path: PathBuf,
    pub source_text: String,
    pub diagnostics: Vec<Diagnostic>,
}

impl SourceError {
    pub fn new(path: impl Into<PathBuf>, source_text: impl Into<String>) -> Self {
        SourceError {
            path: path.into(),
            source_text: source_text.into(),
            diagnostics: Vec::new(),
        }
    }

    pub fn single(
        path: impl Into<PathBuf>,
        source_text: impl Into<String>,
        span: SrcSpan,
        message: impl Into<String>,
    ) -> Self {
        let mut e = SourceError::new(path, source_text);
        e.push(span, message);
        e
    }

    pub fn push(&mut self, span: SrcSpan, message: impl Into<String>) {
        self.diagnostics.push(Diagnostic {
            span,
            message: message.into(),
        });
    }

    pub fn is_empty(&self) -> bool {
        self.diagnostics.is_empty()
    }
}

impl fmt::Display for SourceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use codespan_reporting::diagnostic::{Diagnostic as CsDiag, Label};
        use codespan_reporting::files::SimpleFile;
        use codespan_reporting::term::{self, Config};
        let name = self.path.display().to_string();
        let file = SimpleFile::new(name.clone(), self.source_text.as_str());
        let config = Config::default();
        for (k, d) in self.diagnostics.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            writeln!(
                f,
                "{}:{}:{}: error: {}",
                name, d.span.line, d.span.column, d.message
            )?;
            let end = d.span.end.max(d.span.start).min(self.source_text.len());
            let start = d.span.start.min(end);
            let diag = CsDiag::error().with_labels(vec![Label::primary((), start..end)]);
            let mut buf = String::new();
            // Rendering into a String cannot fail except for a span outside the file, which
            // the clamping above rules out; fall back to the plain line if it does.
            if term::emit_to_string(&mut buf, &config, &file, &diag).is_ok() {
                // Drop codespan's own empty "error" header line: ours above names the position.
                let body: String = buf.lines().skip(1).collect::<Vec<_>>().join("\n");
                write!(f, "{body}")?;
            }
        }
        Ok(())
    }
}

impl std::error::Error for SourceError {}
