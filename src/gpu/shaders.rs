//! The one place that loads and composes WGSL, and validates it with naga.

/// The relight compute shader (shaders/relight.wgsl).
pub const RELIGHT: &str = include_str!("../../shaders/relight.wgsl");

/// The app's preview render shader (shaders/preview.wgsl).
pub const PREVIEW: &str = include_str!("../../shaders/preview.wgsl");

/// Every composed shader, by name.
pub fn all() -> [(&'static str, &'static str); 2] {
    [("relight.wgsl", RELIGHT), ("preview.wgsl", PREVIEW)]
}

/// Parse and validate a WGSL source with naga (what wgpu would do at pipeline creation,
/// without a device). Returns the module for layout checks.
pub fn validate(name: &str, source: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| format!("{name}: {}", e.emit_to_string(source)))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| format!("{name}: {e:?}"))?;
    Ok(module)
}
