//! X3D H-Anim humanoids: the same entry point as figure files, but every input is
//! wrapped so it starts as an X3D document, which steers the fuzzer into the X3D
//! importer (and the X3D parser limits) rather than the strider figure format.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut doc = b"<X3D profile=\"Immersive\" version=\"3.3\"><Scene>".to_vec();
    doc.extend_from_slice(data);
    doc.extend_from_slice(b"</Scene></X3D>");
    for bytes in [data, &doc[..]] {
        let Ok(raw) = strider::figure::parse_bytes(bytes, Path::new("fuzz.x3d")) else {
            continue;
        };
        if let Ok(sk) = raw.build(None, "fuzz.x3d") {
            let _ = sk.missing_for_walk();
        }
    }
});
