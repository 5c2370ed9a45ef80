"""Speed targets of the benchmark (µs, median step of the largest exercise hierarchy).

Reported in report.md and drawn in its figures; never asserted by a test.
"""

TARGET_CASCADE_US = 300.0
TARGET_ICAT_US = 1000.0
