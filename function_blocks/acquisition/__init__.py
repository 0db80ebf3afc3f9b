"""ADC acquisition: raw Hall-sensor counts to a calibrated, baseline-free field (mT)."""
