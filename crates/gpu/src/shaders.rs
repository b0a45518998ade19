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

/// The shared constants against the shaders they are declared for (here rather than in
/// `constants`, which the shaders use: the tests need both).
#[cfg(test)]
mod constants_tests {
    use super::validated;
    use crate::constants::*;
    use spacetime::FateKind;

    /// The value naga reads for a constant's initialiser.
    fn naga_value(module: &naga::Module, init: naga::Handle<naga::Expression>) -> Value {
        let scalar = |h: naga::Handle<naga::Expression>| match module.global_expressions[h] {
            naga::Expression::Literal(naga::Literal::F32(v)) => v,
            ref e => panic!("not an f32 literal: {e:?}"),
        };
        match module.global_expressions[init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => Value::U32(v),
            naga::Expression::Literal(naga::Literal::F32(v)) => Value::F32(v),
            naga::Expression::Compose { ref components, .. } if components.len() == 3 => {
                Value::Vec3(
                    scalar(components[0]),
                    scalar(components[1]),
                    scalar(components[2]),
                )
            }
            ref e => panic!("unexpected initialiser {e:?}"),
        }
    }

    /// The generated block compiles on its own, and naga reads back every constant with
    /// the host's value, bit for bit (f32 included).
    #[test]
    fn the_wgsl_block_declares_every_constant_with_the_hosts_value() {
        let module = validated(&wgsl_declarations());
        let parsed: Vec<(String, Value)> = module
            .constants
            .iter()
            .map(|(_, c)| (c.name.clone().expect("named"), naga_value(&module, c.init)))
            .collect();
        let bits = |v: &Value| match *v {
            Value::U32(u) => vec![u],
            Value::F32(f) => vec![f.to_bits()],
            Value::Vec3(x, y, z) => vec![x.to_bits(), y.to_bits(), z.to_bits()],
        };
        let want: Vec<(String, Vec<u32>)> =
            shared().iter().map(|(n, v)| (n.clone(), bits(v))).collect();
        let got: Vec<(String, Vec<u32>)> =
            parsed.iter().map(|(n, v)| (n.clone(), bits(v))).collect();
        assert_eq!(got, want);
    }

    /// The shaders compile with the block before them: every shared name they use is
    /// declared, and none of them declares one again (naga rejects a redefinition).
    #[test]
    fn both_shaders_compile_with_the_block() {
        for source in [super::trace_source(), super::post_source()] {
            validated(&source);
        }
    }

    #[test]
    fn the_fate_codes_are_the_fate_kinds() {
        let all = shared();
        let code = |name: &str| all.iter().find(|(n, _)| n == name).map(|(_, v)| *v);
        assert_eq!(
            code("FATE_HORIZON"),
            Some(Value::U32(FateKind::Horizon.code() as u32))
        );
        assert_eq!(
            code("FATE_MAX_STEPS"),
            Some(Value::U32(FateKind::MaxSteps.code() as u32))
        );
        assert_eq!(
            code("FATE_ERROR"),
            Some(Value::U32(FateKind::Error.code() as u32))
        );
        for kind in FateKind::ALL {
            assert!(
                kind.code() < COUNTER_STEPS as usize,
                "{kind:?} has a counter"
            );
        }
    }

    /// The closed form's quadrature table reads back as the host's rule, bit for bit.
    #[test]
    fn the_quadrature_table_is_the_hosts_rule() {
        let module = validated(&quadrature_declarations());
        let rule = emission::quadrature::GaussLegendre::new(CLOSED_FORM_GL_ORDER);
        for (name, want) in [
            ("CF_GL_NODES", &rule.nodes),
            ("CF_GL_WEIGHTS", &rule.weights),
        ] {
            let (_, c) = module
                .constants
                .iter()
                .find(|(_, c)| c.name.as_deref() == Some(name))
                .expect("declared");
            let naga::Expression::Compose { ref components, .. } =
                module.global_expressions[c.init]
            else {
                panic!("{name} is not an array");
            };
            let got: Vec<u32> = components
                .iter()
                .map(|h| match module.global_expressions[*h] {
                    naga::Expression::Literal(naga::Literal::F32(v)) => v.to_bits(),
                    ref e => panic!("not an f32 literal: {e:?}"),
                })
                .collect();
            let want: Vec<u32> = want.iter().map(|v| (*v as f32).to_bits()).collect();
            assert_eq!(got, want, "{name}");
        }
    }
}
