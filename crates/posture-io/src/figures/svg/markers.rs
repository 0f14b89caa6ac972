//! The markers other than the filled circle, as plotters elements at a position (a chart's
//! coordinates or a legend's pixels), of half-width `$r` px (an `i32`) in the stroke
//! `$style`: the markers of the second paper's pole maps.

/// A cross (`×`) at `$c`.
macro_rules! cross {
    ($c:expr, $r:expr, $style:expr) => {
        Cross::new($c, $r, $style)
    };
}

/// The muscle (activation) marker of the second paper: an open square at `$c`.
macro_rules! square {
    ($c:expr, $r:expr, $style:expr) => {
        EmptyElement::at($c) + Rectangle::new([(-$r, -$r), ($r, $r)], $style)
    };
}

/// The delay marker of the second paper: an asterisk (`×` over `+`, its bars 2 px longer)
/// at `$c`.
macro_rules! asterisk {
    ($c:expr, $r:expr, $style:expr) => {
        EmptyElement::at($c)
            + Cross::new((0, 0), $r, $style)
            + PathElement::new(vec![(0, -$r - 2), (0, $r + 2)], $style)
            + PathElement::new(vec![(-$r - 2, 0), ($r + 2, 0)], $style)
    };
}
