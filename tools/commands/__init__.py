"""The `plc` subcommands other than run and the compliance tools: one module per command,
and the terminal conventions they share.
"""
