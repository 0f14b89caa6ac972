//! C3D force platforms (<https://www.c3d.org>): the COP of one plate of TYPE 2 or 4 from its
//! force and moment analog channels.
//!
//! The file is parsed by the `c3dio` crate (header, parameter section, analog data with
//! `ANALOG:SCALE`, `OFFSET`, `GEN_SCALE` applied, processor formats); this module interprets
//! the `FORCE_PLATFORM` group itself, as the C3D documentation and ezc3d define it:
//!
//! * `USED` plates; `TYPE` of each (2: six channels `Fx Fy Fz Mx My Mz`; 4: the same six
//!   channels through a 6 x 6 calibration matrix); other types are refused.
//! * `CHANNEL(6 or 8, USED)`: the plate's 1-based analog channel numbers, in the order
//!   `Fx Fy Fz Mx My Mz`.
//! * `CAL_MATRIX(6, 6, USED)` for type 4: `[F; M] = C x channels`, `C(row, column, plate)` with
//!   the row index varying fastest in the file (ezc3d's reading).
//! * `ORIGIN(3, USED)`: the vector between the transducer's origin (about which the moments
//!   are measured) and the centre of the plate's surface, in the plate's frame and in
//!   `POINT:UNITS`. Manufacturers write it with either sign; as ezc3d and BTK do, a positive z
//!   is negated so that the vector is taken from the transducer origin to the surface centre,
//!   the surface above the origin. The COP is then [`cop_from_forces`] with this vector as the
//!   offset: `(px, py) = ((dz Fx - My) / Fz, (Mx + dz Fy) / Fz)` relative to the surface
//!   centre, which equals ezc3d's `-M_s.y / Fz`, `M_s.x / Fz` with `M_s` the moment about the
//!   surface centre.
//! * `CORNERS(3, 4, USED)`, in `POINT:UNITS`: only the plate's size is used, to refuse a COP
//!   that leaves the plate's surface (wrong moment units, a wrong `ORIGIN`, nobody on the
//!   plate): corners 1, 2, 4 give the half sizes `|c1 - c2| / 2` along x and `|c1 - c4| / 2`
//!   along y.
//!
//! Units: forces in `N` (`ANALOG:UNITS`), moments in `Nmm` (also `N.mm`, `N*mm`, `N mm`) or
//! `Nm` (`N.m`, `N*m`, `N m`); for a type 4 plate the units of the force and moment channels
//! are those of the calibrated forces and moments. Lengths in `POINT:UNITS` (`mm`, the C3D
//! default when absent, `cm` or `m`). The sampling rate is `ANALOG:RATE` (every analog sample
//! of a frame is one COP sample).
//!
//! # Which axis is antero-posterior
//!
//! **The plate's x axis is AP and its y axis ML**, with their signs as the plate has them: the
//! BDS reader's choice (the BDS plate's x is AP, see its documentation) and the table reader's
//! convention for force and moment columns. A C3D file says how the plate lies in the
//! laboratory (`CORNERS`), but not how the subject stands on it; a plate whose y axis is the
//! subject's AP axis swaps AP and ML, which changes the AP metrics and not the planar ones.
//! The COP is reported in m in the plate's frame, relative to the centre of its surface.
//!
//! # Where c3dio is worked around
//!
//! c3dio 0.8 drops a type 4 plate's `CAL_MATRIX` while reading it (its force-platform
//! reader fills the matrices after the plates' slots), fails on a missing `CHANNEL` by
//! panicking, and indexes without bounds checks on some damaged files. So the
//! `FORCE_PLATFORM` group is hidden from c3dio's force-platform reader (its name is changed,
//! in a copy of the bytes, to [`RAW_GROUP`] of the same length, found by following the
//! parameter section's record links), its parameters are read as c3dio parsed them, and
//! c3dio is called under `catch_unwind`, a panic becoming an error naming the file, with the
//! panic hook silenced for that call on that thread ([`quiet_panics`]: the user sees only the
//! clean error, no panic message or backtrace on standard error). c3dio also reads a
//! truncated data section as a shorter record without error; the frames it returns are
//! compared with the header's frame count.

use std::io::Read;
use std::path::Path;

use c3dio::{C3d, C3dParseError, Parameter, ParameterData};

use super::{cop_from_forces, CopRecording, ForcePlateError, Result};

/// Largest C3D file read, bytes (128 MiB, a 24-channel float recording at 1 kHz for 23
/// minutes): the file is read whole, copied once and its analog data held as `f64` (up to 4
/// times its size for 16-bit data), so this bounds the memory to about 1 GiB.
pub const MAX_C3D_BYTES: u64 = 128 << 20;

/// Relative margin beyond the plate's surface (from `CORNERS`) within which a COP sample is
/// accepted: the COP cannot leave the surface, and a COP beyond it by more than 10% of the
/// plate's half size is a wrong unit, `ORIGIN` or calibration, or no load on the plate.
pub const PLATE_EDGE_MARGIN: f64 = 0.10;

/// The name the `FORCE_PLATFORM` group is given in the copy of the file handed to c3dio
/// (same length, 14 bytes), so that c3dio keeps its parameters as they are.
pub const RAW_GROUP: &str = "POSTURE_FP_RAW";

const FP: &str = "FORCE_PLATFORM";
/// The C3D key in byte 2 of the header and of the parameter section.
const C3D_KEY: u8 = 0x50;
const BLOCK: usize = 512;

/// `true` when the file's name ends in `.c3d` (any case) or its first bytes are a C3D header
/// (byte 2 the key `0x50`, the parameter section's processor byte 84, 85 or 86).
pub fn is_c3d(path: &Path) -> bool {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
    {
        return true;
    }
    let mut head = Vec::with_capacity(4 * BLOCK);
    let Ok(f) = std::fs::File::open(path) else {
        return false;
    };
    if f.take(256 * BLOCK as u64).read_to_end(&mut head).is_err() {
        return false;
    }
    looks_like_c3d(&head)
}

/// `true` when `bytes` (the start of a file) are a C3D header and parameter section start.
pub fn looks_like_c3d(bytes: &[u8]) -> bool {
    if bytes.len() < 2 || bytes[1] != C3D_KEY || bytes[0] < 2 {
        return false;
    }
    let p = (bytes[0] as usize - 1) * BLOCK;
    bytes
        .get(p + 3)
        .is_some_and(|&b| (0x54..=0x56).contains(&b))
}

/// Read one force platform of a C3D file, see [`parse_c3d`].
///
/// # Errors
/// As [`parse_c3d`]; [`ForcePlateError::Io`] for an unreadable file, and
/// [`ForcePlateError::C3d`] for a file larger than [`MAX_C3D_BYTES`].
pub fn read_c3d(path: &Path, plate: usize) -> Result<CopRecording> {
    let io = |source| ForcePlateError::Io {
        path: path.to_path_buf(),
        source,
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > MAX_C3D_BYTES {
        return Err(c3d_err(
            path,
            "file",
            format!("{len} bytes, more than the {MAX_C3D_BYTES} read (MAX_C3D_BYTES)"),
        ));
    }
    let bytes = std::fs::read(path).map_err(io)?;
    parse_c3d(&bytes, path, plate)
}

thread_local! {
    /// Set while this thread runs c3dio under [`quiet_panics`].
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Clears [`QUIET`] when dropped (also when the closure unwinds).
struct QuietGuard(bool);

impl Drop for QuietGuard {
    fn drop(&mut self) {
        QUIET.with(|q| q.set(self.0));
    }
}

/// `f` under `catch_unwind` with the panic hook silenced for this thread: a panic inside
/// becomes `Err` and prints nothing. The first call wraps the process's hook (once) in one
/// that stays silent on a thread inside `quiet_panics` and calls the previous hook otherwise,
/// so panics elsewhere, on other threads or later, are reported as before.
fn quiet_panics<T>(f: impl FnOnce() -> T) -> std::thread::Result<T> {
    static WRAP: std::sync::Once = std::sync::Once::new();
    WRAP.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(std::cell::Cell::get) {
                previous(info);
            }
        }));
    });
    let _guard = QuietGuard(QUIET.with(|q| q.replace(true)));
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
}

fn c3d_err(path: &Path, field: &str, message: impl Into<String>) -> ForcePlateError {
    ForcePlateError::C3d {
        path: path.to_path_buf(),
        field: field.to_string(),
        message: message.into(),
    }
}

/// The COP of force platform `plate` (1-based) of the C3D file `bytes` (named `source` in
/// errors): AP = the plate's x, ML = its y, m, relative to the centre of the plate's surface,
/// at `ANALOG:RATE` (see the module documentation for the parameters and conventions).
///
/// # Errors
/// [`ForcePlateError::InvalidOption`] for `plate = 0`; [`ForcePlateError::C3d`] naming the part
/// of the file: a truncated or damaged `header`, `parameters` or `data` section, no
/// `FORCE_PLATFORM` group, a missing or unusable parameter (`FORCE_PLATFORM:CHANNEL`, ...,
/// `ANALOG:UNITS`, `POINT:UNITS`), a `plate` beyond `FORCE_PLATFORM:USED`, a plate type other
/// than 2 or 4, a non-finite sample, a zero vertical force or a COP off the plate (`COP`);
/// [`ForcePlateError::Record`] for fewer than 3 samples.
pub fn parse_c3d(bytes: &[u8], source: &Path, plate: usize) -> Result<CopRecording> {
    if plate == 0 {
        return Err(ForcePlateError::invalid(
            "plate",
            "0",
            "a force platform number, 1-based",
        ));
    }
    let err = |field: &str, message: String| c3d_err(source, field, message);
    let sections = sections(bytes, source)?;
    consistent_sizes(bytes, &sections, source)?;
    let mut copy = bytes.to_vec();
    let Some(at) = find_group(bytes, &sections, FP) else {
        return Err(err(
            FP,
            "no FORCE_PLATFORM parameter group: the file describes no force platform".into(),
        ));
    };
    copy[at..at + RAW_GROUP.len()].copy_from_slice(RAW_GROUP.as_bytes());
    let c3d = match quiet_panics(|| C3d::from_bytes(&copy).map_err(|e| describe(&e))) {
        Ok(Ok(c)) => c,
        Ok(Err((field, message))) => return Err(err(&field, message)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            return Err(err(
                "structure",
                format!(
                    "the C3D parser (c3dio) failed on this file ({what}): it is damaged or \
                     truncated"
                ),
            ));
        }
    };
    drop(copy);

    // Frames: the data section must hold the frames the header declares.
    let spf = c3d.analog.samples_per_channel_per_frame as usize;
    if spf == 0 || c3d.analog.cols() == 0 {
        return Err(err(
            "ANALOG:USED",
            "no analog channels: the force platform has no data".into(),
        ));
    }
    let frames_read = c3d.analog.rows() / spf;
    let (first, last) = (c3d.points.first_frame, c3d.points.last_frame);
    let declared = (last as i64 - first as i64 + 1).max(0) as usize;
    if frames_read < declared {
        return Err(err(
            "data",
            format!(
                "truncated: the header declares {declared} frames ({first} to {last}), the data \
                 section holds {frames_read} complete frames ({} bytes after block {})",
                bytes
                    .len()
                    .saturating_sub((sections.data_block - 1) * BLOCK),
                sections.data_block
            ),
        ));
    }

    let group = c3d.parameters.get_group(RAW_GROUP);
    let param = |name: &str| -> Result<&Parameter> {
        group
            .and_then(|g| g.get(name))
            .ok_or_else(|| err(&format!("{FP}:{name}"), "missing".into()))
    };
    let nums = |name: &str| -> Result<Vec<f64>> { numbers(param(name)?, source, name) };
    let used_v = nums("USED")?;
    let used = match used_v.first() {
        Some(&u) if u >= 1.0 && u.fract() == 0.0 => u as usize,
        Some(&u) => {
            return Err(err(
                "FORCE_PLATFORM:USED",
                format!("{u}: the file has no force platform"),
            ))
        }
        None => return Err(err("FORCE_PLATFORM:USED", "empty".into())),
    };
    if plate > used {
        return Err(err(
            "plate",
            format!(
                "plate {plate} asked for, but the file has {used} force platform{} \
                 (FORCE_PLATFORM:USED = {used}): valid 1 to {used}",
                if used == 1 { "" } else { "s" }
            ),
        ));
    }
    let k = plate - 1;
    let need = |name: &str, v: &[f64], per: usize| -> Result<()> {
        if v.len() < per * used {
            return Err(err(
                &format!("{FP}:{name}"),
                format!(
                    "{} values, {per} per plate needed for {used} plate(s)",
                    v.len()
                ),
            ));
        }
        Ok(())
    };
    let types = nums("TYPE")?;
    need("TYPE", &types, 1)?;
    let kind = types[k];
    if kind != 2.0 && kind != 4.0 {
        return Err(err(
            "FORCE_PLATFORM:TYPE",
            format!(
                "plate {plate} is of type {kind}; only types 2 and 4 (channels Fx Fy Fz Mx My Mz) \
                 are read"
            ),
        ));
    }
    let channel_v = nums("CHANNEL")?;
    let per_plate = channel_v.len() / used;
    if channel_v.len() % used != 0 || per_plate < 6 {
        return Err(err(
            "FORCE_PLATFORM:CHANNEL",
            format!(
                "{} values for {used} plate(s): 6 (or 8) channel numbers per plate needed",
                channel_v.len()
            ),
        ));
    }
    let n_analog = c3d.analog.cols();
    let mut channels = [0_usize; 6];
    for (j, c) in channels.iter_mut().enumerate() {
        let v = channel_v[k * per_plate + j];
        if !(v >= 1.0 && v <= n_analog as f64 && v.fract() == 0.0) {
            return Err(err(
                "FORCE_PLATFORM:CHANNEL",
                format!(
                    "plate {plate}, {}: channel {v} is not an analog channel (1 to {n_analog})",
                    ["Fx", "Fy", "Fz", "Mx", "My", "Mz"][j]
                ),
            ));
        }
        *c = v as usize - 1;
    }
    let length_to_m = point_units(&c3d, source)?;
    let origin_v = nums("ORIGIN")?;
    need("ORIGIN", &origin_v, 3)?;
    let mut origin = [0.0; 3];
    for (o, v) in origin.iter_mut().zip(&origin_v[3 * k..3 * k + 3]) {
        *o = v * length_to_m;
    }
    if origin[2] > 0.0 {
        origin = origin.map(|x| -x);
    }
    let corners_v = nums("CORNERS")?;
    need("CORNERS", &corners_v, 12)?;
    let c = &corners_v[12 * k..12 * k + 12];
    let dist = |a: usize, b: usize| {
        (0..3)
            .map(|i| (c[3 * a + i] - c[3 * b + i]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let half = [
        0.5 * dist(0, 1) * length_to_m,
        0.5 * dist(0, 3) * length_to_m,
    ];
    let cal = if kind == 4.0 {
        let v = nums("CAL_MATRIX")?;
        if v.len() < 36 * (k + 1) {
            return Err(err(
                "FORCE_PLATFORM:CAL_MATRIX",
                format!(
                    "{} values: plate {plate} (type 4) needs a 6 x 6 matrix per plate, {} values",
                    v.len(),
                    36 * (k + 1)
                ),
            ));
        }
        let mut m = [[0.0; 6]; 6];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = v[36 * k + 6 * j + i];
            }
        }
        Some(m)
    } else {
        None
    };

    // Units of the six channels.
    let unit = |j: usize| -> String {
        c3d.analog
            .units
            .get(channels[j])
            .map(|u| u.trim().to_string())
            .unwrap_or_default()
    };
    for j in 0..3 {
        if !unit(j).eq_ignore_ascii_case("N") {
            return Err(err(
                "ANALOG:UNITS",
                format!(
                    "channel {} ({}) is in {:?}; forces must be in N",
                    channels[j] + 1,
                    ["Fx", "Fy", "Fz"][j],
                    unit(j)
                ),
            ));
        }
    }
    let mut moment_to_nm = [0.0; 3];
    for j in 0..3 {
        let u = unit(3 + j);
        let compact: String = u
            .chars()
            .filter(|ch| !matches!(ch, '.' | '*' | ' ' | '·'))
            .collect::<String>()
            .to_ascii_lowercase();
        moment_to_nm[j] = match compact.as_str() {
            "nmm" => 1e-3,
            "nm" => 1.0,
            _ => {
                return Err(err(
                    "ANALOG:UNITS",
                    format!(
                        "channel {} ({}) is in {u:?}; moments must be in Nmm or Nm",
                        channels[3 + j] + 1,
                        ["Mx", "My", "Mz"][j]
                    ),
                ))
            }
        };
    }
    let rate = f64::from(c3d.analog.rate);
    if !(rate.is_finite() && rate > 0.0) {
        return Err(err(
            "ANALOG:RATE",
            format!(
                "{}: a sampling rate > 0 Hz is needed",
                posture_core::Num(rate)
            ),
        ));
    }

    let n = frames_read * spf;
    let (mut ap, mut ml) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for r in 0..n {
        let mut raw = [0.0; 6];
        for (j, x) in raw.iter_mut().enumerate() {
            let v = c3d.analog.get(r, channels[j]).copied().unwrap_or(f64::NAN);
            if !v.is_finite() {
                return Err(err(
                    "data",
                    format!(
                        "analog channel {}, sample {}: {v} is not a finite number",
                        channels[j] + 1,
                        r + 1
                    ),
                ));
            }
            *x = v;
        }
        let fm = match &cal {
            Some(m) => {
                let mut out = [0.0; 6];
                for (o, row) in out.iter_mut().zip(m) {
                    *o = row.iter().zip(&raw).map(|(a, b)| a * b).sum();
                }
                out
            }
            None => raw,
        };
        let f = [fm[0], fm[1], fm[2]];
        let m = [
            fm[3] * moment_to_nm[0],
            fm[4] * moment_to_nm[1],
            fm[5] * moment_to_nm[2],
        ];
        let Some((x, y)) = cop_from_forces(f, m, origin) else {
            return Err(err(
                "COP",
                format!(
                    "sample {} (frame {}): vertical force {} N gives no finite COP (nobody on the \
                     plate?)",
                    r + 1,
                    first as usize + r / spf,
                    f[2]
                ),
            ));
        };
        if half[0] > 0.0
            && half[1] > 0.0
            && (x.abs() > half[0] * (1.0 + PLATE_EDGE_MARGIN)
                || y.abs() > half[1] * (1.0 + PLATE_EDGE_MARGIN))
        {
            return Err(err(
                "COP",
                format!(
                    "sample {} (frame {}): the COP from forces and moments, ({:.1}, {:.1}) mm from \
                     the surface centre, is off plate {plate} (+-{:.1} x +-{:.1} mm from \
                     FORCE_PLATFORM:CORNERS): check the moment units (ANALOG:UNITS), \
                     FORCE_PLATFORM:ORIGIN{}, or whether anyone stands on the plate (Fz = {:.1} N)",
                    r + 1,
                    first as usize + r / spf,
                    1e3 * x,
                    1e3 * y,
                    1e3 * half[0],
                    1e3 * half[1],
                    if cal.is_some() { " and CAL_MATRIX" } else { "" },
                    f[2]
                ),
            ));
        }
        ap.push(x);
        ml.push(y);
    }
    CopRecording::new(source, rate, ap, ml)
}

/// Block numbers of the parameter and data sections, and the processor's byte order, checked
/// against the file's length before c3dio sees the file.
struct Sections {
    parameter_block: usize,
    data_block: usize,
    big_endian: bool,
}

impl Sections {
    fn u16(&self, word: [u8; 2]) -> u16 {
        if self.big_endian {
            u16::from_be_bytes(word)
        } else {
            u16::from_le_bytes(word)
        }
    }
}

fn sections(bytes: &[u8], source: &Path) -> Result<Sections> {
    let err = |field: &str, message: String| c3d_err(source, field, message);
    if bytes.len() < BLOCK {
        return Err(err(
            "header",
            format!(
                "the file has {} bytes; a C3D file starts with a {BLOCK}-byte header (truncated?)",
                bytes.len()
            ),
        ));
    }
    if bytes[1] != C3D_KEY {
        return Err(err(
            "header",
            format!(
                "byte 2 is {:#04x}, not the C3D key {C3D_KEY:#04x}: not a C3D file",
                bytes[1]
            ),
        ));
    }
    let p = bytes[0] as usize;
    if p < 2 {
        return Err(err(
            "header",
            format!("the parameter section starts at block {p}; it must be block 2 or later"),
        ));
    }
    if bytes.len() < p * BLOCK {
        return Err(err(
            "parameters",
            format!(
                "truncated: the parameter section starts at block {p} (byte {}), the file has {} \
                 bytes",
                (p - 1) * BLOCK,
                bytes.len()
            ),
        ));
    }
    let proc = bytes[(p - 1) * BLOCK + 3];
    let big_endian = match proc {
        0x54 | 0x55 => false,
        0x56 => true,
        _ => {
            return Err(err(
                "parameters",
                format!(
                    "processor type {proc}: expected 84 (Intel), 85 (DEC) or 86 (MIPS); not a \
                     C3D file or a damaged one"
                ),
            ))
        }
    };
    let word = [bytes[16], bytes[17]];
    let d = if big_endian {
        u16::from_be_bytes(word)
    } else {
        u16::from_le_bytes(word)
    } as usize;
    // (A DEC file's integers are little-endian, as Intel's.)
    if d <= p {
        return Err(err(
            "header",
            format!(
                "the data section starts at block {d}, not after the parameter section (block \
                 {p})"
            ),
        ));
    }
    if bytes.len() < (d - 1) * BLOCK {
        return Err(err(
            "data",
            format!(
                "truncated: the data section starts at block {d} (byte {}), the file has {} bytes",
                (d - 1) * BLOCK,
                bytes.len()
            ),
        ));
    }
    Ok(Sections {
        parameter_block: p,
        data_block: d,
        big_endian,
    })
}

/// One record of the parameter section: a group (`id < 0`) or a parameter of group `-id`.
struct Record {
    /// Group id, negative for a group.
    id: i8,
    /// Byte offset of the name.
    name_at: usize,
    /// Length of the name.
    name_len: usize,
    /// Byte offset just after the next-record offset (a parameter's type byte).
    body_at: usize,
}

/// The records of the parameter section, following their links: each starts with the name's
/// length (`i8`, negative when locked), the group id (`i8`, negative for a group), the name,
/// and the `u16` offset of the next record from that offset's own position (0, or a zero
/// length or id, ends the section). Stops at the first record that leaves the section.
fn records(bytes: &[u8], s: &Sections) -> Vec<Record> {
    let end = ((s.data_block - 1) * BLOCK).min(bytes.len());
    let mut i = (s.parameter_block - 1) * BLOCK + 4;
    let mut out = Vec::new();
    while i + 2 <= end {
        let len = (bytes[i] as i8).unsigned_abs() as usize;
        let id = bytes[i + 1] as i8;
        let off_at = i + 2 + len;
        if len == 0 || id == 0 || off_at + 2 > end {
            break;
        }
        out.push(Record {
            id,
            name_at: i + 2,
            name_len: len,
            body_at: off_at + 2,
        });
        let off = s.u16([bytes[off_at], bytes[off_at + 1]]) as usize;
        if off == 0 {
            break;
        }
        i = off_at + off;
    }
    out
}

fn named(bytes: &[u8], r: &Record, name: &str) -> bool {
    bytes[r.name_at..r.name_at + r.name_len].eq_ignore_ascii_case(name.as_bytes())
}

/// The header's counts of points and of analog samples per frame agree with `POINT:USED` and
/// `ANALOG:USED`, and a frame holds data: c3dio sizes its arrays from the parameters before it
/// compares them with the header, so a file whose parameters claim far more channels than its
/// frames hold would make it allocate without bound.
fn consistent_sizes(bytes: &[u8], s: &Sections, source: &Path) -> Result<()> {
    let word = |i: usize| s.u16([bytes[i], bytes[i + 1]]) as i64;
    let (points, analog_per_frame, per_channel) = (word(2), word(4), word(18));
    if points == 0 && analog_per_frame == 0 {
        return Err(c3d_err(
            source,
            "header",
            "no points and no analog samples per frame: the file holds no data",
        ));
    }
    if let Some(used) = int_parameter(bytes, s, "POINT", "USED") {
        if used != points {
            return Err(c3d_err(
                source,
                "POINT:USED",
                format!("{used} points, where the header has {points}"),
            ));
        }
    }
    if let Some(used) = int_parameter(bytes, s, "ANALOG", "USED") {
        if used != 0 && used * per_channel != analog_per_frame {
            return Err(c3d_err(
                source,
                "ANALOG:USED",
                format!(
                    "{used} channels of {per_channel} samples per frame, where the header has \
                     {analog_per_frame} analog samples per frame"
                ),
            ));
        }
    }
    Ok(())
}

/// Byte offset of the name of parameter group `name` (any case).
fn find_group(bytes: &[u8], s: &Sections, name: &str) -> Option<usize> {
    records(bytes, s)
        .into_iter()
        .find(|r| r.id < 0 && named(bytes, r, name))
        .map(|r| r.name_at)
}

/// The first value of the integer (or byte) parameter `group:name`, if the file has it.
fn int_parameter(bytes: &[u8], s: &Sections, group: &str, name: &str) -> Option<i64> {
    let recs = records(bytes, s);
    let gid = recs
        .iter()
        .find(|r| r.id < 0 && named(bytes, r, group))?
        .id
        .unsigned_abs();
    let p = recs
        .iter()
        .find(|r| r.id > 0 && r.id.unsigned_abs() == gid && named(bytes, r, name))?;
    let kind = *bytes.get(p.body_at)? as i8;
    let dims = *bytes.get(p.body_at + 1)? as usize;
    let data = p.body_at + 2 + dims;
    match kind {
        1 => bytes.get(data).map(|&b| i64::from(b)),
        2 => {
            let w = bytes.get(data..data + 2)?;
            Some(i64::from(s.u16([w[0], w[1]]) as i16))
        }
        _ => None,
    }
}

/// The numbers of a parameter (integer, byte or float data), finite.
fn numbers(p: &Parameter, source: &Path, name: &str) -> Result<Vec<f64>> {
    let field = format!("{FP}:{name}");
    let v: Vec<f64> = match &p.data {
        ParameterData::Integer(v) => v.iter().map(|&x| f64::from(x)).collect(),
        ParameterData::Byte(v) => v.iter().map(|&x| f64::from(x)).collect(),
        ParameterData::Float(v) => v.iter().map(|&x| f64::from(x)).collect(),
        ParameterData::Char(_) => {
            return Err(c3d_err(source, &field, "is text; numbers expected"));
        }
    };
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(c3d_err(
            source,
            &field,
            format!("value {} is {}, not a finite number", i + 1, v[i]),
        ));
    }
    Ok(v)
}

/// Metres per unit of `POINT:UNITS` (the unit of `CORNERS` and `ORIGIN`): `mm` when absent.
fn point_units(c3d: &C3d, source: &Path) -> Result<f64> {
    let text: String = match c3d.parameters.get("POINT", "UNITS").map(|p| &p.data) {
        Some(ParameterData::Char(c)) => c.iter().collect(),
        _ => c3d.points.units.iter().collect(),
    };
    let u = text.trim_matches(|c: char| c.is_whitespace() || c == '\0');
    match u.to_ascii_lowercase().as_str() {
        "" | "mm" => Ok(1e-3),
        "cm" => Ok(1e-2),
        "m" => Ok(1.0),
        _ => Err(c3d_err(
            source,
            "POINT:UNITS",
            format!(
                "{u:?}: the length unit of FORCE_PLATFORM:CORNERS and ORIGIN must be mm, cm or m"
            ),
        )),
    }
}

fn describe(e: &C3dParseError) -> (String, String) {
    match e {
        C3dParseError::ParameterNotFound(g, p) => (format!("{g}:{p}"), "missing".into()),
        C3dParseError::MissingParameter(p) | C3dParseError::RequiredParameterNotFound(p) => {
            (p.clone(), "missing".into())
        }
        C3dParseError::InsufficientBlocks(what) => (
            what.clone(),
            "truncated: the file ends inside this section".into(),
        ),
        C3dParseError::InvalidData(p, what) => (
            what.clone(),
            format!(
                "unusable values (dimensions {:?}, {} data)",
                p.dimensions,
                match p.data {
                    ParameterData::Char(_) => "text",
                    ParameterData::Byte(_) => "byte",
                    ParameterData::Integer(_) => "integer",
                    ParameterData::Float(_) => "float",
                }
            ),
        ),
        C3dParseError::ReadError(io) => ("file".into(), io.to_string()),
        other => (
            "structure".into(),
            format!("{other:?} (reported by the C3D parser, c3dio)"),
        ),
    }
}
