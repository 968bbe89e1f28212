//! `hil-runner`: co-simulate the CE 150 plant and controller FMUs (see `hil-runner --help`).

use clap::Parser;
use hil_runner::args::Cli;
use hil_runner::cli::main_with;
use hil_runner::output;
use realtime::signals;

fn main() {
    // Warnings and errors, and which libpython an FMU that embeds Python was given.
    let default = "warn,fmi_import::python=info";
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(default)).init();
    // A crash inside an FMU's code ends the master: say so, and how to contain it.
    if let Err(e) = signals::note_faults(
        "hil-runner: the process crashed (a fault such as SIGSEGV), most likely in the code of \
         an FMU it loaded; --isolate runs each FMU in a process of its own, which reports such \
         a crash with the results up to then\n",
    ) {
        eprintln!("warning: {e}");
    }
    let cli = Cli::parse();
    let code = match main_with(&cli) {
        Ok(code) => code,
        // The reader of standard output went away (`… | head`): nothing more to say.
        Err(e) if output::is_closed_pipe(&e) => 141,
        Err(e) => {
            eprintln!("error: {e:#}");
            // A stop signal that ended the command (while loading): the shell's convention.
            match signals::pending() {
                Some(sig) if sig != signals::LIVE_STOP => 128 + sig,
                _ => 1,
            }
        }
    };
    std::process::exit(code);
}
