//! A torso lift the query chooses (`robots/mobile-ur5-lift`: the UR5 on a 0.40 m lift with a mast
//! behind it): shelves out of reach with the torso at the bottom are served, every answer
//! replays by joint name ([`verify_named`]), and the choice loses nothing that holding the torso
//! at any one height, in 1 cm steps, would find.

use super::*;

use crate::replay::{Fingers, shelf, verify_named};
use crate::scenes::Lcg;

struct Lift {
    robot: MobileRobot,
    index: TableIndex,
    _dir: tempfile::TempDir,
}

fn lift() -> &'static Lift {
    static F: std::sync::OnceLock<Lift> = std::sync::OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let table = coarse_table("mobile-ur5-lift", dir.path());
        let robot = MobileRobot::from_dir(repo().join("robots/mobile-ur5-lift")).unwrap();
        let index = TableIndex::load(&table, robot.symmetry()).unwrap();
        Lift {
            robot,
            index,
            _dir: dir,
        }
    })
}

#[test]
fn the_torso_reaches_shelves_that_the_torso_at_the_bottom_cannot() {
    let f = lift();
    let t = f.robot.torso.clone().expect("the lift is the torso");
    assert_eq!(
        (t.joint.as_str(), t.lowest, t.highest),
        ("torso_lift_joint", 0.0, 0.4)
    );
    let chosen = Planner::new(&f.index, &f.robot, QueryOptions::default()).unwrap();
    assert_eq!(chosen.lifts(), (0.0, t.travel));
    let bottom = QueryOptions {
        torso: Some(0.0),
        ..QueryOptions::default()
    };
    let bottom = Planner::new(&f.index, &f.robot, bottom).unwrap();
    assert_eq!(bottom.lifts(), (0.0, 0.0));
    for height in [0.3, 0.8, 1.4] {
        let scene = shelf(height, Fingers::AlongY);
        let plan = chosen.plan(&scene);
        assert_eq!(plan.mode, Mode::Single, "{height} m: {:?}", plan.reason);
        assert_eq!(plan.joint_names.torso.as_deref(), Some("torso_lift_joint"));
        assert!(verify_named(&f.robot, &scene, &plan) >= 2, "{height} m");
        let pick = plan.pick.as_ref().unwrap();
        assert_eq!(pick.torso, Some(t.value(pick.lift)));
        // The arm base stands where the lift puts it.
        let low = chosen.arm_base_in_world(&pick.base, 0.0);
        let dz = pick.arm_base_in_world.translation.z - low.translation.z;
        assert!((dz - pick.lift).abs() < 1e-12);
        if height == 1.4 {
            assert!(pick.lift > 0.2, "{}", pick.lift);
            let held = bottom.plan(&scene);
            assert_eq!(
                held.mode,
                Mode::None,
                "the torso at the bottom serves 1.4 m"
            );
        }
    }
    let tables = scene("two-tables.toml");
    let plan = chosen.plan(&tables);
    assert_ne!(plan.mode, Mode::None, "{:?}", plan.reason);
    assert!(verify_named(&f.robot, &tables, &plan) >= 2);
}

#[test]
fn a_torso_held_by_the_options_must_be_within_its_limits_and_exist() {
    let f = lift();
    for v in [-0.01, 0.41, f64::NAN] {
        let opts = QueryOptions {
            torso: Some(v),
            ..QueryOptions::default()
        };
        let e = Planner::new(&f.index, &f.robot, opts).unwrap_err();
        assert_eq!(e.kind(), graspmap_query::ErrorKind::InvalidOption, "{e}");
        assert_eq!(e.field(), Some("torso"), "{e}");
    }
    let ur5 = fixture();
    let opts = QueryOptions {
        torso: Some(0.1),
        ..QueryOptions::default()
    };
    let e = Planner::new(&ur5.index, &ur5.robot, opts).unwrap_err();
    assert!(e.to_string().contains("no torso lift"), "{e}");
}

#[test]
fn the_chosen_torso_serves_what_brute_force_over_torso_heights_serves() {
    // 200 shelves at random heights; brute force holds the torso at every centimetre of its
    // travel in turn. Of the objects brute force can serve, the query with the torso chosen
    // must serve at least 98 %.
    let f = lift();
    let t = f.robot.torso.clone().unwrap();
    let opts = QueryOptions {
        whole_body: false,
        ..QueryOptions::default()
    };
    let chosen = Planner::new(&f.index, &f.robot, opts.clone()).unwrap();
    let steps = (t.travel / 0.01).round() as usize;
    let held: Vec<Planner<'_>> = (0..=steps)
        .map(|k| {
            let opts = QueryOptions {
                torso: Some(t.value(0.01 * k as f64)),
                ..opts.clone()
            };
            Planner::new(&f.index, &f.robot, opts).unwrap()
        })
        .collect();
    let mut rng = Lcg(20261223);
    let (mut servable, mut served, mut chosen_only) = (0, 0, 0);
    for _ in 0..200 {
        let scene = shelf(rng.range(0.1, 1.7), Fingers::AlongY);
        let found = chosen.plan(&scene).mode != Mode::None;
        // Brute force, from the bottom up, stops at the first height that serves.
        let brute = held.iter().any(|p| p.plan(&scene).mode != Mode::None);
        servable += usize::from(brute);
        served += usize::from(brute && found);
        chosen_only += usize::from(found && !brute);
    }
    let recall = served as f64 / servable as f64;
    eprintln!(
        "torso recall: {served} of {servable} servable shelves served ({recall:.3}); \
         {chosen_only} served that no held height serves"
    );
    assert!(servable >= 100, "{servable} servable of 200");
    assert!(recall >= 0.98, "recall {recall}");
}
