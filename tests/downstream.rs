//! The downstream crate in `tests/downstream/` (outside the workspace, depending on dpdem by
//! path with the `testkit` feature) builds and passes its own tests: a user-written force law
//! checked with the exported property checks and simulated with the public API alone.
//!
//! It is built with its own target folder under `target/downstream` (the first build compiles
//! dpdem and its dependencies again, about 40 s on 2 cores).

use std::path::Path;
use std::process::Command;

#[test]
fn the_downstream_crate_builds_and_its_tests_pass() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let output = Command::new(cargo)
        .args(["test", "--release", "--manifest-path"])
        .arg(root.join("tests/downstream/Cargo.toml"))
        .env("CARGO_TARGET_DIR", root.join("target/downstream"))
        .output()
        .expect("cargo runs");
    let (stdout, stderr) = (String::from_utf8_lossy(&output.stdout), String::from_utf8_lossy(&output.stderr));
    assert!(output.status.success(), "the downstream crate failed:\n{stdout}\n{stderr}");
    // Its three tests ran (the property checks, the field checks, the simulation).
    let passed: usize = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("test result: ok. "))
        .filter_map(|l| l.split(' ').next()?.parse::<usize>().ok())
        .sum();
    assert!(passed >= 3, "only {passed} downstream tests ran:\n{stdout}");
}
