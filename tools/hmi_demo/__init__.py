"""`python -m tools.hmi_demo`: the HMI page against a synthetic PLC, without the runtime."""
