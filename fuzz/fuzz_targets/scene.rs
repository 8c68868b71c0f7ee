//! Scene files: any bytes must give a scene or an error; see [`strider_fuzz::scene`].
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| strider_fuzz::scene(data));
