use powerbond::compile::{compile, CompileOptions};
fn main() {
    for f in std::env::args().skip(1) {
        let m = match powerbond::model::load(std::path::Path::new(&f)) { Ok(m) => m, Err(e) => { println!("{e}"); continue } };
        let sys = match compile(&m, &CompileOptions { energy: true }) { Ok(s) => s, Err(e) => { println!("{f}: {e}"); continue } };
        println!("== {f}: states {:?} deriv {:?} loops {:?}", sys.state_names(), sys.report.derivative, sys.report.loops);
        let mut x = sys.x0().to_vec();
        let n = x.len();
        let t_end = m.sim.t_end; let steps = 200000; let h = t_end / steps as f64;
        let mut k1 = vec![0.0; n]; let mut k2 = vec![0.0; n]; let mut k3 = vec![0.0; n]; let mut k4 = vec![0.0; n]; let mut tmp = vec![0.0; n];
        let mut t = 0.0;
        for _ in 0..steps {
            sys.rhs(t, &x, &mut k1);
            for i in 0..n { tmp[i] = x[i] + 0.5*h*k1[i]; } sys.rhs(t+0.5*h, &tmp, &mut k2);
            for i in 0..n { tmp[i] = x[i] + 0.5*h*k2[i]; } sys.rhs(t+0.5*h, &tmp, &mut k3);
            for i in 0..n { tmp[i] = x[i] + h*k3[i]; } sys.rhs(t+h, &tmp, &mut k4);
            for i in 0..n { x[i] += h/6.0*(k1[i]+2.0*k2[i]+2.0*k3[i]+k4[i]); }
            t += h;
        }
        let mut out = vec![0.0; sys.output_names().len()];
        sys.outputs(t, &x, &mut out);
        for (nm, v) in sys.output_names().iter().zip(&out) { print!("{nm}={v:.9} "); }
        println!();
    }
}
