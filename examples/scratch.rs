use slewlab::control::ConstantGain;
use slewlab::plant::{Plant, PlantParams, PointForce};
use slewlab::record::Recorder;
use slewlab::sim::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(64);
    let dt: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(1e-3);
    let force = args.get(3).is_some();
    let mut p = PlantParams::benchmark();
    if force { p.force = Some(PointForce { f: -0.01, x_f: 0.6 }); }
    let plant = Plant::new(p, n);
    let ir = plant.params.ir; let l0 = plant.params.l0;
    let t_end = if force {60.0} else {30.0};
    let mut sim = Simulation::new(plant, Box::new(ConstantGain::paper()), InitialState { theta: -std::f64::consts::FRAC_PI_3, theta_dot: 0.0 }, SimConfig::new(dt, t_end)).unwrap();
    let mut rec = Recorder::every(1);
    let s = sim.run(&mut [&mut rec]).unwrap();
    println!("{:?}", s);
    let th = rec.signal("hub/theta"); let tau = rec.signal("hub/torque"); let thdd = rec.signal("hub/theta_ddot");
    let s0 = rec.signal("beam/root_shear"); let m0 = rec.signal("beam/root_moment");
    let mut tr: f64 = 0.0; let mut tmax: f64 = 0.0;
    for i in 0..th.len() { let t = l0*s0[i]-m0[i]; let r = tau[i]-ir*thdd[i]; tr = tr.max((t-r).abs()); tmax = tmax.max(t.abs()); }
    println!("T residual {tr:.3e} (max |T| {tmax:.3e})");
    let pk = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    println!("peak tau {:.6e} peak M0 {:.6e} peak S0 {:.6e}", pk(tau), pk(m0), pk(s0));
    for t in [0usize, 1, 2, 10, 100, 1000, 5000, 10000, 20000, 29999, 59999] { if t < th.len() { println!("t={:.3} theta={:.10} tau={:.8e} M0={:.6e} S0={:.6e}", t as f64*dt, th[t], tau[t], m0[t], s0[t]); }}
    let rd = rec.signal("lyapunov/dM"); let rp = rec.signal("lyapunov/dM_predicted");
    let mx = rd.iter().zip(rp).fold(0.0f64, |a,(x,y)| a.max((x-y).abs()));
    println!("max |dM - predicted| = {mx:.3e}");
    let mut idx: Vec<usize> = (1..rd.len()).collect(); idx.sort_by(|&a,&b| (rd[b]-rp[b]).abs().total_cmp(&(rd[a]-rp[a]).abs()));
    for &i in idx.iter().take(6) { println!("step {i} dM {:.6e} pred {:.6e} diff {:.3e}", rd[i], rp[i], rd[i]-rp[i]); }
    for i in 1..6 { println!("step {i} dM {:.6e} pred {:.6e} diff {:.3e}", rd[i], rp[i], rd[i]-rp[i]); }
}
#[allow(dead_code)]
fn unused() {}
