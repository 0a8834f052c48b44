"""The pure core: gait, guidance, episode loop and objective. No I/O, no heavy imports."""
