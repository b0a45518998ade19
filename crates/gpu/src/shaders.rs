//! The WGSL sources, assembled from the shared struct declarations and the `.wgsl` files.

/// The ray-tracing shader (entry point `render_tile`).
pub fn trace_source() -> String {
    format!(
        "{}\n{}\n{}",
        crate::layout::wgsl_declarations(),
        include_str!("noise.wgsl"),
        include_str!("trace.wgsl")
    )
}

/// The post-processing shader (entry points `prepare`, `blur_h`, `blur_v`, `combine`).
pub fn post_source() -> String {
    format!(
        "{}\n{}",
        crate::layout::wgsl_declarations(),
        include_str!("post.wgsl")
    )
}
