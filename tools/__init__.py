"""The plc command line, simulators, the physics twin, benchmarks and experiment runners."""
