//! Sky occlusion: the visible sky's SH transfer per receiver element (`sky-occlusion`, kept while
//! the geometry stays) and each element's sky irradiance (`sky-element-irradiance`); `twin` is
//! the CPU twin.

pub mod twin;

use crate::renderer::frame::persistent::{zeros, PersistentBuffer};
use crate::renderer::frame::readback::{self, ReadInto};
use crate::renderer::sky_light::twin::sky_geometry;
use crate::renderer::sky_light::{KEPT, TRANSFER_BYTES_PER_ELEMENT};

/// The visible sky's SH transfer per element side, written by `sky-occlusion` and kept while
/// the geometry stays.
pub const TRANSFER: PersistentBuffer = PersistentBuffer {
    name: "sky-transfer",
    usage: KEPT,
    contents: |s| zeros(2 * sky_geometry(s).elements.count() as u64 * TRANSFER_BYTES_PER_ELEMENT),
};

/// The transfers as floats, 9 per element side (tests hold them to the twin's).
pub fn read_transfer() -> ReadInto {
    readback::into(|_, bytes, _, frame| Ok(frame.sky_transfer = Some(readback::floats(bytes))))
}
