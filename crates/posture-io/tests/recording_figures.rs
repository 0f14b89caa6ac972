//! The figures of a force-plate recording (`analyze --plot`): valid SVG with the expected
//! titles, axes, legend and the ellipse of the reported area drawn at equal scales.

use std::path::Path;

use posture_io::figures::recording::{figure_names, render_recording, write_recording_figures};
use posture_io::forceplate::{analyze_recording, read_c3d};

/// Text contents of an SVG (parsed as XML, so the file is well-formed).
fn texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).expect("valid XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.tag_name().name() == "text")
        .map(|n| {
            n.descendants()
                .filter(|c| c.is_text())
                .filter_map(|c| c.text())
                .collect::<String>()
                .trim()
                .to_string()
        })
        .collect()
}

/// Points of the polylines drawn in `stroke` (pixels).
fn polylines(svg: &str, stroke: &str) -> Vec<Vec<(f64, f64)>> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.tag_name().name() == "polyline" && n.attribute("stroke") == Some(stroke))
        .map(|n| {
            n.attribute("points")
                .unwrap()
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

fn extent(v: impl Iterator<Item = f64> + Clone) -> f64 {
    v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
}

#[test]
fn stabilogram_and_sdf_of_a_recording() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/c3d/bds00001_type2.c3d");
    let rec = read_c3d(&path, 1).unwrap();
    let a = analyze_recording(&rec).unwrap();
    let figs = render_recording(&rec, &a).unwrap();
    let names: Vec<&str> = figs.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["bds00001_type2_stabilogram.svg", "bds00001_type2_sdf.svg"]
    );
    assert_eq!(
        figure_names(&path).map(|s| s),
        [names[0].to_string(), names[1].to_string()]
    );

    let stab = &figs[0].1;
    let t = texts(stab);
    for want in [
        "Stabilogram: bds00001_type2.c3d".to_string(),
        "AP COP (mm)".into(),
        "ML COP (mm)".into(),
        "time (s)".into(),
        format!("95% prediction ellipse, {:.4} cm²", a.cop.area_cm2),
        format!(
            "AP (antero-posterior): rms {:.3} mm, range {:.3} mm, mean speed {:.3} mm/s",
            a.ap.rms_mm, a.ap.range_mm, a.ap.mean_speed_mm_s
        ),
    ] {
        assert!(t.contains(&want), "no text {want:?} in {t:?}");
    }
    // The ellipse (red, the 361-point outline) has the shape of the reported ellipse at equal
    // scales: its pixel height over width is the ellipse's AP extent over its ML extent.
    let red = polylines(stab, "#CD1E1E");
    let outline = red.iter().find(|p| p.len() > 300).expect("the ellipse");
    let e = posture_metrics::prediction_ellipse(&rec.ap_m, &rec.ml_m, 0.95).unwrap();
    assert!((e.area_cm2 - a.cop.area_cm2).abs() < 1e-12);
    let data = e.outline(720);
    let want = extent(data.iter().map(|p| p.0)) / extent(data.iter().map(|p| p.1));
    let got = extent(outline.iter().map(|p| p.1)) / extent(outline.iter().map(|p| p.0));
    // Pixels are integers: 1 px in about 300 px either way.
    assert!((got / want - 1.0).abs() < 0.02, "aspect {got} vs {want}");

    let sdf = &figs[1].1;
    let t = texts(sdf);
    let s = a.sdf_ap.unwrap();
    let caption = format!(
        "critical point {:.3} s, {:.4} mm²; D_short {:.4} mm²/s, D_long {:.4} mm²/s",
        s.critical_time_s, s.critical_msd_mm2, s.d_short_mm2_s, s.d_long_mm2_s
    );
    assert!(t.contains(&caption), "{t:?}");
    assert!(t.contains(&"AP stabilogram diffusion function: bds00001_type2.c3d".to_string()));
    assert!(t.contains(&"mean squared COP displacement (mm²)".to_string()));

    // Written atomically into a new directory; two recordings of one stem are refused.
    let dir = std::env::temp_dir().join(format!("posture-io-recfig-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let paths = write_recording_figures("--plot", &dir, &[(rec.clone(), a.clone())]).unwrap();
    assert_eq!(paths.len(), 2);
    for p in &paths {
        assert_eq!(
            &std::fs::read_to_string(p).unwrap(),
            &figs[paths.iter().position(|q| q == p).unwrap()].1
        );
    }
    let twice = [(rec.clone(), a.clone()), (rec, a)];
    let err = write_recording_figures("--plot", &dir, &twice).unwrap_err();
    assert!(err.to_string().contains("same file stem"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
