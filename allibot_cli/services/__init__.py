"""Services: what the CLI calls. They load configs, build plants, run the core, store results."""
