//! The stability suite as a table: `cargo run --release --example stability` runs the fast
//! cases (those `cargo test --release --test stability` asserts); `-- --long` adds 10⁹
//! events and N = 2×10⁶. Prints the Markdown table of the README's "Where it holds".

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
