//! A dam break run from code through [`Simulation`]: the shipped scene
//! `data/scenes/dam_break_2d.toml` (run from the repository's root; or the scene file given
//! as the first argument), its frames
//! written for ParaView into `dam_break/frames.pvd`, its statistics printed at the end.
//!
//! ```sh
//! cargo run --release -p sph-core --example dam_break
//! ```

use sph_core::io::FrameSeries;
use sph_core::simulation::{FrameWriter, RunStatistics};
use sph_core::{Scene, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1);
    let path = path.unwrap_or("data/scenes/dam_break_2d.toml".into());
    let scene = Scene::from_file(path.as_ref())?;

    let mut simulation = Simulation::new(&scene)?;
    let frames = FrameWriter::new(
        FrameSeries::new("dam_break", "frames")?,
        scene.end_time / 50.0,
    );
    let mut observers = (frames, RunStatistics::default());
    simulation.run_until(scene.end_time, &mut observers)?;

    let (frames, statistics) = observers;
    println!(
        "{} particles, {} steps to t = {:.3} s, {} frames in dam_break/; mean |rho/rho0 - 1| {:.2} %, largest speed {:.2} m/s",
        simulation.len(),
        simulation.steps(),
        simulation.time(),
        frames.len(),
        100.0 * statistics.mean_density_error(),
        statistics.max_speed,
    );
    Ok(())
}
