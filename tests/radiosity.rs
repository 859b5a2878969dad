mod common;
use skylight::radiosity::*;
use std::path::Path;

#[test]
fn explore_computer_room() {
    let scene = skylight::scene::load(Path::new("scenes/computer-room.toml")).unwrap();
    let t = std::time::Instant::now();
    let s = Solution::solve(&scene, |_, _, _| {}).unwrap();
    println!("{}", s.stats());
    println!("{}", s.flux());
    println!("mean indirect {}", s.mean_indirect());
    println!("total {:?}", t.elapsed());
}
