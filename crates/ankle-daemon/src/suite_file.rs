//! Suite files (`bench-configs/suites/*.toml`) → the `POST /api/v1/suites`
//! body.
//!
//! ```toml
//! name = "paper"
//! on_interrupt = "requeue"     # or "report" (the default)
//! [defaults]                   # merged into every run's request
//! profile = "multi-pma-4"
//! [[run]]
//! name = "case-1-sine"
//! repeat = 3                   # optional: case-1-sine#1 .. case-1-sine#3
//! trajectory = { kind = "sine", amplitude_deg = 20, omega_rad_s = 1, duration_s = 12 }
//! ```
//!
//! Every key of a `[[run]]` but `name` and `repeat` is a key of the run
//! request (`POST /api/v1/runs`: `profile`, `trajectory`, `load_kg`, `seed`,
//! `gains`, `controller`, `limits`, `faults`, and the lab's `bench`,
//! `submitted_by`). `[defaults]` is merged in first: a table (`limits`,
//! `trajectory`) merges key by key with the run's value winning, anything
//! else (`faults`, numbers, strings) is replaced whole, and a trajectory of
//! another `kind` replaces the default trajectory whole. Each request is
//! checked here with the daemon's own JSON parsing, so a wrong key or type is
//! reported with the file, the run and the key before anything is sent.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde_json::{Map, Value};

use crate::api::json::parse_json;
pub use crate::api::suites::{MAX_SUITE_RUNS, SuiteEntryRequest, SuiteRequest};
use crate::record::RunRequest;
pub use crate::store::suites::OnInterrupt;

/// Keys of a `[[run]]` that are not request keys.
const RUN_KEYS: [&str; 2] = ["name", "repeat"];

/// A suite file that cannot be used: which file, which key, what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {key}: {message}", file.display())]
pub struct SuiteFileError {
    /// The file.
    pub file: PathBuf,
    /// Dotted key (`run[2].trajectory.omega_rad_s`, `name`, `toml` for syntax).
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// Read and check a suite file.
pub fn load(path: &Path) -> Result<SuiteRequest, SuiteFileError> {
    let text = std::fs::read_to_string(path).map_err(|e| SuiteFileError {
        file: path.to_owned(),
        key: "file".into(),
        message: format!("cannot read it: {e}"),
    })?;
    parse(path, &text)
}

/// Check the text of a suite file (`path` names it in errors).
pub fn parse(path: &Path, text: &str) -> Result<SuiteRequest, SuiteFileError> {
    let err = |key: &str, message: String| SuiteFileError {
        file: path.to_owned(),
        key: key.to_owned(),
        message,
    };
    let table: toml::Table = toml::from_str(text).map_err(|e| {
        err(
            "toml",
            e.to_string()
                .trim_end()
                .replace('\n', " ")
                .replace("  ", " "),
        )
    })?;
    let top = to_json(&toml::Value::Table(table), "").map_err(|(k, m)| err(&k, m))?;
    let Value::Object(mut top) = top else {
        return Err(err("toml", "not a table".into()));
    };
    for key in top.keys() {
        if !["name", "on_interrupt", "defaults", "run"].contains(&key.as_str()) {
            return Err(err(
                key,
                "unknown key (expected name, on_interrupt, [defaults], [[run]])".into(),
            ));
        }
    }
    let name = match top.remove("name") {
        Some(Value::String(s)) if !s.trim().is_empty() => s,
        Some(_) => return Err(err("name", "must be a non-empty string".into())),
        None => return Err(err("name", "missing: every suite has a name".into())),
    };
    let on_interrupt = match top.remove("on_interrupt") {
        None => OnInterrupt::Report,
        Some(Value::String(s)) if s == "requeue" => OnInterrupt::Requeue,
        Some(Value::String(s)) if s == "report" => OnInterrupt::Report,
        Some(v) => {
            return Err(err(
                "on_interrupt",
                format!("{v} is neither \"requeue\" nor \"report\""),
            ));
        }
    };
    let defaults = match top.remove("defaults") {
        None => Map::new(),
        Some(Value::Object(m)) => m,
        Some(_) => return Err(err("defaults", "must be a table ([defaults])".into())),
    };
    for key in RUN_KEYS {
        if defaults.contains_key(key) {
            return Err(err(
                &format!("defaults.{key}"),
                format!("`{key}` belongs to a [[run]], not to [defaults]"),
            ));
        }
    }
    let entries = match top.remove("run") {
        Some(Value::Array(a)) if !a.is_empty() => a,
        Some(Value::Array(_)) | None => {
            return Err(err(
                "run",
                "no [[run]]: a suite has at least one run".into(),
            ));
        }
        Some(_) => return Err(err("run", "must be an array of tables ([[run]])".into())),
    };
    let mut runs = Vec::new();
    let mut names = BTreeSet::new();
    for (i, entry) in entries.into_iter().enumerate() {
        let at = format!("run[{i}]");
        let Value::Object(mut entry) = entry else {
            return Err(err(&at, "must be a table ([[run]])".into()));
        };
        let run_name = match entry.remove("name") {
            Some(Value::String(s)) if !s.trim().is_empty() => s,
            Some(_) => {
                return Err(err(
                    &format!("{at}.name"),
                    "must be a non-empty string".into(),
                ));
            }
            None => {
                return Err(err(
                    &format!("{at}.name"),
                    "missing: every run has a name".into(),
                ));
            }
        };
        let at_named = |key: &str| format!("{at}.{key}");
        let repeat = match entry.remove("repeat") {
            None => None,
            Some(v) => match v.as_u64() {
                Some(n @ 1..) if n as usize <= MAX_SUITE_RUNS => Some(n as usize),
                _ => {
                    return Err(err(
                        &at_named("repeat"),
                        format!(
                            "{v} is not a whole number within [1, {MAX_SUITE_RUNS}] (run {run_name:?})"
                        ),
                    ));
                }
            },
        };
        let mut request = Value::Object(defaults.clone());
        merge(&mut request, Value::Object(entry));
        let parsed = run_request(&request).map_err(|(key, message)| {
            err(&at_named(&key), format!("{message} (run {run_name:?})"))
        })?;
        let expanded: Vec<String> = match repeat {
            None => vec![run_name.clone()],
            Some(n) => (1..=n).map(|k| format!("{run_name}#{k}")).collect(),
        };
        for name in expanded {
            if !names.insert(name.clone()) {
                return Err(err(
                    &at_named("name"),
                    format!("{name:?} is used twice: run names are unique within a suite"),
                ));
            }
            if runs.len() == MAX_SUITE_RUNS {
                return Err(err(
                    "run",
                    format!("more than {MAX_SUITE_RUNS} runs (after `repeat`)"),
                ));
            }
            runs.push(SuiteEntryRequest {
                name,
                request: parsed.clone(),
            });
        }
    }
    Ok(SuiteRequest {
        name,
        on_interrupt,
        runs,
    })
}

/// Merge `over` into `base`: tables key by key (recursively), anything else
/// replaced; a trajectory table of another `kind` replaces the base's whole.
fn merge(base: &mut Value, over: Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            let other_kind = matches!((b.get("kind"), o.get("kind")), (Some(x), Some(y)) if x != y);
            if other_kind {
                *b = o;
                return;
            }
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// The request as the daemon's `POST /runs` parses it: `Err((key, message))`.
pub fn run_request(request: &Value) -> Result<RunRequest, (String, String)> {
    let bytes = serde_json::to_vec(request).map_err(|e| ("request".to_owned(), e.to_string()))?;
    parse_json::<RunRequest>(&bytes).map_err(|e| {
        let body = e.body();
        (body.field.unwrap_or_else(|| "request".into()), body.message)
    })
}

/// A TOML value as JSON (datetimes have no JSON form: an error naming the key).
fn to_json(value: &toml::Value, key: &str) -> Result<Value, (String, String)> {
    let join = |k: &str| {
        if key.is_empty() {
            k.to_owned()
        } else {
            format!("{key}.{k}")
        }
    };
    Ok(match value {
        toml::Value::String(s) => Value::String(s.clone()),
        toml::Value::Integer(i) => Value::from(*i),
        toml::Value::Float(f) => serde_json::Number::from_f64(*f)
            .map(Value::Number)
            .ok_or_else(|| (key.to_owned(), format!("{f} is not a finite number")))?,
        toml::Value::Boolean(b) => Value::Bool(*b),
        toml::Value::Datetime(d) => {
            return Err((
                key.to_owned(),
                format!("a date ({d}) is not a request value"),
            ));
        }
        toml::Value::Array(a) => Value::Array(
            a.iter()
                .enumerate()
                .map(|(i, v)| to_json(v, &format!("{key}[{i}]")))
                .collect::<Result<_, _>>()?,
        ),
        toml::Value::Table(t) => Value::Object(
            t.iter()
                .map(|(k, v)| Ok::<_, (String, String)>((k.clone(), to_json(v, &join(k))?)))
                .collect::<Result<_, _>>()?,
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn ok(text: &str) -> SuiteRequest {
        parse(Path::new("s.toml"), text).unwrap_or_else(|e| panic!("{e}"))
    }

    fn bad(text: &str) -> SuiteFileError {
        match parse(Path::new("s.toml"), text) {
            Ok(s) => panic!("accepted {s:?}"),
            Err(e) => e,
        }
    }

    const SINE: &str =
        "trajectory = { kind = \"sine\", amplitude_deg = 20, omega_rad_s = 1, duration_s = 2 }";

    #[test]
    fn defaults_merge_and_repeats_expand() {
        let s = ok(&format!(
            "name = \"x\"\non_interrupt = \"requeue\"\n\
             [defaults]\nprofile = \"multi-pma-4\"\nseed = 3\n{SINE}\n\
             limits = {{ rmse_deg = {{ max = 2.5 }} }}\n\
             [[run]]\nname = \"a\"\nrepeat = 3\nseed = 4\n\
             [[run]]\nname = \"b\"\nbench = \"rig-2\"\ntrajectory = {{ omega_rad_s = 2 }}\n\
             limits = {{ rmse_deg = {{ min = 0.1 }}, samples = {{ min = 1999 }} }}\n\
             [[run]]\nname = \"c\"\ntrajectory = {{ kind = \"step\", from_deg = 0, to_deg = 10, at_s = 0.5, duration_s = 1 }}\n"
        ));
        assert_eq!(s.name, "x");
        assert_eq!(s.on_interrupt, OnInterrupt::Requeue);
        let names: Vec<&str> = s.runs.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["a#1", "a#2", "a#3", "b", "c"]);
        let request = |i: usize| serde_json::to_value(&s.runs[i].request).expect("request");
        assert_eq!(request(0)["seed"], 4);
        assert_eq!(request(0)["profile"], "multi-pma-4");
        let b = &request(3);
        assert_eq!(b["seed"], 3);
        assert_eq!(b["bench"], "rig-2");
        assert_eq!(
            b["trajectory"],
            json!({"kind": "sine", "amplitude_deg": 20.0, "omega_rad_s": 2.0, "offset_deg": 0.0, "duration_s": 2.0})
        );
        assert_eq!(
            b["limits"],
            json!({"rmse_deg": {"min": 0.1, "max": 2.5}, "samples": {"min": 1999.0}})
        );
        assert_eq!(
            request(4)["trajectory"],
            json!({"kind": "step", "from_deg": 0.0, "to_deg": 10.0, "at_s": 0.5, "duration_s": 1.0})
        );
        // The body the server takes.
        let body = serde_json::to_value(&s).expect("serialise");
        assert_eq!(body["on_interrupt"], "requeue");
        assert_eq!(body["runs"][3]["name"], "b");
    }

    #[test]
    fn on_interrupt_defaults_to_report() {
        let s = ok(&format!(
            "name = \"x\"\n[[run]]\nname = \"a\"\nprofile = \"s-pma\"\n{SINE}\n"
        ));
        assert_eq!(s.on_interrupt, OnInterrupt::Report);
    }

    #[test]
    fn errors_name_the_file_and_the_key() {
        let run = |extra: &str| {
            format!(
                "name = \"x\"\n[defaults]\nprofile = \"s-pma\"\n{SINE}\n[[run]]\nname = \"a\"\n{extra}\n"
            )
        };
        let cases: &[(String, &str)] = &[
            ("name = \"x\"\n[[run]\n".into(), "toml"),
            (
                format!("[[run]]\nname = \"a\"\nprofile = \"s-pma\"\n{SINE}\n"),
                "name",
            ),
            ("name = \"x\"\n".into(), "run"),
            (
                "name = \"x\"\ncolour = 1\n[[run]]\nname = \"a\"\n".into(),
                "colour",
            ),
            (
                "name = \"x\"\non_interrupt = \"retry\"\n[[run]]\nname = \"a\"\n".into(),
                "on_interrupt",
            ),
            (
                "name = \"x\"\n[defaults]\nrepeat = 2\n[[run]]\nname = \"a\"\n".into(),
                "defaults.repeat",
            ),
            (run("colour = \"red\""), "run[0].colour"),
            (run("load_kg = \"heavy\""), "run[0].load_kg"),
            (run("trajectory = { phase = 1 }"), "run[0].trajectory.phase"),
            (
                run("trajectory = { kind = \"zigzag\" }"),
                "run[0].trajectory.kind",
            ),
            (
                run("trajectory = { amplitude_deg = \"big\" }"),
                "run[0].trajectory.amplitude_deg",
            ),
            (
                run("limits = { rmse_deg = { maximum = 1 } }"),
                "run[0].limits.rmse_deg.maximum",
            ),
            (
                run("faults = [{ at_s = 1, fault = { kind = \"meteor\" } }]"),
                "run[0].faults[0].fault.kind",
            ),
            (run("bench = 2"), "run[0].bench"),
            (run("repeat = 0"), "run[0].repeat"),
            (run("repeat = 1001"), "run[0].repeat"),
            (run("seed = 1979-05-27"), "run[0].seed"),
            (
                format!("name = \"x\"\n[[run]]\nname = \"a\"\n{SINE}\n"),
                "run[0].profile",
            ),
            (
                format!(
                    "name = \"x\"\n[defaults]\nprofile = \"s-pma\"\n{SINE}\n[[run]]\nname = \"a\"\n[[run]]\nname = \"a\"\n"
                ),
                "run[1].name",
            ),
            (
                format!(
                    "name = \"x\"\n[defaults]\nprofile = \"s-pma\"\n{SINE}\n[[run]]\nname = \"a\"\nrepeat = 2\n[[run]]\nname = \"a#2\"\n"
                ),
                "run[1].name",
            ),
            (
                format!(
                    "name = \"x\"\n[defaults]\nprofile = \"s-pma\"\n{SINE}\n[[run]]\nname = \"a\"\nrepeat = 600\n[[run]]\nname = \"b\"\nrepeat = 401\n"
                ),
                "run",
            ),
        ];
        for (text, key) in cases {
            let e = bad(text);
            assert_eq!(e.key, *key, "{text}\n→ {e}");
            assert_eq!(e.file, Path::new("s.toml"));
            let shown = e.to_string();
            assert!(shown.starts_with(&format!("s.toml: {key}: ")), "{shown}");
            assert!(!e.message.is_empty(), "{shown}");
        }
    }

    #[test]
    fn a_missing_file_is_an_error_naming_it() {
        let e = load(Path::new("/nonexistent/suite.toml")).expect_err("no file");
        assert_eq!(e.key, "file");
        assert!(
            e.to_string()
                .starts_with("/nonexistent/suite.toml: file: cannot read it")
        );
    }

    /// Every suite file of the repository parses, and the daemon's own
    /// validation (the plan against the profiles) accepts every request.
    #[test]
    fn every_suite_file_is_accepted_by_the_daemons_validation() {
        use crate::runs::plan::{PlanOptions, ProfileCatalog, build_plan};
        let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bench-configs");
        let catalog = ProfileCatalog::load_dir(&configs).expect("profiles");
        let mut files: Vec<PathBuf> = std::fs::read_dir(configs.join("suites"))
            .expect("bench-configs/suites")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        let stems: Vec<String> = files
            .iter()
            .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .collect();
        assert!(
            stems.contains(&"paper".to_owned()) && stems.contains(&"robustness".to_owned()),
            "{stems:?}"
        );
        for file in &files {
            let suite = load(file).unwrap_or_else(|e| panic!("{e}"));
            assert!(!suite.runs.is_empty(), "{}", file.display());
            for run in &suite.runs {
                if let Err(e) = build_plan(&catalog, &PlanOptions::default(), run.request.clone()) {
                    panic!(
                        "{}: run {:?}: the daemon refuses it: {e}",
                        file.display(),
                        run.name
                    );
                }
            }
        }
    }

    #[test]
    fn a_run_error_names_the_run() {
        let e = bad(&format!(
            "name = \"x\"\n[[run]]\nname = \"case-7\"\nprofile = \"s-pma\"\n{SINE}\nload_kg = \"heavy\"\n"
        ));
        assert!(e.message.contains("\"case-7\""), "{e}");
    }
}
