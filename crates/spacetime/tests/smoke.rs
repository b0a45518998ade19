use spacetime::launch::{bardeen_ray, CameraPlacement};
use spacetime::*;
#[test]
fn smoke() {
    let st = Spacetime::schwarzschild(1.0);
    for d in [1e3, 1e6] {
        let cam = CameraPlacement { distance: d, inclination: std::f64::consts::FRAC_PI_2, azimuth: 0.0 };
        let ray = bardeen_ray(&st, &cam, 10.0, 0.0).unwrap();
        let res = trace(&st, ray, &TraceOptions::default(), &mut NullObserver);
        let v0 = {
            let (dx, _, _) = st.hamilton(&ray.pos, &ray.p, 1.0);
            [dx[1], dx[2], dx[3]]
        };
        let photon_future = st.sky_direction(&ray.pos, &[0.0, -v0[0], -v0[1], -v0[2]], 1.0, 1);
        if let Fate::Escaped { direction, .. } = res.fate {
            let defl = linalg::angle_between(&photon_future, &[-direction[0], -direction[1], -direction[2]]);
            println!("D={d} steps={} rej={} defl={defl:.10} err={:.3e} H={:.2e} minr={}", res.steps, res.rejected, defl - 0.59039579, res.hamiltonian, res.min_radius);
        } else { println!("{:?}", res.fate); }
    }
}
#[test]
fn dbg_corr() {
    let x = [1000.0, 10.0, 0.0];
    let d = [1.0, 0.0, 0.0];
    let c = integrate::asymptotic_direction(&x, &d, 1.0);
    println!("corr {:?} angle {}", c, linalg::angle_between(&c, &d));
}
#[test]
fn timing() {
  for frac in [0.5, 1.0, 2.0, 4.0, 100.0] {
    let st = Spacetime::kerr(1.0, 0.9);
    let cam = CameraPlacement { distance: 1000.0, inclination: 60f64.to_radians(), azimuth: 0.0 };
    let n = 64;
    let t = std::time::Instant::now();
    let mut steps = 0; let mut rej = 0; let mut fates = std::collections::BTreeMap::new();
    for j in 0..n { for i in 0..n {
        let a = -15.0 + 30.0 * (i as f64 + 0.5) / n as f64;
        let b = -15.0 + 30.0 * (j as f64 + 0.5) / n as f64;
        let ray = bardeen_ray(&st, &cam, a, b).unwrap();
        let r = trace(&st, ray, &TraceOptions { max_step_fraction: frac, ..Default::default() }, &mut NullObserver);
        steps += r.steps; rej += r.rejected; *fates.entry(r.fate.name()).or_insert(0) += 1;
    }}
    let dt = t.elapsed().as_secs_f64();
    print!("frac {frac} ");
    println!("rays/s {:.0} steps/ray {:.1} rej/ray {:.1} {:?}", (n*n) as f64/dt, steps as f64/(n*n) as f64, rej as f64/(n*n) as f64, fates);
  }
}
#[test]
fn conservation_probe() {
    for tol in [1e-9, 1e-10, 1e-11] {
    let st = Spacetime::kerr(1.0, 0.9);
    let mut drifts = vec![]; let mut steps = 0;
    let mut seed = 12345u64;
    let mut rnd = || { seed ^= seed << 13; seed ^= seed >> 7; seed ^= seed << 17; (seed >> 11) as f64 / (1u64 << 53) as f64 };
    for _ in 0..1000 {
        let cam = CameraPlacement { distance: 1000.0, inclination: (0.05 + 0.9 * rnd()) * std::f64::consts::PI, azimuth: rnd() * 6.28 };
        let a = -12.0 + 24.0 * rnd(); let b = -12.0 + 24.0 * rnd();
        let ray = bardeen_ray(&st, &cam, a, b).unwrap();
        let opts = TraceOptions { tolerance: tol, ..Default::default() };
        let r = trace(&st, ray, &opts, &mut NullObserver);
        steps += r.steps;
        let q0 = st.conserved(&r.start.pos, &r.start.p, r.start.sheet).carter.unwrap();
        let q1 = st.conserved(&r.end.pos, &r.end.p, r.end.sheet).carter.unwrap();
        drifts.push(((q1 - q0) / q0.abs().max(1.0)).abs());
    }
    drifts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!("tol {tol:e}: median {:.2e} p99 {:.2e} max {:.2e} steps/ray {}", drifts[500], drifts[990], drifts[999], steps / 1000);
    }
}
#[test]
fn rhs_speed() {
    let st = Spacetime::kerr(1.0, 0.9);
    let n = 10_000_000;
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        let x = [0.0, 5.0 + (i % 100) as f64 * 0.01, 3.0, 2.0];
        let p = [1.0, 0.3, 0.5, 0.1];
        let (dx, dp, h) = st.hamilton(std::hint::black_box(&x), &p, 1.0);
        acc += dx[1] + dp[2] + h;
    }
    println!("ns/eval {:.1} {acc}", t.elapsed().as_secs_f64() * 1e9 / n as f64);
}
struct Bins([usize; 4]);
impl StepObserver for Bins {
    fn accept(&mut self, _f: &RayState, t: &RayState, _h: f64) -> bool {
        let r = (t.pos[1].powi(2) + t.pos[2].powi(2) + t.pos[3].powi(2)).sqrt();
        let i = if r > 1000.0 { 0 } else if r > 100.0 { 1 } else if r > 20.0 { 2 } else { 3 };
        self.0[i] += 1; true
    }
}
#[test]
fn step_bins() {
    let st = Spacetime::kerr(1.0, 0.9);
    let cam = CameraPlacement { distance: 1000.0, inclination: 60f64.to_radians(), azimuth: 0.0 };
    let n = 32; let mut b = Bins([0; 4]);
    for j in 0..n { for i in 0..n {
        let a = -15.0 + 30.0 * (i as f64 + 0.5) / n as f64;
        let bb = -15.0 + 30.0 * (j as f64 + 0.5) / n as f64;
        let ray = bardeen_ray(&st, &cam, a, bb).unwrap();
        trace(&st, ray, &TraceOptions::default(), &mut b);
    }}
    println!("bins per ray >1000 {:.1} 100-1000 {:.1} 20-100 {:.1} <20 {:.1}", b.0[0] as f64/1024.0, b.0[1] as f64/1024.0, b.0[2] as f64/1024.0, b.0[3] as f64/1024.0);
}
