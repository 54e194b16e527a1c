//! Every example config in clients/agent/examples/ loads and validates.

use graspd_agent::config::AgentConfig;

#[test]
fn every_example_config_loads() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut loaded = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("examples folder") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            // The robot example names its key by environment variable; loading does not need it set.
            let config = AgentConfig::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            config
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            loaded.push(
                path.file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .unwrap_or_default(),
            );
        }
    }
    loaded.sort();
    assert_eq!(
        loaded,
        [
            "replay-sim-hand.toml",
            "robot-http-cameras.toml",
            "serial-side-by-side.toml"
        ]
    );
}
