//! The one place that loads WGSL, and validates it with naga.
//!
//! Nothing is composed: each shader is one whole file of `shaders/`, embedded verbatim at
//! compile time by `include_str!` (no imports, concatenation or preprocessing), so a shader
//! edit takes a rebuild. `tests/gpu.rs` validates every entry of [`all`] with [`validate`]
//! and checks the `#[repr(C)]` mirrors' layouts against the parsed modules.

/// The relight compute shader (shaders/relight.wgsl).
pub const RELIGHT: &str = include_str!("../../shaders/relight.wgsl");

/// The app's preview render shader (shaders/preview.wgsl).
pub const PREVIEW: &str = include_str!("../../shaders/preview.wgsl");

/// Every shader, as (file name, source), for validation.
pub fn all() -> [(&'static str, &'static str); 2] {
    [("relight.wgsl", RELIGHT), ("preview.wgsl", PREVIEW)]
}

/// Parse and validate a WGSL source with naga, without a device: what wgpu does at shader
/// module creation, but with every capability allowed, so it catches syntax and type
/// errors, not the use of a feature some adapter lacks. Returns the module for layout
/// checks; the error is naga's message prefixed by `name`.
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
