//! The classification's per-(face, window) lists packed for the GPU.

use crate::classify::{Classification, FaceClass};
use crate::gpu::pack::GpuList;
use crate::gpu::ListSet;

/// One [`GpuList`] per (receiving face, window), index `face * window_count + window`.
pub(crate) fn gpu_lists(c: &Classification) -> ListSet {
    let mut set = ListSet::default();
    for entry in &c.entries {
        let occ_first = set.items.len() as u32;
        set.items.extend_from_slice(&entry.occluders);
        let ext_first = set.items.len() as u32;
        set.items.extend_from_slice(&entry.exteriors);
        set.lists.push(GpuList {
            occ_first,
            occ_count: entry.occluders.len() as u32,
            ext_first,
            ext_count: entry.exteriors.len() as u32,
            unlit: (entry.class == FaceClass::Unlit) as u32,
            _pad: [0; 3],
        });
    }
    set
}
