//! The planner under random bytes (proptest): no panic, no NaN or inf in any output, every
//! trajectory certified again independently, every error a message with an input index. The
//! cases are those of the cargo-fuzz target (`fuzz/`, same decoder in `support/plan_case.rs`).
//!
//! The random run is ignored by default (a debug build plans one case in seconds); CI runs it
//! optimised for a minute: `COBOTRAJ_FUZZ_SECONDS=60 cargo test --profile ci -p cobotraj-core
//! --test fuzz_plan -- --ignored planner_survives`. Bounded by `COBOTRAJ_FUZZ_SECONDS` (default 10) and
//! `COBOTRAJ_FUZZ_CASES` (default 100 000), whichever ends first; `COBOTRAJ_FUZZ_SEED` (u64)
//! changes the sequence.
//!
//! Below it, the fuzzers' findings, each replayed through the same checks.

#[path = "support/plan_case.rs"]
mod plan_case;

use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use cobotraj_core::kinematics::{IkOptions, Robot};
use cobotraj_core::options::PlanOptions;
use plan_case::Case;
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

#[test]
#[ignore = "fuzzing, optimised: see the module docs"]
fn planner_survives_random_bytes() {
    let budget = Duration::from_secs_f64(env("COBOTRAJ_FUZZ_SECONDS", 10.0));
    let cases: u32 = env("COBOTRAJ_FUZZ_CASES", 100_000);
    let seed: u64 = env("COBOTRAJ_FUZZ_SEED", 0x5EED_C0B0);
    let mut seed_bytes = [0u8; 32];
    seed_bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let config = Config { cases, failure_persistence: None, ..Config::default() };
    let mut runner = TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed_bytes));
    let start = Instant::now();
    let run = Cell::new(0u64);
    let outcomes = RefCell::new(BTreeMap::<&str, u64>::new());
    let result = runner.run(&vec(any::<u8>(), 0..256), |data| {
        // Past the budget the remaining cases pass at once, and so do the shrinking steps of a
        // late failure (it is then reported as found).
        if start.elapsed() < budget {
            run.set(run.get() + 1);
            let t0 = Instant::now();
            let case = plan_case::decode(&data);
            *outcomes.borrow_mut().entry(plan_case::check(&case)).or_default() += 1;
            if t0.elapsed() > Duration::from_secs(5) {
                eprintln!("fuzz_plan: a slow case ({:.1} s): {case:?}", t0.elapsed().as_secs_f64());
            }
        }
        Ok(())
    });
    eprintln!("fuzz_plan: {} cases in {:.1} s: {:?}", run.get(), start.elapsed().as_secs_f64(), outcomes.borrow());
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn tool_speed_between_samples_of_short_fast_spans() {
    // cargo fuzz: four 4 µm segments at v_max = 1 mm/s, a_max = 4769 mm/s²; spans of 4-6 ms
    // sampled 8 times peaked 0.43 ms before a breakpoint at 1.00047 v_max, certified 0.999.
    let case = Case {
        points: vec![
            [349.9999999989704, -8.438613457062035e-10, 8.131629101410719e-10],
            [350.00159057179434, 0.001204284043437949, -0.0030360664804372187],
            [350.0031811446183, 0.0024085689479279655, -0.006072133774037348],
            [350.0047717174422, 0.003612853869608704, -0.009108201067637477],
            [350.00636229026617, 0.004817138808480164, -0.012144268361237606],
        ],
        robot: Robot::paper_arm(60.0).unwrap(),
        opts: PlanOptions::new(1.0, 4769.044474636515),
    };
    assert_eq!(plan_case::check(&case), "planned");
}

#[test]
fn tool_acceleration_between_samples_of_sub_millisecond_spans() {
    // cargo fuzz: a 2.6 µm segment at a corner of a 3-DOF arm; with no tool samples closer
    // than 62.5 µs its spans of 0.2-0.3 ms got 4 samples, and an acceleration peak 1.0016 a_max
    // passed as 0.999.
    let case = Case {
        points: vec![
            [-100.0, -400.0, -82.3529411764706],
            [20.69123369192036, -133.30891889829866, 0.0],
            [20.69123167246864, -133.3089172396124, 1.9438730940960564e-7],
            [308.6861982146944, -399.98779278248264, -116.69489585717555],
            [308.6861982146944, -399.98779278248264, -116.69489585717555],
        ],
        robot: plan_case::three_dof(),
        opts: PlanOptions::new(561073.30720638, 99.13939872692579),
    };
    assert_eq!(plan_case::check(&case), "planned");
}

#[test]
fn tool_speed_of_a_one_span_move() {
    // proptest (seed 7): a 3 µm move of a 3-DOF arm is one 5.3 ms span; its speed bump peaks
    // between two equal samples of 8, where the sampled certificate's parabola read 0.4 % low
    // (1.0028 v_max passed). The enclosures bound the whole span; kept as a regression case.
    let case = Case {
        points: vec![[349.999999999, -1e-9, -1e-9], [349.99999825099707, -1.7490029170607045e-6, -1.7490029170607045e-6]],
        robot: plan_case::three_dof(),
        opts: PlanOptions { ik: IkOptions { allow_singular: true, ..Default::default() }, ..PlanOptions::new(0.0010746467654761797, 0.6672323644794793) },
    };
    assert_eq!(plan_case::check(&case), "planned");
}

/// Replay one input file of cargo fuzz (a crash or timeout artifact, a corpus entry):
/// `COBOTRAJ_FUZZ_REPLAY=path cargo test --release --test fuzz_plan replay -- --ignored --nocapture`.
#[test]
#[ignore = "needs COBOTRAJ_FUZZ_REPLAY"]
fn replay() {
    let path = std::env::var("COBOTRAJ_FUZZ_REPLAY").expect("COBOTRAJ_FUZZ_REPLAY=<file>");
    let case = plan_case::decode(&std::fs::read(&path).expect("read the input file"));
    eprintln!("{case:?}");
    let start = Instant::now();
    let outcome = plan_case::check(&case);
    eprintln!("{outcome} in {:.2} s", start.elapsed().as_secs_f64());
}
