use sph_core::Solver;
use sph_core::forces::*;
use sph_core::glam::DVec3;
use sph_core::neighbours::NeighbourGrid;
use sph_kernels::{CubicSpline, Kernel, KernelSet, KernelSetName, Roles};
use std::time::Instant;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(40);
    let threads: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(2);
    let pool = sph_bench::thread_pool(threads);
    pool.install(|| {
        let scene = sph_bench::block_scene(3, n);
        let params = scene.params.clone();
        let mut p = scene.build::<DVec3>().unwrap();
        let mut solver = Solver::<DVec3>::new(&params).unwrap();
        for _ in 0..3 { solver.step(&mut p, &params).unwrap(); }
        let nf = p.fluid_count() as f64;
        let reps = 10;
        let t = Instant::now();
        for _ in 0..reps { solver.step(&mut p, &params).unwrap(); }
        let step = t.elapsed().as_secs_f64() / reps as f64;
        let mut grid = NeighbourGrid::<DVec3>::new(params.h);
        let c = CubicSpline::<DVec3>::new(params.h);
        let set = Roles { name: KernelSetName::Cubic, density: c, pressure: c, viscosity: c };
        let mut passes = ForcePasses::default();
        let time = |f: &mut dyn FnMut()| { let t = Instant::now(); for _ in 0..reps { f() } t.elapsed().as_secs_f64() / reps as f64 };
        let tb = time(&mut || grid.par_build(&p.position));
        let tl = time(&mut || passes.find_neighbours(&grid, &p));
        let td = time(&mut || passes.density_and_pressure(&set.density(), &mut p, &params));
        let tw = time(&mut || passes.wall_pressure(&set.density(), &mut p, &params));
        let ta = time(&mut || passes.accelerations(&set, &mut p, &params));
        let ns = |t: f64| t * 1e9 / nf;
        println!("n={} walls={} threads={threads}: step {:.0} ns | build {:.0} lists {:.0} density+eos {:.0} wall {:.0} accel {:.0} (ns/fluid particle); pairs/fluid {:.1}, wet walls {}",
            p.fluid_count(), p.len() - p.fluid_count(), ns(step), ns(tb), ns(tl), ns(td), ns(tw), ns(ta),
            passes.lists().fluid.pair_count() as f64 / nf, passes.lists().walls.len());
    });
}
