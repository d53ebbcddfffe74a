//! The reference manual against the code: every scene key has its unit and range, every range
//! is the one the validation enforces, and the generated pages in `docs/reference/` are current.

use granular_edmd::reference::keys::{annotated, scene_keys};
use granular_edmd::scenes::{AnyScene, BUNDLED, Kind};

#[test]
fn every_number_key_has_a_unit_and_range_and_every_entry_is_a_key() {
    for kind in Kind::ALL {
        let keys = scene_keys(kind);
        for k in &keys {
            let numeric = k.kind.starts_with("number")
                || k.kind.starts_with("integer")
                || k.kind.starts_with("[number")
                || k.kind.starts_with("[integer");
            assert!(
                !numeric || !(k.unit.is_empty() || k.range.is_empty()),
                "{} key `{}` ({}) has no unit or range in src/reference/keys.rs",
                kind.name(),
                k.key,
                k.kind
            );
            assert!(
                !k.doc.is_empty(),
                "{} key `{}` has no doc comment",
                kind.name(),
                k.key
            );
        }
        for a in annotated(kind) {
            assert!(
                keys.iter().any(|k| k.key == a),
                "src/reference/keys.rs annotates `{a}`, which is not a {} key",
                kind.name()
            );
        }
    }
}

/// A range's interval: (lower, closed), (upper, closed); infinite ends as ±∞.
fn interval(range: &str) -> ((f64, bool), (f64, bool)) {
    let r = range.split(';').next().unwrap().trim();
    let closed_lo = r.starts_with('[');
    let closed_hi = r.ends_with(']');
    assert!(
        (closed_lo || r.starts_with('(')) && (closed_hi || r.ends_with(')')),
        "range `{range}` is not in interval notation"
    );
    let inner = &r[r.char_indices().nth(1).unwrap().0..r.len() - 1];
    let (a, b) = inner.split_once(',').unwrap();
    let num = |s: &str| match s.trim() {
        "∞" => f64::INFINITY,
        "-∞" => f64::NEG_INFINITY,
        t => t
            .parse::<f64>()
            .unwrap_or_else(|_| panic!("bound `{t}` of `{range}`")),
    };
    ((num(a), closed_lo), (num(b), closed_hi))
}

/// Scenes beyond the bundled ones that set the keys those leave out: a Couette mixture, a
/// chute with a speed threshold, its own grid height and either model of sidewalls.
fn fixtures() -> Vec<String> {
    let case_i = granular_edmd::scenes::bundled("babic_case_i").unwrap();
    let azanza = granular_edmd::scenes::bundled("chute_azanza").unwrap();
    let chute: String = azanza
        .lines()
        .filter(|l| !l.starts_with("tc ="))
        .map(|l| {
            if l == "[chute]" {
                "[chute]\ngrid_height = 60.0\ng_min = 1e-4"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    vec![
        format!("{case_i}\n[mixture]\ndiameter_ratio = 1.4\narea_share = 0.5\n"),
        format!("{chute}\n[chute.sidewalls]\nmodel = \"collision_friction\"\nfriction = 0.1\n"),
        format!(
            "{chute}\n[chute.sidewalls]\nmodel = \"random_contacts\"\nrate = 2.0\nretardation = 0.2\n"
        ),
    ]
}

/// The error of `base` with `key=value`, if any.
fn refused(base: &str, key: &str, value: &str) -> Option<String> {
    AnyScene::parse(base, "probe", &[format!("{key}={value}")])
        .err()
        .map(|e| e.to_string())
}

/// The value of dotted `key` in scene text `text`, if it sets it.
fn value_at(text: &str, key: &str) -> Option<toml::Value> {
    let mut v = toml::Value::Table(text.parse::<toml::Table>().ok()?);
    for part in key.split('.') {
        v = v.get(part)?.clone();
    }
    Some(v)
}

/// Whether error message `e` is about `key` (a validation error's key, or a parse error that
/// quotes it).
fn names(e: &str, key: &str) -> bool {
    match e
        .split_once("scene key `")
        .and_then(|(_, r)| r.split_once('`'))
    {
        Some((named, _)) => named.starts_with(key),
        None => e.contains(key.rsplit('.').next().unwrap()),
    }
}

/// A value as TOML reads it: integers for integer keys.
fn literal(x: f64, integer: bool) -> String {
    if integer {
        format!("{}", x as i64)
    } else {
        format!("{x:e}")
    }
}

#[test]
fn every_range_is_the_one_the_validation_enforces() {
    let mut probed = 0;
    let mut wrong = Vec::new();
    for kind in Kind::ALL {
        let fixtures = fixtures();
        let bases: Vec<&str> = BUNDLED
            .iter()
            .map(|(_, t)| *t)
            .chain(fixtures.iter().map(String::as_str))
            .filter(|t| Kind::of(t) == kind)
            .collect();
        for k in scene_keys(kind) {
            let integer = k.kind.starts_with("integer");
            if !(integer || k.kind.starts_with("number")) || k.key.contains("[]") {
                continue; // arrays and arrays of tables: set in files, not by `--set`
            }
            let ((lo, lo_in), (hi, hi_in)) = interval(k.range);
            // The base of the probes: a bundled scene of the kind that sets the key (its value
            // is valid), or else one that accepts a value inside the range near its lower end.
            let step = |x: f64| {
                if integer {
                    1.0
                } else {
                    1e-9 * x.abs().max(1.0)
                }
            };
            let inside = if lo.is_finite() {
                if lo_in { lo } else { lo + step(lo) }
            } else if hi.is_finite() {
                hi - 1.0
            } else {
                0.0
            };
            let sets = |b: &&&str| value_at(b, &k.key).is_some();
            let accepts = |b: &&&str| refused(b, &k.key, &literal(inside, integer)).is_none();
            let Some(base) = bases
                .iter()
                .find(sets)
                .or_else(|| bases.iter().find(accepts))
            else {
                wrong.push(format!(
                    "no bundled {} scene sets {} or accepts {inside}, inside its documented range {}",
                    kind.name(),
                    k.key,
                    k.range
                ));
                continue;
            };
            let mut outside = Vec::new();
            if lo.is_finite() && !(integer && lo == 0.0) {
                outside.push(if lo_in { lo - step(lo) } else { lo });
            }
            if hi.is_finite() && hi < 1e18 {
                outside.push(if hi_in { hi + step(hi) } else { hi });
                // The upper end itself, when allowed and not tied to other keys, is accepted
                // or refused by another key.
                if hi_in
                    && !k.range.contains(';')
                    && let Some(e) = refused(base, &k.key, &literal(hi, integer))
                    && names(&e, &k.key)
                {
                    wrong.push(format!(
                        "{} = {hi} is inside the documented range {} but refused: {e}",
                        k.key, k.range
                    ));
                }
            }
            for x in outside {
                match refused(base, &k.key, &literal(x, integer)) {
                    None => wrong.push(format!(
                        "{} = {x} is outside the documented range {} but accepted",
                        k.key, k.range
                    )),
                    Some(e) if !names(&e, &k.key) => wrong.push(format!(
                        "{} = {x}: the error does not name the key: {e}",
                        k.key
                    )),
                    Some(_) => probed += 1,
                }
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of the documented ranges are wrong:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
    assert!(probed > 100, "only {probed} probes");
}

#[test]
fn the_reference_pages_are_generated_from_the_code() {
    for kind in Kind::ALL {
        let path = format!(
            "{}/docs/reference/{}.md",
            env!("CARGO_MANIFEST_DIR"),
            kind.name()
        );
        let page = granular_edmd::reference::pages::page(kind);
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == page,
            "{path} differs from the code: regenerate it with \
             `cargo run --release -- keys {} --markdown > docs/reference/{}.md`",
            kind.name(),
            kind.name()
        );
    }
}

/// The shape in an NPY file's header.
fn npy_shape(path: &std::path::Path) -> Vec<u64> {
    let bytes = std::fs::read(path).unwrap();
    npyz::NpyFile::new(&bytes[..]).unwrap().shape().to_vec()
}

#[cfg(feature = "cli")]
#[test]
fn the_output_table_lists_what_runs_write() {
    use granular_edmd::reference::outputs::{column_names, matches, outputs};
    let root = std::env::temp_dir().join(format!("gedmd-outputs-{}", std::process::id()));
    let trajectory = "output.trajectory={every=2.0}";
    // Small runs of every kind with every option that adds a file (rough disks: every
    // column). The last-axis lengths and CSV headers are held to the rough runs.
    let runs: [(Kind, &str, &[&str]); 4] = [
        (
            Kind::Periodic,
            "data/scenes/system_i.toml",
            &[
                "system.n_particles=2000",
                "run.transient_collisions_per_particle=2",
                "run.sampling_collisions_per_particle=4",
                "measure.grid=10",
                "measure.snapshots=2",
                "collision.tangential_restitution=0.0",
                trajectory,
            ],
        ),
        (
            Kind::Couette,
            "data/scenes/intruder_phi1_friction.toml",
            &[
                "run.duration=2",
                "run.profile_window=[1.0, 2.0]",
                "run.tracers=3",
                trajectory,
            ],
        ),
        (
            Kind::Couette,
            "data/scenes/babic_a1.toml",
            &[
                "run.duration=2",
                "run.profile_window=[1.0, 2.0]",
                "run.phase_bins=4",
            ],
        ),
        (
            Kind::Chute,
            "data/scenes/chute_azanza.toml",
            &[
                "run.duration=20",
                "run.profile_window=[10.0, 20.0]",
                "chute.tangential_restitution=0.0",
                "output.trajectory={every=5.0}",
            ],
        ),
    ];
    let mut seen: Vec<(Kind, &str)> = Vec::new();
    for (i, (kind, scene, sets)) in runs.iter().enumerate() {
        let dir = root.join(i.to_string());
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_granular-edmd"));
        cmd.args(["run", scene, "--quiet", "--out"]).arg(&dir);
        for s in *sets {
            cmd.args(["--set", s]);
        }
        let status = cmd.stdout(std::process::Stdio::null()).status().unwrap();
        assert!(status.success(), "{scene} {sets:?}");
        let written = crate::common::files(&dir);
        let written = written.iter().map(|f| f.to_string_lossy().into_owned());
        for f in written.filter(|f| f != ".lock") {
            let f = f.as_str();
            let Some(o) = outputs(*kind).iter().find(|o| matches(o.path, f)) else {
                panic!(
                    "{scene} wrote {f}, which the output table of {} runs lacks",
                    kind.name()
                );
            };
            seen.push((*kind, o.path));
            let names = column_names(o);
            let path = dir.join(f);
            if o.format.starts_with("NPY") {
                let shape = npy_shape(&path);
                if !names.is_empty() {
                    assert_eq!(
                        *shape.last().unwrap() as usize,
                        names.len(),
                        "{f}: shape {shape:?} against the columns {names:?}"
                    );
                }
            }
            if o.format == "CSV" {
                let text = std::fs::read_to_string(&path).unwrap();
                let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
                assert_eq!(header, names, "{f}: header against the output table");
            }
        }
        for o in outputs(*kind)
            .iter()
            .filter(|o| o.when.starts_with("always"))
        {
            assert!(
                dir.join(o.path).exists(),
                "{scene} wrote no {}, which the table says every run writes",
                o.path
            );
        }
        if *kind == Kind::Periodic {
            let cols: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("columns.json")).unwrap())
                    .unwrap();
            for (file, key) in [
                ("profiles.npy", "profiles.npy columns"),
                ("timeseries.npy", "timeseries.npy columns"),
            ] {
                let o = outputs(Kind::Periodic)
                    .iter()
                    .find(|o| o.path == file)
                    .unwrap();
                let listed: Vec<serde_json::Value> = column_names(o)
                    .into_iter()
                    .map(serde_json::Value::from)
                    .collect();
                assert_eq!(cols[key].as_array().unwrap(), &listed, "{file}");
            }
        }
    }
    // A periodic run with nothing optional (no `[measure]`, smooth disks) writes exactly the
    // files the table says every run writes.
    let bare = root.join("bare");
    std::fs::create_dir_all(&bare).unwrap();
    let text = std::fs::read_to_string("data/scenes/system_i.toml").unwrap();
    let text = text.split("[measure]").next().unwrap();
    std::fs::write(bare.join("scene.toml"), text).unwrap();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_granular-edmd"))
        .args(["run", "--quiet", "--set", "system.n_particles=500"])
        .args(["--set", "run.transient_collisions_per_particle=2"])
        .args(["--set", "run.sampling_collisions_per_particle=4"])
        .arg(bare.join("scene.toml"))
        .arg("--out")
        .arg(bare.join("run"))
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let mut written: Vec<String> = crate::common::files(&bare.join("run"))
        .iter()
        .map(|f| f.to_string_lossy().into_owned())
        .filter(|f| f != ".lock")
        .collect();
    written.sort();
    let mut always: Vec<String> = outputs(Kind::Periodic)
        .iter()
        .filter(|o| o.when.starts_with("always"))
        .map(|o| o.path.to_string())
        .collect();
    always.sort();
    assert_eq!(
        written, always,
        "a bare periodic run against the table's `always`"
    );
    for kind in Kind::ALL {
        for o in outputs(kind) {
            assert!(
                seen.contains(&(kind, o.path)),
                "the output table of {} runs lists {}, which none of the runs wrote",
                kind.name(),
                o.path
            );
        }
    }
    let _ = std::fs::remove_dir_all(&root);
}
