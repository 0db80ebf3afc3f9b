"""OPC UA server of the process image, for SCADA, MES and other vendors' clients.

Written only against :class:`~hmi.plc_view.PlcView`, so that it runs wherever the PLC's
snapshots are available: beside the PLC or in a separate communication process.
"""

from hmi.opcua.server import OpcUaServer, make_opcua_server
from hmi.opcua.settings import OpcUaSettings

__all__ = ["OpcUaServer", "OpcUaSettings", "make_opcua_server"]
