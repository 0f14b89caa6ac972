//! `posture-cli plot run.mcap -o DIR` and `simulate --plot DIR`: the four figures exist, are
//! valid SVG (they parse as XML), show the scenario, labelled axes with units, and axis ranges
//! that cover the data's extremes; both commands draw the same figures.

mod common;

use std::path::Path;

use serde_json::Value;

use common::{assert_exit, assert_success, entries, run, text_of, tmpdir};

const FIGURES: [&str; 4] = ["angles.svg", "cop.svg", "sdf.svg", "torques.svg"];

/// Text elements of an SVG: (text-anchor, content, y position).
fn texts(svg: &str) -> Vec<(String, String, f64)> {
    let doc = roxmltree::Document::parse(svg).expect("valid XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.tag_name().name() == "text")
        .map(|n| {
            let content = text_of(n);
            let y = n
                .attribute("y")
                .and_then(|y| y.parse().ok())
                .unwrap_or(f64::NAN);
            (
                n.attribute("text-anchor").unwrap_or("").to_string(),
                content.trim().to_string(),
                y,
            )
        })
        .collect()
}

/// Numeric tick labels: y axis (right-aligned) and x axis (centred) labels.
fn ticks(t: &[(String, String, f64)], anchor: &str) -> Vec<f64> {
    ticks_in(t, anchor, f64::NEG_INFINITY, f64::INFINITY)
}

/// Numeric tick labels between two heights of the figure (one panel of several).
fn ticks_in(t: &[(String, String, f64)], anchor: &str, y0: f64, y1: f64) -> Vec<f64> {
    let mut v: Vec<f64> = t
        .iter()
        .filter(|(a, _, y)| a == anchor && *y >= y0 && *y < y1)
        .filter_map(|(_, s, _)| s.parse::<f64>().ok())
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// The ticks bracket `[lo, hi]` to within one tick spacing, and the axis is not much wider.
fn assert_covers(ticks: &[f64], lo: f64, hi: f64, what: &str) {
    assert!(ticks.len() >= 3, "{what}: ticks {ticks:?}");
    let step = ticks
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let (first, last) = (ticks[0], ticks[ticks.len() - 1]);
    let span = (hi - lo).max(1e-12);
    assert!(
        first <= lo + step && last >= hi - step,
        "{what}: ticks {ticks:?} do not reach the data range [{lo}, {hi}]"
    );
    assert!(
        first >= lo - 0.5 * span - step && last <= hi + 0.5 * span + step,
        "{what}: ticks {ticks:?} far beyond [{lo}, {hi}]"
    );
}

fn column(mcap: &Path, topic: &str, key: &str) -> Vec<f64> {
    let bytes = std::fs::read(mcap).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .map(|m| {
            serde_json::from_slice::<Value>(&m.data).unwrap()[key]
                .as_f64()
                .unwrap()
        })
        .collect()
}

fn extremes(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        })
}

#[test]
fn figures_from_simulate_and_from_the_mcap_file_are_valid_and_show_the_data() {
    let dir = tmpdir("figs");
    let mcap = dir.join("run.mcap");
    let (figs1, figs2) = (dir.join("sim"), dir.join("fromfile"));
    let out = run(&[
        "simulate",
        "--scenario",
        "li2012",
        "--controller",
        "lqr",
        "--duration",
        "30",
        "--noise",
        "0.02",
        "--seed",
        "2",
        "--out",
        mcap.to_str().unwrap(),
        "--plot",
        figs1.to_str().unwrap(),
    ]);
    assert_success(&out);
    let out = run(&[
        "plot",
        mcap.to_str().unwrap(),
        "-o",
        figs2.to_str().unwrap(),
    ]);
    assert_success(&out);
    assert_eq!(entries(&figs1), FIGURES);
    assert_eq!(entries(&figs2), FIGURES);
    for f in FIGURES {
        let a = std::fs::read_to_string(figs1.join(f)).unwrap();
        let b = std::fs::read_to_string(figs2.join(f)).unwrap();
        assert_eq!(a, b, "{f}: simulate --plot and plot draw the same figure");
    }
    let svg = |f: &str| std::fs::read_to_string(figs2.join(f)).unwrap();
    let has = |t: &[(String, String, f64)], s: &str| t.iter().any(|(_, c, _)| c.contains(s));
    // Two-panel figures have a 62 px title band over two 369 px panels: they split at 431 px.
    let mid = 62.0 + 369.0;

    // COP (Fig 4).
    let t = texts(&svg("cop.svg"));
    for s in [
        "Centre of pressure",
        "li2012",
        "LQR",
        "seed 2",
        "time (s)",
        "COP (mm",
        "rms",
    ] {
        assert!(has(&t, s), "cop.svg lacks {s:?}: {t:?}");
    }
    let cop_mm = column(&mcap, "/cop", "plant_mm");
    assert_eq!(cop_mm.len(), 3000);
    let (lo, hi) = extremes(&cop_mm);
    assert_covers(&ticks(&t, "end"), lo, hi, "cop.svg y");
    assert_covers(&ticks(&t, "middle"), 0.0, 29.99, "cop.svg x");

    // Angles (Figs 5, 7): two panels, each its own range; together they cover both series.
    let t = texts(&svg("angles.svg"));
    for s in [
        "Joint angles",
        "ankle angle theta1 (deg)",
        "hip angle theta2 (deg)",
        "time (s)",
    ] {
        assert!(has(&t, s), "angles.svg lacks {s:?}");
    }
    let (a_lo, a_hi) = extremes(&column(&mcap, "/state", "theta1_deg"));
    let (h_lo, h_hi) = extremes(&column(&mcap, "/state", "theta2_deg"));
    assert_covers(
        &ticks_in(&t, "end", 0.0, mid),
        a_lo,
        a_hi,
        "angles.svg ankle y",
    );
    assert_covers(
        &ticks_in(&t, "end", mid, 1e9),
        h_lo,
        h_hi,
        "angles.svg hip y",
    );
    assert_covers(
        &ticks_in(&t, "middle", mid, 1e9),
        0.0,
        29.99,
        "angles.svg x",
    );

    // Torques (Fig 6).
    let t = texts(&svg("torques.svg"));
    for s in [
        "Joint torques",
        "ankle torque (N m)",
        "hip torque (N m)",
        "energy",
    ] {
        assert!(has(&t, s), "torques.svg lacks {s:?}");
    }
    let (u_lo, u_hi) = extremes(&column(&mcap, "/torque", "applied_ankle_nm"));
    let (v_lo, v_hi) = extremes(&column(&mcap, "/torque", "applied_hip_nm"));
    assert_covers(
        &ticks_in(&t, "end", 0.0, mid),
        u_lo,
        u_hi,
        "torques.svg ankle y",
    );
    assert_covers(
        &ticks_in(&t, "end", mid, 1e9),
        v_lo,
        v_hi,
        "torques.svg hip y",
    );

    // SDF with its two-region fit (Fig 8), 0 to 10 s of lag.
    let t = texts(&svg("sdf.svg"));
    for s in [
        "Stabilogram diffusion",
        "time interval",
        "(mm²)",
        "mm²/s",
        "critical point",
        "short-term fit",
        "long-term fit",
    ] {
        assert!(has(&t, s), "sdf.svg lacks {s:?}: {t:?}");
    }
    let x = ticks(&t, "middle");
    assert!(
        x[0] <= 0.0 && x[x.len() - 1] >= 9.0,
        "sdf.svg x ticks {x:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plot_of_a_missing_or_foreign_file_exits_2_and_writes_nothing() {
    let dir = tmpdir("bad");
    let figs = dir.join("figs");
    let out = run(&[
        "plot",
        dir.join("none.mcap").to_str().unwrap(),
        "-o",
        figs.to_str().unwrap(),
    ]);
    assert_exit(&out, 2);
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"not an mcap file at all").unwrap();
    let out = run(&["plot", junk.to_str().unwrap(), "-o", figs.to_str().unwrap()]);
    assert_exit(&out, 2);
    assert!(String::from_utf8_lossy(&out.stderr).contains("invalid FILE.mcap"));
    assert_eq!(entries(&dir), ["junk.mcap"], "no figures directory created");
    let _ = std::fs::remove_dir_all(&dir);
}
