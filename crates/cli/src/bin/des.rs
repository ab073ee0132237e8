//! `des`: the automata toolbox on files (see the README).
fn main() {
    eprintln!("des: not built yet");
    std::process::exit(2);
}
