//! Sweeps: draws, determinism across runs, threads and shards, the merge, the metrics
//! against `hydrohil test`'s, refusals naming file and key, status rows.

use hydrohil_sweep::draw::{Dist, normal_cdf};
use hydrohil_sweep::results::{merge, read_parquet};
use hydrohil_sweep::{
    CaseRow, Options, StabilityCache, Status, Sweep, layout, manifest, merge_dirs, run_sweep, write_outputs,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A sweep file in `dir` over the Figure 9 scenario cut to `duration` s, with `body`
/// (params, metrics) after the `[sweep]` head lines `head`.
fn sweep_file(dir: &Path, head: &str, body: &str) -> PathBuf {
    let scenario = repo().join("scenarios/fig9.toml");
    let text = format!("[sweep]\nscenario = \"{}\"\n{head}\n{body}", scenario.display());
    let p = dir.join("s.toml");
    std::fs::write(&p, text).unwrap();
    p
}

const METRICS: &str = r#"
[[sweep.metric]]
name = "theta1_err"
signal = "theta1"
metric = "max_abs_error"
window = [0.2, 0.6]
[[sweep.metric]]
name = "p1a_max"
signal = "p1a"
metric = "max"
window = [0.0, 0.6]
"#;

/// 2 payloads (grid) × 3 draws of a load and a gain: 6 cases of 0.6 s.
fn small_mc(dir: &Path) -> Sweep {
    let p = sweep_file(
        dir,
        "samples = 3\nseed = 11\nset = { duration = 0.6 }",
        &format!(
            r#"
[[sweep.param]]
key = "arm.m2"
values = [20, 50]
[[sweep.param]]
key = "loads.f_ext"
dist = "normal"
mean = 0.0
sd = 100.0
min = -150.0
[[sweep.param]]
key = "axis.theta1.controller.kp"
dist = "uniform"
min = 2.0
max = 4.0
{METRICS}"#
        ),
    );
    Sweep::load(&p).unwrap()
}

fn run(sweep: &Sweep, jobs: usize, shard: [u64; 2]) -> hydrohil_sweep::Outcome {
    let stop = AtomicBool::new(false);
    run_sweep(
        sweep,
        &Options {
            shard,
            ..Options::new(jobs, &stop)
        },
    )
    .unwrap()
}

/// Rows equal value for value (NaN equal to NaN, bit patterns compared).
fn same_rows(a: &[CaseRow], b: &[CaseRow]) {
    assert_eq!(a.len(), b.len());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (x, y) in a.iter().zip(b) {
        assert_eq!(
            (x.index, bits(&x.values), bits(&x.metrics), x.status, &x.message),
            (y.index, bits(&y.values), bits(&y.metrics), y.status, &y.message)
        );
    }
}

#[test]
fn grid_and_draws_reproduce_across_runs_threads_and_shards_and_merge_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = small_mc(tmp.path());
    assert_eq!((sweep.grid_points(), sweep.samples, sweep.n_cases()), (2, 3, 6));
    let one = run(&sweep, 1, [0, 1]);
    assert!(one.complete);
    assert!(one.rows.iter().all(|r| r.status == Status::Ok), "{:?}", one.rows);
    // one stability estimate per payload: the drawn keys are scenario keys
    assert_eq!(one.estimates, 2);
    // case order, grid axis slowest, the same draws at each grid point
    let idx: Vec<u64> = one.rows.iter().map(|r| r.index).collect();
    assert_eq!(idx, [0, 1, 2, 3, 4, 5]);
    let m2: Vec<f64> = one.rows.iter().map(|r| r.values[0]).collect();
    assert_eq!(m2, [20.0, 20.0, 20.0, 50.0, 50.0, 50.0]);
    for d in 0..3 {
        assert_eq!(one.rows[d].values[1..], one.rows[d + 3].values[1..]);
    }
    // the draws differ between draws and respect the truncation
    assert_ne!(one.rows[0].values[1], one.rows[1].values[1]);
    assert!(
        one.rows
            .iter()
            .all(|r| r.values[1] >= -150.0 && (2.0..4.0).contains(&r.values[2]))
    );
    // the payload changes the metrics (the sweep really sets the key)
    assert_ne!(one.rows[0].metrics[0], one.rows[3].metrics[0]);

    let two = run(&sweep, 2, [0, 1]);
    same_rows(&one.rows, &two.rows);
    let again = run(&small_mc(tmp.path()), 2, [0, 1]);
    same_rows(&one.rows, &again.rows);

    // unsharded output, then 4 shards (one of them of a single case) merged
    let whole = tmp.path().join("whole");
    let m = manifest(&sweep, [0, 1], one.rows.len(), true);
    write_outputs(&whole, &m, &one.rows, true).unwrap();
    let mut dirs = Vec::new();
    for i in 0..4 {
        let o = run(&sweep, 2, [i, 4]);
        assert_eq!(o.rows.len(), if i < 2 { 2 } else { 1 });
        assert!(o.rows.iter().all(|r| r.index % 4 == i));
        let d = tmp.path().join(format!("shard-{i}"));
        write_outputs(&d, &manifest(&sweep, [i, 4], o.rows.len(), true), &o.rows, false).unwrap();
        dirs.push(d);
    }
    let merged = tmp.path().join("merged");
    merge_dirs(&dirs, &merged, true).unwrap();
    let read = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
    assert_eq!(read(&whole, "results.csv"), read(&merged, "results.csv"));
    assert_eq!(read(&whole, "shard.toml"), read(&merged, "shard.toml"));
    let l = layout(&sweep);
    same_rows(
        &read_parquet(&whole.join("results.parquet"), &l).unwrap(),
        &one.rows,
    );
    same_rows(
        &read_parquet(&merged.join("results.parquet"), &l).unwrap(),
        &one.rows,
    );
    // plots: a histogram per metric, a scatter per metric and key
    let plots: Vec<_> = std::fs::read_dir(merged.join("plots")).unwrap().collect();
    assert_eq!(plots.len(), 2 + 2 * 3);
    assert!(merged.join("plots/theta1_err-vs-arm.m2.svg").is_file());

    // a missing shard, a doubled shard, another sweep's shard: refused
    let e = merge(&dirs[..3]).unwrap_err().to_string();
    assert!(
        e.contains("hold 5 of the sweep's 6 cases") && e.contains("case 3"),
        "{e}"
    );
    let e = merge(&[dirs.clone(), vec![dirs[0].clone()]].concat())
        .unwrap_err()
        .to_string();
    assert!(e.contains("case 0 is in two"), "{e}");
    let other = tmp.path().join("other");
    std::fs::create_dir(&other).unwrap();
    let mut m2 = manifest(&sweep, [0, 1], 0, true);
    m2.fingerprint = "0".into();
    hydrohil_sweep::results::write_manifest(&other, &m2).unwrap();
    let e = merge(&[dirs[0].clone(), other]).unwrap_err().to_string();
    assert!(e.contains("another sweep"), "{e}");
}

#[test]
fn empirical_mean_and_sd_of_normal_and_lognormal_draws_within_three_standard_errors() {
    let n = 10_000u64;
    for (d, mean, sd) in [
        (
            Dist::Normal {
                mean: 140e5,
                sd: 5e5,
                min: f64::NEG_INFINITY,
                max: f64::INFINITY,
            },
            140e5,
            5e5,
        ),
        (
            Dist::LogNormal {
                mean: 3.0,
                sd: 0.6,
                min: f64::NEG_INFINITY,
                max: f64::INFINITY,
            },
            3.0,
            0.6,
        ),
    ] {
        let x: Vec<f64> = (0..n).map(|i| d.sample(7, i, 1).unwrap()).collect();
        let m = x.iter().sum::<f64>() / n as f64;
        let s = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        let se_mean = sd / (n as f64).sqrt();
        assert!(
            (m - mean).abs() < 3.0 * se_mean,
            "{d:?}: mean {m} vs {mean} ± {se_mean}"
        );
        if matches!(d, Dist::Normal { .. }) {
            // SE of the sample sd of a normal: sd/√(2(n−1))
            let se_sd = sd / (2.0 * (n - 1) as f64).sqrt();
            assert!((s - sd).abs() < 3.0 * se_sd, "sd {s} vs {sd} ± {se_sd}");
        } else {
            // lognormal: the sample variance's SE from the fourth central moment
            let m4 = x.iter().map(|v| (v - m).powi(4)).sum::<f64>() / n as f64;
            let se_var = ((m4 - s.powi(4)) / n as f64).sqrt();
            assert!(
                (s * s - sd * sd).abs() < 3.0 * se_var,
                "var {} vs {} ± {se_var}",
                s * s,
                sd * sd
            );
        }
        // counter-based: the same (seed, draw, parameter) gives the same value, others not
        assert_eq!(d.sample(7, 5, 1).unwrap(), x[5]);
        assert_ne!(d.sample(8, 5, 1).unwrap(), x[5]);
        assert_ne!(d.sample(7, 5, 2).unwrap(), x[5]);
    }
}

#[test]
fn truncated_draws_stay_in_range_with_the_truncated_mean() {
    // normal truncated to [μ − 0.5σ, μ + 2σ]: mean μ + σ(φ(a) − φ(b))/(Φ(b) − Φ(a))
    let (mu, sd, a, b) = (10.0, 2.0, -0.5, 2.0);
    let d = Dist::Normal {
        mean: mu,
        sd,
        min: mu + a * sd,
        max: mu + b * sd,
    };
    let n = 10_000u64;
    let x: Vec<f64> = (0..n).map(|i| d.sample(3, i, 0).unwrap()).collect();
    assert!(x.iter().all(|v| (mu + a * sd..=mu + b * sd).contains(v)));
    let phi = |z: f64| (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let z = normal_cdf(b) - normal_cdf(a);
    let want = mu + sd * (phi(a) - phi(b)) / z;
    let m = x.iter().sum::<f64>() / n as f64;
    assert!((m - want).abs() < 3.0 * sd / (n as f64).sqrt(), "{m} vs {want}");
    assert!((d.range_probability() - z).abs() < 1e-15);
    // a lognormal truncated above; a uniform on [min, max)
    let l = Dist::LogNormal {
        mean: 1.0,
        sd: 1.0,
        min: 0.5,
        max: 1.2,
    };
    assert!((0..2000).all(|i| (0.5..=1.2).contains(&l.sample(1, i, 0).unwrap())));
    let u = Dist::Uniform { min: -1.0, max: 1.0 };
    assert!((0..2000).all(|i| (-1.0..1.0).contains(&u.sample(1, i, 0).unwrap())));
}

#[test]
fn every_metric_equals_hydrohil_tests_on_the_same_run() {
    let tmp = tempfile::tempdir().unwrap();
    let metrics = [
        ("theta1", "max_abs_error", [0.5, 2.0], ""),
        ("theta1", "rms_error", [0.0, 2.0], ""),
        ("p1a", "max", [0.0, 2.0], ""),
        ("p1b", "min", [0.0, 2.0], ""),
        ("xp", "final", [0.0, 1.7], ""),
        ("theta1", "overshoot", [0.5, 2.0], ""),
        ("xp", "settling_time", [0.5, 2.0], "band = 0.01"),
        ("xp", "stop_hits", [0.0, 2.0], ""),
    ];
    let mut sweep_m = String::new();
    let mut suite_a = String::new();
    for (k, (sig, met, w, extra)) in metrics.iter().enumerate() {
        let common = format!(
            "signal = \"{sig}\"\nmetric = \"{met}\"\nwindow = [{}, {}]\n{extra}\n",
            w[0], w[1]
        );
        sweep_m += &format!("[[sweep.metric]]\nname = \"m{k}\"\n{common}");
        suite_a += &format!("[[case.assert]]\n{common}max = 1e99\n");
    }
    let p = sweep_file(
        tmp.path(),
        "set = { duration = 2.0 }",
        &format!("[[sweep.param]]\nkey = \"arm.m2\"\nvalues = [40]\n{sweep_m}"),
    );
    let sweep = Sweep::load(&p).unwrap();
    let rows = run(&sweep, 1, [0, 1]).rows;
    assert_eq!(rows[0].status, Status::Ok, "{}", rows[0].message);

    let suite_text = format!(
        "[suite]\nname = \"same\"\nscenario = \"{}\"\n[[case]]\nname = \"c\"\nset = {{ duration = 2.0, \"arm.m2\" = 40 }}\n{suite_a}",
        repo().join("scenarios/fig9.toml").display()
    );
    let suite = hydrohil_suite::Suite::parse(&tmp.path().join("suite.toml"), &suite_text).unwrap();
    let case = hydrohil_suite::run_case(&suite.cases[0], None);
    assert_eq!(case.asserts.len(), metrics.len());
    for (k, a) in case.asserts.iter().enumerate() {
        let want = *a.measured.as_ref().unwrap();
        assert_eq!(rows[0].metrics[k].to_bits(), want.to_bits(), "{:?}", metrics[k]);
    }
    // not trivially equal: the figures differ from each other and from zero
    assert!(rows[0].metrics[0] > 0.0 && rows[0].metrics[2] > 1e6);
}

fn load_err(head: &str, body: &str) -> (String, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let p = sweep_file(tmp.path(), head, body);
    let e = Sweep::load(&p).unwrap_err().to_string();
    (e, p)
}

#[test]
fn bad_keys_distributions_and_ranges_are_refused_naming_file_and_key() {
    let cases: [(&str, &str, &[&str]); 8] = [
        (
            "",
            "[[sweep.param]]\nkey = \"arm.m9\"\nvalues = [1]\n",
            &["sweep.param[0].key", "arm.m9", "unknown field"],
        ),
        (
            "samples = 4\nseed = 1",
            "[[sweep.param]]\nkey = \"supply.pressure\"\ndist = \"cauchy\"\nmean = 1\nsd = 1\n",
            &["sweep.param[0].dist", "\"cauchy\"", "must be \"uniform\""],
        ),
        (
            "samples = 4\nseed = 1",
            "[[sweep.param]]\nkey = \"arm.m2\"\ndist = \"uniform\"\nmin = 5\nmax = 5\n",
            &["sweep.param[0].min", "impossible range"],
        ),
        (
            "samples = 4\nseed = 1",
            "[[sweep.param]]\nkey = \"arm.m2\"\ndist = \"normal\"\nmean = 33\nsd = 1\nmin = 40\nmax = 41\n",
            &["sweep.param[0].min", "impossible range", "fraction"],
        ),
        (
            "samples = 4\nseed = 1",
            "[[sweep.param]]\nkey = \"arm.m2\"\ndist = \"lognormal\"\nmean = 33\nsd = 1\nmax = -1\n",
            &["sweep.param[0].max", "impossible range"],
        ),
        ("sampels = 4", "", &["sweep", "unknown field `sampels`"]),
        (
            "",
            "[[sweep.param]]\nkey = \"arm.m2\"\ndist = \"normal\"\nmean = 33\nsd = 1\n",
            &["sweep.samples", "needs samples"],
        ),
        (
            "",
            "[[sweep.param]]\nkey = \"arm.m2\"\nvalues = [20]\n[[sweep.metric]]\nname = \"e\"\nsignal = \"theta7\"\nmetric = \"max\"\nwindow = [0, 1]\n",
            &["sweep.metric[0].signal", "theta7"],
        ),
    ];
    for (head, body, want) in cases {
        let body = if body.contains("sweep.metric") {
            body.to_string()
        } else {
            format!("{body}{METRICS}")
        };
        let (e, p) = load_err(head, &body);
        assert!(e.starts_with(&p.display().to_string()), "{e}");
        for w in want {
            assert!(e.contains(w), "{e} lacks {w}");
        }
    }
}

#[test]
fn refused_and_diverging_cases_are_status_rows() {
    let tmp = tempfile::tempdir().unwrap();
    // a payload the plant refuses and a step beyond the stability estimate: refused rows
    let body = |steps: &str| {
        format!(
            "[[sweep.param]]\nkey = \"arm.m2\"\nvalues = [-1, 33]\n[[sweep.param]]\nkey = \"solver.step\"\nvalues = [{steps}]\n{METRICS}"
        )
    };
    let p = sweep_file(tmp.path(), "set = { duration = 0.6 }", &body("5e-4, 6e-3"));
    let rows = run(&Sweep::load(&p).unwrap(), 2, [0, 1]).rows;
    let st: Vec<Status> = rows.iter().map(|r| r.status).collect();
    assert_eq!(
        st,
        [Status::Refused, Status::Refused, Status::Ok, Status::Refused]
    );
    assert!(rows[0].message.contains("arm.m2"), "{}", rows[0].message);
    assert!(
        rows[3].message.contains("too large for explicit RK4"),
        "{}",
        rows[3].message
    );
    assert!(rows[0].metrics.iter().all(|m| m.is_nan()));
    // forced, a too large step on a stiff cylinder (a tiny dead volume, light links) blows
    // the integration up: a diverged row, the others run
    let p = sweep_file(
        tmp.path(),
        "force = true\nset = { duration = 2.0, \"arm.m1\" = 1e-3, \"arm.m2\" = 1e-3, \"cylinder.dead_volume_a\" = 1e-7 }",
        &body("5e-4, 5e-3"),
    );
    let rows = run(&Sweep::load(&p).unwrap(), 2, [0, 1]).rows;
    assert_eq!(rows[2].status, Status::Ok, "{:?}", rows[2]);
    assert_eq!(rows[3].status, Status::Diverged, "{:?}", rows[3]);
    assert!(rows[3].message.contains("diverged") && !rows[3].message.contains('\n'));
    assert!(rows[3].metrics.iter().all(|m| m.is_nan()));
}

#[test]
fn the_stability_key_is_exactly_what_the_estimate_reads() {
    use hydrohil_model::{Plant, PlantParams, largest_stable_step};
    let p = PlantParams::default();
    let mut q = p;
    q.initial = Default::default();
    q.initial.theta1 = Some(0.3);
    q.initial.xp = Some(0.05);
    // another initial state and another step: same key, same estimate
    let (a, b) = (Plant::new(&p, 5e-4).unwrap(), Plant::new(&q, 1e-4).unwrap());
    assert_eq!(StabilityCache::key(a.params()), StabilityCache::key(b.params()));
    assert_eq!(largest_stable_step(&a), largest_stable_step(&b));
    // a plant parameter changes the key (and the estimate)
    let mut r = p;
    r.fluid.bulk_modulus *= 2.0;
    let c = Plant::new(&r, 5e-4).unwrap();
    assert_ne!(StabilityCache::key(a.params()), StabilityCache::key(c.params()));
    assert_ne!(largest_stable_step(&a), largest_stable_step(&c));
    // the cache computes once per key
    let cache = StabilityCache::default();
    assert_eq!(cache.get(&a), cache.get(&b));
    cache.get(&c).unwrap();
    assert_eq!(cache.computed(), 2);
}
