//! Acceptance tests of the report: the files exist, and the data behind the plots is right.

use std::path::Path;

use hydrohil_model::{PlantParams, Valve, ValveDataSheet};
use hydrohil_valve_id::bode::first_harmonic;
use hydrohil_valve_id::curves::{bode_table, load_column};
use hydrohil_valve_id::{
    BodeOptions, CurvesInput, DataTable, frequency_response, static_curves, write_bode_report,
    write_static_report,
};

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

fn at(t: &DataTable, col: &str, x: f64) -> f64 {
    let xs = t.column("xs").unwrap();
    let i = xs
        .iter()
        .position(|&v| (v - x).abs() < 1e-12)
        .unwrap_or_else(|| panic!("no xs = {x}"));
    t.column(col).unwrap_or_else(|| panic!("no column {col}"))[i]
}

fn exists(dir: &Path, name: &str) {
    let p = dir.join(name);
    let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
    assert!(len > 100, "{} missing or empty", p.display());
}

#[test]
fn static_report_files_hold_the_expected_series() {
    let dir = tempfile::tempdir().unwrap();
    let ps = 140e5;
    for ds in [
        ValveDataSheet::default(),
        ValveDataSheet {
            nominal_flow: 40e-3 / 60.0,
            pressure_gain: 300.0,
            closed_ratio: 0.05,
            ..ValveDataSheet::default()
        },
    ] {
        let input = CurvesInput {
            valve: Valve {
                sections: ds.fit().unwrap(),
                transition_pressure: 1e4,
            },
            supply: ps,
            datasheet: Some(ds),
            n: 401,
        };
        let c = static_curves(&input);
        write_static_report(&c, &input, dir.path()).unwrap();
        for stem in ["sections", "flow", "pressure", "leakage"] {
            exists(dir.path(), &format!("{stem}.png"));
            exists(dir.path(), &format!("{stem}.svg"));
        }
        // the data is read back from the CSV files, as a user would
        let read = |n: &str| DataTable::read_csv(&dir.path().join(n)).unwrap();
        let (sec, flow, pres, zoom, leak) = (
            read("sections.csv"),
            read("flow.csv"),
            read("pressure.csv"),
            read("pressure_zoom.csv"),
            read("leakage.csv"),
        );
        assert_eq!(sec, c.sections);
        assert_eq!(sec.rows.len(), 401);

        // Ap(1) = Qn/√Δpn and Ap(0) = QL/√(2·pL)
        assert!(
            rel(
                at(&sec, "ap", 1.0),
                ds.nominal_flow / ds.nominal_pressure_drop.sqrt()
            ) < 1e-9
        );
        assert!(
            rel(
                at(&sec, "ap", 0.0),
                ds.leakage_flow / (2.0 * ds.leakage_supply_pressure).sqrt()
            ) < 1e-9
        );
        assert_eq!(at(&sec, "an", 0.5), at(&sec, "ap", -0.5));

        // blocked ports: pA = Ps·Ap²/(Ap² + An²) wherever both orifices drop ≥ 100·Δp_tr (10 bar);
        // the regularisation error there is ≤ Ps/4·2·(Δp_tr/10 bar)²/4 ≈ 1.3e-5·Ps
        let k = input.valve.sections;
        let mut checked = 0;
        for t in [&pres, &zoom] {
            let (xs, pa) = (t.column("xs").unwrap(), t.column("pa").unwrap());
            for (i, &x) in xs.iter().enumerate() {
                let (ap, an) = (k.ap(x), k.an(x));
                let plain = ps * ap * ap / (ap * ap + an * an);
                assert!((plain - t.column("pa_plain").unwrap()[i]).abs() <= 1e-9 * ps);
                if plain.min(ps - plain) >= 10e5 {
                    assert!((pa[i] - plain).abs() < 2e-5 * ps, "x={x}: {} vs {plain}", pa[i]);
                    checked += 1;
                }
                // and pB is pA mirrored
                assert!((t.column("pb").unwrap()[i] - at(t, "pa", -x)).abs() < 1e-6 * ps);
            }
        }
        assert!(
            checked >= 5,
            "only {checked} points outside the regularisation region"
        );
        // saturation at full stroke, sign convention: +x opens supply→A
        assert!(at(&pres, "dpl_over_ps", 1.0) > 0.99 && at(&pres, "dpl_over_ps", -1.0) < -0.99);

        // near null the relative load pressure rises with slope Kp0
        let zx = zoom.column("xs").unwrap();
        let w = *zx.last().unwrap();
        assert!(rel(w, 3.0 / ds.pressure_gain) < 1e-12);
        let x1 = zx[zx.len() / 2 + 1];
        let slope = at(&zoom, "dpl_over_ps", x1) / x1;
        assert!(rel(slope, ds.pressure_gain) < 1e-3, "slope {slope}");
        assert!(rel(at(&zoom, "kp0_line", x1), ds.pressure_gain * x1) < 1e-9);

        // null leakage equals QL; regularisation error (Δp_tr/(pL/2))²/4 = 1e-6
        assert!(rel(at(&leak, "qs_at_pl", 0.0), ds.leakage_flow) < 2e-6);
        // leakage peaks at null and falls towards full stroke
        assert!(at(&leak, "qs_at_pl", 1.0) < 0.5 * ds.leakage_flow);

        // no-load flow at Δpn per edge reaches Qn at full stroke, less the closed orifice's
        // return An(1)·√Δpn (≈ 0.1 % of Qn here)
        let q1 = at(&flow, "qa_noload_dpn", 1.0);
        assert!(q1 < ds.nominal_flow && rel(q1, ds.nominal_flow) < 2e-3, "{q1}");
        // the flow curves fall with the load pressure, and vanish at null without load
        assert!(at(&flow, &load_column(0.5), 0.5) < at(&flow, &load_column(0.0), 0.5));
        assert!(at(&flow, &load_column(0.0), 0.0).abs() < 1e-15);
        let markers = std::fs::read_to_string(dir.path().join("markers.csv")).unwrap();
        assert!(markers.contains("Qn at") && markers.contains("QL at") && markers.contains("Ap(1)"));
    }
}

#[test]
fn spool_frequency_response_shows_the_limits() {
    let spool = PlantParams::default().valve.spool;
    let opts = BodeOptions {
        n_freq: 25,
        ..BodeOptions::default()
    };
    let curves = frequency_response(&spool, &opts);
    assert_eq!(curves.len(), 3);
    let small = &curves[0];
    let full = &curves[2];
    assert_eq!((small.amplitude, full.amplitude), (0.05, 1.0));
    // low frequency, small amplitude: unity gain; a linear second order at f/fn = 1/80 has
    // |G| − 1 ≈ −(1 − 2ζ²)·r² ≈ −3e-6 and a phase of −atan(2ζr/(1 − r²)) = −1.0°
    let p = small.points[0];
    assert_eq!(p.frequency, 1.0);
    assert!(p.gain_db.abs() < 0.01, "{p:?}");
    let r: f64 = 1.0 / 80.0;
    let lin_phase = -(2.0 * 0.7 * r / (1.0 - r * r)).atan().to_degrees();
    assert!((p.phase_deg - lin_phase).abs() < 0.05, "{p:?} vs {lin_phase}");
    // at fn, 5 % of stroke stays linear (peak velocity 0.05·ωn/(2ζ) ≈ 18 s⁻¹ ≪ Lv = 200 s⁻¹,
    // peak acceleration 0.05·ωn²/(2ζ) ≈ 9e3 s⁻² ≪ La = 1e5 s⁻²): phase −90°, gain −20·log10(2ζ).
    // Error budget: RK4 at hωn = 0.005, mid-step command hold (O((hω)²) ≈ 1e-5 rad), transient
    // left after 0.1 s e^(−ζωn·0.1) ≈ 6e-16: far below the 0.1° tolerance.
    let (g, ph) = first_harmonic(&spool, 0.05, spool.natural_frequency, &opts);
    assert!((ph.to_degrees() + 90.0).abs() < 0.1, "phase {}", ph.to_degrees());
    assert!(
        (20.0 * g.log10() + 20.0 * (1.4f64).log10()).abs() < 0.01,
        "gain {g}"
    );
    // the full-stroke curve falls off at a lower frequency than the 5 % one
    let (b_small, b_full) = (small.bandwidth_3db().unwrap(), full.bandwidth_3db().unwrap());
    println!(
        "-3 dB: 5 % {b_small} Hz, 25 % {:?} Hz, 100 % {b_full} Hz",
        curves[1].bandwidth_3db()
    );
    assert!((b_small / spool.natural_frequency - 1.0).abs() < 0.1, "{b_small}");
    assert!(b_full < 0.8 * b_small, "{b_full} vs {b_small}");
    assert!(full.phase_90().unwrap() < small.phase_90().unwrap());
    // the files
    let dir = tempfile::tempdir().unwrap();
    write_bode_report(&curves, spool.natural_frequency, dir.path()).unwrap();
    exists(dir.path(), "bode.png");
    exists(dir.path(), "bode.svg");
    let t = DataTable::read_csv(&dir.path().join("bode.csv")).unwrap();
    assert_eq!(t, bode_table(&curves));
    assert_eq!(t.columns, ["amplitude", "frequency_hz", "gain_db", "phase_deg"]);
    assert_eq!(t.rows.len(), 3 * 25);
}
