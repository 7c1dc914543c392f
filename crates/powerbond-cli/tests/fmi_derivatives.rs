//! FMI 3.0 directional derivatives and FMU states, checked through FMPy's bindings of the
//! FMU's own functions (FMPy in target/pyenv, as tests/fmi.rs):
//! - `fmi3GetDirectionalDerivative` of every output and derivative by every state agrees
//!   with central finite differences of the FMU's own `fmi3GetFloat64` (at a state reached by
//!   co-simulation, so not at the initial rest point), to 1e-5 of the row's largest entry
//!   (entries scaled by the states' nominals); a column whose difference step crosses a
//!   switching function (a kink) is skipped and counted;
//! - the derivatives of the derivatives are checked on the FMI 2.0 FMU as well;
//! - the default of `export fmu` is FMI 3.0;
//! - FMU state: after `fmi3GetFMUState` at t1, steps to t2, `fmi3SetFMUState` back to t1
//!   and the same steps again give bit-identical outputs, and so does a state serialized to
//!   bytes and read back; the rewound FMU reports t1 and the outputs of t1.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn python() -> Option<PathBuf> {
    let py = std::env::var_os("POWERBOND_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target/pyenv/bin/python"));
    let ok = Command::new(&py)
        .args(["-c", "import fmpy, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then_some(py)
}

const SCRIPT: &str = r#"
import sys, ctypes, numpy as np
from fmpy import read_model_description, extract
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.fmi2 import FMU2Model, FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, calloc, free

LOG = []
def _log(comp, inst, status, cat, msg):
    LOG.append((status, msg.decode('utf-8', 'replace')))
CB2 = fmi2CallbackFunctions()
CB2.logger = fmi2CallbackLoggerTYPE(_log)
CB2.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
CB2.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

def reach(fmu, md, t1):
    """The states after co-simulation to t1 (a generic point, away from rest)."""
    unz = extract(fmu)
    s = FMU3Slave(guid=md.guid, unzipDirectory=unz, modelIdentifier=md.coSimulation.modelIdentifier, instanceName='cs')
    s.instantiate(); s.enterInitializationMode(); s.exitInitializationMode()
    t, h = 0.0, t1 / 50
    for _ in range(50):
        s.doStep(t, h); t += h
    xv = [d.variable.derivative.valueReference for d in md.derivatives]
    x = s.getFloat64(xv)
    s.terminate(); s.freeInstance()
    return np.array(x)

def compare(m, get, dirder, unknowns, xv, x1, t1, noms, nz):
    """The directional derivatives of `unknowns` by each state against central differences of
    the FMU's own getter: (worst scaled error, checked columns, skipped columns, J)."""
    nx = len(x1)
    def at(x):
        m.setTime(t1)
        m.setContinuousStates((ctypes.c_double * nx)(*x), nx)
        vals = np.array(get(unknowns))
        g = (ctypes.c_double * max(nz, 1))()
        if nz: m.getEventIndicators(g, nz)
        return vals, np.array(g[:nz])
    J = np.zeros((len(unknowns), nx)); F = np.zeros_like(J)
    ok_cols = []
    skipped = 0
    for j in range(nx):
        at(x1)
        J[:, j] = dirder(unknowns, [xv[j]], [1.0])
        h = 1e-6 * max(abs(x1[j]), noms[j])
        xp = x1.copy(); xp[j] += h
        xm = x1.copy(); xm[j] -= h
        fp, gp = at(xp)
        fm, gm = at(xm)
        if nz and np.any(np.sign(gp) != np.sign(gm)):
            skipped += 1
            continue
        F[:, j] = (fp - fm) / (2 * h)
        ok_cols.append(j)
    worst = 0.0
    S = np.abs(F * noms)  # change per nominal change of each state
    for i in range(len(unknowns)):
        scale = S[i, ok_cols].max() if ok_cols else 0.0
        if scale == 0.0:
            err = np.abs(J[i, ok_cols] * noms[ok_cols]).max() if ok_cols else 0.0
            worst = max(worst, 0.0 if err == 0.0 else 1.0)
            continue
        err = (np.abs(J[i, ok_cols] - F[i, ok_cols]) * noms[ok_cols]).max()
        worst = max(worst, err / scale)
    return worst, ok_cols, skipped, J

def check(name, fmu, fmu2, t1):
    md = read_model_description(fmu)
    assert md.fmiVersion == '3.0', md.fmiVersion
    x1 = reach(fmu, md, t1)
    nx = len(x1)
    unz = extract(fmu)
    m = FMU3Model(guid=md.guid, unzipDirectory=unz, modelIdentifier=md.modelExchange.modelIdentifier, instanceName='me')
    m.instantiate(); m.enterInitializationMode(); m.exitInitializationMode(); m.updateDiscreteStates(); m.enterContinuousTimeMode()
    xv = [d.variable.derivative.valueReference for d in md.derivatives]
    dv = [d.variable.valueReference for d in md.derivatives]
    yv = [o.variable.valueReference for o in md.outputs]
    nz = md.numberOfEventIndicators
    noms = (ctypes.c_double * max(nx, 1))()
    m.getNominalsOfContinuousStates(noms, nx)
    noms = np.array(noms[:nx])
    unknowns = yv + dv
    worst, ok_cols, skipped, J = compare(m, m.getFloat64, m.getDirectionalDerivative, unknowns, xv, x1, t1, noms, nz)
    print('DIR|%s|fmi3|%.3e|%d|%d' % (name, worst, len(ok_cols), skipped))
    m.terminate(); m.freeInstance()

    # FMI 2.0: outputs and derivatives by states at the same point, against its own central
    # differences and against the FMI 3 FMU's directional derivatives
    md2 = read_model_description(fmu2)
    assert md2.modelExchange.providesDirectionalDerivative and md2.coSimulation.providesDirectionalDerivative
    assert md2.modelExchange.canGetAndSetFMUstate and md2.coSimulation.canSerializeFMUstate
    unz2 = extract(fmu2)
    m2 = FMU2Model(guid=md2.guid, unzipDirectory=unz2, modelIdentifier=md2.modelExchange.modelIdentifier, instanceName='me2')
    m2.instantiate(callbacks=CB2); m2.setupExperiment(startTime=0.0); m2.enterInitializationMode(); m2.exitInitializationMode()
    m2.newDiscreteStates(); m2.enterContinuousTimeMode()
    xv2 = [d.variable.derivative.valueReference for d in md2.derivatives]
    dv2 = [d.variable.valueReference for d in md2.derivatives]
    yv2 = [o.variable.valueReference for o in md2.outputs]
    assert [v.name for v in md2.modelVariables if v.valueReference in yv2 + dv2] == [v.name for v in md.modelVariables if v.valueReference in yv + dv]
    worst2, ok2, skipped2, J2 = compare(m2, m2.getReal, m2.getDirectionalDerivative, yv2 + dv2, xv2, x1, t1, noms, nz)
    ref = J[:, ok_cols]
    agree = np.abs(J2[:, ok_cols] - ref).max() / max(np.abs(ref).max(), 1e-300) if ok_cols else 1.0
    # a state as unknown is its seed; several seeds add up
    m2.setTime(t1); m2.setContinuousStates((ctypes.c_double * nx)(*x1), nx)
    seeds = np.array(m2.getDirectionalDerivative(xv2, xv2, [2.0] * nx))
    lin = np.array(m2.getDirectionalDerivative(yv2 + dv2, xv2, [1.0] * nx))
    lin_ok = int(np.all(seeds == 2.0) and np.allclose(lin, J2.sum(axis=1), rtol=1e-9, atol=1e-12 * np.abs(J2).max()))
    # bad value references: fmi2Error and a logger message, and the instance still answers
    refused = 0
    for u, z in [([10**6], [xv2[0]]), ([dv2[0]], [dv2[0]]), ([dv2[0]], [10**6])]:
        del LOG[:]
        try:
            m2.getDirectionalDerivative(u, z, [1.0])
        except Exception:
            if any(st == 3 and 'directional derivatives' in msg for st, msg in LOG):
                refused += 1
    again = np.array(m2.getDirectionalDerivative(yv2 + dv2, [xv2[ok_cols[0]]] if ok_cols else [xv2[0]], [1.0]))
    still = int(np.array_equal(again, J2[:, ok_cols[0] if ok_cols else 0]))
    print('DIR2|%s|fmi2|%.3e|%d|%d|%.3e|%d|%d|%d' % (name, worst2, len(ok2), skipped2, agree, lin_ok, refused, still))
    m2.terminate(); m2.freeInstance()

    # FMI 2.0 FMU state: rewind in co-simulation
    s2 = FMU2Slave(guid=md2.guid, unzipDirectory=unz2, modelIdentifier=md2.coSimulation.modelIdentifier, instanceName='rw2')
    s2.instantiate(callbacks=CB2); s2.setupExperiment(startTime=0.0); s2.enterInitializationMode(); s2.exitInitializationMode()
    t, h = 0.0, t1 / 50
    for _ in range(25):
        s2.doStep(t, h); t += h
    tA = t
    yA = s2.getReal(yv2 + xv2)
    st = s2.getFMUstate()
    def run2(t):
        out = []
        for _ in range(25):
            s2.doStep(t, h); t += h
            out.append(s2.getReal(yv2 + xv2))
        return np.array(out)
    first = run2(tA)
    s2.setFMUstate(st)
    back_y = s2.getReal(yv2 + xv2)
    second = run2(tA)
    data = s2.serializeFMUstate(st)
    st2 = s2.deSerializeFMUstate(data)
    s2.setFMUstate(st2)
    third = run2(tA)
    moved = np.abs(first[-1] - np.array(yA)).max() > 0
    same = np.array_equal(first, second) and np.array_equal(first, third)
    # a byte string that is not a state of this FMU is refused
    del LOG[:]
    try:
        s2.deSerializeFMUstate(bytes(len(data)))
        bad = 0
    except Exception:
        bad = int(any(st_ == 3 for st_, _ in LOG))
    print('STATE2|%s|%d|%d|%d|%d' % (name, int(same), int(back_y == yA), int(moved), bad))
    s2.freeFMUstate(st); s2.freeFMUstate(st2)
    s2.terminate(); s2.freeInstance()

    # FMU state: rewind in co-simulation
    s = FMU3Slave(guid=md.guid, unzipDirectory=unz, modelIdentifier=md.coSimulation.modelIdentifier, instanceName='rw')
    s.instantiate(); s.enterInitializationMode(); s.exitInitializationMode()
    t, h = 0.0, t1 / 50
    for _ in range(25):
        s.doStep(t, h); t += h
    tA = t
    yA = s.getFloat64(yv + xv)
    st = s.getFMUState()
    def run_from(t):
        out = []
        for _ in range(25):
            s.doStep(t, h); t += h
            out.append(s.getFloat64(yv + xv))
        return np.array(out)
    first = run_from(tA)
    s.setFMUState(st)
    back_t = s.getFloat64([0])[0]
    back_y = s.getFloat64(yv + xv)
    second = run_from(tA)
    data = s.serializeFMUState(st)
    st2 = s.deserializeFMUState(data)
    s.setFMUState(st2)
    third = run_from(tA)
    moved = np.abs(first[-1] - np.array(yA)).max() > 0
    same = np.array_equal(first, second) and np.array_equal(first, third)
    print('STATE|%s|%d|%d|%d|%d' % (name, int(same), int(back_t == tA), int(back_y == yA), int(moved)))
    s.freeFMUState(st); s.freeFMUState(st2)
    s.terminate(); s.freeInstance()

for line in open(sys.argv[1]):
    name, fmu, fmu2, t1 = line.rstrip('\n').split('|')
    check(name, fmu, fmu2, float(t1))
"#;

#[test]
fn directional_derivatives_match_finite_differences_and_states_rewind_fmi3_and_fmi2() {
    let Some(py) = python() else {
        if std::env::var("POWERBOND_SKIP_FMPY").is_ok_and(|v| v == "1") {
            eprintln!("\n!!!!!!!! POWERBOND_SKIP_FMPY=1: the FMU checks with FMPy were SKIPPED !!!!!!!!\n");
            return;
        }
        panic!(
            "FMPy is missing: the FMU tests need it in target/pyenv. Install it with \
             `bash crates/powerbond-py/setup.sh` (or point POWERBOND_PYTHON at a Python with \
             fmpy and numpy), or set POWERBOND_SKIP_FMPY=1 to skip these checks"
        );
    };
    let d = common::temp_dir("fmi-deriv");
    let mut lines = String::new();
    // (model, time of the point: a moving state)
    for (m, t1) in [
        ("examples/shaker/models/simplified.toml", 0.05),
        ("examples/shaker/models/full_circuit.toml", 0.05),
        ("examples/verification/tank_two_orifices.toml", 1.0),
        ("examples/verification/dc_motor.toml", 0.05),
        ("examples/verification/hydraulic_cylinder.toml", 0.05),
    ] {
        let stem = Path::new(m).file_stem().unwrap().to_string_lossy();
        let model = root().join(m);
        let mut fmus = Vec::new();
        // (FMI 3 is the default: no --fmi for it)
        for ver in ["3", "2"] {
            let fmu = d.join(format!("{stem}-{ver}.fmu"));
            let mut args = vec!["export", "fmu", model.to_str().unwrap()];
            if ver == "2" {
                args.extend(["--fmi", "2"]);
            }
            args.extend(["--out", fmu.to_str().unwrap()]);
            let o = common::run(&args);
            common::assert_code(&o, 0, "export fmu");
            fmus.push(fmu);
        }
        lines += &format!("{stem}|{}|{}|{t1}\n", fmus[0].display(), fmus[1].display());
    }
    let list = d.join("cases.txt");
    std::fs::write(&list, &lines).unwrap();
    let script = d.join("deriv.py");
    std::fs::write(&script, SCRIPT).unwrap();
    let out = Command::new(&py).arg(&script).arg(&list).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the FMPy script failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut failures = Vec::new();
    let (mut dir, mut dir2, mut state, mut state2) = (0, 0, 0, 0);
    for l in stdout.lines() {
        eprintln!("{l}");
        let f: Vec<&str> = l.split('|').collect();
        match f[0] {
            "DIR" => {
                dir += 1;
                let worst: f64 = f[3].parse().unwrap();
                let cols: usize = f[4].parse().unwrap();
                if worst.is_nan() || worst > 1e-5 || cols == 0 {
                    failures.push(format!("{}: directional derivatives {l}", f[1]));
                }
            }
            "DIR2" => {
                // worst against central differences, columns, skipped, agreement with FMI 3,
                // linearity and state seeds, bad references refused (of 3), still answering
                dir2 += 1;
                let worst: f64 = f[3].parse().unwrap();
                let cols: usize = f[4].parse().unwrap();
                let agree: f64 = f[6].parse().unwrap();
                if worst.is_nan()
                    || worst > 1e-5
                    || cols == 0
                    || agree.is_nan()
                    || agree > 1e-12
                    || f[7] != "1"
                    || f[8] != "3"
                    || f[9] != "1"
                {
                    failures.push(format!("{}: FMI 2 directional derivatives {l}", f[1]));
                }
            }
            "STATE2" => {
                state2 += 1;
                if f[2..].iter().any(|v| *v != "1") {
                    failures.push(format!("{}: FMI 2 FMU state rewind {l}", f[1]));
                }
            }
            "STATE" => {
                state += 1;
                if f[2..].iter().any(|v| *v != "1") {
                    failures.push(format!("{}: FMU state rewind {l}", f[1]));
                }
            }
            _ => failures.push(l.to_string()),
        }
    }
    assert_eq!((dir, dir2, state, state2), (5, 5, 5, 5), "{stdout}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
