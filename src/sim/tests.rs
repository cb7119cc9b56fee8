use super::*;
use crate::scene::Scenario;
use std::path::Path;

fn scene(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    Scenario::load(&path, &[]).expect("shipped scene is valid")
}

fn run(s: &Scenario) -> RunSummary {
    simulate(&s.system, &s.sim, &mut NullSink).expect("simulation runs")
}

#[test]
fn explore() {
    for name in [
        "paper_config_a.toml",
        "paper_config_b.toml",
        "scooter_config_a.toml",
        "scooter_config_b.toml",
    ] {
        let s = scene(name);
        let r = run(&s);
        println!(
            "{name}: steps {} rej {} evals {} energy {:?}",
            r.steps, r.rejected_steps, r.evaluations, r.energy
        );
        for e in &r.events {
            println!(
                "  {:>16} t={:9.5} w1={:8.2} rpm w2={:8.2} rpm  {}",
                e.kind.name(),
                e.t,
                rad_s_to_rpm(e.input_speed),
                rad_s_to_rpm(e.driven_speed),
                e.detail
            );
        }
    }
}
