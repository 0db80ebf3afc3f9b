"""YAML projects: schema, loader with file:line:col errors and its section checks
(:mod:`io_config.checks`), builder, shipped projects."""
