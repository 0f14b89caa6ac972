//! Checks of the body parameters (`body`), issue #2: presets as documented, validation of
//! every field (each bad value is an `InvalidParameter` naming exactly that field), unknown
//! presets, and TOML (field-by-field overrides, unknown keys, syntax errors).

use posture_model::{Body, LinearModel, ModelError, PRESETS};

fn presets() -> [Body; 3] {
    [Body::li2012(), Body::winter(), Body::mihelj2003()]
}

/// Preset values are products of a few decimal fractions: a few ulp.
const PRESET_TOL: f64 = 1e-12;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= PRESET_TOL * b.abs().max(1.0)
}

#[test]
fn presets_are_valid_and_as_documented() {
    for body in presets() {
        body.validate().unwrap();
        assert_eq!(Body::preset(&body.name).unwrap(), body);
    }
    assert_eq!(PRESETS, ["li2012", "winter", "mihelj2003"]);
    assert_eq!(Body::default(), Body::li2012());
    // li2012: Tables I-II of Li, Levine & Loeb (2012) as printed.
    let b = Body::li2012();
    let (m, l) = (76.0, 1.76);
    assert!(close(b.total_mass(), m) && b.height == l && b.gravity == 9.81);
    assert!(
        close(b.foot.mass, 2.0 / 35.0 * m)
            && close(b.leg.mass, 6.0 / 35.0 * m)
            && close(b.trunk.mass, 27.0 / 35.0 * m)
    );
    assert!(close(b.leg.com, 0.28 * l) && close(b.leg.length, 0.464 * l));
    assert!(close(b.trunk.com, 0.436 * l) && close(b.trunk.length, 0.436 * l));
    assert_eq!((b.leg.inertia, b.trunk.inertia), (0.45, 0.35));
    assert!(close(b.foot.ankle_height, 0.039 * l));
    // Foot link L0 = 0.117 L from toe (on the ground) to ankle, centre of mass k0 = 0.094 L from
    // the toe along it; heel 0.152 L behind the toe.
    let (l0, k0) = (0.117 * l, 0.094 * l);
    assert!(close(b.foot.toe_x.hypot(b.foot.ankle_height), l0));
    assert!(close((b.foot.toe_x - b.foot.com_x) / b.foot.toe_x, k0 / l0));
    assert!(close(b.foot.toe_x - b.foot.heel_x, 0.152 * l));
    // winter: 76 kg, 1.76 m; Winter's mass fractions add up to the whole body; segment ends at
    // ankle 0.039 H, hip 0.530 H, shoulder 0.818 H; HAT centre of mass 0.626 of its length.
    let w = Body::winter();
    assert!(close(w.total_mass(), 76.0) && w.height == 1.76);
    assert!(close(w.trunk.mass, 0.678 * 76.0) && close(w.foot.mass, 0.029 * 76.0));
    assert!(
        close(w.leg.length, (0.530 - 0.039) * 1.76)
            && close(w.trunk.length, (0.818 - 0.530) * 1.76)
    );
    assert!(close(w.trunk.com, 0.626 * w.trunk.length));
    assert!(close(
        w.trunk.inertia,
        w.trunk.mass * (0.496 * w.trunk.length).powi(2)
    ));
    // Leg = shank + thigh, recombined here: shank 0.0465, thigh 0.100 (per leg, two legs), knee
    // at 0.285 H; centres of mass 0.433 of each segment from its upper end; radii of gyration
    // 0.302 and 0.323 of the segment lengths about their own centres of mass.
    let (h, mt): (f64, f64) = (1.76, 76.0);
    let shank = (0.285 - 0.039) * h;
    let thigh = (0.530 - 0.285) * h;
    let (ms, mth) = (2.0 * 0.0465 * mt, 2.0 * 0.100 * mt);
    let (zs, zt) = (shank - 0.433 * shank, shank + thigh - 0.433 * thigh);
    let k = (ms * zs + mth * zt) / (ms + mth);
    let i = ms * ((0.302 * shank).powi(2) + (zs - k).powi(2))
        + mth * ((0.323 * thigh).powi(2) + (zt - k).powi(2));
    assert!(close(w.leg.mass, ms + mth) && close(w.leg.com, k) && close(w.leg.inertia, i));
    // mihelj2003: 64 kg, 1.74 m, ankle-hip 0.81 m, hip-shoulder 0.59 m.
    let mj = Body::mihelj2003();
    assert!(close(mj.total_mass(), 64.0) && mj.height == 1.74);
    assert_eq!((mj.leg.length, mj.trunk.length), (0.81, 0.59));
    // Upright equilibrium COP in front of the ankle, inside the base of support.
    for body in presets() {
        let cop = body.cop_equilibrium();
        assert!(
            body.foot.heel_x < 0.0 && 0.0 < cop && cop < body.foot.toe_x,
            "{}",
            body.name
        );
    }
}

#[test]
fn unknown_preset_is_an_error_listing_the_valid_ones() {
    for bad in ["tall", "Li2012", "", "winter "] {
        match Body::preset(bad) {
            Err(ModelError::UnknownPreset { name, valid }) => {
                assert_eq!(name, bad);
                for p in PRESETS {
                    assert!(valid.contains(p), "{valid}");
                }
            }
            other => panic!("{bad}: {other:?}"),
        }
    }
}

type Mutation = (&'static str, fn(&mut Body, f64), &'static [f64]);

const NON_FINITE: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

/// Every field with values that must be rejected, and the name the error must carry.
/// (Non-finite values are added to each list in the test.)
fn mutations() -> Vec<Mutation> {
    vec![
        ("height", |b, v| b.height = v, &[0.0, -1.76, 0.5]),
        ("gravity", |b, v| b.gravity = v, &[0.0, -9.81]),
        ("leg.mass", |b, v| b.leg.mass = v, &[0.0, -1.0]),
        ("leg.length", |b, v| b.leg.length = v, &[0.0, -0.8]),
        ("leg.com", |b, v| b.leg.com = v, &[0.0, -0.1]),
        ("leg.inertia", |b, v| b.leg.inertia = v, &[-0.1]),
        ("trunk.mass", |b, v| b.trunk.mass = v, &[0.0, -1.0]),
        ("trunk.length", |b, v| b.trunk.length = v, &[0.0, -0.5]),
        ("trunk.com", |b, v| b.trunk.com = v, &[0.0, -0.1]),
        ("trunk.inertia", |b, v| b.trunk.inertia = v, &[-0.1]),
        ("foot.mass", |b, v| b.foot.mass = v, &[-1.0]),
        (
            "foot.ankle_height",
            |b, v| b.foot.ankle_height = v,
            &[0.0, -0.05],
        ),
        ("foot.com_x", |b, v| b.foot.com_x = v, &[]),
        ("foot.heel_x", |b, v| b.foot.heel_x = v, &[0.0, -0.0, 0.05]),
        ("foot.toe_x", |b, v| b.foot.toe_x = v, &[0.0, -0.05]),
        (
            "limits.theta1_min",
            |b, v| b.limits.theta1_min = v,
            &[0.0, 0.1, -4.0],
        ),
        (
            "limits.theta1_max",
            |b, v| b.limits.theta1_max = v,
            &[0.0, -0.1, 4.0],
        ),
        (
            "limits.theta2_min",
            |b, v| b.limits.theta2_min = v,
            &[0.0, 0.1, -4.0],
        ),
        (
            "limits.theta2_max",
            |b, v| b.limits.theta2_max = v,
            &[0.0, -0.1, 4.0],
        ),
    ]
}

fn expect_invalid(body: &Body, field: &str, what: &str) {
    match body.validate() {
        Err(ModelError::InvalidParameter(posture_model::InvalidParameter {
            name,
            value,
            valid,
        })) => {
            assert_eq!(name, field, "{what}: wrong field named ({value}: {valid})");
            assert!(!valid.is_empty());
        }
        other => panic!("{what}: expected InvalidParameter {field}, got {other:?}"),
    }
    // Everything that builds on a body validates it first.
    assert!(
        matches!(
            LinearModel::linearize(body),
            Err(ModelError::InvalidParameter(
                posture_model::InvalidParameter { .. }
            ))
        ),
        "{what}"
    );
}

#[test]
fn every_bad_field_is_named() {
    for base in presets() {
        for (field, set, values) in mutations() {
            for &v in values.iter().chain(NON_FINITE.iter()) {
                let mut b = base.clone();
                set(&mut b, v);
                expect_invalid(&b, field, &format!("{} {field} = {v}", base.name));
            }
        }
    }
}

#[test]
fn consistency_errors_name_the_offending_field() {
    for base in presets() {
        let n = &base.name;
        // Centre of mass beyond the segment's end.
        for seg in ["leg", "trunk"] {
            let mut b = base.clone();
            let s = if seg == "leg" {
                &mut b.leg
            } else {
                &mut b.trunk
            };
            s.com = s.length + 1e-3;
            expect_invalid(
                &b,
                &format!("{seg}.com"),
                &format!("{n} {seg}.com > length"),
            );
        }
        // The centre of mass exactly at the end is fine (li2012 has k2 = L2).
        let mut b = base.clone();
        b.leg.com = b.leg.length;
        b.validate().unwrap();
        // Feet's centre of mass outside the base of support.
        let mut b = base.clone();
        b.foot.com_x = b.foot.heel_x - 1e-3;
        expect_invalid(&b, "foot.com_x", &format!("{n} foot.com_x behind heel"));
        let mut b = base.clone();
        b.foot.com_x = b.foot.toe_x + 1e-3;
        expect_invalid(&b, "foot.com_x", &format!("{n} foot.com_x in front of toe"));
        // Segments longer than the body.
        let mut b = base.clone();
        b.leg.length = b.height;
        expect_invalid(&b, "height", &format!("{n} leg longer than the body"));
        let mut b = base.clone();
        b.trunk.length = b.height - b.leg.length;
        b.trunk.com = 0.5 * b.trunk.length;
        expect_invalid(
            &b,
            "height",
            &format!("{n} trunk longer than the rest of the body"),
        );
        let mut b = base.clone();
        b.foot.ankle_height = b.height - b.leg.length - b.trunk.length + 1e-3;
        expect_invalid(&b, "height", &format!("{n} ankle too high"));
        // Limits that are valid edge-wise: zero inertia (point masses) and massless feet.
        let mut b = base.clone();
        b.leg.inertia = 0.0;
        b.trunk.inertia = 0.0;
        b.foot.mass = 0.0;
        b.validate().unwrap();
        LinearModel::linearize(&b).unwrap();
    }
}

#[test]
fn toml_overrides_field_by_field() {
    let b = Body::from_toml_str("preset = \"winter\"\n[trunk]\nmass = 55.0\n").unwrap();
    let mut want = Body::winter();
    want.trunk.mass = 55.0;
    want.name = "winter (modified)".into();
    assert_eq!(b, want);
    // Integers are accepted for floats.
    assert_eq!(
        Body::from_toml_str("preset = \"winter\"\n[trunk]\nmass = 55\n").unwrap(),
        want
    );
    // Top level and nested, several fields, default preset li2012.
    let b = Body::from_toml_str(
        "height = 1.8\ngravity = 9.80665\n[foot]\ntoe_x = 0.2\n[limits]\ntheta2_max = 1.0\n",
    )
    .unwrap();
    let mut want = Body::li2012();
    want.height = 1.8;
    want.gravity = 9.80665;
    want.foot.toe_x = 0.2;
    want.limits.theta2_max = 1.0;
    want.name = "li2012 (modified)".into();
    assert_eq!(b, want);
    // Empty file: the default preset under its own name; a preset alone: that preset.
    assert_eq!(Body::from_toml_str("").unwrap(), Body::li2012());
    assert_eq!(
        Body::from_toml_str("preset = \"mihelj2003\"").unwrap(),
        Body::mihelj2003()
    );
    // A user's name is kept.
    assert_eq!(
        Body::from_toml_str("name = \"me\"\npreset = \"winter\"")
            .unwrap()
            .name,
        "me"
    );
    // Round trip of every preset through TOML.
    for body in presets() {
        assert_eq!(Body::from_toml_str(&body.to_toml_string()).unwrap(), body);
    }
}

#[test]
fn toml_errors() {
    for text in [
        "weight = 70.0",
        "[leg]\nweight = 3.0",
        "[trunk]\nmas = 50.0",
        "[foot]\nsize = 0.2",
        "[limits]\ntheta3_max = 1.0",
        "[arms]\nmass = 5.0",
    ] {
        assert!(
            matches!(Body::from_toml_str(text), Err(ModelError::Toml(_))),
            "unknown key accepted: {text}"
        );
    }
    for text in [
        "height = ",
        "[trunk",
        "height = 1.8\nheight = 1.9",
        "[trunk]\nmass = \"heavy\"",
        "leg = 5.0",
    ] {
        assert!(
            matches!(Body::from_toml_str(text), Err(ModelError::Toml(_))),
            "bad TOML accepted: {text}"
        );
    }
    // An invalid value names the field; values are validated after merging.
    for (text, field) in [
        ("preset = 3", "preset"),
        ("[foot]\nheel_x = 0.1", "foot.heel_x"),
        ("preset = \"winter\"\n[trunk]\nmass = -55.0", "trunk.mass"),
        ("[limits]\ntheta1_min = nan", "limits.theta1_min"),
    ] {
        match Body::from_toml_str(text) {
            Err(ModelError::InvalidParameter(posture_model::InvalidParameter { name, .. })) => {
                assert_eq!(name, field, "{text}")
            }
            other => panic!("{text}: {other:?}"),
        }
    }
    match Body::from_toml_str("preset = \"tall\"") {
        Err(ModelError::UnknownPreset { name, .. }) => assert_eq!(name, "tall"),
        other => panic!("{other:?}"),
    }
}

/// Relative tolerance of the scaling checks: the scaled body is built by the same arithmetic
/// as `winter()`, so only rounding separates `m H²` scaled inertias (a few ulps).
const SCALING_REL_TOL: f64 = 1e-12;

#[test]
fn a_scaled_winter_body_at_winter_size_is_the_winter_body() {
    let mut b = Body::from_height_mass(1.76, 76.0).unwrap();
    assert_ne!(b.name, "winter");
    b.name = "winter".into();
    assert_eq!(b, Body::winter());
}

#[test]
fn a_scaled_body_scales_lengths_with_height_masses_with_mass_and_inertias_with_m_h2() {
    let w = Body::winter();
    let (h, m) = (1.575, 54.2);
    let b = Body::from_height_mass(h, m).unwrap();
    let (sh, sm) = (h / w.height, m / w.total_mass());
    let close = |a: f64, e: f64| (a - e).abs() <= SCALING_REL_TOL * e.abs();
    assert!(close(b.height, h));
    assert!(close(b.total_mass(), m));
    for (bs, ws) in [(&b.leg, &w.leg), (&b.trunk, &w.trunk)] {
        assert!(close(bs.length, ws.length * sh));
        assert!(close(bs.com, ws.com * sh));
        assert!(close(bs.mass, ws.mass * sm));
        assert!(close(bs.inertia, ws.inertia * sm * sh * sh));
    }
    assert!(close(b.foot.toe_x, w.foot.toe_x * sh));
    assert!(close(b.foot.heel_x, w.foot.heel_x * sh));
}

#[test]
fn a_scaled_body_out_of_range_names_the_parameter_and_range() {
    let e = Body::from_height_mass(5.0, 70.0).unwrap_err().to_string();
    assert!(
        e.contains("height") && e.contains('5') && e.contains("[0.3, 3]"),
        "{e}"
    );
    let e = Body::from_height_mass(1.7, -3.0).unwrap_err().to_string();
    assert!(
        e.contains("mass") && e.contains("-3") && e.contains("700"),
        "{e}"
    );
    assert!(Body::from_height_mass(f64::NAN, 70.0).is_err());
}
