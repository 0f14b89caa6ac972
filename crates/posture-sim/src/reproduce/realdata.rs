//! Claims of `realdata` (being written).

use super::{Context, Pending, Study};
use crate::error::Result;

/// Plan this module's claims.
pub fn plan<'a>(_ctx: &Context<'_>, _study: &mut Study) -> Result<Vec<Pending<'a>>> {
    Ok(Vec::new())
}
