fn main() -> anyhow::Result<()> {
    gearbox_monitor::cli::main()
}
