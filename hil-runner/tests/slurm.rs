//! The sweep on a real Slurm cluster: munged, slurmctld and slurmd (Debian's `munge` and
//! `slurm-wlm`, installed by scripts/bootstrap.sh) started here as a one-node cluster on
//! localhost; the shipped job-array script runs 4 shards, the shipped merge script (a job
//! depending on the array) merges them, and the result must be the bytes one process writes.

mod common;

use common::{hil, require_fmus, text, workspace};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The cluster's daemons, stopped when the test ends however it ends.
struct Cluster {
    dir: tempfile::TempDir,
    daemons: Vec<Child>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for d in &mut self.daemons {
            let _ = d.kill();
            let _ = d.wait();
        }
    }
}

impl Cluster {
    fn conf(&self) -> PathBuf {
        self.dir.path().join("slurm.conf")
    }

    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", self.conf());
        c
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn found(program: &str) -> Option<PathBuf> {
    ["/usr/sbin", "/usr/bin", "/sbin", "/bin"]
        .iter()
        .map(|d| Path::new(d).join(program))
        .find(|p| p.is_file())
}

fn user() -> String {
    let out = Command::new("id").arg("-un").output().unwrap();
    String::from_utf8(out.stdout).unwrap().trim().to_string()
}

/// Starts munged, slurmctld and slurmd in a scratch directory; waits until the node is idle.
fn start() -> Result<Cluster, String> {
    let [munged, slurmctld, slurmd] = ["munged", "slurmctld", "slurmd"].map(|p| {
        found(p).ok_or(format!(
            "{p} is not installed (scripts/bootstrap.sh installs it)"
        ))
    });
    let (munged, slurmctld, slurmd) = (munged?, slurmctld?, slurmd?);
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().to_path_buf();
    let p = |n: &str| root.join(n).to_str().unwrap().to_string();
    for sub in ["state", "spool"] {
        std::fs::create_dir(root.join(sub)).unwrap();
    }
    let key: Vec<u8> = (0..1024u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    std::fs::write(p("munge.key"), key).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p("munge.key"), std::fs::Permissions::from_mode(0o400)).unwrap();
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let user = user();
    let conf = format!(
        "ClusterName=ce150test\nSlurmctldHost=localhost\nSlurmUser={user}\nSlurmdUser={user}\n\
         AuthType=auth/munge\nAuthInfo=socket={sock}\nCredType=cred/munge\n\
         SlurmctldPort={cport}\nSlurmdPort={dport}\nStateSaveLocation={state}\n\
         SlurmdSpoolDir={spool}\nSlurmctldPidFile={cpid}\nSlurmdPidFile={dpid}\n\
         SlurmctldLogFile={clog}\nSlurmdLogFile={dlog}\nProctrackType=proctrack/linuxproc\n\
         TaskPlugin=task/none\nSwitchType=switch/none\nMpiDefault=none\nReturnToService=2\n\
         SchedulerType=sched/builtin\nSelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n\
         JobCompType=jobcomp/none\nAccountingStorageType=accounting_storage/none\n\
         JobAcctGatherType=jobacct_gather/none\n\
         NodeName=localhost CPUs={cpus} State=UNKNOWN\n\
         PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP\n",
        sock = p("munge.sock"),
        cport = free_port(),
        dport = free_port(),
        state = p("state"),
        spool = p("spool"),
        cpid = p("slurmctld.pid"),
        dpid = p("slurmd.pid"),
        clog = p("slurmctld.log"),
        dlog = p("slurmd.log"),
    );
    std::fs::write(p("slurm.conf"), conf).unwrap();
    let mut cluster = Cluster {
        dir,
        daemons: Vec::new(),
    };
    let spawn = |c: &mut Command| {
        c.stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| format!("{c:?}: {e}"))
    };
    cluster.daemons.push(spawn(
        Command::new(&munged)
            .arg("-F")
            .arg("-f")
            .arg(format!("--socket={}", p("munge.sock")))
            .arg(format!("--key-file={}", p("munge.key")))
            .arg(format!("--log-file={}", p("munged.log")))
            .arg(format!("--pid-file={}", p("munged.pid")))
            .arg(format!("--seed-file={}", p("munged.seed"))),
    )?);
    let waited = |what: &str, ok: &dyn Fn() -> bool| -> Result<(), String> {
        let t = Instant::now();
        while !ok() {
            if t.elapsed() > Duration::from_secs(30) {
                return Err(format!("{what} did not come up within 30 s"));
            }
            std::thread::sleep(Duration::from_millis(200));
        }
        Ok(())
    };
    waited("munged", &|| Path::new(&p("munge.sock")).exists())?;
    let conf = cluster.conf();
    cluster.daemons.push(spawn(
        Command::new(&slurmctld).arg("-D").arg("-f").arg(&conf),
    )?);
    cluster.daemons.push(spawn(
        Command::new(&slurmd)
            .args(["-D", "-N", "localhost", "-f"])
            .arg(&conf),
    )?);
    waited("the node", &|| {
        cluster
            .command("sinfo")
            .args(["-h", "-o", "%T"])
            .output()
            .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "idle")
    })
    .map_err(|e| {
        let log = |n: &str| std::fs::read_to_string(p(n)).unwrap_or_default();
        format!(
            "{e}\nslurmctld.log:\n{}\nslurmd.log:\n{}",
            log("slurmctld.log"),
            log("slurmd.log")
        )
    })?;
    Ok(cluster)
}

#[test]
#[ignore = "needs dist/*.fmu (cargo xtask fmus) and Slurm (scripts/bootstrap.sh); cargo xtask test runs it"]
fn a_slurm_job_array_and_its_merge_job_write_what_one_process_writes() {
    require_fmus();
    if found("sbatch").is_none() {
        eprintln!(
            "SKIPPED: Slurm is not installed (scripts/bootstrap.sh installs slurmctld, slurmd, \
             slurm-client and munge from Debian)"
        );
        return;
    }
    let cluster = match start() {
        Ok(c) => c,
        Err(e) => panic!("the one-node cluster did not start: {e}"),
    };
    let work = tempfile::tempdir().unwrap();
    let spec = work.path().join("spec.toml");
    std::fs::write(
        &spec,
        "modes = [\"dob\", \"pd\"]\nsamples = 3\nseed = 5\nstop_time = 2.0\n[[vary]]\n\
         names = [\"plant.a_psi\", \"plant.T2\"]\ndist = \"uniform\"\nspread = 0.2\n",
    )
    .unwrap();
    let out = work.path().join("cluster");
    let runner = env!("CARGO_BIN_EXE_hil-runner");
    let sbatch = |args: &[&str]| {
        let o = cluster
            .command("sbatch")
            .current_dir(workspace())
            .env("HIL_RUNNER", runner)
            .args(args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "sbatch {args:?}: {}{}",
            text(&o.stdout),
            text(&o.stderr)
        );
        text(&o.stdout).trim().to_string()
    };
    let spec_s = spec.to_str().unwrap();
    let out_s = out.to_str().unwrap();
    let logs = work.path().join("%x-%A_%a.out");
    let array = sbatch(&[
        "--parsable",
        "--wait",
        "--array=0-3",
        "--cpus-per-task=1",
        &format!("--output={}", logs.display()),
        "examples/slurm/sweep.sbatch",
        spec_s,
        out_s,
    ]);
    let array = array.split(';').next().unwrap().to_string();
    sbatch(&[
        "--wait",
        &format!("--dependency=afterok:{array}"),
        &format!("--output={}", work.path().join("merge-%j.out").display()),
        "examples/slurm/merge.sbatch",
        out_s,
    ]);
    for k in 0..4 {
        assert!(
            out.join(format!("shard-{k}/runs.csv")).is_file(),
            "shard {k} missing"
        );
    }
    let one = work.path().join("one");
    let o = hil(&["sweep", spec_s, "--out", one.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in ["runs.csv", "summary.json"] {
        assert_eq!(
            std::fs::read(out.join("merged").join(f)).unwrap(),
            std::fs::read(one.join(f)).unwrap(),
            "{f}: the cluster's merge differs from one process"
        );
    }
}
