//! `--shard` values and the variables `--shard auto` reads; see [`strider_fuzz::shard`].
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| strider_fuzz::shard(data));
