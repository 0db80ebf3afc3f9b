"""Schema of a project's ``hmi:`` section (which variables feed the HMI's views)."""

from __future__ import annotations

from runtime.schema import ListOf, MapOf, Record, Scalar

HMI_SCHEMA = Record({
    "host": Scalar("str", doc="default bind address (the --hmi option overrides it)"),
    "port": Scalar("int", minimum=0, maximum=65535),
    "tracking": MapOf(Scalar("any"), doc="variables of the workspace view"),
    "sensors": MapOf(Scalar("any"), doc="variables of the Hall heatmap"),
    "trends": ListOf(Scalar("str"), doc="variables drawn over the last minute"),
    "parameters": ListOf(Scalar("str"), doc="parameters the operator may write"),
    "title": Scalar("str"),
})
