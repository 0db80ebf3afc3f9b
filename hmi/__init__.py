"""The PLC's communication servers, each on the :class:`~hmi.plc_view.PlcView` protocol:
the web HMI (``web/``), the OPC UA server (``opcua/``), the Modbus TCP server
(``modbus/``), and the communication process that hosts them apart from the cycle
(``comm/``)."""
