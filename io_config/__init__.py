"""YAML projects: schema, loader with file:line:col errors, builder, shipped projects."""
