//! Resolving `--body` / `--body-file` / `--height --mass` into a validated [`Body`].

use anyhow::Context;
use posture_model::Body;

use crate::args::BodyArgs;
use crate::InputError;

/// The body chosen by the user (default `li2012`; `--height` with `--mass`: Winter's
/// anthropometry scaled to them).
pub fn resolve(args: &BodyArgs) -> anyhow::Result<Body> {
    if let (Some(h), Some(m)) = (args.height, args.mass) {
        return Ok(Body::from_height_mass(h, m)?);
    }
    let body = match (&args.body, &args.body_file) {
        (_, Some(path)) => {
            let text = read_input("--body-file", path, MAX_BODY_FILE_BYTES)?;
            Body::from_toml_str(&text)
                .with_context(|| format!("in --body-file {}", path.display()))?
        }
        (Some(name), None) => Body::preset(name)?,
        (None, None) => Body::default(),
    };
    body.validate()?;
    Ok(body)
}

/// Largest body TOML file read, bytes (a complete body is about 600 bytes).
pub const MAX_BODY_FILE_BYTES: usize = 64 << 10;

/// The text of the input file `path` (parameter `name`), refused when it is not readable, not
/// UTF-8 or longer than `max_bytes` (read no further than that).
pub fn read_input(
    name: &str,
    path: &std::path::Path,
    max_bytes: usize,
) -> Result<String, InputError> {
    use std::io::Read;
    let bad = |why: String| InputError(format!("invalid {name} = {}: {why}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| bad(format!("cannot read it ({e})")))?;
    let mut bytes = Vec::new();
    file.take(max_bytes as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| bad(format!("cannot read it ({e})")))?;
    if bytes.len() > max_bytes {
        return Err(bad(format!(
            "longer than {max_bytes} bytes; not a {name} file"
        )));
    }
    String::from_utf8(bytes).map_err(|_| bad("not UTF-8 text".into()))
}
