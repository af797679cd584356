//! Writes a synthetic `hand_pose` LeRobot v3.0 dataset for benches:
//! `cargo run --release -p acego-loaders --example synthetic_dataset -- DIR EPISODES STEPS`.

#[path = "../benches/synthetic_hands.rs"]
mod synthetic_hands;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, episodes, steps] = args.as_slice() else {
        eprintln!("usage: synthetic_dataset DIR EPISODES STEPS");
        std::process::exit(2);
    };
    let (Ok(episodes), Ok(steps)) = (episodes.parse(), steps.parse()) else {
        eprintln!("EPISODES and STEPS are counts");
        std::process::exit(2);
    };
    synthetic_hands::write_source(std::path::Path::new(dir), episodes, steps, 0, None);
    println!("wrote {dir}: {episodes} episodes × {steps} steps");
}
