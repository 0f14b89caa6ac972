//! Text that has to fit: the width of a line in characters (the SVG backend has no font
//! metrics) and wrapping at spaces.

use crate::report::format::truncate;

/// Mean advance of a sans-serif character as a fraction of the SVG font size (for wrapping;
/// no font metrics are available to the SVG backend).
pub(super) const CHAR_WIDTH_EM: f64 = 0.55;

/// Characters of a font of plotters size `font` that fit in `px` pixels.
pub(super) fn chars_fitting(px: f64, font: f64) -> usize {
    ((px / (CHAR_WIDTH_EM * font / 1.24)).floor() as usize).max(4)
}

/// Pixels that `chars` characters of a font of plotters size `font` take (rounded up).
pub(super) fn px_of_chars(chars: usize, font: f64) -> u32 {
    (chars as f64 * CHAR_WIDTH_EM * font / 1.24).ceil() as u32
}

/// `text` wrapped at spaces into lines of at most `width` characters (a longer word gets a
/// line of its own), at most `max_lines` (the last one cut with `…`).
pub(super) fn wrap(text: &str, width: usize, max_lines: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for paragraph in text.lines() {
        let mut line = String::new();
        for word in paragraph.split_whitespace() {
            if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
                lines.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        if !line.is_empty() {
            lines.push(line);
        }
    }
    if lines.len() > max_lines {
        lines.truncate(max_lines);
        if let Some(last) = lines.last_mut() {
            *last = truncate(&format!("{last} …"), width);
            if !last.ends_with('…') {
                last.push('…');
            }
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping() {
        let w = wrap("one two three four five", 9, 10);
        assert_eq!(w, ["one two", "three", "four five"]);
        let cut = wrap("one two three four five", 9, 2);
        assert_eq!(cut.len(), 2);
        assert!(cut[1].ends_with('…'));
        assert_eq!(wrap("", 9, 2), Vec::<String>::new());
        assert_eq!(chars_fitting(0.0, 14.0), 4);
        assert_eq!(px_of_chars(10, 14.0), 63);
    }
}
