//! `posture-cli linearize`.

use std::fmt::Write;

use posture_model::{LinearModel, Units};
use serde_json::json;

use crate::args::LinearizeArgs;
use crate::console::{matrix_text, rows};

/// Run the subcommand.
pub fn run(args: &LinearizeArgs) -> anyhow::Result<()> {
    let body = crate::body_arg::resolve(&args.body)?;
    if let Some(dt) = args.dt {
        posture_model::check_dt_s("--dt", dt)?;
    }
    let units = Units::of(&body);
    let si = LinearModel::linearize(&body)?;
    let nd = si.nondimensional(&units)?;
    let poles = si.poles();
    let poles_nd = nd.poles();
    let modes = si.modes();
    let disc = match args.dt {
        Some(dt) => Some((dt, si.discretize(dt)?, nd.discretize(units.time_to_nd(dt))?)),
        None => None,
    };
    let cplx = |v: &[nalgebra::Complex<f64>]| v.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>();

    if args.json {
        let mut obj = json!({
            "body": body,
            "total_mass_kg": body.total_mass(),
            "units": {"beta_s": units.beta, "length_m": units.length, "torque_nm": units.torque},
            "state": ["theta1_rad", "theta2_rad", "theta1_dot_rad_s", "theta2_dot_rad_s"],
            "input": ["u_ankle_nm", "u_hip_nm"],
            "cop_equilibrium_m": si.cop_equilibrium,
            "A": rows(&si.a), "B": rows(&si.b), "C": rows(&si.c), "D": rows(&si.d),
            "poles": cplx(&poles),
            "A_nd": rows(&nd.a), "B_nd": rows(&nd.b), "C_nd": rows(&nd.c), "D_nd": rows(&nd.d),
            "poles_nd": cplx(&poles_nd),
            "modes": modes.iter().map(|m| json!({
                "lambda_squared_per_s2": m.lambda_squared,
                "shape_theta1_theta2": m.shape,
            })).collect::<Vec<_>>(),
        });
        if let Some((dt, d_si, d_nd)) = &disc {
            obj["dt_s"] = json!(dt);
            obj["Abar"] = json!(rows(&d_si.a));
            obj["Bbar"] = json!(rows(&d_si.b));
            obj["dt_nd"] = json!(d_nd.dt);
            obj["Abar_nd"] = json!(rows(&d_nd.a));
            obj["Bbar_nd"] = json!(rows(&d_nd.b));
        }
        crate::outln!("{}", serde_json::to_string_pretty(&obj)?);
        return Ok(());
    }

    let mut s = String::new();
    let f = &body.foot;
    let _ = writeln!(s, "Body `{}` (SI)", crate::console::printable(&body.name));
    let _ = writeln!(
        s,
        "  height L = {:.4} m, total mass M = {:.3} kg, g = {} m/s^2",
        body.height,
        body.total_mass(),
        body.gravity
    );
    let _ = writeln!(
        s,
        "  {:<6} {:>9} {:>9} {:>9} {:>11}",
        "", "mass kg", "length m", "com m", "inertia kgm2"
    );
    for (n, g) in [("leg", &body.leg), ("trunk", &body.trunk)] {
        let _ = writeln!(
            s,
            "  {:<6} {:>9.3} {:>9.4} {:>9.4} {:>11.4}",
            n, g.mass, g.length, g.com, g.inertia
        );
    }
    let _ = writeln!(
        s,
        "  foot   mass {:.3} kg, ankle height {:.4} m, com x {:.4} m, heel {:.4} m, toe {:.4} m",
        f.mass, f.ankle_height, f.com_x, f.heel_x, f.toe_x
    );
    let _ = writeln!(
        s,
        "  COP* (equilibrium) = {:.3} mm",
        1e3 * si.cop_equilibrium
    );
    let _ = writeln!(s, "\nState x = [theta1, theta2, theta1_dot, theta2_dot] (rad, rad/s); input u = [u_ankle, u_hip] (N m)");
    let _ = writeln!(s, "COP - COP* = C x + D u (m)\n");
    s += &matrix_text("A (1/s, 1/s^2)", &si.a);
    s += &matrix_text("B (1/(kg m^2))", &si.b);
    s += &matrix_text("C (m/rad, m s/rad)", &si.c);
    s += &matrix_text("D (m/(N m))", &si.d);
    let _ = writeln!(
        s,
        "\nDimensionless units: beta = sqrt(L/g) = {:.6} s, torque unit M g L = {:.3} N m, COP unit L = {} m\n",
        units.beta, units.torque, units.length
    );
    s += &matrix_text("A_nd", &nd.a);
    s += &matrix_text("B_nd", &nd.b);
    s += &matrix_text("C_nd", &nd.c);
    s += &matrix_text("D_nd", &nd.d);
    let _ = writeln!(s, "\nOpen-loop poles (1/s; dimensionless = beta x SI):");
    for (p, q) in poles.iter().zip(&poles_nd) {
        let _ = writeln!(
            s,
            "  {:>+12.6} {:>+12.6}i    nd: {:>+10.6} {:>+10.6}i",
            p.re, p.im, q.re, q.im
        );
    }
    let _ = writeln!(
        s,
        "\nMode shapes (joint-angle direction [theta1, theta2], poles +-sqrt(lambda^2)):"
    );
    for m in &modes {
        let kind = if m.lambda_squared > 0.0 {
            format!("unstable, growth rate {:.4} 1/s", m.lambda_squared.sqrt())
        } else {
            format!("oscillatory, {:.4} rad/s", (-m.lambda_squared).sqrt())
        };
        let _ = writeln!(
            s,
            "  lambda^2 = {:>+10.4} 1/s^2 ({kind}): [{:+.4}, {:+.4}]",
            m.lambda_squared, m.shape[0], m.shape[1]
        );
    }
    if let Some((dt, d_si, d_nd)) = &disc {
        let _ = writeln!(
            s,
            "\nZero-order hold, dt = {dt} s (dimensionless dt = {:.6}):",
            d_nd.dt
        );
        s += &matrix_text("Abar", &d_si.a);
        s += &matrix_text("Bbar (SI)", &d_si.b);
        s += &matrix_text("Abar_nd", &d_nd.a);
        s += &matrix_text("Bbar_nd", &d_nd.b);
    }
    crate::out!("{s}");
    Ok(())
}
