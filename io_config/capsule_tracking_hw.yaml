# The capsule tracking machine on real hardware: four CiA 402 winch drives on a
# SocketCAN interface and the Hall ADC as a Modbus TCP analog-input module. No simulator
# is started; the PLC reaches its devices only through these addresses. Override them
# from the command line, e.g.
#   plc run io_config/capsule_tracking_hw.yaml --set devices.adc.host=192.168.1.50 \
#       --set devices.drives.channel=can1
# Commission it against the simulators first (see the README):
#   plc sim drives io_config/capsule_tracking_hw.yaml --interface socketcan --channel vcan0
#   plc sim adc io_config/capsule_tracking_hw.yaml --port 5020
extends: capsule_tracking.yaml

project:
  name: capsule-tracking-hw

devices:
  adc:
    host: 192.168.1.50
    port: 502
    timeout_ms: 4
    retries: 1
  drives:
    interface: socketcan
    channel: can0
    bitrate: 1000000
    boot_timeout_ms: 5000
    sdo_timeout_ms: 500

# Real sensors: no true magnet variables to show, no simulated machine.
simulation: null
hmi:
  tracking:
    true_x: null
    true_y: null
