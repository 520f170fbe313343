# RWI B12 base: calibration and line settings (docs/b12.md). Every key is optional.
baud: 19200                          # 8N1, no flow control; DIP switches 1-3 set the rate
translate_counts_per_m: 12800        # ~128 counts per cm ("T> 400 ~ 8cm"); calibrate this unit
rotate_counts_per_rev: 1024          # "400 ~ 360 degrees"
watchdog_period_s: 0.15              # WD: base halts both axes unless re-armed within this
report_period_s: 0.1                 # SP: periodic status report (SD A0A7A)
max_translate_velocity_mps: 0.40     # TV is clamped to this
max_translate_acceleration_mps2: 0.50
max_rotate_velocity_radps: 1.50
max_rotate_acceleration_radps2: 3.00
reply_timeout_s: 2.0                 # a query unanswered this long is a timeout
reconnect_backoff_initial_s: 0.1     # first pause before reopening a lost line, doubling
reconnect_backoff_max_s: 2.0
