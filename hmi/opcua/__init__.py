"""OPC UA server of the process image, for SCADA, MES and other vendors' clients.

Written only against :class:`~hmi.plc_view.PlcView`, so that it runs wherever the PLC's
snapshots are available: beside the PLC or in a separate communication process.

The server (``hmi.opcua.server``) imports asyncua, which takes longer to import than the
rest of a ``plc`` command: it is imported from its module where it runs, never here, so
that reading the settings (``hmi.opcua.settings``) does not pay for it.
"""
