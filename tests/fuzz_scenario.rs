//! Fuzzing the scenario parser and its validation (issue 7): 10^5 mutated scenario files, from
//! every shipped scenario, must each give a scenario or an error, never a panic. Mutations
//! replace numbers with hostile values (NaN, infinities, zero, negatives, huge and tiny),
//! delete, duplicate or insert lines, truncate, and flip bytes. Scenarios that parse are also
//! set up and stepped briefly on small meshes, so the law designs (KYP, Lyapunov and Sylvester
//! solves) and the factorizations see the same inputs.
//!
//! `SLEWLAB_FUZZ_CASES` overrides the number of cases (default 100000).

use proptest::prelude::*;
use slewlab::scenario::{Overrides, Scenario};

const SEEDS: &[&str] = &[
    include_str!("../data/scenarios/fig4_pd.toml"),
    include_str!("../data/scenarios/fig5_filter.toml"),
    include_str!("../data/scenarios/fig6_observer.toml"),
    include_str!("../data/scenarios/fig7_prefilter.toml"),
    include_str!("../data/scenarios/fig8_pd_force.toml"),
    include_str!("../data/scenarios/fig9_integral_force.toml"),
    include_str!("../data/scenarios/multiplier_force.toml"),
    include_str!("../data/scenarios/combined_rof.toml"),
    include_str!("../data/scenarios/ablation_shape_derivatives.toml"),
    include_str!("../data/scenarios/ablation_lagged_loop.toml"),
];

const NUMBERS: &[&str] = &[
    "0", "0.0", "-0.0", "-1", "1", "2", "3", "1e308", "-1e308", "1e-308", "5e-324", "nan", "inf",
    "-inf", "64.5", "1e9", "4194305", "-7", "0.999999", "1e-12", "\"1\"", "[]", "[[1.0]]", "true",
];

const LINES: &[&str] = &[
    "foo = 1",
    "[law.filter]",
    "[law.observer]",
    "[law.prefilter]",
    "[numerics]",
    "[force]",
    "A = [[1.0, 2.0], [3.0]]",
    "A = [[-1.0, 0.0], [0.0, -2.0]]",
    "B = [1.0, 1.0]",
    "C = []",
    "D = [[0.0]]",
    "kind = \"observer\"",
    "kind = \"combined\"",
    "kind = \"pr_filter\"",
    "integrator = \"hht\"",
    "integrator = \"gauss\"",
    "alpha = -0.5",
    "preset = \"low_pass\"",
    "preset = \"minimal\"",
    "root_forces = \"shape_derivatives\"",
    "algebraic_loop = \"lagged\"",
    "x = [",
    "= 3",
    "[[law]]",
    "elements = 3",
    "tau = [0.0, 1.0]",
    "times = [0.0, -1.0]",
];

#[derive(Debug, Clone)]
enum Op {
    Number(usize, usize),
    Delete(usize),
    Duplicate(usize),
    Insert(usize, usize),
    Truncate(usize),
    Byte(usize, u8),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => (any::<usize>(), 0..NUMBERS.len()).prop_map(|(i, v)| Op::Number(i, v)),
        1 => any::<usize>().prop_map(Op::Delete),
        1 => any::<usize>().prop_map(Op::Duplicate),
        2 => (any::<usize>(), 0..LINES.len()).prop_map(|(i, l)| Op::Insert(i, l)),
        1 => any::<usize>().prop_map(Op::Truncate),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Op::Byte(i, b)),
    ]
}

// Byte ranges of the numeric literals in `text`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
        let after_ident = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !after_ident {
            let s = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_digit() || b"eE.-+".contains(&b[i])) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn mutate(seed: &str, ops: &[Op]) -> String {
    let mut text = seed.to_string();
    for op in ops {
        let lines: Vec<&str> = text.lines().collect();
        let n = lines.len().max(1);
        text = match *op {
            Op::Number(i, v) => {
                let spans = numbers(&text);
                if spans.is_empty() {
                    continue;
                }
                let (s, e) = spans[i % spans.len()];
                format!("{}{}{}", &text[..s], NUMBERS[v], &text[e..])
            }
            Op::Delete(i) => {
                let k = i % n;
                lines
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != k)
                    .map(|(_, l)| *l)
                    .collect::<Vec<_>>()
                    .join("\n")
            }
            Op::Duplicate(i) => {
                let k = i % n;
                let mut v = lines.clone();
                if let Some(l) = lines.get(k) {
                    v.insert(k, l);
                }
                v.join("\n")
            }
            Op::Insert(i, l) => {
                let mut v = lines.clone();
                v.insert(i % (v.len() + 1), LINES[l]);
                v.join("\n")
            }
            Op::Truncate(i) => {
                let mut k = i % (text.len() + 1);
                while !text.is_char_boundary(k) {
                    k -= 1;
                }
                text[..k].to_string()
            }
            Op::Byte(i, b) => {
                let mut bytes = text.into_bytes();
                if !bytes.is_empty() {
                    let k = i % bytes.len();
                    bytes[k] = b;
                }
                String::from_utf8_lossy(&bytes).into_owned()
            }
        };
    }
    text
}

fn cases() -> u32 {
    std::env::var("SLEWLAB_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_scenarios_never_panic(
        seed in 0..SEEDS.len(),
        ops in proptest::collection::vec(op(), 1..5),
        steps in 0u64..4,
    ) {
        let text = mutate(SEEDS[seed], &ops);
        if let Ok(sc) = Scenario::parse(&text, "fuzz.toml", "fuzz", &Overrides::default()) {
            let _ = sc.law.controller().certificate();
            // Set up and step on a small mesh: a valid scenario with 4 million elements is
            // legal, and slow.
            let small = Overrides { elements: Some(8), ..Overrides::default() };
            if let Ok(sc) = Scenario::parse(&text, "fuzz.toml", "fuzz", &small) {
                if let Ok(mut sim) = sc.simulation() {
                    sim.advance(steps);
                }
            }
        }
    }
}

// The mutator does what it says, so the fuzzing above reaches the validation.
#[test]
fn the_mutator_reaches_numbers_and_lines() {
    let t = "a = 1.5\nb = -2e-3\nname = \"x1\"\n";
    assert_eq!(numbers(t).len(), 2);
    assert_eq!(
        mutate(t, &[Op::Number(1, 11)]),
        "a = 1.5\nb = nan\nname = \"x1\"\n"
    );
    assert_eq!(mutate(t, &[Op::Delete(0)]), "b = -2e-3\nname = \"x1\"");
    // NaN in place of each number of fig4 in turn: the ones in values (not comments) fail.
    let spans = numbers(SEEDS[0]).len();
    let refused = (0..spans)
        .filter(|&i| {
            let t = mutate(SEEDS[0], &[Op::Number(i, 11)]);
            Scenario::parse(&t, "m", "m", &Overrides::default()).is_err()
        })
        .count();
    assert!(refused >= 10, "{refused} of {spans}");
}
