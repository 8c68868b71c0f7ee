//! The `strider` binary: all logic lives in the library's `cli` module.

fn main() {
    std::process::exit(strider::cli::main());
}
