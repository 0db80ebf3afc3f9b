# A demo project that uses only IEC 61131-3 standard blocks: a 1 Hz blinker made of
# two TONs, a counter of blinks, an edge trigger and a TOF run-on, on a 10 ms task.
project:
  name: standard-blocks-demo
  description: Blinker, counter and run-on timer from the IEC standard blocks

plc:
  base_tick_ms: 1
  watchdog_reaction: warn

tasks:
  main:
    interval_ms: 10
    priority: 10
    watchdog_ms: 10
    watchdog_sensitivity: 3
    budgets: {exec_p99_ms: 1.0, exec_max_ms: 5.0, lateness_p99_ms: 2.0, overruns: 0}
    blocks: [on_time, off_time, blinks, blink_edge, run_on]
  slow:
    interval_ms: 100
    priority: 20
    blocks: [slow_counter]

variables:
  lamp:        {type: BOOL, area: output, address: "%QX0.0", description: blinking lamp}
  lamp_off:    {type: BOOL}
  blink_count: {type: INT, address: "%MW2"}
  five_blinks: {type: BOOL}
  blink_pulse: {type: BOOL}
  fan:         {type: BOOL, area: output, address: "%QX0.1", safe_value: false}
  reset:       {type: BOOL, writable: true, description: reset the blink counter}
  ticks_100ms: {type: INT}
  half_period: {type: TIME, initial: 0.5, writable: true, min: 0.02, max: 10.0, unit: s}

blocks:
  on_time:
    type: TON
    inputs: {IN: NOT lamp_off, PT: half_period}
    outputs: {Q: lamp}
  off_time:
    type: TON
    inputs: {IN: lamp, PT: half_period}
    outputs: {Q: lamp_off}
  blinks:
    type: CTU
    inputs: {CU: lamp, R: reset, PV: 5}
    outputs: {Q: five_blinks, CV: blink_count}
  blink_edge:
    type: R_TRIG
    inputs: {CLK: lamp}
    outputs: {Q: blink_pulse}
  run_on:
    type: TOF
    inputs: {IN: lamp, PT: 2.0}
    outputs: {Q: fan}
  slow_counter:
    type: CTU
    inputs: {CU: NOT five_blinks, R: false, PV: 32767}
    outputs: {CV: ticks_100ms}

trace:
  variables: [lamp, lamp_off, blink_count, fan]
