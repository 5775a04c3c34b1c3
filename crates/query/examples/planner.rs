//! A planner's use of the library: load once, then ask per scene.
//!
//! `cargo run -p graspmap-query --example planner -- TABLE_DIR [SCENE.toml]`
use graspmap_query::{MobileRobot, Mode, Planner, QueryOptions, Scene, TableIndex};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let table = args.next().ok_or("usage: planner TABLE_DIR [SCENE.toml]")?;
    let scene = args
        .next()
        .unwrap_or("docs/examples/two-tables.toml".into());

    let robot = MobileRobot::from_dir("robots/mobile-ur5")?;
    let index = TableIndex::load(&table, robot.symmetry())?;
    let planner = Planner::new(&index, &robot, QueryOptions::default())?;

    let plan = planner.plan(&Scene::from_file(&scene)?);
    match plan.mode {
        Mode::None => println!("nothing feasible: {}", plan.reason.unwrap()),
        mode => {
            for p in plan.pick.iter().chain(&plan.place) {
                let b = p.base;
                println!(
                    "{:?} ({mode:?}): drive to x={:.3} y={:.3} yaw={:.3}, q={:?}",
                    p.phase, b.x, b.y, b.yaw, p.q
                );
            }
        }
    }
    Ok(())
}
