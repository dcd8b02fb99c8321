//! The FMI 2 and FMI 3 get/set functions beyond one Float64 or Int32 value: Booleans,
//! several values per call, bad value references and types, nValues ≠ nValueReferences,
//! null arrays, and the types the FMU has no variables of.

mod common;

use common::{Drive, Fmu2, Fmu3, SIGNALS, default_cfg, sym, vr};
use hydrohil_fmu::vars;
use std::ffi::{c_int, c_uint, c_void};

const OK: i32 = 0;
const ERROR: i32 = 3;
const H: f64 = 5e-4;

fn both() -> Vec<Box<dyn Drive>> {
    let cfg = default_cfg();
    vec![Box::new(Fmu2::new("v2", &cfg)), Box::new(Fmu3::new("v3", &cfg))]
}

fn last_message(f: &dyn Drive) -> String {
    f.messages().last().map(|m| m.2.clone()).unwrap_or_default()
}

fn vrs(names: &[&str]) -> Vec<u32> {
    names.iter().map(|n| vr(n)).collect()
}

#[test]
fn spool_off_gives_the_clamped_command_as_spool_position() {
    for f in both() {
        let v = f.version();
        assert!(
            f.get_bool("valve.spool.enabled"),
            "FMI {v}: the plant file's start value"
        );
        assert_eq!(f.set_bool("valve.spool.enabled", false), OK);
        assert!(!f.get_bool("valve.spool.enabled"));
        assert_eq!(f.init(), OK);
        let u = vrs(&["u1", "u2", "u3"]);
        let xs = vrs(&["xs1", "xs2", "xs3"]);
        // the algebraic valve: xs = sat(u) at once, every step
        let mut t = 0.0;
        for cmd in [[0.5, 1.7, -3.0], [-0.25, -1.0, 1.0 + 1e-12], [0.0, 0.999, -0.3]] {
            assert_eq!(f.set_reals(&u, &cmd), OK);
            assert_eq!(f.do_step(t, H), OK);
            t += H;
            let (s, got) = f.get_reals(&xs);
            assert_eq!(s, OK);
            let want: Vec<f64> = cmd.iter().map(|c| c.clamp(-1.0, 1.0)).collect();
            assert_eq!(got, want, "FMI {v}: command {cmd:?}");
        }
        // fixed: refused in step mode, and the value stays
        assert_eq!(f.set_bool("valve.spool.enabled", true), ERROR);
        assert!(last_message(&*f).contains("valve.spool.enabled is a fixed parameter"));
        assert!(!f.get_bool("valve.spool.enabled"));
        // with the spool on (the start value after reset) the spool lags the command
        assert_eq!(f.reset(), OK);
        assert!(f.get_bool("valve.spool.enabled"));
        assert_eq!(f.init(), OK);
        assert_eq!(f.set("u1", 0.5), OK);
        assert_eq!(f.do_step(0.0, H), OK);
        let xs1 = f.get("xs1");
        assert!(
            xs1 > 0.0 && xs1 < 0.5,
            "FMI {v}: second-order spool after one step: {xs1}"
        );
    }
}

#[test]
fn several_values_per_call_equal_one_value_per_call() {
    for f in both() {
        let v = f.version();
        assert_eq!(f.init(), OK);
        let inputs = vrs(&["u1", "u2", "u3", "tau_ext1", "tau_ext2", "F_ext"]);
        let values = [0.3, -0.2, 0.6, 5.0, -4.0, 20.0];
        assert_eq!(f.set_reals(&inputs, &values), OK);
        for k in 0..40 {
            assert_eq!(f.do_step(k as f64 * 1e-3, 1e-3), OK);
        }
        let outs = vrs(&SIGNALS);
        let (s, all) = f.get_reals(&outs);
        assert_eq!(s, OK);
        let one: Vec<f64> = SIGNALS.iter().map(|n| f.get(n)).collect();
        assert_eq!(all, one, "FMI {v}");
        assert_eq!(f.get_reals(&inputs), (OK, values.to_vec()));
        // the same reference twice, and in any order
        let (s, twice) = f.get_reals(&vrs(&["xp", "theta1", "xp"]));
        assert_eq!(s, OK);
        assert_eq!(twice, vec![f.get("xp"), f.get("theta1"), f.get("xp")]);
        let (s, modes) = f.get_ints(&vrs(&["mode1", "mode2", "mode3"]));
        assert_eq!(s, OK);
        assert_eq!(modes, ["mode1", "mode2", "mode3"].map(|m| f.get_int(m)).to_vec());
        assert_eq!(
            f.get_bools(&vrs(&["valve.spool.enabled", "solver.force"])),
            (OK, vec![1, 0])
        );
        // parameters several at a time, before initialization
        assert_eq!(f.reset(), OK);
        let p = vrs(&["arm.m2", "cylinder.mass", "solver.step"]);
        assert_eq!(f.set_reals(&p, &[40.0, 20.0, 2.5e-4]), OK);
        assert_eq!(f.get_reals(&p), (OK, vec![40.0, 20.0, 2.5e-4]));
        assert_eq!(
            f.set_bools(&vrs(&["solver.force", "valve.spool.enabled"]), &[true, false]),
            OK
        );
        assert_eq!(
            f.get_bools(&vrs(&["valve.spool.enabled", "solver.force"])),
            (OK, vec![0, 1])
        );
        // an empty call is fine
        assert_eq!(f.set_reals(&[], &[]), OK);
        assert_eq!(f.get_reals(&[]), (OK, vec![]));
    }
}

#[test]
fn unknown_and_mistyped_references_are_errors_and_a_setter_takes_nothing() {
    let unknown = [
        7,
        9,
        28,
        29,
        33,
        97,
        vars::VR_PARAMS + vars::REAL_PARAMS.len() as u32,
        u32::MAX,
    ];
    for f in both() {
        let v = f.version();
        let (get_real, set_real, get_int, get_bool) = if v == 2 {
            ("fmi2GetReal", "fmi2SetReal", "fmi2GetInteger", "fmi2GetBoolean")
        } else {
            (
                "fmi3GetFloat64",
                "fmi3SetFloat64",
                "fmi3GetInt32",
                "fmi3GetBoolean",
            )
        };
        for r in unknown {
            assert_eq!(f.get_reals(&[r]).0, ERROR, "FMI {v}: vr {r}");
            assert_eq!(
                last_message(&*f),
                format!("{get_real}: unknown value reference {r}")
            );
            assert_eq!(f.set_reals(&[r], &[0.0]), ERROR);
            assert_eq!(f.get_ints(&[r]).0, ERROR);
            assert_eq!(f.get_bools(&[r]).0, ERROR);
            assert_eq!(f.set_bools(&[r], &[true]), ERROR);
        }
        // the wrong type for a known reference names the variable and both types
        assert_eq!(f.enter_initialization(), OK);
        assert_eq!(f.get_reals(&[vr("mode1")]).0, ERROR);
        assert_eq!(
            last_message(&*f),
            format!("{get_real}: mode1 (value reference 30) is of type Integer, not Real")
        );
        assert_eq!(f.get_ints(&[vr("theta1")]).0, ERROR);
        assert_eq!(
            last_message(&*f),
            format!("{get_int}: theta1 (value reference 10) is of type Real, not Integer")
        );
        assert_eq!(f.get_bools(&[vr("u1")]).0, ERROR);
        assert_eq!(
            last_message(&*f),
            format!("{get_bool}: u1 (value reference 1) is of type Real, not Boolean")
        );
        assert_eq!(f.get_reals(&[vr("solver.force")]).0, ERROR);
        // a bad reference in the middle of an array: the call sets nothing
        assert_eq!(f.set_reals(&vrs(&["u1", "u2"]), &[0.0, 0.0]), OK);
        assert_eq!(f.set_reals(&[vr("u1"), 7, vr("u2")], &[0.1, 0.2, 0.3]), ERROR);
        assert_eq!(
            last_message(&*f),
            format!("{set_real} (value 2 of 3): unknown value reference 7")
        );
        assert_eq!(f.get_reals(&vrs(&["u1", "u2"])), (OK, vec![0.0, 0.0]));
        // …nor does a bad value after good ones, parameters included
        let p = vrs(&["arm.m2", "u3", "cylinder.mass"]);
        assert_eq!(f.set_reals(&p, &[40.0, 0.5, f64::NAN]), ERROR);
        assert!(last_message(&*f).contains("(value 3 of 3): bad parameter cylinder.mass = NaN refused"));
        assert_eq!(f.get_reals(&p), (OK, vec![33.0, 0.0, 15.0]));
        // outputs and time cannot be set, and the error says so
        assert_eq!(f.set_reals(&[vr("xp")], &[0.1]), ERROR);
        assert!(last_message(&*f).contains("xp is an output and cannot be set"));
        assert_eq!(f.set_reals(&[vr("time")], &[1.0]), ERROR);
        assert!(last_message(&*f).contains("time cannot be set"));
        // and the instance still works
        assert_eq!(
            f.call(if v == 2 {
                "fmi2ExitInitializationMode"
            } else {
                "fmi3ExitInitializationMode"
            }),
            OK
        );
        assert_eq!(f.do_step(0.0, H), OK);
    }
}

#[test]
fn fmi3_n_values_must_equal_n_value_references() {
    let f = Fmu3::new("n3", &default_cfg());
    let u = vrs(&["u1", "u2"]);
    assert_eq!(f.set_reals_n(&u, &[0.4, 0.5, 0.6]), ERROR);
    assert_eq!(
        f.messages().last().unwrap().2,
        "fmi3SetFloat64: all variables are scalars, nValues must equal nValueReferences"
    );
    assert_eq!(f.set_reals_n(&u, &[0.4]), ERROR);
    assert_eq!(f.get_reals(&u), (OK, vec![0.0, 0.0]), "nothing was set");
    assert_eq!(f.get_reals_n(&u, 1).0, ERROR);
    assert_eq!(
        f.messages().last().unwrap().2,
        "fmi3GetFloat64: all variables are scalars, nValues must equal nValueReferences"
    );
    assert_eq!(f.get_reals_n(&u, 3).0, ERROR);
    assert_eq!(f.set_reals_n(&u, &[0.4, 0.5]), OK);
    assert_eq!(f.get_reals(&u), (OK, vec![0.4, 0.5]));
}

#[test]
fn null_arrays_with_values_are_errors() {
    type GetReal2 = unsafe extern "C" fn(*mut c_void, *const c_uint, usize, *mut f64) -> c_int;
    type GetF64 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64, usize) -> c_int;
    let cfg = default_cfg();
    let f2 = Fmu2::new("null2", &cfg);
    let g2: GetReal2 = sym("fmi2GetReal");
    let r = vr("u1");
    let mut x = 0.0;
    assert_eq!(unsafe { g2(f2.c, std::ptr::null(), 1, &mut x) }, ERROR);
    assert_eq!(unsafe { g2(f2.c, &r, 1, std::ptr::null_mut()) }, ERROR);
    assert_eq!(f2.messages().last().unwrap().2, "fmi2GetReal: null array");
    assert_eq!(unsafe { g2(f2.c, std::ptr::null(), 0, std::ptr::null_mut()) }, OK);
    let f3 = Fmu3::new("null3", &cfg);
    let g3: GetF64 = sym("fmi3GetFloat64");
    assert_eq!(unsafe { g3(f3.c, &r, 1, std::ptr::null_mut(), 1) }, ERROR);
    assert_eq!(f3.messages().last().unwrap().2, "fmi3GetFloat64: null array");
    assert_eq!(
        unsafe { g3(f3.c, std::ptr::null(), 0, std::ptr::null_mut(), 0) },
        OK
    );
    // a null instance is an error, not a crash
    assert_eq!(unsafe { g2(std::ptr::null_mut(), &r, 1, &mut x) }, ERROR);
    assert_eq!(unsafe { g3(std::ptr::null_mut(), &r, 1, &mut x, 1) }, ERROR);
}

#[test]
fn types_without_variables_accept_zero_references_only() {
    let cfg = default_cfg();
    let f2 = Fmu2::new("s2", &cfg);
    for (set, name) in [(false, "fmi2GetString"), (true, "fmi2SetString")] {
        assert_eq!(f2.strings(set, &[]), OK, "{name}");
        assert_eq!(f2.strings(set, &[0]), ERROR, "{name}");
        assert_eq!(
            f2.messages().last().unwrap().2,
            format!("{name}: this FMU has no String variables")
        );
    }
    let f3 = Fmu3::new("s3", &cfg);
    for ty in [
        "Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64", "String",
    ] {
        for dir in ["Get", "Set"] {
            let name = format!("fmi3{dir}{ty}");
            assert_eq!(f3.no_vars(&name, &[]), OK, "{name}");
            // any reference, even one of a variable of another type
            assert_eq!(f3.no_vars(&name, &[vr("u1"), 5]), ERROR, "{name}");
            assert_eq!(
                f3.messages().last().unwrap().2,
                format!("{name}: this FMU has no {ty} variables")
            );
        }
    }
    for (set, name) in [(false, "fmi3GetBinary"), (true, "fmi3SetBinary")] {
        assert_eq!(f3.binary(set, &[]), OK, "{name}");
        assert_eq!(f3.binary(set, &[1]), ERROR, "{name}");
        assert_eq!(
            f3.messages().last().unwrap().2,
            format!("{name}: this FMU has no Binary variables")
        );
    }
    // still usable
    assert_eq!(f2.init(), OK);
    assert_eq!(f3.init(), OK);
}
