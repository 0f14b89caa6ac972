//! What a command writes to the terminal: standard output that never panics (`outln!`, `out!`),
//! matrices as text and rows, printable names, and the progress bar on standard error.

use std::fmt::Write;

use nalgebra::{Dim, Matrix, RawStorage};

/// A matrix as rows of numbers (for JSON).
pub fn rows<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// A matrix as aligned text with a title.
pub fn matrix_text<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    title: &str,
    m: &Matrix<f64, R, C, S>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{title}");
    for i in 0..m.nrows() {
        s.push_str("  [");
        for j in 0..m.ncols() {
            let _ = write!(s, " {:>13.6e}", m[(i, j)]);
        }
        s.push_str(" ]\n");
    }
    s
}

/// Standard output could not be written (a closed pipe, `/dev/full`). [`crate::exit::classify`]
/// makes a closed pipe (`EPIPE`) a quiet exit and anything else an I/O error (exit 1).
#[derive(Debug, thiserror::Error)]
#[error("cannot write to standard output: {0}")]
pub struct StdoutError(#[source] pub std::io::Error);

/// Write `text` to standard output and flush it; an error is a [`StdoutError`] (never a
/// panic, as `print!` would be).
pub fn print(text: &str) -> Result<(), StdoutError> {
    let mut out = std::io::stdout().lock();
    std::io::Write::write_all(&mut out, text.as_bytes())
        .and_then(|()| std::io::Write::flush(&mut out))
        .map_err(StdoutError)
}

/// [`print()`] with a newline.
pub fn println(text: &str) -> Result<(), StdoutError> {
    print(&format!("{text}\n"))
}

/// `text` with control characters escaped (`\n`, `\u{1b}`, ...), for names that come from the
/// user's files and reach the terminal.
pub fn printable(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// `println!` that returns a [`StdoutError`] from the enclosing function instead of
/// panicking on a closed pipe or a full device.
#[macro_export]
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::console::println(&format!($($t)*))?
    };
}

/// `print!` that returns a [`StdoutError`] from the enclosing function (see [`outln!`]).
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => {
        $crate::console::print(&format!($($t)*))?
    };
}

/// A progress bar of `total` runs with the indicatif `template`, on stderr when it is a
/// terminal (`None` otherwise, so piped output stays clean).
pub fn progress_bar(total: usize, template: &str) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let pb = indicatif::ProgressBar::new(total as u64);
    pb.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    Some(pb)
}
