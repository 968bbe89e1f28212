//! Throwaway parameter search (deleted after use).
mod scenario;

use fmu_controller::analysis::{LoopPlant, loop_margins};
use fmu_controller::{AxisParams, ControllerParams, Mode};
use fmu_plant::Params;
use scenario::{figures, simulate};

fn env_list(name: &str, dflt: &[f64]) -> Vec<f64> {
    std::env::var(name)
        .ok()
        .map(|s| s.split(',').map(|x| x.trim().parse().unwrap()).collect())
        .unwrap_or_else(|| dflt.to_vec())
}

fn margin_ok(a: &AxisParams, ts: f64) -> f64 {
    let mut worst = f64::INFINITY;
    for mode in [Mode::Dob, Mode::Pd, Mode::Pid] {
        let m = loop_margins(a, mode, ts, &LoopPlant::azimuth());
        if m.spectral_radius >= 1.0 || m.gain_margin_db < 6.0 {
            return -1.0;
        }
        worst = worst.min(m.phase_margin_deg);
    }
    worst
}

/// (score, details): score = max over runs of sse/target on phi and psi.
fn score(c: ControllerParams, quick: bool) -> (f64, String) {
    let mut worst: f64 = 0.0;
    let mut det = String::new();
    let scales: &[f64] = if quick { &[1.0] } else { &[1.0, 0.8, 1.2] };
    for &q in &[true, false] {
        for &s in scales {
            let p = Params::default();
            let plant = Params { quantize: q, C_phi: p.C_phi * s, ..p };
            let f = figures(&simulate(c, plant));
            let tgt = if q { 1.5 } else { 0.5 };
            let w = f.phi.worst_sse().max(f.psi.worst_sse()) / tgt;
            worst = worst.max(w);
            det += &format!(
                " [{}{s}: {}]",
                if q { "q" } else { "x" },
                f.phi.sse().iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(",")
            );
            if quick && w > 1.0 {
                return (worst, det);
            }
        }
    }
    (worst, det)
}

#[test]
#[ignore]
fn search() {
    let d = ControllerParams::default();
    let mut cands = Vec::new();
    for &tr in &env_list("TREST", &[0.3]) {
        for &cff in &env_list("CFF", &[0.001]) {
            for &tu in &env_list("TU", &[0.02]) {
                for &vo in &env_list("VOBS", &[0.0]) {
                    for &wr in &env_list("WREF", &[2.0]) {
                        for &k in &env_list("K", &[1.5]) {
                            for &k1 in &env_list("K1", &[2.5]) {
                                cands.push(AxisParams {
                                    t_rest: tr,
                                    c_ff: cff,
                                    t_u: tu,
                                    v_obs: vo,
                                    w_ref: wr,
                                    k,
                                    k1,
                                    ..d.phi
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    let quick = std::env::var("QUICK").is_ok();
    let threads = 2;
    let chunks: Vec<Vec<AxisParams>> = (0..threads)
        .map(|i| cands.iter().skip(i).step_by(threads).copied().collect())
        .collect();
    std::thread::scope(|s| {
        for ch in chunks {
            s.spawn(move || {
                for a in ch {
                    let pm = margin_ok(&a, d.ts);
                    let tag = format!(
                        "Trest {} Cff {} Tu {} vobs {} wref {} k {} k1 {}",
                        a.t_rest, a.c_ff, a.t_u, a.v_obs, a.w_ref, a.k, a.k1
                    );
                    if pm < 40.0 {
                        println!("SKIP {tag} pm {pm:.1}");
                        continue;
                    }
                    let (sc, det) = score(ControllerParams { phi: a, ..d }, quick);
                    println!("RES {sc:.3} {tag} pm {pm:.1}{det}");
                }
            });
        }
    });
}
