//! Fuzz target: `daylit::fuzzing::scene_toml` must return (Ok or Err) on any input, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = daylit::fuzzing::scene_toml(data);
});
