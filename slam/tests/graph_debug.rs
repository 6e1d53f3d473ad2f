use slam::graph::*;
#[test]
fn trace() {
    let Ok(f) = std::env::var("GF") else { return };
    let g0 = read_graph_file(std::path::Path::new(&f)).unwrap().graph;
    for method in [Method::GaussNewton, Method::LevenbergMarquardt] {
        for it in 1..=40 {
            let mut g = g0.clone();
            let opts = SolverOptions { method, max_iterations: it, ..Default::default() };
            let t = std::time::Instant::now();
            let r = optimize(&mut g, &opts);
            let dt = t.elapsed().as_secs_f64()*1e3;
            match r { Ok(r) => { println!("{method:?} it={it} {:.6} {} {dt:.1}ms", r.chi2_final, r.converged); if r.converged {break;} }, Err(e) => {println!("{e}"); break;} }
        }
    }
}
#[test]
fn phases() {
    let Ok(f) = std::env::var("GF") else { return };
    let g0 = read_graph_file(std::path::Path::new(&f)).unwrap().graph;
    for _ in 0..5 {
        let t = std::time::Instant::now();
        let mut s = Solver::new(&g0).unwrap();
        let t1 = t.elapsed().as_secs_f64()*1e3;
        let mut g = g0.clone();
        let opts = SolverOptions { method: Method::GaussNewton, max_iterations: 1, ..Default::default() };
        let t = std::time::Instant::now();
        s.solve(&mut g, &opts).unwrap();
        let t2 = t.elapsed().as_secs_f64()*1e3;
        let t = std::time::Instant::now();
        s.solve(&mut g, &opts).unwrap();
        let t3 = t.elapsed().as_secs_f64()*1e3;
        println!("new {t1:.2}ms, solve1 {t2:.2}ms, solve1 again {t3:.2}");
    }
}
