//! `simulate`: flies the paper's scenario and checks the trace against the verified model.
fn main() {
    eprintln!("simulate: not built yet");
    std::process::exit(2);
}
