//! WGSL sources: one kernel per file in `shaders/`, with `common.wgsl` (the shared structs,
//! mirrored by `gpu::pack`) prepended by plain string concatenation.

/// Shared structs and constants.
pub const COMMON: &str = include_str!("../../shaders/common.wgsl");
/// The direct-illuminance kernel.
pub const DIRECT: &str = include_str!("../../shaders/direct.wgsl");

/// The primary-visibility kernel.
pub const GBUFFER: &str = include_str!("../../shaders/gbuffer.wgsl");

/// The preview window's blit: a fullscreen triangle sampling the composed frame.
pub const BLIT: &str = include_str!("../../shaders/blit.wgsl");

/// Every kernel by name, as compiled (common prepended).
pub fn all() -> Vec<(&'static str, String)> {
    vec![
        ("direct", direct_source()),
        ("gbuffer", gbuffer_source()),
        ("blit", BLIT.to_string()),
    ]
}

/// The G-buffer kernel's full source.
pub fn gbuffer_source() -> String {
    format!("{COMMON}\n{GBUFFER}")
}

/// The direct kernel's full source.
pub fn direct_source() -> String {
    format!("{COMMON}\n{DIRECT}")
}

/// Parses and validates a WGSL source with naga; the module and its info, or the error
/// rendered with the source.
pub fn validate(source: &str) -> Result<(naga::Module, naga::valid::ModuleInfo), String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(source))?;
    Ok((module, info))
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_shader_validates() {
        for (name, src) in super::all() {
            if let Err(e) = super::validate(&src) {
                panic!("shader {name} does not validate:\n{e}");
            }
        }
    }
}
