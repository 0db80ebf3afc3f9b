"""A user's tests of the generic-I/O demo project (IEC standard blocks, no devices)."""

from pathlib import Path

PROJECT = Path(__file__).resolve().parents[1] / "io_config" / "demo_standard_blocks.yaml"


def test_lamp_blinks_with_the_half_period(plc_run):
    result = plc_run(PROJECT, cycles=120, record=["lamp", "blink_count", "fan"])
    # TON with PT 0.5 s on a 10 ms task: the lamp comes on after cycle 50's latch.
    result.assert_value("lamp", cycle=49, expected=False)
    result.assert_value("lamp", cycle=50, expected=True)
    result.assert_value("blink_count", cycle=50, expected=1)
    result.assert_value("fan", cycle=119, expected=True)
    result.assert_no_faults()


def test_a_shorter_half_period_blinks_faster(plc_run):
    result = plc_run(PROJECT, cycles=120, record=["blink_count"],
                     overrides=["variables.half_period.initial=0.1"])
    assert result.value("blink_count", cycle=-1) >= 5
