//! Reference PNGs of `strider check`; see [`strider_fuzz::png`].
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| strider_fuzz::png(data));
