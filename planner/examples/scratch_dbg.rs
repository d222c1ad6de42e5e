use planner::*;
fn main() {
    let params = PlannerParameters {
        time_budget: 8.0,
        ..Default::default()
    };
    let mut tot = 0.0;
    for seed in 1..=16u64 {
        let s = scenario::embedded::random_lines(seed)
            .unwrap()
            .build()
            .unwrap();
        let t = s.geometry();
        let req = planner::request_for_scenario(&s, 1).unwrap();
        let p = planner::plan(&req, &t, &params);
        tot += p.planning_time;
        println!(
            "seed {seed}: {:?} {} steps {:.2} s, {} exp cost {:.2}",
            p.status,
            p.steps.len(),
            p.planning_time,
            p.expansions,
            p.cost
        );
    }
    for name in scenario::names() {
        let s = scenario::embedded(name).unwrap();
        let t = s.geometry();
        let Some(req) = planner::request_for_scenario(&s, 1) else {
            continue;
        };
        let p = planner::plan(&req, &t, &params);
        tot += p.planning_time;
        println!(
            "{name}: {:?} {} steps {:.2} s, {} exp cost {:.2}",
            p.status,
            p.steps.len(),
            p.planning_time,
            p.expansions,
            p.cost
        );
    }
    println!("total {tot:.2}");
}
