//! Property-based fuzzing of the metric-expression language (`spacetime::expr`) and of
//! user-typed metrics (`spacetime::custom::CustomMetric`).
//!
//! The properties say that no input makes the parser, the compiler, the evaluator or the
//! metric panic: parsing returns `Ok` or an error whose position lies within the text,
//! and evaluation may give NaN or ±inf but never panics.
//!
//! CI runs proptest's default 256 cases per property; long runs set `PROPTEST_CASES`
//! (and `PROPTEST_RNG_SEED`), see `fuzz/run.sh` and `docs/FUZZING.md`. Failure
//! persistence is off, so runs leave no files behind.

use num_dual::{Dual64, DualSVec64};
use proptest::prelude::*;
use proptest::test_runner::Config;
use spacetime::custom::{CustomCoordinates, CustomMetric, CustomMetricSpec};
use spacetime::expr::{Context, Expr, ExprError};

/// Proptest's defaults (which read `PROPTEST_CASES` and friends from the environment)
/// without failure-persistence files.
fn config() -> Config {
    Config {
        failure_persistence: None,
        ..Config::default()
    }
}

const SPHERICAL: [&str; 4] = ["t", "r", "theta", "phi"];
const CARTESIAN: [&str; 4] = ["t", "x", "y", "z"];
const PARAMS: [(&str, f64); 3] = [("M", 1.0), ("a", 0.5), ("Q", -0.25)];
const FUNCS1: [&str; 14] = [
    "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "log", "ln",
    "sqrt", "abs",
];
const FUNCS2: [&str; 4] = ["atan2", "pow", "min", "max"];

fn context(spherical: bool) -> Context {
    let vars = if spherical { SPHERICAL } else { CARTESIAN };
    Context::new(&vars, &PARAMS).expect("the test context is valid")
}

fn names(spherical: bool) -> Vec<&'static str> {
    let vars = if spherical { SPHERICAL } else { CARTESIAN };
    vars.iter()
        .copied()
        .chain(PARAMS.iter().map(|p| p.0))
        .chain(["pi", "e"])
        .collect()
}

// ---------------------------------------------------------------------------
// Generators
// ---------------------------------------------------------------------------

/// A number as a user might type it (always finite).
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (0u32..1000).prop_map(|n| n.to_string()),
        (0.0f64..1e3).prop_map(|v| format!("{v}")),
        (1u32..10, -300i32..300).prop_map(|(m, e)| format!("{m}e{e}")),
        (0u32..100).prop_map(|n| format!(".{n}")),
        (0u32..100).prop_map(|n| format!("{n}.")),
        Just("1e-300".to_owned()),
        Just("1e300".to_owned()),
        Just("1.7976931348623157e308".to_owned()),
        Just("5e-324".to_owned()),
        Just("0".to_owned()),
    ]
}

/// Any token, valid or not: numbers, known and unknown identifiers, operators,
/// brackets, commas, function names, stray characters.
fn token() -> impl Strategy<Value = String> {
    let words = prop::sample::select(vec![
        "t", "r", "theta", "phi", "x", "y", "z", "M", "a", "Q", "pi", "e", "thtea", "rr", "_",
        "foo", "E", "e5", "sin", "cos", "atan2", "pow", "min", "max", "sqrt", "log", "exp", "abs",
        "tanh", "sinh", "nan", "inf",
    ]);
    let ops = prop::sample::select(vec![
        "+", "-", "*", "/", "^", "**", "(", ")", ",", " ", "\t", "\n", ".", "e", "E", "1e", "1e+",
        "1.e-", "..", "=", "!", "%", "&", "[", "]", "{", "}", "'", "\"", "\u{0}", "é", "θ", "😀",
        "\u{202e}", "\u{feff}", "\u{00a0}",
    ]);
    prop_oneof![
        3 => number(),
        3 => words.prop_map(str::to_owned),
        3 => ops.prop_map(str::to_owned),
        1 => "[a-zA-Z_][a-zA-Z0-9_]{0,6}",
        1 => any::<char>().prop_map(|c| c.to_string()),
    ]
}

/// A sequence of tokens, mostly near-valid.
fn token_soup() -> impl Strategy<Value = String> {
    prop::collection::vec(token(), 0..40).prop_map(|t| t.concat())
}

/// A syntactically valid expression over the names of `spherical`'s context, of
/// bounded depth.
fn valid_expr(spherical: bool) -> BoxedStrategy<String> {
    let leaf = prop_oneof![
        number(),
        prop::sample::select(names(spherical)).prop_map(str::to_owned),
    ];
    leaf.prop_recursive(6, 64, 4, |inner| {
        prop_oneof![
            (
                inner.clone(),
                prop::sample::select(vec!["+", "-", "*", "/", "^", "**"]),
                inner.clone()
            )
                .prop_map(|(a, op, b)| format!("{a} {op} {b}")),
            (prop::sample::select(vec!["-", "+"]), inner.clone())
                .prop_map(|(op, a)| format!("{op}{a}")),
            inner.clone().prop_map(|a| format!("({a})")),
            (prop::sample::select(FUNCS1.to_vec()), inner.clone())
                .prop_map(|(f, a)| format!("{f}({a})")),
            (prop::sample::select(FUNCS2.to_vec()), inner.clone(), inner)
                .prop_map(|(f, a, b)| format!("{f}({a}, {b})")),
        ]
    })
    .boxed()
}

/// One random edit of a string, on character boundaries.
#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize),
    Insert(usize, String),
    Duplicate(usize, usize),
    Swap(usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        (any::<usize>(), token()).prop_map(|(i, t)| Mutation::Insert(i, t)),
        (any::<usize>(), 1usize..8).prop_map(|(i, n)| Mutation::Duplicate(i, n)),
        any::<usize>().prop_map(Mutation::Swap),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply_mutations(s: &str, mutations: &[Mutation]) -> String {
    let mut c: Vec<char> = s.chars().collect();
    for m in mutations {
        let n = c.len();
        match m {
            Mutation::Delete(i) if n > 0 => {
                c.remove(i % n);
            }
            Mutation::Insert(i, t) => {
                let at = i % (n + 1);
                c.splice(at..at, t.chars());
            }
            Mutation::Duplicate(i, len) if n > 0 => {
                let a = i % n;
                let b = (a + len).min(n);
                let piece: Vec<char> = c[a..b].to_vec();
                c.splice(b..b, piece);
            }
            Mutation::Swap(i) if n > 1 => {
                let a = i % (n - 1);
                c.swap(a, a + 1);
            }
            Mutation::Truncate(i) => c.truncate(i % (n + 1)),
            _ => {}
        }
    }
    c.into_iter().collect()
}

/// A valid expression with 0..4 random edits.
fn mutated_expr(spherical: bool) -> impl Strategy<Value = String> {
    (
        valid_expr(spherical),
        prop::collection::vec(mutation(), 0..4),
    )
        .prop_map(|(s, m)| apply_mutations(&s, &m))
}

/// Any expression text: unicode, token soup, valid or mutated.
fn any_expr(spherical: bool) -> impl Strategy<Value = String> {
    prop_oneof![
        1 => any::<String>(),
        2 => token_soup(),
        3 => valid_expr(spherical),
        3 => mutated_expr(spherical),
    ]
}

/// A coordinate value: ordinary, special or arbitrary.
fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0f64..100.0,
        1 => -1e-6f64..1e-6,
        1 => prop::sample::select(vec![
            0.0, -0.0, 1.0, -1.0, 2.0, 1e-300, -1e-300, 5e-324, 1e300, -1e300, f64::MAX,
            f64::MIN, f64::MIN_POSITIVE, f64::NAN, f64::INFINITY, f64::NEG_INFINITY,
        ]),
        1 => any::<f64>(),
    ]
}

fn point() -> impl Strategy<Value = [f64; 4]> {
    prop::array::uniform4(coordinate())
}

// ---------------------------------------------------------------------------
// Checks
// ---------------------------------------------------------------------------

/// The error points inside the text (or just past its end) and prints something.
fn check_error(src: &str, e: &ExprError) -> Result<(), TestCaseError> {
    let len = src.chars().count();
    if let Some(p) = e.position {
        prop_assert!(
            p <= len,
            "position {} beyond length {} of {:?}: {}",
            p,
            len,
            src,
            e
        );
    }
    prop_assert!(!e.message.is_empty(), "empty message for {:?}", src);
    prop_assert!(!e.to_string().is_empty());
    Ok(())
}

/// Evaluates with f64, `Dual64` and `DualSVec64<4>` seeds; any value is fine.
fn evaluate_everywhere(e: &Expr, points: &[[f64; 4]]) {
    for x in points {
        let v: f64 = e.eval(&x[..]);
        let _ = v;
        let d: Vec<Dual64> = x.iter().map(|&v| Dual64::from_re(v).derivative()).collect();
        let _ = e.eval(&d);
        let s: [DualSVec64<4>; 4] =
            std::array::from_fn(|i| DualSVec64::<4>::from_re(x[i]).derivative(i));
        let _ = e.eval(&s);
        let _ = e.depends_on(0);
    }
}

fn parse_and_check(src: &str, spherical: bool, points: &[[f64; 4]]) -> Result<bool, TestCaseError> {
    let ctx = context(spherical);
    match Expr::parse(src, &ctx) {
        Ok(e) => {
            prop_assert_eq!(e.source(), src);
            evaluate_everywhere(&e, points);
            Ok(true)
        }
        Err(e) => {
            check_error(src, &e)?;
            Ok(false)
        }
    }
}

fn component_key(spherical: bool) -> impl Strategy<Value = String> {
    let vars = if spherical { SPHERICAL } else { CARTESIAN };
    prop_oneof![
        8 => (prop::sample::select(vars.to_vec()), prop::sample::select(vars.to_vec()))
            .prop_map(|(a, b)| format!("{a}_{b}")),
        1 => prop::sample::select(vec![
            "", "_", "t", "tt", "t_t_t", "_t", "t_", "r_x", "x_r", "theta_theta ", "T_T",
            "phi_φ", "t__t",
        ])
        .prop_map(str::to_owned),
        1 => any::<String>(),
    ]
}

fn parameter() -> impl Strategy<Value = (String, f64)> {
    let name = prop_oneof![
        6 => prop::sample::select(vec!["M", "a", "Q", "b", "k", "mass", "spin", "_x1"])
            .prop_map(str::to_owned),
        1 => prop::sample::select(vec![
            "pi", "e", "sin", "t", "r", "x", "theta", "1a", "", "a b", "é", "M",
        ])
        .prop_map(str::to_owned),
        1 => any::<String>(),
    ];
    (name, coordinate())
}

// ---------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------

proptest! {
    #![proptest_config(config())]

    /// Arbitrary unicode never panics the parser.
    #[test]
    fn parse_arbitrary_unicode(s in any::<String>(), spherical in any::<bool>()) {
        parse_and_check(&s, spherical, &[[0.0, 3.0, 1.0, 0.5]])?;
    }

    /// Token soup (near-valid expressions) never panics; Ok ones evaluate.
    #[test]
    fn parse_token_soup(s in token_soup(), spherical in any::<bool>(),
                        points in prop::collection::vec(point(), 1..4)) {
        parse_and_check(&s, spherical, &points)?;
    }

    /// Grammatical expressions parse, and evaluate anywhere without panicking.
    #[test]
    fn valid_expressions_parse_and_evaluate(
        (spherical, s) in any::<bool>().prop_flat_map(|sp| (Just(sp), valid_expr(sp))),
        points in prop::collection::vec(point(), 1..6),
    ) {
        let ok = parse_and_check(&s, spherical, &points)?;
        prop_assert!(ok, "a grammatical expression was rejected: {:?}: {}", s,
            Expr::parse(&s, &context(spherical)).unwrap_err());
    }

    /// Valid expressions with random edits never panic; errors point inside the text.
    #[test]
    fn mutated_expressions(
        (spherical, s) in any::<bool>().prop_flat_map(|sp| (Just(sp), mutated_expr(sp))),
        points in prop::collection::vec(point(), 1..4),
    ) {
        parse_and_check(&s, spherical, &points)?;
    }

    /// Deep nesting and long chains neither panic nor overflow the stack.
    #[test]
    fn deep_nesting(n in 0usize..3000, kind in 0usize..8, spherical in any::<bool>()) {
        let s = match kind {
            0 => format!("{}r{}", "(".repeat(n), ")".repeat(n)),
            1 => format!("{}r", "-".repeat(n)),
            2 => format!("{}2", "2^".repeat(n)),
            3 => format!("{}M{}", "sin(".repeat(n), ")".repeat(n)),
            4 => vec!["t"; n + 1].join("+"),
            5 => vec!["M"; n + 1].join("*"),
            6 => format!("{}1", "(-".repeat(n)),
            _ => format!("{}1{}", "pow(1, ".repeat(n), ")".repeat(n)),
        };
        parse_and_check(&s, spherical, &[[0.1, 2.0, 0.3, 0.4]])?;
    }

    /// Building a metric from random component maps and parameters never panics; a
    /// metric that builds can be evaluated anywhere.
    #[test]
    fn custom_metric_from_random_maps(
        (spherical, components) in any::<bool>().prop_flat_map(|sp| (
            Just(sp),
            prop::collection::vec((component_key(sp), any_expr(sp)), 0..8),
        )),
        parameters in prop::collection::vec(parameter(), 0..5),
        points in prop::collection::vec(point(), 1..4),
    ) {
        let spec = CustomMetricSpec {
            coordinates: if spherical { CustomCoordinates::Spherical } else { CustomCoordinates::Cartesian },
            components,
            parameters,
        };
        match CustomMetric::new(&spec) {
            Ok(m) => {
                for x in &points {
                    let _ = m.g_cov(x);
                    let _ = m.g_con_with_gradient(x);
                }
                let _ = m.is_stationary();
            }
            Err(e) => {
                prop_assert!(!e.to_string().is_empty());
                if let Some(p) = e.position {
                    prop_assert!(p <= e.expression.chars().count(),
                        "position {} beyond {:?}", p, e.expression);
                }
            }
        }
    }

    /// A metric with valid keys and grammatical expressions builds, and its inverse and
    /// gradient never panic at any point.
    #[test]
    fn valid_metric_g_con_with_gradient(
        (spherical, exprs) in any::<bool>().prop_flat_map(|sp| (
            Just(sp),
            prop::collection::vec(prop::option::weighted(0.7, valid_expr(sp)), 10),
        )),
        points in prop::collection::vec(point(), 1..6),
    ) {
        let vars = if spherical { SPHERICAL } else { CARTESIAN };
        let mut components = Vec::new();
        let mut k = 0;
        for a in 0..4 {
            for b in a..4 {
                if let Some(e) = &exprs[k] {
                    // Alternate the order of the names within the key.
                    let key = if k % 2 == 0 { format!("{}_{}", vars[a], vars[b]) }
                              else { format!("{}_{}", vars[b], vars[a]) };
                    components.push((key, e.clone()));
                }
                k += 1;
            }
        }
        let spec = CustomMetricSpec {
            coordinates: if spherical { CustomCoordinates::Spherical } else { CustomCoordinates::Cartesian },
            components,
            parameters: PARAMS.iter().map(|&(n, v)| (n.to_owned(), v)).collect(),
        };
        let m = CustomMetric::new(&spec);
        prop_assert!(m.is_ok(), "valid spec rejected: {}", m.unwrap_err());
        let m = m.unwrap();
        for x in &points {
            let _ = m.g_cov(x);
            let (con, d) = m.g_con_with_gradient(x);
            let _ = (con, d);
        }
    }
}
