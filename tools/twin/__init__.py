"""Physics twin: magnet, Hall array and cable robot with the standard error model."""
