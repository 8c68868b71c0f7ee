//! The `strider` command line: parses arguments, calls the library, prints `error: …` and
//! exits non-zero. Built with the `cli` feature (on by default); the library itself has no
//! command-line dependencies.

#![forbid(unsafe_code)]

mod cli;

fn main() {
    std::process::exit(cli::main());
}
