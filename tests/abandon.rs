//! `encode::atomic::abandon_outputs`: what a process exiting at once (a second SIGTERM)
//! calls. Its own test binary: after it, the process makes no new temporary.

mod common;

use std::io::Write;
use std::sync::mpsc;

#[test]
fn abandoning_removes_live_temporaries_and_refuses_new_ones() {
    let dir = common::TempDir::new("abandon");
    let target = dir.join("out.csv");
    std::fs::write(&target, "old").expect("old");
    let (started, wait_started) = mpsc::channel();
    let (go_on, wait_go_on) = mpsc::channel::<()>();
    let writer = std::thread::spawn(move || {
        strider::encode::atomic::write_atomically(&target, |out| -> std::io::Result<()> {
            out.write_all(b"partial")?;
            out.flush()?;
            let _ = started.send(());
            // Held open, mid-write, while the process abandons its outputs.
            let _ = wait_go_on.recv();
            out.write_all(b" and more")
        })
    });
    wait_started.recv().expect("the writer started");
    assert_eq!(
        common::temporaries(&dir).len(),
        1,
        "{:?}",
        common::files_in(&dir)
    );
    let removed = strider::encode::atomic::abandon_outputs();
    assert_eq!(removed, 1);
    assert!(
        common::temporaries(&dir).is_empty(),
        "{:?}",
        common::files_in(&dir)
    );
    // The writer cannot put its file in place afterwards, and no new temporary is made.
    go_on.send(()).expect("writer waits");
    let r = writer.join().expect("no panic");
    assert!(r.is_err(), "a commit after the abandon went through");
    let again =
        strider::encode::atomic::write_atomically(&dir.join("new.csv"), |out| out.write_all(b"x"));
    assert!(again.is_err());
    assert_eq!(common::files_in(&dir), ["out.csv"]);
    assert_eq!(
        std::fs::read_to_string(dir.join("out.csv")).expect("old"),
        "old"
    );
}
