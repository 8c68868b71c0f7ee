//! X3D H-Anim humanoids, every input also wrapped as an X3D document; see
//! [`strider_fuzz::x3d`].
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| strider_fuzz::x3d(data));
