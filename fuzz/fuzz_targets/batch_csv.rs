//! Fuzz target: `daylit::fuzzing::batch_csv` must return (Ok or Err) on any input, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = daylit::fuzzing::batch_csv(data);
});
