#!/usr/bin/env python3
"""Write the C3D force-platform fixtures of posture-io's tests from bundled BDS trials.

    python scripts/make_c3d_fixtures.py [BDS_DIR] [OUT_DIR]

BDS_DIR defaults to the repository's data/bds, OUT_DIR to
crates/posture-io/tests/fixtures/c3d. Needs numpy and ezc3d (`pip install ezc3d`).

The BDS files give forces (N) and moments (N m) about the centre of the plate's surface in
the plate's frame, x antero-posterior (see posture-io's BDS reader), and their COP columns are
`COPx = -My/Fz`, `COPy = Mx/Fz`. The fixtures store the same loads as C3D analog channels:

* `bds00001_type2.c3d`: BDS00001, all 60 s at 100 Hz, one TYPE 2 plate. Analog channel 1 is
  an unrelated signal, the plate's channels are 2..7 (Fx Fy Fz in N, Mx My Mz in N mm). The
  moments are about the transducer origin 40 mm below the surface and off-centre, with
  FORCE_PLATFORM:ORIGIN = (0.5, -0.3, -40) mm (the vector from the transducer origin to the
  surface centre, the sign convention of ezc3d and BTK). ANALOG:SCALE 1, GEN_SCALE 1.
* `bds_two_plates_type4.c3d`: the first 30 s of two trials, POINT:RATE 50 Hz and ANALOG:RATE
  100 Hz (two analog samples per frame). Plate 1, TYPE 2, carries BDS00002; plate 2, TYPE 4,
  carries BDS00001 through a non-identity, non-symmetric calibration matrix C: the stored
  channels are C^-1 [F; M] so that C x channels = [F; M]. ORIGIN of plate 2 is written with
  the opposite sign, (-0.5, 0.3, 40) mm, which readers normalise to a negative z (ezc3d, BTK).
  Per-channel ANALOG:SCALE and a GEN_SCALE that are not 1 (ezc3d stores
  value / (SCALE GEN_SCALE) and writes ANALOG:OFFSET 0 for float data).

Every file is read back here with ezc3d's own force-platform module, whose COP must equal the
BDS COP columns to 1e-7 m (float32 storage and the 6 printed decimals), so the fixtures do
not rest on posture-io's reading of the parameters alone.
"""

import sys
from pathlib import Path

import ezc3d
import numpy as np

REPO = Path(__file__).resolve().parent.parent
BDS_DIR = Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "data" / "bds"
OUT_DIR = Path(sys.argv[2]) if len(sys.argv) > 2 else REPO / "crates/posture-io/tests/fixtures/c3d"

# Plate surface half sizes, mm (an AMTI OR6-size plate, 464 x 508 mm); x is AP.
HALF_X_MM, HALF_Y_MM = 232.0, 254.0
# ORIGIN: from the transducer origin to the surface centre, mm, plate frame.
ORIGIN_MM = np.array([0.5, -0.3, -40.0])
# Agreement asked of ezc3d's COP with the BDS COP columns, m: float32 channels (7 digits of
# a 540 N force and a 43000 N mm moment: about 1e-8 m) and the 1e-8 m printed COP.
COP_CHECK_M = 1e-7
# The calibration matrix of the TYPE 4 plate: gains near 1 and cross-talk terms, well
# conditioned, not symmetric (a transposed reading gives another COP).
CAL = np.eye(6)
CAL[np.diag_indices(6)] = [1.02, 0.97, 1.01, 0.99, 1.03, 0.98]
CAL[0, 1], CAL[1, 0] = 0.020, -0.015
CAL[2, 0], CAL[2, 1] = 0.010, 0.012
CAL[3, 1], CAL[3, 2] = 15.0, 0.8  # N mm per N: moments pick up force cross-talk
CAL[4, 0], CAL[4, 2] = -12.0, -0.6
CAL[5, 3], CAL[4, 3] = 0.004, 0.01


def load_bds(trial, n=None):
    d = np.loadtxt(BDS_DIR / f"{trial}.txt", skiprows=1)
    if n is not None:
        d = d[:n]
    f = d[:, 1:4]
    m_surface_nmm = d[:, 4:7] * 1e3
    cop_m = d[:, 7:9] * 1e-2
    return f, m_surface_nmm, cop_m


def about_transducer(f, m_surface_nmm, origin_mm):
    """Moments about the transducer origin O from those about the surface centre S, with
    origin_mm = S - O: M_S = M_O + (O - S) x F, so M_O = M_S + (S - O) x F."""
    return m_surface_nmm + np.cross(origin_mm, f)


def corners(dx_mm):
    # Corners 1..4 at the plate's (+x+y), (-x+y), (-x-y), (+x-y): a plate frame equal to the
    # lab's, shifted by dx_mm along x.
    c = np.array(
        [
            [HALF_X_MM, HALF_Y_MM, 0.0],
            [-HALF_X_MM, HALF_Y_MM, 0.0],
            [-HALF_X_MM, -HALF_Y_MM, 0.0],
            [HALF_X_MM, -HALF_Y_MM, 0.0],
        ]
    )
    c[:, 0] += dx_mm
    return c.T  # (3, 4)


def new_c3d(point_rate, analog_rate, labels, units, scale, gen_scale, analogs):
    c = ezc3d.c3d()
    del c["data"]["rotations"]
    n_frames = analogs.shape[1] * point_rate // analog_rate
    c["data"]["points"] = np.zeros((4, 0, int(n_frames)))
    c["parameters"]["POINT"]["RATE"]["value"] = np.array([float(point_rate)])
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    c["parameters"]["ANALOG"]["RATE"]["value"] = np.array([float(analog_rate)])
    c["parameters"]["ANALOG"]["LABELS"]["value"] = labels
    c["parameters"]["ANALOG"]["UNITS"]["value"] = units
    c["parameters"]["ANALOG"]["SCALE"]["value"] = np.asarray(scale, dtype=float)
    c["parameters"]["ANALOG"]["OFFSET"]["value"] = np.zeros(len(labels), dtype=int)
    c["parameters"]["ANALOG"]["GEN_SCALE"]["value"] = np.array([gen_scale])
    c["data"]["analogs"] = analogs[np.newaxis, :, :]
    return c


def set_plates(c, types, corner_list, origins, channels, cal=None):
    fp = c["parameters"]["FORCE_PLATFORM"]
    n = len(types)
    fp["USED"]["value"] = np.array([n])
    fp["TYPE"]["value"] = np.array(types)
    fp["ZERO"]["value"] = np.array([1, 0])
    fp["CORNERS"]["value"] = np.stack(corner_list, axis=-1)  # (3, 4, n)
    fp["ORIGIN"]["value"] = np.stack(origins, axis=-1)  # (3, n)
    fp["CHANNEL"]["value"] = np.stack(channels, axis=-1)  # (6, n)
    if cal is not None:
        fp["CAL_MATRIX"]["value"] = np.stack(cal, axis=-1)  # (6, 6, n), [row, column, plate]


def check(path, expected_cops):
    """ezc3d's force-platform COP (lab frame = plate frame shifted) against the BDS COP."""
    r = ezc3d.c3d(str(path), extract_forceplat_data=True)
    for k, (cop_m, dx_mm) in enumerate(expected_cops):
        if cop_m is None:
            continue
        got = r["data"]["platform"][k]["center_of_pressure"]  # (3, n), mm
        ap = (got[0] - dx_mm) * 1e-3
        ml = got[1] * 1e-3
        err = max(np.abs(ap - cop_m[:, 0]).max(), np.abs(ml - cop_m[:, 1]).max())
        print(f"{path.name} plate {k + 1}: ezc3d COP vs BDS COP, max |difference| {err:.2e} m")
        if not err < COP_CHECK_M:
            raise SystemExit(f"{path.name} plate {k + 1}: COP differs by {err} m")


def main():
    OUT_DIR.mkdir(parents=True, exist_ok=True)

    # TYPE 2, one plate, 60 s.
    f, m_s, cop = load_bds("BDS00001")
    m_o = about_transducer(f, m_s, ORIGIN_MM)
    n = len(f)
    t = np.arange(n) / 100.0
    other = np.sin(2 * np.pi * 1.3 * t)  # an unrelated channel before the plate's
    analogs = np.vstack([other, f.T, m_o.T])
    c = new_c3d(
        100,
        100,
        ["EMG1", "Fx1", "Fy1", "Fz1", "Mx1", "My1", "Mz1"],
        ["V", "N", "N", "N", "Nmm", "Nmm", "Nmm"],
        [1.0] * 7,
        1.0,
        analogs,
    )
    set_plates(c, [2], [corners(0.0)], [ORIGIN_MM], [np.arange(2, 8)])
    path = OUT_DIR / "bds00001_type2.c3d"
    c.write(str(path))
    check(path, [(cop, 0.0)])

    # Two plates, 30 s, 50 Hz frames with 2 analog samples each.
    n = 3000
    f1, m1_s, cop1 = load_bds("BDS00002", n)
    f2, m2_s, cop2 = load_bds("BDS00001", n)
    m1_o = about_transducer(f1, m1_s, ORIGIN_MM)
    m2_o = about_transducer(f2, m2_s, ORIGIN_MM)
    raw2 = np.linalg.solve(CAL, np.hstack([f2, m2_o]).T)  # C raw = [F; M]
    # Plate 1 on channels 1..6 in the order Fz Fx Fy My Mx Mz, plate 2 on 7..12.
    plate1 = np.vstack([f1[:, 2], f1[:, 0], f1[:, 1], m1_o[:, 1], m1_o[:, 0], m1_o[:, 2]])
    analogs = np.vstack([plate1, raw2])
    scale = [0.5, 2.0, 1.0, 0.25, 4.0, 1.0, 1.5, 0.8, 2.5, 0.2, 0.4, 3.0]
    c = new_c3d(
        50,
        100,
        ["Fz1", "Fx1", "Fy1", "My1", "Mx1", "Mz1", "F1x2", "F2y2", "F3z2", "M1x2", "M2y2", "M3z2"],
        ["N", "N", "N", "N.mm", "N.mm", "N.mm", "N", "N", "N", "Nmm", "Nmm", "Nmm"],
        scale,
        0.9,
        analogs,
    )
    set_plates(
        c,
        [2, 4],
        [corners(-600.0), corners(600.0)],
        [ORIGIN_MM, -ORIGIN_MM],
        [np.array([2, 3, 1, 5, 4, 6]), np.arange(7, 13)],
        cal=[np.zeros((6, 6)), CAL],
    )
    path = OUT_DIR / "bds_two_plates_type4.c3d"
    c.write(str(path))
    check(path, [(cop1, -600.0), (cop2, 600.0)])
    for p in sorted(OUT_DIR.glob("*.c3d")):
        print(f"{p}: {p.stat().st_size} bytes")


if __name__ == "__main__":
    main()
