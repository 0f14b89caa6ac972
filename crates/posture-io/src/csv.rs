//! A run as CSV: one row per step, streamed while the run is simulated.
//!
//! Columns ([`CSV_HEADER`]), SI units as their names say: time `t_s` (s); the true state
//! `theta1_rad, theta2_rad, theta1_dot_rad_s, theta2_dot_rad_s` (ankle and hip angle, rad,
//! positive forward lean of the legs and flexion of the trunk relative to the legs, ARCHITECTURE.md
//! section 2, and their rates, rad/s); the controller's estimate `est_*` of the state at which
//! its command acts (`x̂(k + n_a | k)`); the commands `cmd_ankle_nm, cmd_hip_nm` issued at the
//! step and the torques `torque_ankle_nm, torque_hip_nm` acting during it (N m); the plant's
//! COP `cop_m` and the linearized COP `cop_linear_m` (m, antero-posterior, from the ankle,
//! positive forward); the controller's `backend` (`lqr`, `newton` or `clarabel`), its
//! `iterations` and `fell_back` (1 when the quartic MPC fell back to Clarabel at that step).
//! Numbers are written with Rust's shortest round-trip formatting, so reading them back gives
//! the same `f64`.

use std::io::Write;

use posture_mpc::Backend;
use posture_sim::{Recorder, StepRecord};

/// The header line of [`CsvRecorder`] (without the newline).
pub const CSV_HEADER: &str = "t_s,theta1_rad,theta2_rad,theta1_dot_rad_s,theta2_dot_rad_s,est_theta1_rad,est_theta2_rad,est_theta1_dot_rad_s,est_theta2_dot_rad_s,cmd_ankle_nm,cmd_hip_nm,torque_ankle_nm,torque_hip_nm,cop_m,cop_linear_m,backend,iterations,fell_back";

/// Streams a run's steps as CSV rows to `W` (for example an [`crate::AtomicFile`]).
#[derive(Debug)]
pub struct CsvRecorder<W: Write> {
    out: W,
}

impl<W: Write> CsvRecorder<W> {
    /// Write the header line and return the recorder.
    ///
    /// # Errors
    /// The writer's error.
    pub fn new(mut out: W) -> std::io::Result<Self> {
        writeln!(out, "{CSV_HEADER}")?;
        Ok(Self { out })
    }

    /// The writer, after the last row.
    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: Write> Recorder for CsvRecorder<W> {
    fn record(&mut self, r: &StepRecord) -> Result<(), String> {
        let backend = match r.status.backend {
            Backend::Lqr => "lqr",
            Backend::Newton => "newton",
            Backend::Clarabel => "clarabel",
        };
        let [x1, x2, x3, x4] = r.state;
        let [e1, e2, e3, e4] = r.estimate;
        let [c1, c2] = r.command;
        let [u1, u2] = r.torque;
        writeln!(
            self.out,
            "{},{x1},{x2},{x3},{x4},{e1},{e2},{e3},{e4},{c1},{c2},{u1},{u2},{},{},{backend},{},{}",
            r.t_s,
            r.cop_m,
            r.cop_linear_m,
            r.status.iterations,
            u8::from(r.status.fell_back)
        )
        .map_err(|e| format!("cannot write the CSV file: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use posture_sim::{simulate, Overrides, Scenario};

    /// Every row has the header's number of fields, and the numbers read back are the
    /// trajectory's own (shortest round-trip formatting).
    #[test]
    fn rows_round_trip_the_trajectory() {
        let mut sc = Scenario::default();
        Overrides {
            duration: Some(0.5),
            ..Default::default()
        }
        .apply(&mut sc)
        .unwrap();
        let (_, traj) = simulate(&sc).unwrap();
        let mut rec = CsvRecorder::new(Vec::new()).unwrap();
        posture_sim::run(&sc, &mut rec, None).unwrap();
        let text = String::from_utf8(rec.into_inner()).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), 18);
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), traj.t_s.len());
        for (k, row) in rows.iter().enumerate() {
            assert_eq!(row.len(), header.len(), "row {k}");
            assert_eq!(row[0].parse::<f64>().unwrap(), traj.t_s[k]);
            assert_eq!(row[1].parse::<f64>().unwrap(), traj.state[k][0]);
            assert_eq!(row[12].parse::<f64>().unwrap(), traj.torque[k][1]);
            assert_eq!(row[13].parse::<f64>().unwrap(), traj.cop_m[k]);
        }
    }
}
