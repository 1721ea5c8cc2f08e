//! observer-proc binary: the fixed-rate iceoryx2 shell arrives with issue 4.

fn main() {
    eprintln!("observer-proc: the real-time process is not built yet (issue 4); see README.md");
    std::process::exit(2);
}
