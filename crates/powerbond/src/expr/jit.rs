//! Native code for a [`super::tape::Tape`]: the dynamic part of the tape compiled with
//! Cranelift into one function.
//!
//! The interpreter spends 20-30 machine instructions per tape instruction on dispatch,
//! bounds checks and slot traffic; the compiled function keeps intermediate values in
//! registers and costs about one machine instruction per arithmetic operation (see
//! docs/performance.md). It computes exactly what the interpreter computes: the same IEEE
//! operations in the same order (no fused multiply-add, `powi` by the same sequence of
//! multiplications as the runtime library, the same NaN rules for `max`, `min`, `clamp`,
//! `sign` and `step`), and it calls the same Rust functions for `sin`, `exp`, `pow`,
//! tables and the rest; `tests::jit_matches_interpreter` checks that bit for bit.
//!
//! The parameter-only prologue still runs in the interpreter (once per parameter set);
//! the function reads its results from the tape's slots.

#![allow(unsafe_code)]

use std::sync::OnceLock;

use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::{types, AbiParam, InstBuilder, MemFlagsData, Signature, Value};
use cranelift_codegen::isa::OwnedTargetIsa;
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{FuncId, Linkage, Module};

use super::tape::Op;
use super::{eval_f1, eval_f2, Func1, Func2, LookupTable};

/// The compiled function: `(slots, t, x, u, z, tables, out)`.
type Entry = unsafe extern "C" fn(
    *const f64,
    f64,
    *const f64,
    *const f64,
    *const f64,
    *const LookupTable,
    *mut f64,
);

/// Native code of one tape. The code is immutable once finalised and only reads and
/// writes through the pointers it is given.
pub(crate) struct JitCode {
    entry: Entry,
    /// Owns the executable memory behind `entry`; freed on drop.
    module: Option<JITModule>,
}

// SAFETY: the executable memory is written once (before `entry` is taken) and never
// again; calling `entry` touches only the memory its arguments point to. The module is
// only used again to free the memory, in `drop`, which takes `&mut self`.
unsafe impl Send for JitCode {}
// SAFETY: as above: shared references only ever call the immutable code.
unsafe impl Sync for JitCode {}

impl Drop for JitCode {
    fn drop(&mut self) {
        if let Some(m) = self.module.take() {
            // SAFETY: `entry` is not used after this point: `self` is being dropped.
            unsafe { m.free_memory() };
        }
    }
}

impl std::fmt::Debug for JitCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("JitCode")
    }
}

impl JitCode {
    /// Run the compiled function.
    ///
    /// # Safety
    /// `slots` must hold every prologue slot of the tape, `x`, `u` and `z` at least as
    /// many values as the tape's largest state, input and loop index + 1, `tables` the
    /// tape's tables and `out` room for all its outputs.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(crate) unsafe fn call(
        &self,
        slots: *const f64,
        t: f64,
        x: *const f64,
        u: *const f64,
        z: *const f64,
        tables: *const LookupTable,
        out: *mut f64,
    ) {
        // SAFETY: forwarded to the caller.
        unsafe { (self.entry)(slots, t, x, u, z, tables, out) }
    }
}

fn isa() -> Option<&'static OwnedTargetIsa> {
    static ISA: OnceLock<Option<OwnedTargetIsa>> = OnceLock::new();
    ISA.get_or_init(|| {
        let mut flags = settings::builder();
        // `speed` and the default (backtracking) register allocator. `none` with the
        // single-pass allocator compiled the shaker's tapes in 4.4 M instead of 8.1 M
        // instructions but made the code slower: the solve of a 1,000-segment hose line
        // grew by 20 % (docs/performance.md, "Tiered evaluation"). Tiered evaluation
        // (tape.rs) keeps short runs from paying for the optimiser instead.
        flags.set("opt_level", "speed").ok()?;
        flags.set("is_pic", "false").ok()?;
        // the IR is generated here, from a checked tape: verifying it again costs a third
        // of the compile time
        flags.set("enable_verifier", "false").ok()?;
        let builder = cranelift_native::builder().ok()?;
        builder.finish(settings::Flags::new(flags)).ok()
    })
    .as_ref()
}

extern "C" fn call_f1(code: u32, x: f64) -> f64 {
    // codes come from `f1_code`; never unwind out of an `extern "C"` function
    F1S.get(code as usize).map_or(f64::NAN, |&f| eval_f1(f, x))
}

extern "C" fn call_pow(a: f64, b: f64) -> f64 {
    a.powf(b)
}

extern "C" fn call_atan2(a: f64, b: f64) -> f64 {
    eval_f2(Func2::Atan2, a, b)
}

extern "C" fn call_table(tables: *const LookupTable, k: u64, x: f64) -> f64 {
    // SAFETY: the generated code passes the tape's own table pointer and an index
    // below its number of tables (checked when the code was generated).
    let t = unsafe { &*tables.add(k as usize) };
    t.eval(x)
}

/// The functions of one argument the code calls out for, by code (the others are
/// generated inline).
const F1S: [Func1; 11] = [
    Func1::Sin,
    Func1::Cos,
    Func1::Tan,
    Func1::Exp,
    Func1::Ln,
    Func1::Tanh,
    Func1::Atan,
    Func1::Asin,
    Func1::Acos,
    Func1::Sinh,
    Func1::Cosh,
];

/// Code of `f` in [`F1S`]; `None` for a function missing there (the tape then stays
/// interpreted rather than computing something else).
fn f1_code(f: Func1) -> Option<u32> {
    F1S.iter().position(|&g| g == f).map(|k| k as u32)
}

/// Compile the instructions `ops[n_pre..]`; operands below `n_pre` are read from the
/// slots. `None` when the platform has no Cranelift back end or code generation failed
/// (the tape then stays interpreted).
pub(crate) fn compile(
    ops: &[Op],
    n_pre: usize,
    outputs: &[u32],
    n_tables: usize,
) -> Option<JitCode> {
    let isa = isa()?.clone();
    let mut jb = JITBuilder::with_isa(isa, cranelift_module::default_libcall_names());
    jb.symbol("pb_f1", call_f1 as *const u8);
    jb.symbol("pb_pow", call_pow as *const u8);
    jb.symbol("pb_atan2", call_atan2 as *const u8);
    jb.symbol("pb_table", call_table as *const u8);
    let mut module = JITModule::new(jb);
    let id = match build(&mut module, ops, n_pre, outputs, n_tables) {
        Some(id) => id,
        None => {
            // SAFETY: no code of this module was handed out.
            unsafe { module.free_memory() };
            return None;
        }
    };
    if module.finalize_definitions().is_err() {
        // SAFETY: as above.
        unsafe { module.free_memory() };
        return None;
    }
    let ptr = module.get_finalized_function(id);
    // SAFETY: the function was declared with exactly this signature (pointer-sized
    // integers for the pointers, F64 for t, the platform's C calling convention).
    let entry: Entry = unsafe { std::mem::transmute::<*const u8, Entry>(ptr) };
    Some(JitCode {
        entry,
        module: Some(module),
    })
}

fn build(
    module: &mut JITModule,
    ops: &[Op],
    n_pre: usize,
    outputs: &[u32],
    n_tables: usize,
) -> Option<FuncId> {
    let ptr = module.target_config().pointer_type();
    let cc = module.isa().default_call_conv();
    let sig_of = |params: &[types::Type], ret: bool| {
        let mut s = Signature::new(cc);
        for &p in params {
            s.params.push(AbiParam::new(p));
        }
        if ret {
            s.returns.push(AbiParam::new(types::F64));
        }
        s
    };
    let f64t = types::F64;
    let sig = sig_of(&[ptr, f64t, ptr, ptr, ptr, ptr, ptr], false);
    let f1_id = module
        .declare_function("pb_f1", Linkage::Import, &sig_of(&[types::I32, f64t], true))
        .ok()?;
    let pow_id = module
        .declare_function("pb_pow", Linkage::Import, &sig_of(&[f64t, f64t], true))
        .ok()?;
    let atan2_id = module
        .declare_function("pb_atan2", Linkage::Import, &sig_of(&[f64t, f64t], true))
        .ok()?;
    let table_id = module
        .declare_function(
            "pb_table",
            Linkage::Import,
            &sig_of(&[ptr, types::I64, f64t], true),
        )
        .ok()?;
    let id = module.declare_function("tape", Linkage::Local, &sig).ok()?;
    let mut ctx = module.make_context();
    ctx.func.signature = sig;
    let f1_ref = module.declare_func_in_func(f1_id, &mut ctx.func);
    let pow_ref = module.declare_func_in_func(pow_id, &mut ctx.func);
    let atan2_ref = module.declare_func_in_func(atan2_id, &mut ctx.func);
    let table_ref = module.declare_func_in_func(table_id, &mut ctx.func);
    let mut fbc = FunctionBuilderContext::new();
    {
        let mut b = FunctionBuilder::new(&mut ctx.func, &mut fbc);
        let blk = b.create_block();
        b.append_block_params_for_function_params(blk);
        b.switch_to_block(blk);
        b.seal_block(blk);
        let p = b.block_params(blk).to_vec();
        let (slots, t, x, u, z, tables, out) = (p[0], p[1], p[2], p[3], p[4], p[5], p[6]);
        let mem = MemFlagsData::trusted();
        let ro = MemFlagsData::trusted().with_readonly().with_can_move();
        let mut val: Vec<Option<Value>> = vec![None; ops.len()];
        fn off(i: u32) -> Option<i32> {
            i32::try_from(u64::from(i) * 8).ok()
        }
        // value of slot `i`: computed earlier, or a prologue slot loaded once
        let get = |b: &mut FunctionBuilder<'_>, val: &mut Vec<Option<Value>>, i: u32| {
            let i = i as usize;
            if let Some(v) = val.get(i).copied().flatten() {
                return Some(v);
            }
            if i >= n_pre {
                return None; // an operand after its use: not a tape
            }
            let v = b.ins().load(f64t, ro, slots, off(i as u32)?);
            val[i] = Some(v);
            Some(v)
        };
        macro_rules! g {
            ($i:expr) => {
                get(&mut b, &mut val, $i)?
            };
        }
        for (k, op) in ops.iter().enumerate().skip(n_pre) {
            let v = match *op {
                Op::Const(c) => b.ins().f64const(c),
                Op::Time => t,
                Op::State(i) => b.ins().load(f64t, ro, x, off(i)?),
                Op::Input(i) => b.ins().load(f64t, ro, u, off(i)?),
                Op::Loop(i) => b.ins().load(f64t, ro, z, off(i)?),
                Op::Param(_) => return None, // parameters live in the prologue
                Op::Add(a0, a1) => {
                    let (l, r) = (g!(a0), g!(a1));
                    b.ins().fadd(l, r)
                }
                Op::Sub(a0, a1) => {
                    let (l, r) = (g!(a0), g!(a1));
                    b.ins().fsub(l, r)
                }
                Op::Mul(a0, a1) => {
                    let (l, r) = (g!(a0), g!(a1));
                    b.ins().fmul(l, r)
                }
                Op::Div(a0, a1) => {
                    let (l, r) = (g!(a0), g!(a1));
                    b.ins().fdiv(l, r)
                }
                Op::Neg(a0) => {
                    let l = g!(a0);
                    b.ins().fneg(l)
                }
                Op::Pow(a0, a1) => {
                    let (l, r) = (g!(a0), g!(a1));
                    let c = b.ins().call(pow_ref, &[l, r]);
                    b.inst_results(c)[0]
                }
                Op::Powi(a0, n) => {
                    // the runtime library's powi: square-and-multiply, then 1/r for n < 0
                    let mut base = g!(a0);
                    let mut r = None;
                    let mut e = n.unsigned_abs();
                    loop {
                        if e & 1 == 1 {
                            // 1 * base is base exactly
                            r = Some(match r {
                                None => base,
                                Some(acc) => b.ins().fmul(acc, base),
                            });
                        }
                        e /= 2;
                        if e == 0 {
                            break;
                        }
                        base = b.ins().fmul(base, base);
                    }
                    let r = match r {
                        Some(r) => r,
                        None => b.ins().f64const(1.0),
                    };
                    if n < 0 {
                        let one = b.ins().f64const(1.0);
                        b.ins().fdiv(one, r)
                    } else {
                        r
                    }
                }
                Op::F1(f, a0) => {
                    let l = g!(a0);
                    match f {
                        Func1::Neg => b.ins().fneg(l),
                        Func1::Sqrt => b.ins().sqrt(l),
                        Func1::Abs => b.ins().fabs(l),
                        Func1::Sign => {
                            let zero = b.ins().f64const(0.0);
                            let one = b.ins().f64const(1.0);
                            let m_one = b.ins().f64const(-1.0);
                            let lt = b.ins().fcmp(FloatCC::LessThan, l, zero);
                            let neg = b.ins().select(lt, m_one, zero);
                            let gt = b.ins().fcmp(FloatCC::GreaterThan, l, zero);
                            b.ins().select(gt, one, neg)
                        }
                        Func1::Step => {
                            let zero = b.ins().f64const(0.0);
                            let one = b.ins().f64const(1.0);
                            let ge = b.ins().fcmp(FloatCC::GreaterThanOrEqual, l, zero);
                            b.ins().select(ge, one, zero)
                        }
                        _ => {
                            let code = b.ins().iconst(types::I32, i64::from(f1_code(f)?));
                            let c = b.ins().call(f1_ref, &[code, l]);
                            b.inst_results(c)[0]
                        }
                    }
                }
                Op::F2(f, a0, a1) => {
                    let (l, r) = (g!(a0), g!(a1));
                    match f {
                        // f64::max / f64::min: a NaN operand gives the other one
                        Func2::Max | Func2::Min => {
                            let cc = if f == Func2::Max {
                                FloatCC::GreaterThan
                            } else {
                                FloatCC::LessThan
                            };
                            let r_wins = b.ins().fcmp(cc, r, l);
                            let pick = b.ins().select(r_wins, r, l);
                            let l_nan = b.ins().fcmp(FloatCC::Unordered, l, l);
                            b.ins().select(l_nan, r, pick)
                        }
                        Func2::Atan2 => {
                            let c = b.ins().call(atan2_ref, &[l, r]);
                            b.inst_results(c)[0]
                        }
                        Func2::Sroot => {
                            let aa = b.ins().fmul(l, l);
                            let dd = b.ins().fmul(r, r);
                            let s = b.ins().fadd(aa, dd);
                            let s = b.ins().sqrt(s);
                            let s = b.ins().sqrt(s);
                            let q = b.ins().fdiv(l, s);
                            let zero = b.ins().f64const(0.0);
                            let is0 = b.ins().fcmp(FloatCC::Equal, l, zero);
                            b.ins().select(is0, zero, q)
                        }
                    }
                }
                Op::Clamp(a0, lo, hi) => {
                    let (xv, lv, hv) = (g!(a0), g!(lo), g!(hi));
                    let above = b.ins().fcmp(FloatCC::GreaterThan, xv, hv);
                    let inner = b.ins().select(above, hv, xv);
                    let below = b.ins().fcmp(FloatCC::LessThan, xv, lv);
                    b.ins().select(below, lv, inner)
                }
                Op::IfPos(c0, a0, a1) => {
                    let (cv, l, r) = (g!(c0), g!(a0), g!(a1));
                    let zero = b.ins().f64const(0.0);
                    let pos = b.ins().fcmp(FloatCC::GreaterThan, cv, zero);
                    b.ins().select(pos, l, r)
                }
                Op::Table(tk, a0) => {
                    if tk as usize >= n_tables {
                        return None;
                    }
                    let l = g!(a0);
                    let kv = b.ins().iconst(types::I64, i64::from(tk));
                    let c = b.ins().call(table_ref, &[tables, kv, l]);
                    b.inst_results(c)[0]
                }
            };
            val[k] = Some(v);
        }
        for (j, &s) in outputs.iter().enumerate() {
            let v = get(&mut b, &mut val, s)?;
            b.ins().store(mem, v, out, off(j as u32)?);
        }
        b.ins().return_(&[]);
        b.finalize(module.target_config());
    }
    module.define_function(id, &mut ctx).ok()?;
    module.clear_context(&mut ctx);
    Some(id)
}
