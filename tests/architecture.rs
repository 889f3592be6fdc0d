//! The architecture invariants of `ARCHITECTURE.md` ("Crates by layer",
//! "Architecture invariants"), checked over `cargo metadata`: which crate of
//! the workspace may depend on which, and which outside crates the
//! `no_std` layers must never pull in. A new crate, or a new edge between
//! our crates, fails here until the table and the rules below agree.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

use serde_json::Value;

/// One workspace package as `cargo metadata --no-deps` describes it.
#[derive(Debug)]
struct Package {
    name: String,
    /// Manifest directory relative to the workspace root (`protocol`, `crates/x`, …).
    dir: String,
    /// Dependencies of kind normal or build: (name, optional).
    deps: Vec<(String, bool)>,
}

fn workspace_packages() -> (Vec<Package>, String) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace");
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(root)
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: Value = serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON");
    let root_dir = meta["workspace_root"]
        .as_str()
        .expect("workspace_root")
        .to_owned();
    let packages = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| {
            let manifest = p["manifest_path"].as_str().expect("manifest_path");
            let dir = Path::new(manifest)
                .parent()
                .and_then(|d| d.strip_prefix(&root_dir).ok())
                .map(|d| d.to_string_lossy().into_owned())
                .unwrap_or_default();
            let deps = p["dependencies"]
                .as_array()
                .expect("dependencies")
                .iter()
                .filter(|d| d["kind"].as_str() != Some("dev"))
                .map(|d| {
                    (
                        d["name"].as_str().expect("dependency name").to_owned(),
                        d["optional"].as_bool().unwrap_or(false),
                    )
                })
                .collect();
            Package {
                name: p["name"].as_str().expect("name").to_owned(),
                dir,
                deps,
            }
        })
        .collect();
    (packages, root_dir)
}

/// The crates of ours each crate may depend on (normal and build
/// dependencies), by layer. Everything not listed is forbidden.
fn allowed_internal(pkg: &Package) -> Option<BTreeSet<&'static str>> {
    let set = |names: &[&'static str]| Some(names.iter().copied().collect());
    match pkg.name.as_str() {
        // The ICD: both ends import it, it imports nothing of ours.
        "ankle-protocol" => set(&[]),
        // The control core: the protocol's value types (the ICD pattern), nothing else.
        "ankle-firmware" => set(&["ankle-protocol"]),
        // The plant knows no wire and no controller.
        "ankle-model" => set(&[]),
        "ankle-profile" => set(&["ankle-protocol"]),
        "ankle-analysis" => set(&["ankle-protocol"]),
        "ankle-rerun" => set(&["ankle-protocol"]),
        // Record formats: the one row type of the samples, nothing above it.
        "ankle-records" => set(&["ankle-protocol", "ankle-analysis"]),
        "ankle-emulator" => set(&[
            "ankle-protocol",
            "ankle-firmware",
            "ankle-model",
            "ankle-profile",
            "ankle-analysis",
            "ankle-records",
        ]),
        // The host knows the bench only through the protocol; it spawns the
        // emulator binary, never links it.
        "ankle-daemon" => set(&[
            "ankle-protocol",
            "ankle-profile",
            "ankle-analysis",
            "ankle-rerun",
            "ankle-records",
        ]),
        // End-to-end tests and their harness may use anything.
        "ankle-e2e" => None,
        // Board and processor-in-the-loop binaries: the core and the ICD only.
        _ if pkg.dir.starts_with("firmware") => set(&["ankle-protocol", "ankle-firmware"]),
        other => panic!(
            "crate `{other}` ({}) has no row in ARCHITECTURE.md's crates table and no \
             rule in tests/architecture.rs: add both",
            pkg.dir
        ),
    }
}

/// Outside crates the `no_std` layers (the ICD and the control core, and
/// what is built from them for the MCU) must never depend on: a runtime, a
/// host I/O stack, an allocator-bound format or an error type that needs std.
const HOST_ONLY: &[&str] = &[
    "tokio",
    "tokio-serial",
    "serialport",
    "axum",
    "reqwest",
    "sqlx",
    "rerun",
    "serde_json",
    "toml",
    "anyhow",
    "clap",
    "tracing-subscriber",
    "rand",
];

fn is_no_std_layer(pkg: &Package) -> bool {
    matches!(pkg.name.as_str(), "ankle-protocol" | "ankle-firmware")
        || pkg.dir.starts_with("firmware")
}

#[test]
fn dependency_edges_follow_the_layers() {
    let (packages, _) = workspace_packages();
    let ours: BTreeSet<&str> = packages.iter().map(|p| p.name.as_str()).collect();
    let mut violations = Vec::new();
    for pkg in &packages {
        let Some(allowed) = allowed_internal(pkg) else {
            continue;
        };
        for (dep, _) in &pkg.deps {
            if ours.contains(dep.as_str()) && !allowed.contains(dep.as_str()) {
                violations.push(format!("{} → {dep}", pkg.name));
            }
        }
    }
    assert!(
        violations.is_empty(),
        "dependency edges the layers forbid (ARCHITECTURE.md, \"Architecture invariants\"): {violations:?}"
    );
}

#[test]
fn no_std_layers_pull_in_no_host_crate() {
    let (packages, _) = workspace_packages();
    let mut violations = Vec::new();
    for pkg in packages.iter().filter(|p| is_no_std_layer(p)) {
        for (dep, optional) in &pkg.deps {
            // An optional dependency behind a `std` feature is the host's
            // business; the MCU build never enables it.
            if HOST_ONLY.contains(&dep.as_str()) && !optional {
                violations.push(format!("{} → {dep}", pkg.name));
            }
        }
    }
    assert!(
        violations.is_empty(),
        "no_std crates depending on host-only crates: {violations:?}"
    );
}

/// Every crate of the workspace has its row in ARCHITECTURE.md's "Crates by
/// layer" table, and every row names a crate of the workspace (or a board
/// binary under `firmware/`, which may live outside it).
#[test]
fn the_crates_table_lists_the_workspace() {
    let (packages, root) = workspace_packages();
    let text = std::fs::read_to_string(Path::new(&root).join("ARCHITECTURE.md"))
        .expect("ARCHITECTURE.md at the workspace root");
    let table: BTreeMap<String, String> = text
        .split("## Crates by layer")
        .nth(1)
        .expect("a \"Crates by layer\" section")
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let name = cells.get(2)?.strip_prefix('`')?.strip_suffix('`')?;
            let path = cells.get(3)?.trim_matches('`').trim_end_matches('/');
            Some((name.to_owned(), path.to_owned()))
        })
        .collect();
    for pkg in &packages {
        match table.get(&pkg.name) {
            Some(path) => assert_eq!(
                path, &pkg.dir,
                "ARCHITECTURE.md gives `{}` the path {path}, cargo says {}",
                pkg.name, pkg.dir
            ),
            None => assert!(
                pkg.dir.starts_with("firmware"),
                "crate `{}` ({}) is missing from ARCHITECTURE.md's crates table",
                pkg.name,
                pkg.dir
            ),
        }
    }
    let names: BTreeSet<&str> = packages.iter().map(|p| p.name.as_str()).collect();
    for (name, path) in &table {
        assert!(
            names.contains(name.as_str()) || outside_the_workspace(path),
            "ARCHITECTURE.md lists `{name}` ({path}), which is not a crate of the workspace"
        );
    }
}

/// The cargo workspaces of their own: the Cortex-M3 firmware and the fuzzers.
fn outside_the_workspace(path: &str) -> bool {
    path.starts_with("firmware") || path.ends_with("/fuzz")
}

/// ARCHITECTURE.md names every top-level folder of the repository and every
/// crate, of the host workspace and of the workspaces of their own
/// (`firmware/*`, `*/fuzz`): a new folder or crate fails here until the map
/// says what it is.
#[test]
fn the_map_names_every_crate_and_top_level_folder() {
    let (packages, root) = workspace_packages();
    let root = Path::new(&root);
    let text = std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let mut missing = Vec::new();
    // The folders git keeps or would keep (tracked, or new and not
    // ignored): build output, the test tools' virtualenvs and caches and a
    // local run's records are in .gitignore, the one list of them.
    let listed = std::process::Command::new("git")
        .args(["ls-files", "--cached", "--others", "--exclude-standard"])
        .current_dir(root)
        .output()
        .expect("git ls-files (the test runs in a git checkout)");
    assert!(listed.status.success(), "git ls-files failed");
    let mut dirs: Vec<String> = String::from_utf8_lossy(&listed.stdout)
        .lines()
        .filter_map(|p| p.split_once('/').map(|(top, _)| top.to_owned()))
        .collect();
    dirs.dedup();
    dirs.sort();
    dirs.dedup();
    for dir in &dirs {
        if !text.contains(&format!("{dir}/")) {
            missing.push(format!("folder {dir}/"));
        }
    }
    let mut crates: Vec<(String, String)> = packages
        .iter()
        .map(|p| (p.name.clone(), p.dir.clone()))
        .collect();
    for nested in ["firmware", "protocol/fuzz", "crates/ankle-firmware/fuzz"] {
        let manifest = root.join(nested).join("Cargo.toml");
        let Ok(toml) = std::fs::read_to_string(&manifest) else {
            continue;
        };
        let members: Vec<String> = toml
            .lines()
            .find(|l| l.trim_start().starts_with("members"))
            .map(|l| {
                l.split('"')
                    .skip(1)
                    .step_by(2)
                    .map(|m| match m {
                        "." => nested.to_owned(),
                        m => format!("{nested}/{m}"),
                    })
                    .collect()
            })
            .unwrap_or_else(|| vec![nested.to_owned()]);
        for dir in members {
            let Ok(m) = std::fs::read_to_string(root.join(&dir).join("Cargo.toml")) else {
                continue;
            };
            if let Some(name) = m.lines().find_map(|l| {
                l.strip_prefix("name = \"")
                    .and_then(|r| r.strip_suffix('"'))
            }) {
                crates.push((name.to_owned(), dir));
            }
        }
    }
    for (name, dir) in &crates {
        if !text.contains(&format!("`{name}`")) || !text.contains(dir.as_str()) {
            missing.push(format!("crate `{name}` ({dir})"));
        }
    }
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md does not name: {}",
        missing.join(", ")
    );
}

/// The rules hold on a made-up violation (the checks can fail).
#[test]
fn the_rules_reject_a_forbidden_edge() {
    let daemon = Package {
        name: "ankle-daemon".to_owned(),
        dir: "crates/ankle-daemon".to_owned(),
        deps: vec![("ankle-firmware".to_owned(), false)],
    };
    let allowed = allowed_internal(&daemon).expect("the daemon has a rule");
    assert!(!allowed.contains("ankle-firmware"));
    let firmware = Package {
        name: "ankle-firmware".to_owned(),
        dir: "crates/ankle-firmware".to_owned(),
        deps: vec![],
    };
    let allowed = allowed_internal(&firmware).expect("the firmware has a rule");
    assert!(allowed.contains("ankle-protocol"));
    assert!(!allowed.contains("ankle-model"));
    assert!(is_no_std_layer(&firmware));
}
