//! The one SVG renderer (`posture_io::figures::svg`) on what the run figures need beyond the
//! report's: shaded intervals, a closed outline at equal scales, the pole maps' markers, a
//! panel spanning rows, fixed axis ends, a subtitle, thinning of long lines and paths, and
//! log axes; and the figures it refuses. Every check parses the SVG.

use posture_io::figures::svg::{render, render_figure, MAX_DRAWN_POINTS};
use posture_io::IoError;
use posture_study::reproduce::figure::{
    Bounds, Figure, Layout, Marker, Panel, Series, SeriesStyle, Shade,
};

/// An element of the SVG: its tag and attributes, and its text.
#[derive(Debug, Clone)]
struct El {
    tag: String,
    attrs: Vec<(String, String)>,
    text: String,
}

impl El {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    fn num(&self, name: &str) -> f64 {
        self.attr(name)
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{name} of {self:?}"))
    }

    /// The points of a polyline, px.
    fn points(&self) -> Vec<(f64, f64)> {
        self.attr("points")
            .unwrap_or("")
            .split_whitespace()
            .map(|p| {
                let (x, y) = p.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect()
    }
}

/// Every element of `svg` (which must parse as XML with an `svg` root).
fn elements(svg: &str) -> Vec<El> {
    let doc = roxmltree::Document::parse(svg).expect("valid XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.is_element())
        .map(|n| El {
            tag: n.tag_name().name().to_string(),
            attrs: n
                .attributes()
                .map(|a| (a.name().to_string(), a.value().to_string()))
                .collect(),
            text: n
                .descendants()
                .filter(|c| c.is_text())
                .filter_map(|c| c.text())
                .collect::<String>()
                .trim()
                .to_string(),
        })
        .collect()
}

fn with_tag<'a>(els: &'a [El], tag: &str) -> Vec<&'a El> {
    els.iter().filter(|e| e.tag == tag).collect()
}

fn texts(els: &[El]) -> Vec<&str> {
    with_tag(els, "text")
        .into_iter()
        .map(|e| e.text.as_str())
        .collect()
}

fn extent(v: impl Iterator<Item = f64> + Clone) -> f64 {
    v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
}

fn figure(name: &str, columns: usize, panels: Vec<Panel>) -> Figure {
    Figure {
        name: name.into(),
        title: format!("Figure {name}"),
        caption: String::new(),
        columns,
        panels,
    }
}

fn line(label: &str, x: Vec<f64>, y: Vec<f64>, color: usize) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        color,
        ..Series::default()
    }
}

/// A time course from 0 to 10 s with the interval [2, 4] s shaded, one beyond the axis
/// (clipped away) and one half beyond it (clipped to the axis).
fn shaded_panel() -> Panel {
    let t: Vec<f64> = (0..=100).map(|i| 0.1 * f64::from(i)).collect();
    let y = t.iter().map(|t| (2.0 * t).sin()).collect();
    Panel {
        title: "a perturbed run".into(),
        x_label: "time (s)".into(),
        y_label: "COP (mm)".into(),
        series: vec![line("COP", t, y, 0)],
        shades: vec![
            Shade {
                from: 2.0,
                to: 4.0,
                label: "perturbation acts".into(),
            },
            Shade {
                from: 12.0,
                to: 15.0,
                label: "perturbation acts".into(),
            },
            Shade {
                from: 9.0,
                to: 30.0,
                label: String::new(),
            },
        ],
        x_bounds: Bounds::fixed(0.0, 10.0),
        ..Panel::default()
    }
}

/// An ellipse of semi-axes 4 (x) and 1 (y) about (10, -80), 100 points not closed.
fn ellipse_panel() -> Panel {
    let (x, y): (Vec<f64>, Vec<f64>) = (0..100)
        .map(|i| {
            let t = std::f64::consts::TAU * f64::from(i) / 100.0;
            (10.0 + 4.0 * t.cos(), -80.0 + t.sin())
        })
        .unzip();
    Panel {
        title: "plane".into(),
        x_label: "ML (mm)".into(),
        y_label: "AP (mm)".into(),
        series: vec![Series {
            closed: true,
            ..line("ellipse", x, y, 2)
        }],
        equal_aspect: true,
        row_span: 2,
        ..Panel::default()
    }
}

#[test]
fn shaded_intervals_are_clipped_to_the_axis_and_in_the_legend() {
    let fig = figure("shaded", 1, vec![shaded_panel()]);
    let svg = render(
        &fig,
        &Layout {
            subtitle: "scenario line".into(),
            panel_px: Some((800, 400)),
        },
    )
    .unwrap();
    let els = elements(&svg);
    let root = &els[0];
    assert_eq!(root.num("width"), 800.0);
    // 62 px of title and subtitle, the panel, 14 px under it.
    assert_eq!(root.num("height"), 62.0 + 400.0 + 14.0);
    let t = texts(&els);
    for want in [
        "Figure shaded",
        "scenario line",
        "a perturbed run",
        "time (s)",
    ] {
        assert!(t.contains(&want), "no {want:?} in {t:?}");
    }
    // One legend entry for the shaded intervals, one for the line.
    assert_eq!(t.iter().filter(|s| **s == "perturbation acts").count(), 1);
    assert!(t.contains(&"COP"));
    let shades: Vec<&El> = with_tag(&els, "rect")
        .into_iter()
        .filter(|r| r.attr("fill") == Some("#FFC878"))
        .collect();
    // [2, 4], [9, 10] (clipped) and the legend's swatch; [12, 15] is beyond the axis.
    assert_eq!(shades.len(), 3, "{shades:?}");
    let (a, b) = (shades[0].num("width"), shades[1].num("width"));
    assert!((a / b - 2.0).abs() < 0.1, "widths {a} and {b}: 2 s and 1 s");
    // The x axis is the fixed 0 .. 10 s: its first and last tick labels are the ends.
    let ticks: Vec<f64> = with_tag(&els, "text")
        .into_iter()
        .filter(|e| e.attr("text-anchor") == Some("middle"))
        .filter_map(|e| e.text.parse().ok())
        .collect();
    assert_eq!(ticks.first(), Some(&0.0), "{ticks:?}");
    assert_eq!(ticks.last(), Some(&10.0), "{ticks:?}");
    // The shaded interval [2, 4] starts a fifth of the way along the axis (the clipped one
    // [9, 10] gives the axis' position and scale).
    let (x0, w) = (shades[1].num("x") - 9.0 * b, 10.0 * b);
    let start = shades[0].num("x");
    assert!(
        ((start - x0) / w - 0.2).abs() < 0.01,
        "{start} in {x0} + {w}"
    );
}

#[test]
fn a_closed_outline_keeps_its_shape_at_equal_scales_in_a_panel_over_two_rows() {
    let course = |title: &str| Panel {
        title: title.into(),
        ..shaded_panel()
    };
    let fig = figure(
        "stabilogram",
        2,
        vec![course("AP course"), ellipse_panel(), course("ML course")],
    );
    let svg = render(
        &fig,
        &Layout {
            subtitle: String::new(),
            panel_px: Some((400, 300)),
        },
    )
    .unwrap();
    let els = elements(&svg);
    assert_eq!(els[0].num("width"), 800.0);
    assert_eq!(els[0].num("height"), 46.0 + 600.0 + 14.0);
    // The panels flow around the plane: AP course top left, the plane right over both
    // rows, the ML course under the AP course.
    let title = |s: &str| {
        with_tag(&els, "text")
            .into_iter()
            .find(|e| e.text == s)
            .unwrap_or_else(|| panic!("no title {s}"))
    };
    let (ap, plane, ml) = (title("AP course"), title("plane"), title("ML course"));
    assert!(ap.num("x") < 400.0 && ap.num("y") < 46.0 + 300.0);
    assert!(plane.num("x") > 400.0 && plane.num("y") < 46.0 + 300.0);
    assert!(ml.num("x") < 400.0 && ml.num("y") > 46.0 + 300.0);
    // The outline is closed (its first point repeated) and 4 : 1 in pixels, as in data.
    let red: Vec<&El> = with_tag(&els, "polyline")
        .into_iter()
        .filter(|p| p.attr("stroke") == Some("#CD1E1E") && p.points().len() > 50)
        .collect();
    assert_eq!(red.len(), 1);
    let pts = red[0].points();
    assert_eq!(pts.len(), 101);
    assert_eq!(pts[0], pts[100]);
    let ratio = extent(pts.iter().map(|p| p.0)) / extent(pts.iter().map(|p| p.1));
    assert!((ratio / 4.0 - 1.0).abs() < 0.03, "aspect {ratio}");
    // Over two rows: the outline is taller than one row allows at 4 : 1 in a 400 px cell.
    assert!(extent(pts.iter().map(|p| p.1)) > 40.0);

    // Without equal scales the same outline fills its plot instead.
    let stretched = Panel {
        equal_aspect: false,
        row_span: 0,
        ..ellipse_panel()
    };
    let svg = render(
        &figure("stretched", 1, vec![stretched]),
        &Layout {
            subtitle: String::new(),
            panel_px: Some((400, 400)),
        },
    )
    .unwrap();
    let els = elements(&svg);
    let pts = with_tag(&els, "polyline")
        .into_iter()
        .find(|p| p.attr("stroke") == Some("#CD1E1E") && p.points().len() > 50)
        .unwrap()
        .points();
    let ratio = extent(pts.iter().map(|p| p.0)) / extent(pts.iter().map(|p| p.1));
    assert!(ratio < 2.0, "aspect {ratio}");
}

#[test]
fn markers_colours_and_widths_are_drawn_as_given() {
    let pts = |marker: Marker, color: usize, label: &str| Series {
        label: label.into(),
        x: vec![-3.0, -1.0],
        y: vec![2.0, -2.0],
        style: SeriesStyle::Points,
        marker,
        color,
        ..Series::default()
    };
    let panel = Panel {
        title: "poles".into(),
        series: vec![
            Series {
                x: vec![0.0, 0.0],
                y: vec![-5.0, 5.0],
                rgb: Some([90, 90, 90]),
                width_px: Some(1),
                ..Series::default()
            },
            pts(Marker::Cross, 0, "pendulum"),
            pts(Marker::Square, 2, "activation"),
            Series {
                rgb: Some([170, 170, 170]),
                ..pts(Marker::Asterisk, 1, "open loop: delay")
            },
            Series {
                x: vec![-2.0],
                y: vec![0.0],
                style: SeriesStyle::Points,
                rgb: Some([0, 0, 0]),
                size_px: Some(6),
                label: "critical point".into(),
                ..Series::default()
            },
        ],
        x_bounds: Bounds::fixed(-4.0, 1.0),
        y_bounds: Bounds::fixed(-5.0, 5.0),
        ..Panel::default()
    };
    let svg = render_figure(&figure("markers", 1, vec![panel])).unwrap();
    let els = elements(&svg);
    // The axis: one grey line 1 px wide from the bottom of the plot to its top.
    let axis: Vec<&El> = with_tag(&els, "polyline")
        .into_iter()
        .filter(|p| p.attr("stroke") == Some("#5A5A5A"))
        .collect();
    assert_eq!(axis.len(), 1);
    assert_eq!(axis[0].attr("stroke-width"), Some("1"));
    // Squares: open, 12 px, two points and the legend's.
    let squares: Vec<&El> = with_tag(&els, "rect")
        .into_iter()
        .filter(|r| r.attr("stroke") == Some("#CD1E1E"))
        .collect();
    assert_eq!(squares.len(), 3);
    assert!(squares
        .iter()
        .all(|r| r.attr("fill") == Some("none") && r.num("width") == 12.0));
    // Crosses: two strokes each (two points and the legend's).
    let blue = with_tag(&els, "line")
        .into_iter()
        .filter(|l| l.attr("stroke") == Some("#1F5ABE"))
        .count();
    assert_eq!(blue, 6);
    // Asterisks in their own grey: a cross and two bars each.
    let grey = |tag: &str| {
        with_tag(&els, tag)
            .into_iter()
            .filter(|l| l.attr("stroke") == Some("#AAAAAA"))
            .count()
    };
    assert_eq!(grey("line") + grey("polyline"), 3 * 4);
    // The critical point: a black dot of radius 6, and its legend's.
    let dots: Vec<&El> = with_tag(&els, "circle")
        .into_iter()
        .filter(|c| c.attr("fill") == Some("#000000"))
        .collect();
    assert_eq!(dots.len(), 2);
    assert!(dots.iter().all(|c| c.num("r") == 6.0));
    let t = texts(&els);
    for want in [
        "pendulum",
        "activation",
        "open loop: delay",
        "critical point",
    ] {
        assert!(t.contains(&want), "no legend entry {want:?}");
    }
}

#[test]
fn long_lines_and_paths_are_thinned_but_keep_their_extremes_and_ends() {
    let n = 200_000;
    let t: Vec<f64> = (0..n).map(|i| f64::from(i) * 0.001).collect();
    let mut y: Vec<f64> = t.iter().map(|t| (7.0 * t).sin()).collect();
    y[123_457] = 5.0;
    let (mut px, py): (Vec<f64>, Vec<f64>) = (0..n)
        .map(|i| {
            let a = f64::from(i) * 0.01;
            (a.cos() * (1.0 + 0.00001 * f64::from(i)), a.sin())
        })
        .unzip();
    // The last sample is the rightmost: a stride that dropped it would end further left.
    px[n as usize - 1] = 10.0;
    let fig = figure(
        "long",
        2,
        vec![
            Panel {
                title: "course".into(),
                series: vec![line("y", t, y, 0)],
                ..Panel::default()
            },
            Panel {
                title: "path".into(),
                series: vec![Series {
                    width_px: Some(1),
                    ..line("path", px.clone(), py.clone(), 1)
                }],
                ..Panel::default()
            },
        ],
    );
    let svg = render_figure(&fig).unwrap();
    let els = elements(&svg);
    let stroke = |c: &str| {
        with_tag(&els, "polyline")
            .into_iter()
            .filter(|p| p.attr("stroke") == Some(c))
            .max_by_key(|p| p.points().len())
            .unwrap()
            .points()
    };
    let course = stroke("#1F5ABE");
    assert!(course.len() <= MAX_DRAWN_POINTS + 2, "{}", course.len());
    assert!(course.len() > MAX_DRAWN_POINTS / 2);
    // The spike (the highest point, smallest pixel y) is kept.
    let top = course.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let second = course
        .iter()
        .map(|p| p.1)
        .filter(|&v| v > top)
        .fold(f64::INFINITY, f64::min);
    assert!(second - top > 50.0, "spike at {top}, next {second}");
    let path = stroke("#148C46");
    assert!(path.len() <= MAX_DRAWN_POINTS + 1, "{}", path.len());
    assert!(path.len() > MAX_DRAWN_POINTS / 2);
    // A path in a plane is every k-th sample with its last one, the rightmost point.
    let right = path.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(path[path.len() - 1].0, right);
    assert!(path[..path.len() - 1].iter().all(|p| p.0 < right - 50.0));
}

#[test]
fn log_axes_skip_values_they_cannot_draw() {
    let x: Vec<f64> = (0..30).map(|i| 0.01 * 1.3f64.powi(i)).collect();
    let mut y: Vec<f64> = x.iter().map(|x| 3.0 * x).collect();
    y[10] = 0.0;
    let panel = Panel {
        title: "log-log".into(),
        x_log: true,
        y_log: true,
        series: vec![line("sdf", x, y, 0)],
        x_bounds: Bounds {
            min: Some(0.01),
            max: None,
        },
        ..Panel::default()
    };
    let svg = render_figure(&figure("logs", 1, vec![panel])).unwrap();
    let els = elements(&svg);
    let lines: Vec<&El> = with_tag(&els, "polyline")
        .into_iter()
        .filter(|p| p.attr("stroke") == Some("#1F5ABE") && p.points().len() > 2)
        .collect();
    // Broken at the 0: ten points, then nineteen.
    let mut lens: Vec<usize> = lines.iter().map(|p| p.points().len()).collect();
    lens.sort_unstable();
    assert_eq!(lens, [10, 19]);
    // Decades as tick labels on both axes.
    let t = texts(&els);
    for want in ["0.1", "1", "10"] {
        let n = t.iter().filter(|s| **s == want).count();
        assert_eq!(n, 2, "tick {want:?} in {t:?}");
    }
    // The x axis starts at its fixed end, the first point: nothing is drawn left of it.
    let first = lines
        .iter()
        .flat_map(|p| p.points())
        .map(|p| p.0)
        .fold(f64::INFINITY, f64::min);
    let grid_left = with_tag(&els, "line")
        .into_iter()
        .filter(|l| l.attr("stroke") == Some("#EEEEEE"))
        .map(|l| l.num("x1"))
        .fold(f64::INFINITY, f64::min);
    assert!(
        grid_left >= first,
        "grid from {grid_left}, data from {first}"
    );

    // Tiny values on a log axis keep their ticks (a linear axis' rounded 0 is written 0).
    let tiny = Panel {
        title: "tiny".into(),
        y_log: true,
        series: vec![line(
            "shift",
            vec![0.0, 1.0, 2.0],
            vec![1e-15, 1e-8, 0.1],
            0,
        )],
        ..Panel::default()
    };
    let els = elements(&render_figure(&figure("tiny", 1, vec![tiny])).unwrap());
    let t = texts(&els);
    assert!(t.contains(&"1e-15") && t.contains(&"1e-13"), "{t:?}");
}

#[test]
fn figures_that_cannot_be_drawn_as_described_are_errors_naming_them() {
    let ok = || figure("bad", 1, vec![shaded_panel()]);
    let cases: Vec<(Figure, Layout, &str)> = vec![
        (
            {
                let mut f = ok();
                f.panels[0].shades[0].to = 1.0;
                f
            },
            Layout::default(),
            "shaded interval [2, 1]",
        ),
        (
            {
                let mut f = ok();
                f.panels[0].x_bounds = Bounds::fixed(3.0, 3.0);
                f
            },
            Layout::default(),
            "fixed x range [3, 3] is empty",
        ),
        (
            {
                let mut f = ok();
                f.panels[0].y_log = true;
                f.panels[0].y_bounds.min = Some(0.0);
                f
            },
            Layout::default(),
            "fixed y end 0",
        ),
        (
            {
                let mut f = ok();
                f.panels[0].x_log = true;
                f.panels[0].x_bounds = Bounds::default();
                f.panels[0].equal_aspect = true;
                f
            },
            Layout::default(),
            "equal aspect needs linear numeric axes",
        ),
        (
            {
                let mut f = ok();
                f.panels[0].row_span = 7;
                f
            },
            Layout::default(),
            "spans 7 rows",
        ),
        (
            {
                let mut f = ok();
                f.panels[0].series[0].width_px = Some(0);
                f
            },
            Layout::default(),
            "width 0 px",
        ),
        (
            {
                let mut f = ok();
                f.panels[0].series[0].size_px = Some(50);
                f
            },
            Layout::default(),
            "marker radius 50 px",
        ),
        (
            {
                let mut f = ok();
                f.panels[0].series[0].style = SeriesStyle::Points;
                f.panels[0].series[0].closed = true;
                f
            },
            Layout::default(),
            "markers cannot be a closed outline",
        ),
        (
            ok(),
            Layout {
                subtitle: String::new(),
                panel_px: Some((20, 400)),
            },
            "panels of 20 x 400 px",
        ),
    ];
    for (fig, layout, want) in cases {
        let e = render(&fig, &layout).expect_err(want);
        assert!(matches!(e, IoError::Figure(_)), "{want}: {e}");
        let msg = e.to_string();
        assert!(
            msg.contains("figure `bad`") && msg.contains(want),
            "{want}: {msg}"
        );
        if !want.starts_with("panels of") {
            assert!(msg.contains("panel 1 (`a perturbed run`)"), "{msg}");
        }
    }
}
