//! The `droplet` command-line tool: parses, calls the library, prints.

mod cli;

fn main() {
    // Ctrl-C during a long write must not leave `.NAME.PID.tmp` files behind; 130 = 128 + SIGINT.
    let _ = ctrlc::set_handler(|| {
        droplet::atomic::remove_temporaries();
        std::process::exit(130);
    });
    std::process::exit(cli::run());
}
