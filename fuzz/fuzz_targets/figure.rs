//! Figure files (strider figure XML, or X3D recognised by content): any bytes must give a
//! figure or an error; see [`strider_fuzz::figure`].
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| strider_fuzz::figure(data));
