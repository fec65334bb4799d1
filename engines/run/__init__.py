"""Run machinery: every parameter and its parser (params), the checks between them
(checks), what is computed before YADE starts (setup), the glue a scene calls (scene),
the run loop with its outputs, guard and restart (runner), yade-batch tables (batch) and the CPU
slots that keep concurrent runs to the cores (slots)."""
