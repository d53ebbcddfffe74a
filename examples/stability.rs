//! The stability suite as a table: `cargo run --release --features examples --example stability` runs the fast
//! cases (those `cargo test --release --test stability` asserts); `-- --long` adds 10⁹
//! events and N = 2×10⁶. Prints the Markdown table of `docs/limits.md`.

#[path = "../tests/it/common/stability.rs"]
mod stability;

fn main() {
    let long = std::env::args().any(|a| a == "--long");
    let records = stability::suite(long);
    println!("{}", stability::HEADER);
    for r in &records {
        println!("{}", r.row());
    }
}
