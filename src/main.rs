fn main() -> std::process::ExitCode {
    gearbox_monitor::cli::main()
}
