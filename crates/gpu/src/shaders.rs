//! The WGSL sources, assembled from the shared struct declarations ([`crate::layout`]),
//! the shared constants ([`crate::constants`]) and the `.wgsl` files.

/// The ray tracer's WGSL files by subject, joined in this order: the noise, the tracer
/// (bindings, metrics, ray ends, integrator, entry point), the colour table and skies,
/// the emitters, the closed-form Kerr rays. WGSL lets a module-scope declaration be used
/// before it is declared.
const TRACE_FILES: &str = concat!(
    include_str!("noise.wgsl"),
    "\n",
    include_str!("trace.wgsl"),
    "\n",
    include_str!("sky.wgsl"),
    "\n",
    include_str!("emitters.wgsl"),
    "\n",
    include_str!("kerr_rays.wgsl"),
);

/// What every shader starts with: the shared structs and constants.
pub(crate) fn prelude() -> String {
    format!(
        "{}{}",
        crate::layout::wgsl_declarations(),
        crate::constants::wgsl_declarations()
    )
}

/// The ray-tracing shader (entry point `render_tile`).
pub fn trace_source() -> String {
    format!(
        "{}{}\n{}",
        prelude(),
        crate::constants::quadrature_declarations(),
        TRACE_FILES
    )
}

/// The post-processing shader (entry points `prepare`, `blur_h`, `blur_v`, `combine`).
pub fn post_source() -> String {
    format!("{}\n{}", prelude(), include_str!("post.wgsl"))
}

/// The module naga parses and validates from `source` (as wgpu's shader creation does),
/// or a panic with naga's message pointing into the source.
#[cfg(test)]
pub(crate) fn validated(source: &str) -> naga::Module {
    let module = match naga::front::wgsl::parse_str(source) {
        Ok(m) => m,
        Err(e) => panic!("{}", e.emit_to_string(source)),
    };
    if let Err(e) = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    {
        panic!("{}", e.emit_to_string(source));
    }
    module
}
