//! Figures and reports: SVG plots, PNG rasterization, a self-contained HTML report, CSV logs
//! (docs/design.md §8, `src/report/`).
//!
//! This layer is **outside the trust boundary**: it draws and formats numbers that were
//! computed elsewhere and certifies nothing. Its own guarantees are about the files it writes:
//!
//! * `plot.rs` ([`Figure`], [`Grid`]) writes standalone, well-formed SVG text by itself (no plotting crate), with
//!   non-finite values breaking a line instead of corrupting the figure, and with
//!   min/max-preserving decimation of long series, so a decimated curve still shows every
//!   extreme value at pixel resolution;
//! * `png.rs` ([`svg_to_png`]) rasterizes that SVG with `resvg` (pure Rust), using the system fonts;
//! * `html.rs` ([`HtmlReport`]) builds one offline HTML file (inline CSS and SVG, no external URL) in which
//!   every piece of caller text is escaped;
//! * `csv.rs` ([`Csv`]) writes RFC 4180 CSV;
//! * [`write_atomic`] replaces a file so that a failure never leaves a half-written one.

mod csv;
mod html;
mod plot;
mod png;

use std::borrow::Cow;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

pub use csv::{quote, Csv, Field};
pub use html::{format_sig, Badge, Cell, HtmlReport, SvgSource, Table};
pub use plot::{
    decimate_min_max, nice_ticks, tick_labels, Color, Dash, Figure, Grid, LegendPos, Style,
    DECIMATE_ABOVE, MAX_BOXES, PALETTE,
};
pub use png::{font_count, svg_to_png, MAX_PNG_SIDE};

/// Why a figure or report could not be produced or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A file-system operation on `path` failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file (or its temporary sibling) being written.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// Two arrays of one series (or one CSV row and the header) differ in length.
    #[error("{what} `{name}`: expected {expected} values, got {got}")]
    LengthMismatch {
        /// What was being built ("series", "csv row", "table row").
        what: &'static str,
        /// The series name, or the row number.
        name: String,
        /// Length of the first array (or of the header).
        expected: usize,
        /// Length of the offending array.
        got: usize,
    },
    /// A figure was placed outside its grid.
    #[error("grid cell ({row}, {col}) is outside a {rows}x{cols} grid")]
    GridCell {
        /// Requested row.
        row: usize,
        /// Requested column.
        col: usize,
        /// Grid rows.
        rows: usize,
        /// Grid columns.
        cols: usize,
    },
    /// The SVG could not be parsed for rasterization.
    #[error("cannot rasterize SVG: {reason}")]
    Svg {
        /// The parser's message.
        reason: String,
    },
    /// The requested PNG size is not positive, not finite, or too large.
    #[error("invalid PNG size {width}x{height} px (scale {scale})")]
    PngSize {
        /// Requested width in pixels (after scaling).
        width: f64,
        /// Requested height in pixels (after scaling).
        height: f64,
        /// The scale factor given.
        scale: f32,
    },
    /// PNG encoding failed.
    #[error("PNG encoding failed: {reason}")]
    PngEncode {
        /// The encoder's message.
        reason: String,
    },
}

/// Writes `bytes` to `path` atomically: the data go to a temporary file in the same directory,
/// are flushed to disk, and the temporary file is renamed onto `path`.
///
/// Guarantee: on success `path` holds exactly `bytes` (an existing file is replaced); on
/// failure `path` is unchanged (it still holds its old content, or does not exist) and the
/// temporary file has been removed. The error carries the path that failed. Rename is atomic
/// on POSIX file systems when source and target are in the same directory, which is why the
/// temporary file is created next to the target.
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), ReportError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let path = path.as_ref();
    let io_err = |p: &Path, source| ReportError::Io {
        path: p.to_path_buf(),
        source,
    };
    let name = path.file_name().ok_or_else(|| {
        io_err(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name"),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}-{n}", std::process::id()));
    let tmp = dir.join(tmp_name);

    let result = (|| {
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        fs::rename(&tmp, path)
    })();
    match result {
        Ok(()) => Ok(()),
        Err(e) => {
            // Best effort: the temporary file may not exist if `open` failed.
            let _ = fs::remove_file(&tmp);
            Err(io_err(path, e))
        }
    }
}

/// Escapes text for XML and HTML content and attribute values (`& < > " '`).
///
/// Characters that XML 1.0 forbids even when escaped (C0 controls other than tab, newline and
/// carriage return) are replaced by U+FFFD, so the result is always well-formed.
pub fn escape_xml(s: &str) -> Cow<'_, str> {
    let needs = s
        .chars()
        .any(|c| matches!(c, '&' | '<' | '>' | '"' | '\'') || is_forbidden_xml_char(c));
    if !needs {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 16);
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c if is_forbidden_xml_char(c) => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

fn is_forbidden_xml_char(c: char) -> bool {
    (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{FFFE}' | '\u{FFFF}')
}
