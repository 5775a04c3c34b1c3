use graspmap_kinematics::*;
fn main() {
    for name in ["ur5", "panda", "mobile-ur5"] {
        let r = Robot::from_dir(format!("robots/{name}")).unwrap();
        let mut models = vec![(name.to_string(), r.arm.clone(), r.home().to_vec())];
        if let Some(m) = &r.mobile {
            let mut h = vec![0.0; 3];
            h.extend_from_slice(r.home());
            models.push((format!("{name}-whole"), m.model.clone(), h));
        }
        for (n, model, home) in models {
            let mut d = model.new_data();
            forward_kinematics(&model, &mut d, &home);
            println!(
                "{n}: home contact {:?}  w={}",
                check_collisions(&model, &d),
                manipulability(&model, &mut d, &home)
            );
            let mut counts = std::collections::BTreeMap::new();
            let mut s = 1u64;
            for _ in 0..5000 {
                let q: Vec<f64> = model
                    .joints()
                    .iter()
                    .map(|j| {
                        s = s
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        let u = (s >> 11) as f64 / (1u64 << 53) as f64;
                        let lo = j.lower.max(-3.14);
                        let hi = j.upper.min(3.14);
                        lo + (hi - lo) * u
                    })
                    .collect();
                forward_kinematics(&model, &mut d, &q);
                for &(a, b) in model.self_collision_pairs() {
                    let one = Model::clone(&model);
                    let _ = one;
                    let (sa, sb) = (&model.shapes()[a as usize], &model.shapes()[b as usize]);
                    let _ = (sa, sb);
                }
                match check_collisions(&model, &d) {
                    Contact::SelfCollision { a, b } => {
                        let k = format!(
                            "{}-{}",
                            model.links()[model.shapes()[a as usize].link].name,
                            model.links()[model.shapes()[b as usize].link].name
                        );
                        *counts.entry(k).or_insert(0) += 1;
                    }
                    Contact::Floor { shape } => {
                        *counts
                            .entry(format!(
                                "floor:{}",
                                model.links()[model.shapes()[shape as usize].link].name
                            ))
                            .or_insert(0) += 1;
                    }
                    Contact::Free => {
                        *counts.entry("free".into()).or_insert(0) += 1;
                    }
                }
            }
            println!("  {counts:?}");
        }
    }
}
