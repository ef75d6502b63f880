//! libFuzzer over the whole planner: the bytes are decoded into a case and checked by the same
//! code as the proptest harness (`tests/support/plan_case.rs`); a panic is a finding.
#![no_main]

#[path = "../../tests/support/plan_case.rs"]
mod plan_case;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    plan_case::check(&plan_case::decode(data));
});
