//! The sections of the benchmark run: scaling, compile times and the comparisons.

use super::*;

/// Section 6: the hose line with hose A in N = 1, 10, 100, 1000 segments.
pub(crate) fn scaling_section(cfg: &Cfg, table: &mut Table) -> Result<(), String> {
    println!("== scaling: hose A in N segments (examples/shaker/models/hose_line.toml, step)");
    // The same window for every N: the first 20 ms of the step, the valve saturated (the
    // hardest part of the run). Tolerances: the model file's (rtol 1e-6, atol = "nominal":
    // rtol times each state's nominal magnitude, so every N is asked the same accuracy
    // per segment), and for comparison one scalar atol of 1e-9 on every state (which asks
    // 10x more of each segment flow at N = 1000 than at N = 100).
    let t_end = if cfg.quick { 0.005 } else { 0.02 };
    // per tolerance mode (the file's, then the scalar 1e-9) and N: (time per simulated
    // second, time per step, steps), None for a failed run; each N compiled once
    let mut per_second: [Vec<Option<(f64, f64, usize)>>; 2] = [Vec::new(), Vec::new()];
    for n in [1usize, 10, 100, 1000] {
        let text = hose_line_text(n)?;
        let (sys, sim) = compile_text_sim("hose_line.toml", &text, &[])?;
        for (mode, atol) in [sim.atol.clone(), Atol::Value(1e-9)]
            .into_iter()
            .enumerate()
        {
            let target = mode == 0;
            let opts = SolverOptions {
                t_end,
                dt_out: 1e-3,
                rtol: sim.rtol,
                atol: sys.absolute_tolerances(&atol, sim.rtol),
                wall_clock_limit: Some(Duration::from_secs(120)),
                method: Method::Auto,
                ..SolverOptions::default()
            };
            let r = match (cfg.quick, n) {
                (true, _) => 1,
                (false, 1000) => 3,
                (false, _) => 5,
            };
            let (t, sol) = timed(r, || solve(&sys, sys.x0(), &opts));
            let fail = sol.error.as_ref().map(|e| e.to_string());
            println!(
                "  atol {atol}, N = {n}: {} states, {} for {t_end} s ({}){}",
                sys.n_states(),
                ms(t),
                sol.stats,
                fail.clone()
                    .map_or(String::new(), |e| format!(" FAILED: {e}"))
            );
            if target {
                table.add(
                    &format!(
                        "hose N = {n}: time per simulated second (auto = {})",
                        sol.method
                    ),
                    match &fail {
                        None => format!(
                            "{} ({} states, {} steps)",
                            ms(t / t_end),
                            sys.n_states(),
                            sol.stats.steps
                        ),
                        Some(e) => format!("failed: {e}"),
                    },
                    "-",
                    "info",
                );
            }
            per_second[mode].push(fail.is_none().then_some((
                t / t_end,
                t / sol.stats.steps.max(1) as f64,
                sol.stats.steps,
            )));
        }
    }
    for (mode, runs) in per_second.iter().enumerate() {
        let target = mode == 0;
        let what = if target {
            "scaling: time(N=1000) / time(N=100)"
        } else {
            "scaling with one scalar atol 1e-9: time(N=1000) / time(N=100)"
        };
        match (runs[2], runs[3]) {
            (Some((a, step_a, n_a)), Some((b, step_b, n_b))) => {
                let r = b / a;
                if target {
                    table.add(
                        "scaling, per step: (time/step)(N=1000) / (time/step)(N=100)",
                        format!(
                            "{:.1} ({} vs {} per step)",
                            step_b / step_a,
                            ms(step_b),
                            ms(step_a)
                        ),
                        "-",
                        "info",
                    );
                    table.add(what, format!("{r:.1}"), "<= 12", pass(r <= 12.0));
                } else {
                    table.add(what, format!("{r:.1} (steps {n_a} -> {n_b})"), "-", "info");
                }
            }
            _ => table.add(
                what,
                "a run failed".into(),
                if target { "<= 12" } else { "-" },
                if target { "FAIL" } else { "info" },
            ),
        }
    }

    Ok(())
}

/// Section 8: model text -> ready `System` for the full circuit and the N = 1000 hose line.
pub(crate) fn compile_section(cfg: &Cfg, table: &mut Table) -> Result<(), String> {
    println!("== model compilation (read file, validate, causality, equations, Jacobian)");
    {
        let path = shaker_dir().join("models/full_circuit.toml");
        let (t, sys) = timed(if cfg.quick { 1 } else { 5 }, || {
            let text = std::fs::read_to_string(&path).map_err(|e| e.to_string())?;
            compile_text_native("full_circuit.toml", &text)
        });
        let sys = sys?;
        table.add(
            "compile full_circuit.toml",
            format!("{} ({} states)", ms(t), sys.n_states()),
            "<= 10 ms",
            pass(t <= 10e-3),
        );
        let text = hose_line_text(1000)?;
        let (t, sys) = timed(if cfg.quick { 1 } else { 3 }, || {
            compile_text_native("hose_line.toml", &text)
        });
        let sys = sys?;
        table.add(
            "compile hose_line.toml, N = 1000",
            format!("{} ({} states)", ms(t), sys.n_states()),
            "<= 200 ms",
            pass(t <= 0.2),
        );
    }

    Ok(())
}

pub(crate) fn run_all(cfg: &Cfg, table: &mut Table) -> Result<(), String> {
    let reps = cfg.reps;
    // ---- 1. the shaker scenarios
    println!("== shaker scenarios (rtol, atol and solver of the files; output every 1 ms)");
    let mut scen = Vec::new();
    let mut auto_times = Vec::new();
    for (name, file) in [
        ("step", "step.toml"),
        ("sine", "sine.toml"),
        ("full-circuit", "full-circuit.toml"),
    ] {
        let (sys, opts) = load_experiment(file)?;
        // as a user runs it: the file's settings (solver auto), with the output columns
        let (t_auto_sim, r_auto) = timed(reps, || simulate(&sys, &opts));
        if let Some(e) = &r_auto.error {
            return Err(format!("{name}: {e}"));
        }
        let (t_auto, _) = timed(reps, || solve(&sys, sys.x0(), &opts));
        table.add(
            &format!(
                "{name}: time (auto = {}, rtol {:e})",
                r_auto.method, opts.rtol
            ),
            format!(
                "{} solve, {} with the output columns ({} states)",
                ms(t_auto),
                ms(t_auto_sim),
                sys.n_states()
            ),
            "-",
            "info",
        );
        // BDF, the integrator of the hand-written, CVODE and scipy comparisons; the solve
        // alone (states on the output grid), as those runs are timed
        let opts = SolverOptions {
            method: Method::Bdf,
            ..opts
        };
        let r = simulate(&sys, &opts);
        if let Some(e) = &r.error {
            return Err(format!("{name} (bdf): {e}"));
        }
        let (t, _) = timed(reps, || solve(&sys, sys.x0(), &opts));
        table.add(
            &format!("{name}: time (bdf)"),
            format!("{} solve; {}", ms(t), r.stats),
            "-",
            "info",
        );
        scen.push((name, sys, opts, t, r));
        auto_times.push((t_auto, r_auto.method, sim_final(&r_auto)));
    }

    // ---- 2. the hand-written ODE through the same integrator
    println!("== hand-written simplified shaker, same integrator (diffsol BDF via OdeSystem)");
    for (k, (name, p)) in [("step", Params::step()), ("sine", Params::sine())]
        .into_iter()
        .enumerate()
    {
        let (_, _, opts, t_pb, r_pb) = &scen[k];
        let ode = HandOde::new(p.clone());
        let x0 = p.initial();
        let (t, sol) = timed(reps, || solve(&ode, &x0, opts));
        if let Some(e) = &sol.error {
            return Err(format!("hand-written {name}: {e}"));
        }
        if k == 0 {
            let (jc, at) = jacobian_check(&p, &sol.x);
            println!(
                "  analytic Jacobian vs forward differences: max rel. difference {jc:.1e} {at}"
            );
        }
        let same = match (hand_final(&sol), sim_final(r_pb)) {
            (Some(a), Some(b)) => diff_text(&a, &b),
            _ => ("no final state".into(), false),
        };
        println!(
            "  {name}: final state hand-written vs powerbond: {}",
            same.0
        );
        let ratio = t_pb / t;
        table.add(
            &format!("{name}: powerbond / hand-written Rust (same BDF)"),
            format!(
                "{ratio:.2} ({} vs {}; hand: {})",
                ms(*t_pb),
                ms(t),
                sol.stats
            ),
            "<= 1.2",
            pass(ratio <= 1.2),
        );
    }

    // ---- 3. SUNDIALS CVODE on the same equations
    println!("== SUNDIALS CVODE (bench/cvode/shaker_cvode.c)");
    let cvode = root().join("target/bench/shaker_cvode");
    for (k, name) in ["step", "sine"].into_iter().enumerate() {
        let (_, _, opts, t_pb, r_pb) = &scen[k];
        let n = if cfg.quick { 3 } else { 20 };
        let res = run_external(
            Command::new(&cvode)
                .arg(name)
                .arg(format!("{}", opts.t_end))
                .arg(n.to_string()),
        );
        match res {
            Ok(e) => {
                let same = match (ext_final(&e), sim_final(r_pb)) {
                    (Some(a), Some(b)) => diff_text(&a, &b),
                    _ => ("no final state".into(), false),
                };
                println!(
                    "  {name}: CVODE {} ({} steps, {} rhs, {} jac, {} LU setups; {}); final state vs powerbond: {}",
                    ms(e.seconds),
                    e.get("steps").unwrap_or("?"),
                    e.get("rhs_evals").unwrap_or("?"),
                    e.get("jac_evals").unwrap_or("?"),
                    e.get("lu_setups").unwrap_or("?"),
                    e.get("jacobian").unwrap_or("?"),
                    same.0
                );
                let verdict = |ratio: f64| {
                    if !same.1 {
                        "FAIL (trajectories differ)"
                    } else if ratio <= 0.5 {
                        "pass"
                    } else if ratio <= 1.0 {
                        "FAIL (but < 1.0)"
                    } else {
                        "FAIL"
                    }
                };
                let within = |ok: bool| if ok { "within bounds" } else { "OUT of bounds" };
                // as a user runs it (the default solver, auto), and method for method
                let (t_auto, m_auto, final_auto) = auto_times[k];
                let same_auto = match (ext_final(&e), final_auto) {
                    (Some(a), Some(b)) => diff_text(&a, &b).1,
                    _ => false,
                };
                let ratio = t_auto / e.seconds;
                table.add(
                    &format!("{name}: powerbond (auto = {m_auto}) / CVODE"),
                    format!(
                        "{ratio:.2} ({} vs {}; final-state diff {})",
                        ms(t_auto),
                        ms(e.seconds),
                        within(same_auto)
                    ),
                    "<= 0.5, never > 1.0",
                    if same_auto {
                        verdict(ratio)
                    } else {
                        "FAIL (trajectories differ)"
                    },
                );
                let ratio = t_pb / e.seconds;
                table.add(
                    &format!("{name}: powerbond BDF / CVODE BDF"),
                    format!(
                        "{ratio:.2} ({} vs {}; final-state diff {})",
                        ms(*t_pb),
                        ms(e.seconds),
                        within(same.1)
                    ),
                    "<= 0.5, never > 1.0",
                    verdict(ratio),
                );
            }
            Err(e) => table.add(
                &format!("{name}: powerbond / CVODE"),
                format!("not measured: {e}"),
                "<= 0.5, never > 1.0",
                "n/a",
            ),
        }
    }

    // ---- 4. scipy solve_ivp BDF
    println!("== scipy solve_ivp BDF (bench/scipy/shaker_scipy.py)");
    {
        let (_, _, opts, t_pb, r_pb) = &scen[0];
        let n = if cfg.quick { 1 } else { 3 };
        let res = run_external(
            Command::new("python3")
                .arg(root().join("bench/scipy/shaker_scipy.py"))
                .arg("step")
                .arg(format!("{}", opts.t_end))
                .arg(n.to_string()),
        );
        match res {
            Ok(e) => {
                let same = match (ext_final(&e), sim_final(r_pb)) {
                    (Some(a), Some(b)) => diff_text(&a, &b),
                    _ => ("no final state".into(), false),
                };
                println!(
                    "  step: scipy {} ({} rhs, {} jac, {} LU); final state vs powerbond: {}",
                    ms(e.seconds),
                    e.get("rhs_evals").unwrap_or("?"),
                    e.get("jac_evals").unwrap_or("?"),
                    e.get("lu_setups").unwrap_or("?"),
                    same.0
                );
                let speedup = e.seconds / t_pb;
                table.add(
                    "step: scipy BDF / powerbond",
                    format!("{speedup:.0}x ({} vs {})", ms(e.seconds), ms(*t_pb)),
                    ">= 100x",
                    pass(speedup >= 100.0),
                );
            }
            Err(e) => table.add(
                "step: scipy BDF / powerbond",
                format!("not measured: {e}"),
                ">= 100x",
                "n/a",
            ),
        }
    }

    // ---- 5. auto against every solver
    println!("== --solver auto against each solver");
    let limit = Duration::from_secs(if cfg.quick { 10 } else { 30 });
    let sreps = if cfg.quick { 1 } else { 3 };
    for (name, sys, opts, _, _) in &scen {
        solver_sweep(name, sreps, limit, &sim_runner(sys), opts, table);
    }
    {
        let ode = HandOde::new(Params::step());
        let x0 = ode.p.initial();
        let run = |o: &SolverOptions| {
            let sol = solve(&ode, &x0, o);
            (sol.error.map(|e| e.to_string()), sol.stats, sol.method)
        };
        solver_sweep("hand-written step", sreps, limit, &run, &scen[0].2, table);
    }

    // ---- 6. scaling with the hose segments
    scaling_section(cfg, table)?;

    // ---- 7. fixed step at 10 kHz
    println!("== fixed step h = 1e-4 s on the simplified shaker (step, 1 s)");
    {
        let (_, sys, opts, _, _) = &scen[0];
        for (label, scheme) in [
            (
                "linearly implicit Euler",
                FixedScheme::LinearlyImplicitEuler,
            ),
            ("RK4", FixedScheme::Rk4),
        ] {
            let o = SolverOptions {
                method: Method::FixedStep { scheme, h: 1e-4 },
                ..opts.clone()
            };
            let (t, sol) = timed(reps, || solve(sys, sys.x0(), &o));
            let steps = sol.stats.steps.max(1);
            let us = t / steps as f64 * 1e6;
            match &sol.error {
                None => table.add(
                    &format!("fixed step 10 kHz ({label}): time per step"),
                    format!("{us:.2} µs ({steps} steps)"),
                    "<= 5 µs",
                    pass(us <= 5.0),
                ),
                Some(e) => table.add(
                    &format!("fixed step 10 kHz ({label}): time per step"),
                    format!("failed: {e}"),
                    "<= 5 µs",
                    "FAIL",
                ),
            }
        }
    }

    // ---- 8. compilation, file -> ready System
    compile_section(cfg, table)?;

    // ---- 9. peak memory of a 10 s run
    println!("== peak memory: 10 s step run, 1 ms output, in a child process");
    {
        let exe = std::env::current_exe().map_err(|e| e.to_string())?;
        let out = Command::new(&exe)
            .arg("--child-peak-memory")
            .output()
            .map_err(|e| format!("cannot start {}: {e}", exe.display()))?;
        let text = String::from_utf8_lossy(&out.stdout);
        let kb: Option<f64> = text
            .lines()
            .find_map(|l| l.strip_prefix("vmhwm_kb "))
            .and_then(|v| v.trim().parse().ok());
        match (out.status.success(), kb) {
            (true, Some(kb)) => {
                let mb = kb / 1024.0;
                table.add(
                    "peak memory (VmHWM), 10 s step, 1 ms output",
                    format!("{mb:.1} MB"),
                    "<= 50 MB",
                    pass(mb <= 50.0),
                );
            }
            _ => table.add(
                "peak memory (VmHWM), 10 s step, 1 ms output",
                format!(
                    "not measured: {}",
                    String::from_utf8_lossy(&out.stderr).trim()
                ),
                "<= 50 MB",
                "FAIL",
            ),
        }
    }
    Ok(())
}
