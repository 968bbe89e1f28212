#[path = "../tests/scenario/mod.rs"]
mod scenario;

use fmu_controller::ControllerParams;
use fmu_plant::Params;

fn set(c: &mut ControllerParams, k: &str, v: f64) {
    let (name, axis) = match k.rsplit_once('_') {
        Some((n, a)) if a == "psi" || a == "phi" => (n, Some(a)),
        _ => (k, None),
    };
    if let Some(a) = axis {
        let p = if a == "psi" { &mut c.psi } else { &mut c.phi };
        match name {
            "k" => p.k = v,
            "k1" => p.k1 = v,
            "l1" => p.l1 = v,
            "l2" => p.l2 = v,
            "tv" => p.t_vel = v,
            "tm" => p.t_motor = v,
            "cff" => p.c_ff = v,
            "fcb" => p.fc_band = v.to_radians(),
            "trest" => p.t_rest = v,
            "dumax" => p.du_max = v,
            "wref" => p.w_ref = v,
            "vobs" => p.v_obs = v,
            "tu" => p.t_u = v,
            "db" => p.db = v.to_radians(),
            _ => panic!("unknown {k}"),
        }
    } else {
        match name {
            "tc" => c.tc_ff = v,
            "kr" => c.k_r_ff = v,
            _ => panic!("unknown {k}"),
        }
    }
}

fn main() {
    let mut c = ControllerParams::default();
    let mut plant = Params::default();
    let mut dump: Option<String> = None;
    for a in std::env::args().skip(1) {
        if a == "q" {
            plant.quantize = true;
        } else if let Some(d) = a.strip_prefix("dump:") {
            dump = Some(d.to_string());
        } else if a == "paper" {
            c = ControllerParams::paper();
        } else if let Some((k, v)) = a.split_once('=') {
            set(&mut c, k, v.parse().unwrap());
        }
    }
    use fmu_controller::analysis::{LoopPlant, loop_margins};
    use fmu_controller::Mode;
    for mode in [Mode::Dob, Mode::Pd, Mode::Pid] {
        let a = loop_margins(&c.psi, mode, c.ts, &LoopPlant::elevation());
        let b = loop_margins(&c.phi, mode, c.ts, &LoopPlant::azimuth());
        println!("{mode:?}: psi PM {:.1} wc {:.2} GM {:.1} | phi PM {:.1} wc {:.2} GM {:.1}",
            a.phase_margin_deg, a.crossover_rad_s, a.gain_margin_db, b.phase_margin_deg, b.crossover_rad_s, b.gain_margin_db);
    }
    let tr = scenario::simulate(c, plant);
    let f = scenario::figures(&tr);
    if let Some(d) = dump {
        use std::io::Write;
        let mut w = std::io::BufWriter::new(std::fs::File::create(d).unwrap());
        writeln!(w, "t,psi,phi,psi_ref,phi_ref,u1,u2,yref_psi,yref_phi,dhat_psi,dhat_phi,omega2,tau_r").unwrap();
        for i in (0..tr.t.len()).step_by(10) {
            let o = &tr.out[i];
            writeln!(w, "{},{},{},{},{},{},{},{},{},{},{},{},{}", tr.t[i], tr.psi[i].to_degrees(), tr.phi[i].to_degrees(),
                tr.psi_ref[i].to_degrees(), tr.phi_ref[i].to_degrees(), tr.u1[i], tr.u2[i], o.y_ref_psi.to_degrees(), o.y_ref_phi.to_degrees(),
                o.tau_dis_hat_psi, o.tau_dis_hat_phi, tr.plant[i].omega2, tr.plant[i].tau_r).unwrap();
        }
    }
    println!("{}", scenario::summary("run", &f));
    let strain = |u: &[f64]| u.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>();
    let changes = |y: &[f64]| y.windows(2).filter(|w| w[1] != w[0]).count();
    println!("changes psi {} phi {}", changes(&tr.psi), changes(&tr.phi));
    let win = |u: &[f64], a: f64, b: f64| {
        let (i, j) = ((a / 1e-3) as usize, (b / 1e-3) as usize);
        strain(&u[i..j])
    };
    for (a, b) in [
        (0.0, 5.0),
        (5.0, 15.0),
        (15.0, 20.0),
        (20.0, 30.0),
        (30.0, 35.0),
        (35.0, 45.0),
        (45.0, 50.0),
        (50.0, 60.0),
    ] {
        println!(
            "  [{a:>4}, {b:>4}) u1 {:7.2} u2 {:7.2} dpsi {} dphi {}",
            win(&tr.u1, a, b),
            win(&tr.u2, a, b),
            changes(&tr.psi[(a / 1e-3) as usize..(b / 1e-3) as usize]),
            changes(&tr.phi[(a / 1e-3) as usize..(b / 1e-3) as usize])
        );
    }
    println!(
        "strain u1 {:.2} u2 {:.2}  lift {:.1}°",
        strain(&tr.u1),
        strain(&tr.u2),
        scenario::liftoff_phi_excursion_deg(&f)
    );
}
